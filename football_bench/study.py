"""The paper's uncertainty study (its Figure 2): how far Table 3's uncertainty scatters a kick.

For each of ``n_kicks`` kicks from the reference kick mix, the same take-off is flown
``n_flights`` times with freshly drawn parameters. The mean landing point is the target;
a flight's relative error is its distance from the target over the target's distance from
the take-off point. The study reports each kick's average relative error, their mean and max.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from football_bench.physics import Event, FlightParams, make_engine, sample_kick_mix

PAPER_MEAN_PCT = 10.63
PAPER_MAX_PCT = 66.97


@dataclass(frozen=True)
class StudyResult:
    per_kick_error_pct: np.ndarray
    """Average relative landing error of each kick [%]."""
    per_kick_range_m: np.ndarray
    """Distance from take-off to the mean landing point [m]."""
    ceiling_fraction: float
    """Share of flights that hit the ceiling instead of landing (left out of the errors)."""

    @property
    def mean_pct(self) -> float:
        return float(self.per_kick_error_pct.mean())

    @property
    def max_pct(self) -> float:
        return float(self.per_kick_error_pct.max())


def uncertainty_study(
    n_kicks: int = 20, n_flights: int = 100, seed: int = 0, engine: str = "fast", landing_only: bool = True
) -> StudyResult:
    """Fly ``n_kicks`` reference-mix kicks ``n_flights`` times each under fresh Table 3 parameters.

    With ``landing_only`` kicks are redrawn until their nominal flight lands (the figure is
    about landing points; a kick into the 12 m ceiling has none).
    """
    rng = np.random.default_rng(seed)
    sim = make_engine(engine)
    vel, spin = np.empty((0, 3)), np.empty((0, 3))
    while vel.shape[0] < n_kicks:
        v, w = sample_kick_mix(rng, n_kicks)
        if landing_only:
            nominal = sim.fly(np.zeros((n_kicks, 3)), v, w, FlightParams.nominal(n_kicks))
            keep = nominal.event == Event.GROUND
            v, w = v[keep], w[keep]
        vel, spin = np.vstack([vel, v])[:n_kicks], np.vstack([spin, w])[:n_kicks]
    total = n_kicks * n_flights
    result = sim.fly(
        np.zeros((total, 3)),
        np.repeat(vel, n_flights, axis=0),
        np.repeat(spin, n_flights, axis=0),
        FlightParams.sample(rng, total),
    )
    landed = (result.event == Event.GROUND).reshape(n_kicks, n_flights)
    ends = result.end_pos_m.reshape(n_kicks, n_flights, 3)[..., :2]
    errors, ranges = np.empty(n_kicks), np.empty(n_kicks)
    for k in range(n_kicks):
        points = ends[k][landed[k]]
        target = points.mean(axis=0)
        ranges[k] = np.linalg.norm(target)
        errors[k] = 100.0 * np.linalg.norm(points - target, axis=1).mean() / ranges[k]
    return StudyResult(errors, ranges, float(1.0 - landed.mean()))


def format_study(result: StudyResult) -> str:
    lines = [
        f"Uncertainty study: {len(result.per_kick_error_pct)} kicks x 100 uncertain flights (Table 3 parameters)",
        "",
        "kick  range to mean landing [m]  average relative error [%]",
    ]
    for k, (err, rng_m) in enumerate(zip(result.per_kick_error_pct, result.per_kick_range_m, strict=True)):
        lines.append(f"{k:4d}  {rng_m:26.2f}  {err:26.2f}")
    lines += [
        "",
        f"{'':22s}{'this run':>10s}{'paper (Fig. 2)':>16s}",
        f"{'mean of averages [%]':22s}{result.mean_pct:10.2f}{PAPER_MEAN_PCT:16.2f}",
        f"{'max of averages [%]':22s}{result.max_pct:10.2f}{PAPER_MAX_PCT:16.2f}",
        f"flights into the ceiling (left out): {100 * result.ceiling_fraction:.1f} %",
    ]
    return "\n".join(lines)
