"""Statistics for the metrics: Wilson intervals, the exact McNemar test, paired differences."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

Z95 = float(stats.norm.ppf(0.975))


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval for a binomial proportion (scipy's implementation)."""
    if n == 0:
        return (0.0, 1.0)
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


@dataclass(frozen=True)
class PairedComparison:
    """A against B on the same states: discordant counts, the difference and its tests."""

    n: int
    both: int
    only_a: int
    only_b: int
    neither: int
    difference: float
    """Re(A) - Re(B)."""
    ci95: tuple[float, float]
    """Newcombe's score interval for a paired difference (1998, method 10)."""
    mcnemar_p: float
    """Exact (binomial) McNemar test of equal success rates, two-sided."""


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value from the discordant counts (statsmodels' test; the concordant cells
    do not enter it). Imported here: statsmodels takes a second to load, and only ``compare`` needs it."""
    from statsmodels.stats.contingency_tables import mcnemar

    return float(mcnemar(np.array([[0, only_a], [only_b, 0]]), exact=True).pvalue)


def paired_comparison(a: np.ndarray, b: np.ndarray) -> PairedComparison:
    """Compare paired success flags ``a`` and ``b`` (same states, same order)."""
    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired outcomes need equal 1-D shapes; got {a.shape} and {b.shape}.")
    n = a.size
    both, only_a, only_b = int(np.sum(a & b)), int(np.sum(a & ~b)), int(np.sum(~a & b))
    neither = n - both - only_a - only_b
    p1, p2 = (both + only_a) / n, (both + only_b) / n
    l1, u1 = wilson_interval(both + only_a, n)
    l2, u2 = wilson_interval(both + only_b, n)
    denom = (both + only_a) * (only_b + neither) * (both + only_b) * (only_a + neither)
    phi = (both * neither - only_a * only_b) / math.sqrt(denom) if denom > 0 else 0.0
    d = p1 - p2
    delta = math.sqrt(max((p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2, 0.0))
    epsilon = math.sqrt(max((u1 - p1) ** 2 - 2 * phi * (u1 - p1) * (p2 - l2) + (p2 - l2) ** 2, 0.0))
    return PairedComparison(
        n, both, only_a, only_b, neither, d, (d - delta, d + epsilon), mcnemar_exact(only_a, only_b)
    )
