"""Kicks per second of the torch engine on the device it finds, against the fast engine in
the same run, with float64's and float32's landing errors against DOP853, and IRRL's training
states per second on that device against the host path; writes a JSON.

    python benchmarks/bench_gpu.py [--device cuda|cpu] [--quick] [--[no-]compile] [--out PATH]

Batch sizes run from 1k to 4M kicks of the reference mix, each measured with the inputs
already on the device, in float64 and float32, eager and (``--compile``, the default on a
GPU) with the sub-step fused by ``torch.compile`` (compile time not counted). A size is
skipped when the previous size's rate says it would take longer than ``--budget-s`` or need
more memory than the device has free (on a CPU only the first few sizes fit). The fast
engine is measured at the same sizes under the same limits. Then IRRL trains ``--irrl-states``
states (20k; the first task's default config) twice: on the device (the whole loop there, as
``--device cuda`` trains; on a CPU, torch tensors on it) and on the host path (numpy, the fast
engine: ``--device cpu``), each timed from its first iteration. About 5 minutes on a GPU;
``--quick`` (a smaller budget and 100 reference kicks) for a few minutes on a CPU.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from football_bench.algorithms.irrl import IRRL, IRRLConfig
from football_bench.algorithms.problem import DeviceTaskProblem, OneStepProblem, TaskProblem
from football_bench.physics import Event, FlightParams, make_engine, sample_kick_mix
from football_bench.physics.torch_engine import TorchEngine
from football_bench.tasks import TASKS
from tests.reference import reference_flights

BATCH_SIZES = [1_000, 4_000, 16_000, 64_000, 250_000, 1_000_000, 4_000_000]
BYTES_PER_KICK = {torch.float64: 1_700, torch.float32: 800}
"""Peak memory of a flight per kick [B], measured on the CPU (inputs, states, temporaries)."""
RESULTS = Path(__file__).resolve().parent / "results"


def progress(message: str) -> None:
    print(message, flush=True)


def device_name(device: torch.device) -> str:
    if device.type == "cuda":
        return torch.cuda.get_device_name(device)
    model = next(
        (
            ln.split(":", 1)[1].strip()
            for ln in Path("/proc/cpuinfo").read_text().splitlines()
            if ln.startswith("model name")
        ),
        platform.processor(),
    )
    return f"{model} ({os.cpu_count()} logical cores)"


def free_bytes(device: torch.device) -> int:
    if device.type == "cuda":
        return torch.cuda.mem_get_info(device)[0]
    info = dict(ln.split(":", 1) for ln in Path("/proc/meminfo").read_text().splitlines())
    return int(info["MemAvailable"].split()[0]) * 1024


def kick_batch(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, FlightParams]:
    rng = np.random.default_rng(seed)
    vel, spin = sample_kick_mix(rng, n)
    return np.zeros((n, 3)), vel, spin, FlightParams.sample(rng, n)


def timed(fn: Callable[[], object], sync: Callable[[], None], seconds_hint: float) -> float:
    """Best wall time of ``fn`` [s]: three runs when one is short, one otherwise."""
    best = np.inf
    for _ in range(3 if seconds_hint < 2.0 else 1):
        start = time.perf_counter()
        fn()
        sync()
        best = min(best, time.perf_counter() - start)
    return best


def irrl_rate(problem: OneStepProblem, task: str, n_states: int, sync: Callable[[], None]) -> dict[str, float]:
    """IRRL's training states per second over ``n_states`` states of ``task``'s default config on ``problem``."""
    config = IRRLConfig.for_task(task, total_samples=n_states, start_agent="", mirror=False)
    learner = IRRL(config, problem)
    start = time.perf_counter()
    while learner.samples < n_states:
        learner.iteration()
    sync()
    seconds = time.perf_counter() - start
    return {"states": learner.samples, "seconds": seconds, "states_per_s": learner.samples / seconds}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    parser.add_argument("--quick", action="store_true", help="smaller time budget and 100 reference kicks")
    parser.add_argument("--budget-s", type=float, help="longest single flight batch to attempt [s]")
    parser.add_argument("--check", type=int, help="kicks checked against DOP853 (default 300, 100 with --quick)")
    parser.add_argument(
        "--compile", action=argparse.BooleanOptionalAction, help="also torch.compile (default: on a GPU)"
    )
    parser.add_argument("--threads", type=int, default=torch.get_num_threads(), help="torch threads on a CPU")
    parser.add_argument("--irrl-states", type=int, default=20_000, help="IRRL training states per path")
    parser.add_argument(
        "--out", type=Path, help="JSON path (default benchmarks/results/bench_gpu_<device>[_quick].json)"
    )
    args = parser.parse_args()
    budget_s = args.budget_s or (8.0 if args.quick else 30.0)
    n_check = args.check or (100 if args.quick else 300)
    device = torch.device(args.device)
    start, load_before = time.perf_counter(), os.getloadavg()[0]

    def sync() -> None:
        if device.type == "cuda":
            torch.cuda.synchronize(device)

    compiled = device.type == "cuda" if args.compile is None else args.compile
    engines: dict[str, TorchEngine] = {
        f"torch_{dtype}{'_compiled' * c}": make_engine("torch", device=device, dtype=dtype, compile=c)
        for c in ([False, True] if compiled else [False])
        for dtype in ("float64", "float32")
    }
    fast = make_engine("fast")
    name = device_name(device)
    progress(
        f"device: {device} = {name}; torch {torch.__version__}; torch threads {args.threads} (CPU only); "
        f"load average {load_before:.1f}"
    )

    warm = kick_batch(1000, 0)
    fast.fly(*warm)
    for key, engine in engines.items():
        torch.set_num_threads(args.threads)
        t = time.perf_counter()
        engine.fly(*warm)
        progress(
            f"{key:<22} first 1,000 kicks (warm-up{', compile' * engine.compiled}): {time.perf_counter() - t:.1f} s"
        )

    rates: dict[str, dict[int, float]] = {key: {} for key in (*engines, "fast")}
    skipped: dict[str, str] = {}

    def measure(key: str, n: int, bytes_per_kick: int, run: Callable[[], object], wait: Callable[[], None]) -> None:
        """Time ``run`` on ``n`` kicks unless the last rate or the free memory says it will not fit."""
        last = max(rates[key], default=None)
        predicted = n / rates[key][last] if last else 0.0
        if predicted > budget_s or n * bytes_per_kick > 0.8 * free_bytes(device):
            skipped.setdefault(key, f"from {n:,} kicks (time or memory)")
            return
        seconds = timed(run, wait, predicted)
        rates[key][n] = n / seconds
        progress(f"{key:<22} {n:>10,} kicks  {seconds:8.3f} s  {n / seconds:14,.0f} kicks/s")

    for n in BATCH_SIZES:
        pos, vel, spin, params = kick_batch(n, n)
        for key, engine in engines.items():
            torch.set_num_threads(args.threads)
            inputs = [torch.as_tensor(a, dtype=engine.dtype, device=device) for a in (pos, vel, spin, params.packed())]
            sync()
            measure(key, n, BYTES_PER_KICK[engine.dtype], lambda e=engine, a=inputs: e.fly_tensors(*a), sync)
            del inputs
        batch = (pos, vel, spin, params)
        measure("fast", n, 0, lambda b=batch: fast.fly(*b), lambda: None)

    progress(f"accuracy: {n_check} kicks of the mix against DOP853 (rtol = atol = 1e-10) ...")
    pos, vel, spin, params = kick_batch(n_check, 1)
    reference = np.array([r[2] for r in reference_flights(pos, vel, spin, params)])
    torch.set_num_threads(args.threads)
    ends = {key: e.fly(pos, vel, spin, params).end_pos_m for key, e in engines.items()}
    ends["fast"] = fast.fly(pos, vel, spin, params).end_pos_m
    errors_mm = {}
    for key, end in ends.items():
        err = 1000 * np.linalg.norm(end - reference, axis=1)
        errors_mm[key] = {"max": float(err.max()), "median": float(np.median(err))}
        progress(f"{key:<22} end-point error vs DOP853: max {err.max():.5f} mm, median {np.median(err):.6f} mm")
    n_agree = 20_000 if args.quick else 100_000
    pos, vel, spin, params = kick_batch(n_agree, 2)
    fast_flights = fast.fly(pos, vel, spin, params)
    landing = fast_flights.event == Event.GROUND
    agreement_mm = {}
    for key, engine in engines.items():
        torch.set_num_threads(args.threads)
        flights = engine.fly(pos, vel, spin, params)
        gap = 1000 * np.linalg.norm(flights.end_pos_m - fast_flights.end_pos_m, axis=1)
        same_events = bool(np.array_equal(flights.event, fast_flights.event))
        agreement_mm[key] = {
            "max": float(gap.max()),
            "max_landings": float(gap[landing].max()),
            "same_events": same_events,
        }
        progress(
            f"{key:<22} vs the fast engine over {n_agree:,} kicks: max {gap.max():.3g} mm "
            f"(landings {gap[landing].max():.3g} mm, ceiling hits {gap[~landing].max():.3g} mm); "
            f"same events: {same_events}"
        )

    task = next(iter(TASKS))
    irrl: dict[str, dict[str, float]] = {}
    paths = {f"device_{device.type}": DeviceTaskProblem(task, device), "host": TaskProblem(task)}
    for key, problem in paths.items():
        torch.set_num_threads(args.threads)
        irrl[key] = irrl_rate(problem, task, args.irrl_states, sync)
        progress(
            f"IRRL {TASKS[task].id}, {key} path: {irrl[key]['states']:,} states in "
            f"{irrl[key]['seconds']:.1f} s = {irrl[key]['states_per_s']:,.0f} states/s"
        )

    best = {key: max(r.values()) for key, r in rates.items() if r}
    progress("best kicks/s: " + ", ".join(f"{key} {rate:,.0f}" for key, rate in best.items()))
    figures = {
        "device": str(device),
        "device_name": name,
        "torch": torch.__version__,
        "torch_threads": args.threads if device.type == "cpu" else None,
        "compiled": compiled,
        "quick": args.quick,
        "budget_s": budget_s,
        "kicks_per_s": {key: {str(n): rate for n, rate in r.items()} for key, r in rates.items()},
        "skipped": skipped,
        "end_error_vs_dop853_mm": {"kicks": n_check, **errors_mm},
        "max_gap_to_fast_engine_mm": {"kicks": n_agree, **agreement_mm},
        "irrl_training": {"task": TASKS[task].id, "torch_threads": args.threads, **irrl},
        "wall_s": time.perf_counter() - start,
        "load_average_1min": {"start": load_before, "end": os.getloadavg()[0]},
    }
    out = args.out or RESULTS / f"bench_gpu_{device.type}{'_quick' * args.quick}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(figures, indent=2) + "\n")
    progress(f"wrote {out} ({figures['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
