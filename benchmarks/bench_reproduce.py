"""What Ray costs and what it gains: a smoke reproduction's wall time without and with Ray on this machine,
Ray's own start-up, and the speed-up on k such machines estimated from the runs' measured durations.

Runs a subset of ``football-bench reproduce --budget smoke`` (default: Pass-v0, IRRL and PPO, seeds 0 and 1)
twice in temporary folders: ``--backend local --jobs <cores>`` and ``--backend ray`` (a local Ray on the
cores, started by the reproduction, so its start-up is in the wall time), and times a bare
``ray.init`` + one task + ``ray.shutdown`` on its own. The serial part is what one driver does
whatever the cluster: Ray's start-up and writing the report (``--report-only``, timed). The parallel
part is the runs (each run's training and evaluation, from its files). Amdahl with these:
``T(k) = serial + work / (k * cores)``, never below ``serial + longest run`` (one run is one task).
Writes the figures between the markers of docs/cluster.md (``--doc``; ``--no-doc`` only prints).

    .venv/bin/python benchmarks/bench_reproduce.py
    .venv/bin/python benchmarks/bench_reproduce.py --algorithms ppo --seeds 0 --no-doc
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from football_bench.evaluation import read_result  # noqa: E402
from football_bench.reproduce import reproduce  # noqa: E402

BEGIN, END = "<!-- bench_reproduce:begin -->", "<!-- bench_reproduce:end -->"
MACHINES = (1, 2, 4, 8, 16)


def _timed(**kwargs: object) -> float:
    """Wall time of one ``reproduce`` (its progress lines kept quiet); a failed run is an error."""
    began = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        _, failed = reproduce("smoke", **kwargs)  # type: ignore[arg-type]
    if failed:
        raise SystemExit(f"bench_reproduce: runs failed: {', '.join(failed)}")
    return time.perf_counter() - began


def ray_start_up(cores: int) -> float:
    """Seconds from nothing to a local Ray that has answered one task, and back to nothing."""
    import ray

    began = time.perf_counter()
    ray.init(num_cpus=cores, include_dashboard=False, logging_level="WARNING", log_to_driver=False)
    ray.get(ray.remote(lambda: None).remote())
    ray.shutdown()
    return time.perf_counter() - began


def run_durations(out: Path) -> dict[str, float]:
    """Each run's time as a task: its training session and the evaluation of its policy."""
    durations = {}
    for run in sorted((out / "runs").iterdir()):
        training = json.loads((run / "resources.json").read_text())["last_session_wall_s"]
        durations[run.name] = training + read_result(run / "result.json")["run"]["wall_time_s"]
    return durations


def markdown(figures: dict[str, object]) -> str:
    cores, serial, work, longest = (figures[k] for k in ("cores", "serial_s", "work_s", "longest_run_s"))
    before, after = figures["load_average"]
    lines = [
        BEGIN,
        f"Measured by `benchmarks/bench_reproduce.py` on this project's development machine ({cores} cores; 1-minute "
        f"load average {before:.1f} before, {after:.1f} after: a shared machine's times are noisy), "
        f"`reproduce --budget smoke {figures['subset']}` "
        f"({figures['runs']} runs):",
        "",
        "| | wall time |",
        "|---|---|",
        f"| `--backend local --jobs {cores}` | {figures['local_s']:.0f} s |",
        f"| `--backend ray` (a local Ray started by the command) | {figures['ray_s']:.0f} s |",
        f"| Ray's start-up alone (`ray.init`, one task, `ray.shutdown`) | {figures['ray_start_s']:.1f} s |",
        f"| writing the report (`--report-only`) | {figures['report_s']:.1f} s |",
        "",
        f"Serial part: {serial:.1f} s (Ray's start-up and the report); the runs' work: {work:.0f} s in all, the "
        f"longest run {longest:.0f} s; serial fraction on one machine {100 * figures['serial_fraction']:.1f} %. "
        f"Estimated wall time and speed-up on k machines of {cores} cores (Amdahl, never below the serial part plus "
        "the longest run):",
        "",
        "| machines | estimated wall time | speed-up |",
        "|---|---|---|",
    ]
    for k, (wall, speedup) in figures["machines"].items():
        lines.append(f"| {k} | {wall:.0f} s | {speedup:.2f}x |")
    return "\n".join([*lines, END]) + "\n"


def write_block(text: str, doc: Path) -> None:
    old = doc.read_text()
    if BEGIN not in old or END not in old:
        raise SystemExit(f"bench_reproduce: {doc} has no {BEGIN} ... {END} block to fill")
    doc.write_text(old[: old.index(BEGIN)] + text.rstrip("\n") + old[old.index(END) + len(END) :])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", default="pass")
    parser.add_argument("--algorithms", nargs="+", default=["irrl", "ppo"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--doc", type=Path, default=ROOT / "docs" / "cluster.md")
    parser.add_argument("--no-doc", action="store_true", help="print the figures only")
    parser.add_argument("--out", type=Path, help="also write the figures as JSON here")
    args = parser.parse_args(argv)
    cores = os.cpu_count() or 1
    subset = {"tasks": (args.task,), "algorithms": tuple(args.algorithms), "seeds": tuple(args.seeds)}
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="bench-reproduce-") as scratch:
        local, ray_out = Path(scratch) / "local", Path(scratch) / "ray"
        ray_start = ray_start_up(cores)
        local_s = _timed(out=local, jobs=cores, **subset)
        ray_s = _timed(out=ray_out, backend="ray", **subset)
        report_s = _timed(out=local, report_only=True, **subset)
        durations = run_durations(ray_out)
    load_after = os.getloadavg()[0]
    serial, work, longest = ray_start + report_s, sum(durations.values()), max(durations.values())
    one = serial + work / cores
    machines = {}
    for k in MACHINES:
        wall = max(serial + work / (k * cores), serial + longest)
        machines[k] = (wall, one / wall)
    seeds = " ".join(map(str, args.seeds))
    figures = {
        "cores": cores,
        "load_average": (load_before, load_after),
        "subset": f"--task {args.task} --algorithms {' '.join(args.algorithms)} --seeds {seeds}",
        "runs": len(durations),
        "local_s": local_s,
        "ray_s": ray_s,
        "ray_start_s": ray_start,
        "report_s": report_s,
        "serial_s": serial,
        "work_s": work,
        "longest_run_s": longest,
        "durations_s": durations,
        "serial_fraction": serial / one,
        "machines": machines,
    }
    text = markdown(figures)
    print(text)
    if args.out:
        args.out.write_text(json.dumps(figures, indent=1) + "\n")
    if not args.no_doc:
        write_block(text, args.doc)
        print(f"written into {args.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
