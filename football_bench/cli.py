"""The ``football-bench`` command line."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence


def _study(args: argparse.Namespace) -> int:
    from football_bench.study import format_study, uncertainty_study

    start = time.perf_counter()
    result = uncertainty_study(n_kicks=args.kicks, n_flights=args.flights, seed=args.seed, engine=args.engine)
    print(format_study(result))
    print(f"\n{args.kicks * args.flights} flights on the {args.engine} engine in {time.perf_counter() - start:.2f} s")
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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    for name in ("kicks", "flights"):
        if getattr(args, name, 1) < 1:
            print(f"football-bench: --{name} must be at least 1", file=sys.stderr)
            return 2
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
