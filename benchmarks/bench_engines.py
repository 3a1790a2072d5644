"""Flights per second of both engines and of a plain vectorized-numpy RK4 of the same model,
measured in the same run on the reference kick mix, with accuracy against DOP853 and the
peak memory of 100,000 kicks.

    .venv/bin/python benchmarks/bench_engines.py [--kicks 20000] [--check 300]
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from football_bench.physics import (
    DEFAULT_TIMESTEP_S,
    FastEngine,
    FlightParams,
    MujocoEngine,
    sample_kick_mix,
)
from football_bench.physics import constants as C
from tests.reference import reference_flights


def numpy_rk4(vel: np.ndarray, spin: np.ndarray, params: FlightParams, h: float = DEFAULT_TIMESTEP_S) -> np.ndarray:
    """Baseline: every ball stepped at once by numpy RK4 until all landed; linear landing interpolation."""
    n = vel.shape[0]
    x = np.concatenate([np.zeros((n, 3)), vel, spin], axis=1)
    packed = params.packed()

    def deriv(x: np.ndarray, p: np.ndarray) -> np.ndarray:
        rho, m, r = p[:, 0:1], p[:, 1:2], p[:, 2:3]
        a_c, v_c, v_s, b_min, b_max, v_min, v_max, b_r = (p[:, 3 + j : 4 + j] for j in range(8))
        k_area = 0.5 * rho * np.pi * r**2
        v, w = x[:, 3:6], x[:, 6:9]
        speed = np.linalg.norm(v, axis=1, keepdims=True)
        spin_mag = np.linalg.norm(w, axis=1, keepdims=True)
        sp = r * spin_mag / np.maximum(speed, 1e-12)
        cd = (a_c - b_min) / (1 + np.exp((speed - v_c) / v_s)) + b_min
        cd += (speed - v_min) / (1 + np.exp(-(speed - v_min) / v_s)) * (b_max - b_min) / (v_max - v_min) + b_r * sp
        cross = np.cross(w, v)
        norm = np.linalg.norm(cross, axis=1, keepdims=True)
        cl = (1 - C.LIFT_SPEED_COEFF_S2PM2 * speed**2) * sp**C.LIFT_SPIN_EXPONENT
        lift = np.where(norm > 0, k_area * cl * speed**2 / np.maximum(norm, 1e-300), 0.0) * cross
        acc = (-k_area * cd * speed * v + lift) / m
        acc[:, 2] -= C.GRAVITY_MPS2
        return np.concatenate([v, acc, -C.SPIN_DECAY_PER_S * w], axis=1)

    end = np.full((n, 3), np.nan)
    flying = np.ones(n, dtype=bool)
    for _ in range(int(C.FLIGHT_TIME_CAP_S / h)):
        idx = np.flatnonzero(flying)
        if idx.size == 0:
            break
        xs, p = x[idx], packed[idx]
        k1 = deriv(xs, p)
        k2 = deriv(xs + 0.5 * h * k1, p)
        k3 = deriv(xs + 0.5 * h * k2, p)
        k4 = deriv(xs + h * k3, p)
        x1 = xs + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        hit = ((xs[:, 2] >= 0) & (x1[:, 2] < 0)) | (x1[:, 2] >= C.CEILING_Z_M)
        level = np.where(x1[:, 2] >= C.CEILING_Z_M, C.CEILING_Z_M, 0.0)
        frac = (xs[:, 2] - level) / np.where(hit, xs[:, 2] - x1[:, 2], 1.0)
        end[idx[hit]] = xs[hit, :3] + frac[hit, None] * (x1[hit, :3] - xs[hit, :3])
        flying[idx[hit]] = False
        x[idx] = x1
    return end


def rate(fn, n: int, repeats: int = 3) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return n / best, out


def fresh_process_first_call() -> float:
    code = (
        "import time,numpy as np;t=time.perf_counter();"
        "from football_bench.physics import FastEngine,FlightParams;"
        "FastEngine().fly(np.zeros((1,3)),np.array([[5.,5,5]]),np.zeros((1,3)),FlightParams.nominal(1));"
        "print(time.perf_counter()-t)"
    )
    return float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kicks", type=int, default=20_000)
    parser.add_argument("--check", type=int, default=300, help="kicks checked against DOP853")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    vel, spin = sample_kick_mix(rng, args.kicks)
    params = FlightParams.sample(rng, args.kicks)
    pos = np.zeros((args.kicks, 3))
    fast, mj = FastEngine(), MujocoEngine()
    fast.fly(pos[:10], vel[:10], spin[:10], params[:10])
    mj.fly(pos[:10], vel[:10], spin[:10], params[:10])

    n_np = min(args.kicks, 5000)
    np_rate, np_end = rate(lambda: numpy_rk4(vel[:n_np], spin[:n_np], params[:n_np]), n_np, repeats=1)
    fast_rate, fast_res = rate(lambda: fast.fly(pos, vel, spin, params), args.kicks)
    n_mj = min(args.kicks, 5000)
    mj_rate, mj_res = rate(lambda: mj.fly(pos[:n_mj], vel[:n_mj], spin[:n_mj], params[:n_mj]), n_mj, repeats=1)

    m = min(args.check, n_np, n_mj)
    ref = np.array([r[2] for r in reference_flights(pos[:m], vel[:m], spin[:m], params[:m])])

    def err(end: np.ndarray) -> str:
        e = np.linalg.norm(end[:m] - ref, axis=1)
        return f"{1000 * e.max():9.4f} {1000 * np.median(e):9.5f}"

    print(f"kick mix: {args.kicks} kicks, mean flight {fast_res.t_f_s.mean():.3f} s, RK4 step {DEFAULT_TIMESTEP_S} s")
    print(f"{'engine':<14}{'kicks/s':>12}{'x numpy':>10}   max/median landing error vs DOP853 [mm] ({m} kicks)")
    print(f"{'numpy RK4':<14}{np_rate:12,.0f}{1.0:10.2f}   {err(np_end)}")
    print(f"{'fast (numba)':<14}{fast_rate:12,.0f}{fast_rate / np_rate:10.2f}   {err(fast_res.end_pos_m)}")
    print(f"{'mujoco':<14}{mj_rate:12,.0f}{mj_rate / np_rate:10.2f}   {err(mj_res.end_pos_m)}")
    gap = np.linalg.norm(fast_res.end_pos_m[:n_mj] - mj_res.end_pos_m, axis=1)
    print(f"fast vs mujoco over {n_mj} kicks: max {1000 * gap.max():.4f} mm")
    print("targets: fast >= 40,000 kicks/s, mujoco >= 2,000 kicks/s, landing error < 10 mm")

    big = 100_000
    vel_b, spin_b = sample_kick_mix(rng, big)
    params_b = FlightParams.sample(rng, big)
    for engine in (fast, mj):
        tracemalloc.start()
        engine.fly(np.zeros((big, 3)), vel_b, spin_b, params_b)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        print(
            f"peak memory, 100,000 kicks on {engine.name}: {peak / 2**20:.1f} MiB allocated by the flight "
            f"(process max RSS so far {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB)"
        )
    print(f"fresh process, import + first flight (compiled code from the cache): {fresh_process_first_call():.2f} s")


if __name__ == "__main__":
    main()
