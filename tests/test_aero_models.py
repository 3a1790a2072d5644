"""The selectable aerodynamic models: each law against hand-computed values, the default unchanged, every
engine agreeing under every model, the validation table of docs/physics.md, and scoring under a model."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from football_bench import aero_validation
from football_bench import leaderboard as lb
from football_bench.cli import main
from football_bench.constants import REPO_ROOT
from football_bench.evaluation import evaluate, read_result, write_result
from football_bench.evaluation.harness import metrics_from_outcomes
from football_bench.evaluation.protocol import N_RELIABILITY_FLIGHTS
from football_bench.evaluation.report import format_result
from football_bench.physics import AERO_NAMES, FlightParams, MujocoEngine, aero_force, make_engine, sample_kick_mix
from football_bench.physics.aero import (
    drag_coefficient_speed_part_law,
    fitted_lift_coefficient,
    goff2010_drag_coefficient_law,
    kl2018_lift_coefficient_law,
)
from football_bench.tasks import get_task
from football_bench.tasks.action import kick_to_action

AGENTS = REPO_ROOT / "agents"
_cd0 = drag_coefficient_speed_part_law(np.exp)
kl2018_cl = kl2018_lift_coefficient_law(_cd0, fitted_lift_coefficient, np.where)
goff2010_cd = goff2010_drag_coefficient_law(np.exp, np.where)


def packed(ball: int) -> np.ndarray:
    return FlightParams.nominal(1, ball_type=ball).packed()[0]


@pytest.mark.parametrize(
    ("speed", "sp", "expected"),
    [
        (12.19, 0.0, 0.155 + 0.346 / 2),  # the no-spin fit at its midpoint
        (10.0, 0.2, 0.44632),  # below 12.19 m/s the spin law does not hold: the no-spin fit
        (20.0, 0.03, 0.15588),  # Sp <= 0.05: the no-spin fit
        (20.0, 0.2, 0.25237),  # 0.4127 * 0.2^0.3056
    ],
)
def test_goff2010_drag_by_hand(speed, sp, expected):
    assert float(goff2010_cd(np.float64(speed), np.float64(sp))) == pytest.approx(expected, abs=1e-5)


@pytest.mark.parametrize(
    ("ball", "speed", "sp", "expected"),
    [
        # Tango12: C_D0 = 0.54518 at Re = 0; reference 22.80 m/s (Re 333793, r 0.1098 m), C_D^ref = 0.27750
        (0, 20.0, 0.25, 0.32485),
        (0, 25.0, 0.1, 0.19845),
        (0, 14.0, 0.2, 0.18262),
        (0, 10.0, 0.3, 0.0),  # drag above the laminar value: no lift below the crisis
        # Teamgeist: C_D0 = 0.49270, C_D^ref = 0.24156
        (1, 20.0, 0.25, 0.31876),
        (1, 25.0, 0.1, 0.20047),
    ],
)
def test_kl2018_lift_by_hand(ball, speed, sp, expected):
    assert float(kl2018_cl(np.float64(speed), np.float64(sp), packed(ball))) == pytest.approx(expected, abs=1e-5)


def test_kl2018_lift_is_their_fit_at_the_reference_point():
    p = packed(1)
    ref_speed = 333793 * 1.5e-5 / (2 * p[2])
    assert float(kl2018_cl(np.float64(ref_speed), np.float64(0.19), p)) == pytest.approx(1.15 * 0.19**0.83, rel=1e-12)


@pytest.mark.parametrize("aero", ["kl2018", "goff2010"])
def test_force_is_the_coefficients_times_dynamic_pressure(aero):
    v, w = np.array([[18.0, 3.0, 6.0]]), np.array([[0.0, 10.0, 40.0]])
    params = FlightParams.nominal(1)
    p, speed, spin = packed(0), float(np.linalg.norm(v)), float(np.linalg.norm(w))
    sp = p[2] * spin / speed
    k = 0.5 * p[0] * math.pi * p[2] ** 2
    if aero == "kl2018":
        cd, cl = _cd0(speed, p) + p[10] * sp, float(kl2018_cl(speed, sp, p))
    else:
        cd, cl = float(goff2010_cd(speed, sp)), 1.15 * sp**0.83
    cross = np.cross(w[0], v[0])
    expected = -k * cd * speed * v[0] + k * cl * speed**2 * cross / np.linalg.norm(cross)
    np.testing.assert_allclose(aero_force(v, w, params, aero)[0], expected, rtol=1e-12)


def test_default_is_the_papers_model_and_unknown_models_are_refused():
    v, w = np.array([[18.0, 3.0, 6.0]]), np.array([[0.0, 10.0, 40.0]])
    params = FlightParams.nominal(1)
    assert np.array_equal(aero_force(v, w, params), aero_force(v, w, params, "pan2022"))
    assert make_engine("fast").aero == "pan2022"
    for name in AERO_NAMES[1:]:
        assert not np.allclose(aero_force(v, w, params, name), aero_force(v, w, params))
    with pytest.raises(ValueError, match="unknown aerodynamic model 'pan2023'; choose one of pan2022, kl2018"):
        make_engine("fast", aero="pan2023")


@pytest.mark.parametrize("aero", AERO_NAMES)
def test_every_engine_agrees_within_a_centimetre(aero):
    rng = np.random.default_rng(7)
    vel, spin = sample_kick_mix(rng, 24)
    params = FlightParams.sample(rng, 24)
    engines = [make_engine("fast", aero=aero), MujocoEngine(batch_size=24, aero=aero), make_engine("torch", aero=aero)]
    ends = {e.name: e.fly(np.zeros_like(vel), vel, spin, params).end_pos_m for e in engines}
    assert np.abs(ends["mujoco"] - ends["fast"]).max() < 0.01
    assert np.abs(ends["torch"] - ends["fast"]).max() < 0.01


def test_models_differ_where_the_literature_does():
    """A curled 20 m/s kick curls more under both alternatives than under the paper's lift law, and the
    no-spin kick of the validation flies equally far under kl2018 (same drag) but not goff2010."""
    flown = {(f.kick.name, f.aero): f for f in aero_validation.fly_all()}
    curl = {a: flown["curling kick", a].curl_m for a in AERO_NAMES}
    assert curl["pan2022"] < curl["kl2018"] < curl["goff2010"]
    plain = {a: flown["no-spin kick", a].range_m for a in AERO_NAMES}
    assert plain["kl2018"] == plain["pan2022"] != plain["goff2010"]


def test_validation_table_in_the_docs_regenerates_exactly():
    assert aero_validation.doc_block() == aero_validation.block(aero_validation.fly_all()), (
        "docs/physics.md's validation table is stale: run `football-bench validate-physics --write`."
    )


class CurledChip:
    """A chip at the goal with sidespin, from any state: the models disagree on some of its flights."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        vel = np.column_stack([-obs[:, 0:2] / 1.25, np.full(len(obs), 8.0)])
        return kick_to_action(vel, np.tile([0.0, 0.0, 25.0], (len(obs), 1))).astype(np.float32)


@pytest.fixture(scope="module")
def curled() -> dict[str, dict]:
    """CurledChip's result documents on Chip-v0 under the official model and under kl2018."""
    return {aero: evaluate(CurledChip(), get_task("chip"), aero=aero, progress=False).doc for aero in AERO_NAMES[:2]}


@pytest.mark.slow
def test_re_under_another_model_is_the_cross_model_figure(curled):
    default, other = curled["pan2022"], curled["kl2018"]
    assert default["engine"]["aero"] == "pan2022" and other["engine"]["aero"] == "kl2018"
    cross = default["metrics"]["Re_other_aero"]
    assert set(cross["models"]) == {"kl2018", "goff2010"}
    assert cross["models"]["kl2018"] == other["metrics"]["Re"]
    assert other["metrics"]["Re_other_aero"]["models"]["pan2022"] == default["metrics"]["Re"]
    assert cross["worst"] == min(cross["models"].values())
    assert 0.0 < default["metrics"]["Re"] < 1.0 and len({default["metrics"]["Re"], *cross["models"].values()}) > 1
    assert "Re, other models mean / worst" in format_result(default)


@pytest.mark.slow
def test_leaderboard_shows_the_other_models_and_checks_them(curled, tmp_path):
    root = tmp_path / "board"
    (root / "entries").mkdir(parents=True)
    doc = curled["pan2022"]
    lb.submit(write_result(doc, tmp_path / "new.json"), root)
    old = copy.deepcopy(doc)  # a result made before the models: none of their fields
    old["agent"]["name"] = "old"
    del old["engine"]["aero"], old["metrics"]["Re_other_aero"], old["per_state"]["test"]["success_other_aero"]
    lb.submit(write_result(old, tmp_path / "old.json"), root)
    cross = doc["metrics"]["Re_other_aero"]
    rows = {line.split(" | ")[1]: line for line in lb.build_markdown(root).splitlines() if line.startswith("| ")}
    assert f"| {100 * cross['mean']:.1f} / {100 * cross['worst']:.1f} |" in rows["CurledChip"]
    assert "| — |" in rows["old"]
    forged = copy.deepcopy(doc)
    forged["agent"]["name"] = "forged"
    forged["metrics"]["Re_other_aero"]["mean"] = 1.0
    with pytest.raises(lb.SubmitError, match="its Re_other_aero does not follow from its outcomes"):
        lb.submit(write_result(forged, tmp_path / "forged.json"), root)
    with pytest.raises(lb.SubmitError, match="not the official"):
        lb.submit(write_result(curled["kl2018"], tmp_path / "kl.json"), root)
    short = copy.deepcopy(doc)  # ten outcomes under kl2018, figures made to follow from them
    short["agent"]["name"] = "short"
    short["per_state"]["test"]["success_other_aero"]["kl2018"] = [1] * 10
    labels = doc["metrics"]["R_r"]["labels"]
    short["metrics"] = metrics_from_outcomes(short["per_state"], N_RELIABILITY_FLIGHTS, labels)
    with pytest.raises(lb.SubmitError, match="per-state test outcomes are not 1000 of each kind"):
        lb.submit(write_result(short, tmp_path / "short.json"), root)
    itself = copy.deepcopy(doc)
    itself["agent"]["name"] = "itself"
    itself["per_state"]["test"]["success_other_aero"]["pan2022"] = doc["per_state"]["test"]["success"]
    itself["metrics"] = metrics_from_outcomes(itself["per_state"], N_RELIABILITY_FLIGHTS, labels)
    with pytest.raises(lb.SubmitError, match="the model it was scored under, among the others"):
        lb.submit(write_result(itself, tmp_path / "itself.json"), root)
    assert sorted(p.name for p in (root / "entries" / "chip").iterdir()) == ["curledchip.self.json", "old.self.json"]


def test_validate_physics_prints_the_table(capsys):
    assert main(["validate-physics"]) == 0
    out = capsys.readouterr().out
    assert out.strip() == aero_validation.table(aero_validation.fly_all())
    assert "| curling kick | `kl2018` |" in out


def test_evaluate_refuses_an_unknown_model(capsys, tmp_path):
    with pytest.raises(SystemExit):
        main(["evaluate", str(AGENTS / "random.py"), "--aero", "pan2023", "--out", str(tmp_path / "r.json")])
    assert "invalid choice: 'pan2023'" in capsys.readouterr().err
    assert not (tmp_path / "r.json").exists()


@pytest.mark.slow
def test_evaluate_cli_scores_under_another_model(capsys, tmp_path):
    out = tmp_path / "r.json"
    args = ["--task", "chip", "--aero", "goff2010", "--out", str(out), "--quiet"]
    assert main(["evaluate", str(AGENTS / "heuristic.py"), *args]) == 0
    doc = read_result(out)
    assert doc["engine"]["aero"] == "goff2010"
    assert set(doc["metrics"]["Re_other_aero"]["models"]) == {"pan2022", "kl2018"}
    assert "goff2010 aerodynamics" in capsys.readouterr().out
