"""The paper's reported figures (SPEC §7), shown beside every evaluation."""

from __future__ import annotations

PAPER: dict[str, dict[str, dict[str, float | None]]] = {
    "pass": {
        "IRRL": {"Re": 0.982, "R_r": 1.0, "t_a": 0.0483},
        "DDPG": {"Re": 0.793, "R_r": 0.8488, "t_a": 0.0484},
        "PPO": {"Re": 0.805, "R_r": 0.9688, "t_a": 0.074},
    },
    "chip": {
        "IRRL": {"Re": 0.977, "R_r": 0.9933, "t_a": None},
        "DDPG": {"Re": 0.911, "R_r": 0.9617, "t_a": None},
        "PPO": {"Re": 0.241, "R_r": None, "t_a": None},
    },
}
