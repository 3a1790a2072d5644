"""The ``football-bench`` command line."""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from football_bench.aero_validation import add_validate_physics_parser
from football_bench.algorithms import REPRODUCED, TRAINABLE
from football_bench.algorithms.run_agent import agent_file
from football_bench.cluster import FANNED_BATCH, add_backend_options, check_backend
from football_bench.evaluation.limits import add_agent_process_options, limits_from_args
from football_bench.physics.aero import AERO_NAMES, DEFAULT_AERO
from football_bench.service.commands import add_serve_parser, add_submit_options, submit_to_server
from football_bench.tasks import TASKS, known_tasks, task_name
from football_bench.version import __version__

TRACEBACK_ENV = "FOOTBALL_BENCH_TRACEBACK"
"""Set, an unexpected error shows its traceback rather than a one-line message."""


def _study(args: argparse.Namespace) -> int:
    from football_bench.study import format_study, uncertainty_study

    start = time.perf_counter()
    result = uncertainty_study(n_kicks=args.kicks, n_flights=args.flights, seed=args.seed, engine=args.engine)
    print(format_study(result))
    print(f"\n{args.kicks * args.flights} flights on the {args.engine} engine in {time.perf_counter() - start:.2f} s")
    return 0


def _tasks(name: str) -> list[str]:
    return list(TASKS) if name == "all" else [name]


def _validate(args: argparse.Namespace) -> int:
    from football_bench.evaluation.validate import validate_agent

    for name in _tasks(args.task):
        with agent_file(args.agent) as path:
            print(
                validate_agent(
                    path, name, limits=limits_from_args(args), isolation=args.isolation, where=str(args.agent)
                )
            )
    return 0


def _out_path(out: Path | None, task: str, n_tasks: int) -> Path | None:
    if out is None or n_tasks == 1:
        return out
    return out.with_name(f"{out.stem}.{task}{out.suffix or '.json'}")


def _evaluate_file(args: argparse.Namespace, name: str, seed, secrets=()):
    """Evaluate the agent file ``args.agent`` on task ``name`` and ``seed``, in its own process."""
    from football_bench.evaluation.sandbox import evaluate_file
    from football_bench.tasks import get_task

    task = get_task(name)
    backend, fanned = getattr(args, "backend", "local"), None
    check_backend(backend, getattr(args, "address", None))
    if backend == "ray":
        from football_bench.evaluation.fanout import FannedAgent

        fanned = functools.partial(FannedAgent, address=args.address)
    with agent_file(args.agent) as path:
        result = evaluate_file(
            path,
            task,
            seed=seed,
            engine=getattr(args, "engine", "fast"),
            aero=getattr(args, "aero", DEFAULT_AERO),
            batch=args.batch or (FANNED_BATCH if backend == "ray" else 1000),
            limits=limits_from_args(args),
            isolation=args.isolation,
            secrets=(args.hidden_seed_file, *secrets),
            progress=not args.quiet,
            where=str(args.agent),
            source=None if path == args.agent else args.agent,
            agent_process=fanned,
        )
    return task, result


def _evaluate(args: argparse.Namespace) -> int:
    from football_bench.evaluation import PUBLIC, hidden_seed, write_result
    from football_bench.evaluation.report import format_result

    seed = hidden_seed(args.hidden_seed_file) if args.hidden else PUBLIC
    names = _tasks(args.task)
    for name in names:
        task, result = _evaluate_file(args, name, seed)
        print(format_result(result.doc))
        path = _out_path(args.out, name, len(names))
        if path is not None:
            write_result(result.doc, path)
            print(f"result written to {path}")
        if args.plots is not None:
            from football_bench.plots import evaluation_plots

            for written in evaluation_plots(task, result, args.plots):
                print(f"plot written to {written}")
        print()
    return 0


def _train(args: argparse.Namespace) -> int:
    overrides = {
        "seed": args.seed,
        "total_samples": args.total_samples,
        "time_budget_s": args.time_budget,
        "eval_every_samples": args.eval_every,
        "n_validation_states": args.validation_states,
        "hidden": args.hidden,
    }
    if args.algorithm == "irrl":
        from football_bench.algorithms.irrl import IRRLConfig
        from football_bench.algorithms.train import train_irrl as train

        overrides.update(repeats=args.k, target_networks=True if args.target_networks else None, device=args.device)
        config = (
            IRRLConfig.from_toml(args.config, **overrides)
            if args.config
            else IRRLConfig.for_task(args.task, args.setting, **overrides)
        )
        label = f"{args.task}-{config.setting}"
    else:
        from football_bench.algorithms.baselines import BaselineConfig
        from football_bench.algorithms.baselines import train_baseline as train

        if args.k is not None or args.target_networks or args.setting != "fast" or args.device is not None:
            raise ValueError("--k, --target-networks, --setting and --device are IRRL's; the baselines take --config.")
        overrides["task"] = args.task
        if args.config:
            config = BaselineConfig.from_toml(args.config, **overrides)
            if config.algorithm != args.algorithm:
                raise ValueError(f"{args.config} is a config for {config.algorithm!r}, not {args.algorithm!r}.")
        else:
            config = BaselineConfig.for_algorithm(args.algorithm, **overrides)
        label = args.task
    if config.task != args.task:
        raise ValueError(f"{args.config} is a config for {config.task!r}, not {args.task!r}.")
    out = args.out or Path("runs") / f"{args.algorithm}-{label}-seed{config.seed}"
    summary = train(config, out, resume=args.resume, progress=not args.quiet, wandb=args.wandb)
    from football_bench.algorithms.train import format_summary

    print(format_summary(summary))
    print(f"run written to {out} (summary.json; TensorBoard: tensorboard --logdir {out})")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from football_bench.reproduce import reproduce

    _, failed = reproduce(
        args.budget,
        out=args.out,
        report_path=args.report,
        jobs=args.jobs,
        algorithms=tuple(args.algorithms) if args.algorithms else None,
        tasks=tuple(_tasks(args.task)),
        seeds=tuple(args.seeds) if args.seeds else None,
        report_only=args.report_only,
        backend=args.backend,
        address=args.address,
        storage=args.storage,
    )
    if failed:
        print(f"football-bench: error: {len(failed)} runs failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _render(args: argparse.Namespace) -> int:
    from football_bench.evaluation import AgentProcess, task_spec
    from football_bench.render import STILL_SUFFIX, check_media_path, render_kicks, write_media
    from football_bench.tasks import get_task

    still = check_media_path(args.out).suffix.lower() == STILL_SUFFIX
    task = get_task(args.task)
    start = time.perf_counter()
    with (
        agent_file(args.agent) as path,
        AgentProcess(
            path, task_spec(task), limits=limits_from_args(args), isolation=args.isolation, where=str(args.agent)
        ) as agent,
    ):
        frames = render_kicks(
            task,
            agent,
            agent.name,
            seed=args.seed,
            n_states=args.states,
            camera=args.camera,
            width=args.width,
            height=args.height,
            last_only=still,
        )
    path = write_media(frames, args.out)
    elapsed = time.perf_counter() - start
    size = f"{frames[0].shape[1]}x{frames[0].shape[0]}"
    length = "the last frame" if still else f"{len(frames)} frames ({len(frames) / 30:.1f} s at 30 fps)"
    print(f"{path}: {length} of {size}, rendered in {elapsed:.1f} s")
    return 0


def _submit(args: argparse.Namespace) -> int:
    if args.server is not None:
        return submit_to_server(args)
    from football_bench.leaderboard import submit

    for path in args.results:
        print(f"{path}: accepted as {submit(path)}")
    return 0


def _leaderboard(args: argparse.Namespace) -> int:
    from football_bench import leaderboard as lb

    if args.action == "build":
        if args.from_url is not None:
            from football_bench.service.client import mirror

            for path in mirror(args.from_url, lb.LEADERBOARD_DIR):
                print(f"mirrored {path}")
        for path in lb.build():
            print(f"written {path}")
        return 0
    if args.action == "register-seed":
        for line in lb.register_seed(args.hidden_seed_file):
            print(line)
        return 0
    if args.agent is None:
        raise ValueError("leaderboard verify needs the agent file: football-bench leaderboard verify agent.py")
    from football_bench.evaluation import hidden_seed, write_result
    from football_bench.evaluation.signing import sign

    seed = hidden_seed(args.hidden_seed_file)
    key_file, key = lb.verifier_key(args.hidden_seed_file, args.signing_key)
    for name in _tasks(args.task):
        task, result = _evaluate_file(args, name, seed, secrets=(key_file,))
        if result.doc["isolation"] != "sandbox" and not args.allow_unsandboxed:
            raise ValueError(
                f"{args.agent}: bubblewrap could not run here, so the agent ran as a plain process "
                "(isolation: process); a verified entry needs the sandbox. Install bubblewrap, or pass "
                "--allow-unsandboxed to accept the weaker isolation on purpose."
            )
        with tempfile.TemporaryDirectory() as scratch:
            path = write_result(sign(result.doc, key), Path(scratch) / "verified.json")
            entry = lb.submit(path)
        print(f"{task.id}: Re {100 * result.re:.1f} % on the hidden seed; signed, verified entry {entry}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from football_bench.evaluation import compare, read_result
    from football_bench.evaluation.report import format_comparison

    a, b = read_result(args.a), read_result(args.b)
    print(format_comparison(a, b, compare(a, b)))
    return 0


def _diagnose(args: argparse.Namespace) -> int:
    from football_bench.algorithms.diagnose import diagnose, format_diagnosis, plot_diagnosis

    doc = diagnose(args.run_dir, n_states=args.states, flights=args.flights)
    out = args.out or args.run_dir
    out.mkdir(parents=True, exist_ok=True)
    (out / "diagnosis.json").write_text(json.dumps(doc, indent=1) + "\n")
    plot_diagnosis(doc, out / "diagnosis.png")
    print(format_diagnosis(doc))
    print(f"written: {out / 'diagnosis.json'}, {out / 'diagnosis.png'}")
    return 0


def _task_option(parser: argparse.ArgumentParser, every: bool = True, **kwargs: Any) -> None:
    """``--task``: a registered task by short name or versioned id (``TASKS``); ``every``: or ``all``."""
    parser.add_argument(
        "--task",
        type=task_name,
        choices=[*TASKS, "all"] if every else list(TASKS),
        default="all" if every else None,
        help=f"the task, by name or id: {known_tasks()}" + (", or all (the default)" if every else ""),
        **kwargs,
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="football-bench",
        description="MuJoCo football-kick benchmark for immediate-return reinforcement learning.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    study = sub.add_parser("study", help="the paper's uncertainty study (Figure 2): how far Table 3 scatters a kick")
    study.add_argument("--kicks", type=int, default=20, help="random kicks from the reference mix (default 20)")
    study.add_argument("--flights", type=int, default=100, help="uncertain flights per kick (default 100)")
    study.add_argument("--seed", type=int, default=0, help="seed of kicks and parameters (default 0)")
    study.add_argument("--engine", choices=["fast", "mujoco"], default="fast", help="simulator engine (default fast)")
    study.set_defaults(run=_study)

    validate = sub.add_parser("validate", help="check in seconds that an agent file follows the submission contract")
    validate.add_argument("agent", type=Path, help="a Python file that defines `class Agent`")
    _task_option(validate)
    add_agent_process_options(validate)
    validate.set_defaults(run=_validate)

    add_validate_physics_parser(sub)

    ev = sub.add_parser("evaluate", help="evaluate an agent file under SPEC §7 (Re, t_a, R_r, R_r@50)")
    ev.add_argument("agent", type=Path, help="a Python file that defines `class Agent` (or a run's policy.pt)")
    _task_option(ev)
    ev.add_argument("--out", type=Path, help="result JSON to write (with --task all: OUT.<task>.json for each task)")
    ev.add_argument("--engine", choices=["fast", "mujoco"], default="fast", help="simulator engine (default fast)")
    ev.add_argument(
        "--aero",
        choices=AERO_NAMES,
        default=DEFAULT_AERO,
        help=f"aerodynamic model to score under (default {DEFAULT_AERO}, the official one; docs/physics.md)",
    )
    ev.add_argument("--hidden", action="store_true", help="evaluate on the hidden seed (verified runs)")
    ev.add_argument("--hidden-seed-file", type=Path, help="file outside the repository holding the hidden seed")
    ev.add_argument(
        "--batch", type=int, help=f"observations per `act` call (default 1000; {FANNED_BATCH} with --backend ray)"
    )
    ev.add_argument("--plots", type=Path, help="also write landing and reliability plots into this folder")
    ev.add_argument("--quiet", action="store_true", help="no progress bar")
    add_agent_process_options(ev)
    add_backend_options(ev, "the batches acted on by agent processes on the Ray workers (slow agents: the planner)")
    ev.set_defaults(run=_evaluate)

    tr = sub.add_parser(
        "train", help="train a learning agent (IRRL or an SB3 baseline) with validation, checkpoints and curves"
    )
    tr.add_argument("algorithm", choices=TRAINABLE, help="irrl (the paper's algorithm) or an SB3 baseline")
    _task_option(tr, every=False, required=True)
    tr.add_argument(
        "--setting",
        choices=["fast", "paper", "scratch"],
        default="fast",
        help="IRRL's config (default fast; scratch: the fast setting without its start agent, where a task has it)",
    )
    tr.add_argument("--config", type=Path, help="a TOML config instead of the default one")
    tr.add_argument("--out", type=Path, help="run directory (default runs/<algorithm>-<task>[-<setting>]-seed<seed>)")
    tr.add_argument("--seed", type=int, help="training seed (default: the config's, 0)")
    tr.add_argument("--total-samples", type=int, help="training states (default: the config's, 300k)")
    tr.add_argument("--time-budget", type=float, help="wall-clock budget in seconds (default: the config's)")
    tr.add_argument("--eval-every", type=int, help="validation interval in training states (default: the config's)")
    tr.add_argument("--validation-states", type=int, help="validation states per point (default: the config's)")
    tr.add_argument("--hidden", type=int, nargs="+", help="hidden layer widths of every network (default 512 384)")
    tr.add_argument("--k", type=int, help="flights averaged per (state, action); 1 is the no-averaging ablation")
    tr.add_argument("--target-networks", action="store_true", help="ablation: train with target networks")
    tr.add_argument(
        "--device",
        help="IRRL: cpu (the host, numpy and the fast engine; default), cuda[:N] (the whole loop on the GPU) or auto",
    )
    tr.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint")
    tr.add_argument("--quiet", action="store_true", help="no progress bar")
    tr.add_argument("--wandb", action="store_true", help="log to Weights & Biases too (pip install wandb)")
    tr.set_defaults(run=_train)

    rp = sub.add_parser("reproduce", help="train IRRL, its K=1 ablation and the baselines over seeds; write the report")
    rp.add_argument("--budget", choices=["smoke", "full"], required=True, help="smoke: minutes (CI); full: 300k each")
    rp.add_argument("--out", type=Path, help="runs folder (default results/reproduce-full or runs/reproduce-smoke)")
    rp.add_argument("--report", type=Path, help="markdown report (default docs/results.md for full, OUT/results.md)")
    rp.add_argument(
        "--jobs", type=int, default=1, help="training runs at once, the cores shared among them (local backend)"
    )
    rp.add_argument("--algorithms", nargs="+", choices=REPRODUCED, help="a subset (default all)")
    _task_option(rp)
    rp.add_argument("--seeds", type=int, nargs="+", help="training seeds (default 0 1 2)")
    rp.add_argument("--report-only", action="store_true", help="train nothing; report the runs finished so far")
    add_backend_options(rp, "each run a Ray task with one CPU")
    rp.add_argument(
        "--storage", metavar="PATH|URI", help="the runs folder every Ray node sees (default --out; file:// URIs too)"
    )
    rp.set_defaults(run=_reproduce)

    rd = sub.add_parser("render", help="render an agent's kick(s) off-screen to .mp4, .gif or .png")
    rd.add_argument("agent", type=Path, help="a Python file that defines `class Agent`")
    _task_option(rd, every=False, required=True)
    rd.add_argument("--seed", type=int, default=0, help="draws the state(s) and the flight parameters")
    rd.add_argument("--out", type=Path, required=True, help="kick.mp4, kick.gif or kick.png (the last frame)")
    rd.add_argument("--states", type=int, default=1, help="several kicks tiled in a montage")
    rd.add_argument(
        "--camera",
        choices=["side", "behind", "top"],
        default="side",
        help="side: across the kick (default); behind: from behind the ball; top: from above",
    )
    rd.add_argument("--width", type=int, default=640, help="pixels of the whole picture (default 640)")
    rd.add_argument("--height", type=int, default=480, help="pixels of the whole picture (default 480)")
    add_agent_process_options(rd)
    rd.set_defaults(run=_render)

    sm = sub.add_parser(
        "submit", help="add result files to leaderboard/entries after checking them, or upload an agent (--server)"
    )
    sm.add_argument("results", metavar="FILE", type=Path, nargs="+", help="result files; with --server, the agent")
    add_submit_options(sm)
    sm.set_defaults(run=_submit)

    lb = sub.add_parser("leaderboard", help="build the leaderboard, or verify an agent on the hidden seed")
    lb.add_argument(
        "action",
        choices=["build", "verify", "register-seed"],
        help="build: the site from the entries; verify: evaluate an agent on the hidden seed and sign its entry; "
        "register-seed: make (or register) the hidden seed and signing key",
    )
    lb.add_argument("agent", type=Path, nargs="?", help="with verify: the agent file")
    _task_option(lb)
    lb.add_argument("--hidden-seed-file", type=Path, help="file outside the repository holding the hidden seed")
    lb.add_argument("--batch", type=int, default=1000, help="with verify: observations per `act` call (default 1000)")
    lb.add_argument("--from", dest="from_url", metavar="URL", help="with build: first mirror a service's entries")
    lb.add_argument("--quiet", action="store_true", help="with verify: no progress bar")
    lb.add_argument(
        "--signing-key", type=Path, help="with verify: the Ed25519 key (default: beside the hidden seed's file)"
    )
    lb.add_argument(
        "--allow-unsandboxed", action="store_true", help="with verify: accept an agent run without bubblewrap"
    )
    add_agent_process_options(lb)
    lb.set_defaults(run=_leaderboard)

    dg = sub.add_parser(
        "diagnose", help="an IRRL run's kicks and critic against the planner's: why it falls short of the ceiling"
    )
    dg.add_argument("run_dir", metavar="RUN", type=Path, help="an IRRL run directory (with its checkpoint.pt)")
    dg.add_argument("--states", type=int, default=60, help="validation states (default 60)")
    dg.add_argument("--flights", type=int, default=200, help="uncertain flights per kick (default 200)")
    dg.add_argument("--out", type=Path, help="folder for diagnosis.json and .png (default: the run directory)")
    dg.set_defaults(run=_diagnose)

    add_serve_parser(sub)

    cmp = sub.add_parser("compare", help="paired comparison of two result files (difference in Re, McNemar)")
    cmp.add_argument("a", type=Path, help="result file A (football-bench evaluate --out)")
    cmp.add_argument("b", type=Path, help="result file B, of the same task, seed and protocol")
    cmp.set_defaults(run=_compare)
    return parser


OUTPUTS = {
    "evaluate": {"out": "file", "plots": "folder"},
    "render": {"out": "file"},
    "train": {"out": "folder"},
    "reproduce": {"out": "folder", "report": "file"},
    "diagnose": {"out": "folder"},
}
"""Each command's outputs by option, a file or a folder: checked before any work is done."""


def _check_outputs(args: argparse.Namespace) -> None:
    """A ``ValueError`` for an output that is a folder where a file is written, or the other way round."""
    for name, kind in OUTPUTS.get(args.command, {}).items():
        path = getattr(args, name, None)
        if path is not None and kind == "file" and path.is_dir():
            raise ValueError(f"--{name} {path} is a folder; give the name of the file to write.")
        if path is not None and kind == "folder" and path.exists() and not path.is_dir():
            raise ValueError(f"--{name} {path} is a file; give a folder (made when missing).")


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    for name in ("kicks", "flights", "batch", "states", "width", "height", "eval_every", "validation_states", "jobs"):
        if getattr(args, name, None) is not None and getattr(args, name) < 1:
            print(f"football-bench: error: --{name.replace('_', '-')} must be at least 1", file=sys.stderr)
            return 2
    from football_bench.evaluation import AgentError, CompareError, ResultFileError
    from football_bench.leaderboard import SubmitError
    from football_bench.render import RenderError

    try:
        _check_outputs(args)
        return args.run(args)
    except (AgentError, ResultFileError, CompareError, RenderError, SubmitError, ValueError) as exc:
        print(f"football-bench: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # a file or folder of the command line that is missing, a folder, unreadable...
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"football-bench: error: {where}{exc.strerror or exc}.", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("football-bench: interrupted; no partial result file was written.", file=sys.stderr)
        return 130
    except Exception as exc:
        if os.environ.get(TRACEBACK_ENV):
            raise
        print(
            f"football-bench: error: {type(exc).__name__}: {exc}\nThis is a bug of football-bench, not of your "
            f"input: please report it with the command (set {TRACEBACK_ENV}=1 to see where it happened).",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
