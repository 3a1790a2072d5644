"""The ``info`` of a kick, shared by the gymnasium and dm_env adapters."""

from __future__ import annotations

import numpy as np

from football_bench.tasks import Outcome


def outcome_info(outcome: Outcome) -> dict[str, np.ndarray]:
    """Flat per-flight arrays: reward terms (``reward_<term>``, summing to the reward), ``delta``,
    ``t_f`` [s], ``t_s`` [s/m], ``event``, ``end_pos`` [m], ``is_success``, the sampled
    physical parameters and the task's extras (``Outcome.extras``). ``outcome`` holds one flight per row."""
    info: dict[str, np.ndarray] = {f"reward_{k}": v for k, v in outcome.terms.items()}
    info.update(
        delta=outcome.delta,
        t_f=outcome.t_f_s,
        t_s=outcome.t_s_spm,
        event=outcome.event_names(),
        end_pos=outcome.end_pos_m,
        is_success=outcome.success,
    )
    info.update(outcome.params)
    info.update(outcome.extras)
    return info


def single(info: dict[str, np.ndarray]) -> dict[str, object]:
    """The first flight's entries as Python scalars (end point as a float array)."""
    return {k: (v[0].item() if v[0].ndim == 0 else v[0].copy()) for k, v in info.items()}
