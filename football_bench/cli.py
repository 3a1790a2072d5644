"""The ``football-bench`` command line."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

TASK_CHOICES = ("pass", "chip")


def _study(args: argparse.Namespace) -> int:
    from football_bench.study import format_study, uncertainty_study

    start = time.perf_counter()
    result = uncertainty_study(n_kicks=args.kicks, n_flights=args.flights, seed=args.seed, engine=args.engine)
    print(format_study(result))
    print(f"\n{args.kicks * args.flights} flights on the {args.engine} engine in {time.perf_counter() - start:.2f} s")
    return 0


def _tasks(name: str) -> list[str]:
    return list(TASK_CHOICES) if name == "all" else [name]


def _validate(args: argparse.Namespace) -> int:
    from football_bench.evaluation.validate import validate_agent

    for name in _tasks(args.task):
        print(validate_agent(args.agent, name))
    return 0


def _out_path(out: Path | None, task: str, n_tasks: int) -> Path | None:
    if out is None or n_tasks == 1:
        return out
    return out.with_name(f"{out.stem}.{task}{out.suffix or '.json'}")


def _evaluate(args: argparse.Namespace) -> int:
    from football_bench.evaluation import PUBLIC, evaluate, hidden_seed, load_agent, task_spec, write_result
    from football_bench.evaluation.report import format_result
    from football_bench.tasks import get_task

    seed = hidden_seed(args.hidden_seed_file) if args.hidden else PUBLIC
    names = _tasks(args.task)
    for name in names:
        task = get_task(name)
        loaded = load_agent(args.agent, task_spec(task))
        result = evaluate(
            loaded.agent,
            task,
            seed=seed,
            engine=args.engine,
            agent_name=loaded.name,
            agent_file=loaded.path,
            agent_sha256=loaded.sha256,
            act_batch=args.batch,
            progress=not args.quiet,
            where=str(args.agent),
        )
        print(format_result(result.doc))
        path = _out_path(args.out, name, len(names))
        if path is not None:
            write_result(result.doc, path)
            print(f"result written to {path}")
        if args.plots is not None:
            from football_bench.plots import evaluation_plots

            for written in evaluation_plots(loaded.agent, task, result, args.plots, seed=seed, engine=args.engine):
                print(f"plot written to {written}")
        print()
    return 0


def _compare(args: argparse.Namespace) -> int:
    from football_bench.evaluation import compare, read_result
    from football_bench.evaluation.report import format_comparison

    a, b = read_result(args.a), read_result(args.b)
    print(format_comparison(a, b, compare(a, b)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="football-bench",
        description="MuJoCo football-kick benchmark for immediate-return reinforcement learning.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    study = sub.add_parser("study", help="the paper's uncertainty study (Figure 2): how far Table 3 scatters a kick")
    study.add_argument("--kicks", type=int, default=20, help="random kicks from the reference mix (default 20)")
    study.add_argument("--flights", type=int, default=100, help="uncertain flights per kick (default 100)")
    study.add_argument("--seed", type=int, default=0, help="seed of kicks and parameters (default 0)")
    study.add_argument("--engine", choices=["fast", "mujoco"], default="fast", help="simulator engine (default fast)")
    study.set_defaults(run=_study)

    validate = sub.add_parser("validate", help="check in seconds that an agent file follows the submission contract")
    validate.add_argument("agent", type=Path, help="a Python file that defines `class Agent`")
    validate.add_argument("--task", choices=[*TASK_CHOICES, "all"], default="all")
    validate.set_defaults(run=_validate)

    ev = sub.add_parser("evaluate", help="evaluate an agent file under SPEC §7 (Re, t_a, R_r, R_r@50)")
    ev.add_argument("agent", type=Path, help="a Python file that defines `class Agent`")
    ev.add_argument("--task", choices=[*TASK_CHOICES, "all"], default="all")
    ev.add_argument("--out", type=Path, help="result JSON to write (with --task all: OUT.pass.json and OUT.chip.json)")
    ev.add_argument("--engine", choices=["fast", "mujoco"], default="fast", help="simulator engine (default fast)")
    ev.add_argument("--hidden", action="store_true", help="evaluate on the hidden seed (verified runs)")
    ev.add_argument("--hidden-seed-file", type=Path, help="file outside the repository holding the hidden seed")
    ev.add_argument("--batch", type=int, default=1000, help="observations per `act` call (default 1000)")
    ev.add_argument("--plots", type=Path, help="also write landing and reliability plots into this folder")
    ev.add_argument("--quiet", action="store_true", help="no progress bar")
    ev.set_defaults(run=_evaluate)

    cmp = sub.add_parser("compare", help="paired comparison of two result files (difference in Re, McNemar)")
    cmp.add_argument("a", type=Path)
    cmp.add_argument("b", type=Path)
    cmp.set_defaults(run=_compare)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    for name in ("kicks", "flights", "batch"):
        if getattr(args, name, 1) < 1:
            print(f"football-bench: error: --{name} must be at least 1", file=sys.stderr)
            return 2
    from football_bench.evaluation import AgentError, CompareError, ResultFileError

    try:
        return args.run(args)
    except (AgentError, ResultFileError, CompareError, ValueError) as exc:
        print(f"football-bench: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("football-bench: interrupted; no partial result file was written.", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
