"""Tasks: the action mapping, rewards against hand-computed values for every branch, events
with hand-placed kicks, state samplers, and the batched API."""

from __future__ import annotations

import math

import numpy as np
import pytest

from football_bench.physics import Event, FlightParams, FlightResult
from football_bench.physics.flight import empty_result
from football_bench.tasks import (
    TASKS,
    ChipTask,
    PassTask,
    Pose,
    ShotTask,
    TaskEvent,
    action_to_kick,
    get_task,
    kick_to_action,
    mirror_actions,
)
from football_bench.tasks.shot_v0 import keeper_pose

PASS, CHIP, SHOT = PassTask(), ChipTask(), ShotTask()


def synthetic(
    end: list[float], t_f: float, event: Event, wall: tuple[float, list[float]] | None = None
) -> FlightResult:
    """A hand-made one-flight result: how the engine would report it."""
    r = empty_result(1, 2)
    r.end_state[0, :3], r.t_f_s[0], r.event[0] = end, t_f, event
    r.plane[0] = 1 if event == Event.PLANE else -1
    if wall is not None:
        r.cross_t_s[0, 0], r.cross_pos_m[0, 0] = wall[0], wall[1]
    return r


def one(task, state, result):
    out = task.outcome(np.array([state], dtype=float), result, FlightParams.nominal(1))
    return out, float(out.reward[0])


# --- the action mapping (SPEC §3) -----------------------------------------------------------


def test_action_mapping_centre_and_caps():
    vel, spin = action_to_kick(np.zeros(6))
    np.testing.assert_allclose(vel, [[0, 0, 17.0]])
    np.testing.assert_allclose(spin, [[0, 0, 0]])
    vel, spin = action_to_kick(np.ones((1, 6)))
    assert np.linalg.norm(vel) == pytest.approx(34.0) and np.linalg.norm(spin) == pytest.approx(62.8)
    np.testing.assert_allclose(vel[0] / np.linalg.norm(vel), np.ones(3) / math.sqrt(3))
    np.testing.assert_allclose(action_to_kick(np.full(6, 5.0))[0], vel)  # clipped to [-1, 1] first
    assert action_to_kick(-np.ones(6))[0][0, 2] == 0.0  # never downwards


def test_action_inverse_round_trip():
    rng = np.random.default_rng(0)
    vel, spin = action_to_kick(rng.uniform(-1, 1, (500, 6)))
    back = action_to_kick(kick_to_action(vel, spin))
    np.testing.assert_allclose(back[0], vel, atol=1e-12)
    np.testing.assert_allclose(back[1], spin, atol=1e-12)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: action_to_kick(np.array([0, 0, np.nan, 0, 0, 0])), r"action\[0, 2\] is nan"),
        (lambda: action_to_kick(np.array([[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, np.inf, 0]])), r"action\[1, 4\] is inf"),
        (lambda: action_to_kick(np.zeros(5)), r"expected \(6,\) or \(n, 6\)"),
        (lambda: kick_to_action(np.array([[0, 0, 35.0]]), np.zeros((1, 3))), "reaches 34"),
        (lambda: kick_to_action(np.array([[0, 10, -1.0]]), np.zeros((1, 3))), "cannot be kicked downwards"),
    ],
)
def test_bad_actions_raise(call, message):
    with pytest.raises(ValueError, match=message):
        call()


# --- Pass-v0 rewards (eq. 41) ---------------------------------------------------------------


def test_pass_reward_by_hand_fast_landing():
    # Ball from (0, -20), runner at 6 m/s along +x, lands at (3, 0.5) after 1 s: destination (6, 0, 0).
    out, reward = one(PASS, [0, -20, 0, 6, 0], synthetic([3.0, 0.5, 0.0], 1.0, Event.GROUND))
    delta = math.sqrt(3**2 + 0.5**2) / math.sqrt(20**2 + 6**2)
    assert out.delta[0] == pytest.approx(delta)
    assert out.t_s_spm[0] == pytest.approx(0.05)  # below t_0 = 0.055: full time reward
    assert reward == pytest.approx(14 / 9 * (1 - delta**0.4) + 4 / 9)
    assert out.event[0] == TaskEvent.GROUND and not out.success[0]


def test_pass_reward_by_hand_slow_and_successful():
    # Runner along +y at 5 m/s; lands 0.3 m from the destination (0, 10, 0) after 2 s.
    out, reward = one(PASS, [0, -20, 0, 0, 5], synthetic([0.3, 10.0, 0.0], 2.0, Event.GROUND))
    delta, t_s = 0.3 / 30.0, 2.0 / 20.0
    assert reward == pytest.approx(14 / 9 * (1 - delta**0.4) + 4 / 9 * (1 - (t_s - 0.055) ** 0.15))
    assert out.success[0]
    assert out.terms["accuracy"][0] + out.terms["time"][0] == pytest.approx(reward)


def test_pass_reward_by_hand_ceiling():
    # Into the ceiling at (2, -5, 12) after 0.8 s; runner along +y at 5 m/s: destination (0, 4, 0).
    out, reward = one(PASS, [0, -20, 0, 0, 5], synthetic([2.0, -5.0, 12.0], 0.8, Event.CEILING))
    delta = math.sqrt(2**2 + 9**2 + 12**2) / 24.0
    assert reward == pytest.approx(14 / 9 * (1 - delta**0.4) + 4 / 9)
    assert out.event[0] == TaskEvent.CEILING and not out.success[0]


def test_pass_pays_four_ninths_for_not_kicking():
    """The degenerate optimum SB3's PPO collapses onto (docs/results.md): a kick with no speed ends at
    take-off (t_f = 0, delta = 1), so eq. 41 pays its full time term and nothing for accuracy."""
    rng = np.random.default_rng(5)
    states = PASS.sample_states(rng, 64)
    no_kick = np.tile([0.0, 0.0, -1.0, 0.0, 0.0, 0.0], (64, 1))
    out, _ = PASS.fly(states, no_kick, rng)
    np.testing.assert_allclose(out.reward[:, 0], 4 / 9)
    np.testing.assert_allclose(out.delta[:, 0], 1.0)
    assert not out.success.any()
    chip, _ = CHIP.fly(CHIP.sample_states(rng, 64), no_kick, rng)
    assert (chip.reward < 0).all()  # on Chip-v0 a miss costs -2 delta


# --- Chip-v0 rewards (eqs. 45-49) -----------------------------------------------------------

CHIP_STATE = [0.0, -20.0, 0.0, 2.0, 0.0, -10.85, 1.2]
D_D = math.sqrt(20**2 + 1.22**2)


def chip_state(dr: float) -> list[float]:
    return [*CHIP_STATE[:3], dr, *CHIP_STATE[4:]]


def test_chip_eq45_ground_and_ceiling():
    _, reward = one(CHIP, CHIP_STATE, synthetic([1.0, -5.0, 0.0], 1.0, Event.GROUND))
    assert reward == pytest.approx(-2 * math.sqrt(1 + 25 + 1.22**2) / D_D)
    _, reward = one(CHIP, CHIP_STATE, synthetic([0.0, -8.0, 12.0], 0.7, Event.CEILING))
    assert reward == pytest.approx(-2 * math.sqrt(64 + 10.78**2) / D_D)


@pytest.mark.parametrize(
    ("dr", "cross", "expected"),
    [
        (1, [1.0, -10.85, 1.5], -0.17 * (1.0 - 0.0 + 3)),  # dr 1, x_f >= x_w - 3
        (2, [4.5, -10.85, 1.0], -0.17 * (4.5 - 3) - 0.5),  # dr 2, beside (also below the top)
        (2, [-1.0, -10.85, 2.0], -0.21 * (2.4 - 2.0)),  # dr 2, under the top
        (3, [-2.0, -10.85, 3.0], -0.17 * (0 + 3 + 2.0)),  # dr 3, x_f <= x_w + 3
    ],
)
def test_chip_eq46_every_wall_branch(dr, cross, expected):
    # The engine flew on to the goal plane; the task ends the flight at the breaching crossing.
    result = synthetic([0.0, 0.0, 1.0], 1.2, Event.PLANE, wall=(0.6, cross))
    out, reward = one(CHIP, chip_state(dr), result)
    assert out.event[0] == TaskEvent.WALL
    assert reward == pytest.approx(expected)
    assert out.t_f_s[0] == 0.6 and out.end_pos_m[0, 0] == cross[0]


@pytest.mark.parametrize(
    ("end", "t_f", "r23a", "success"),
    [
        ([5.0, 0.0, 1.0], 1.0, -0.068 * 5.0 + 0.75, False),  # wide: |x_f - x_d| > 3.66
        ([1.0, 0.0, 3.0], 1.0, -0.14 * (3.0 - 1.22) + 1.1708, False),  # over the bar
        ([1.0, 0.0, 1.0], 1.0, -0.26 * math.sqrt(1 + 0.22**2) + 3, True),  # in the frame
        ([1.0, 0.0, 1.0], 2.0, -0.26 * math.sqrt(1 + 0.22**2) + 3, True),  # slow: time term < 1
    ],
)
def test_chip_eq47_48_goal_plane_branches(end, t_f, r23a, success):
    out, reward = one(CHIP, CHIP_STATE, synthetic(end, t_f, Event.PLANE, wall=(0.5, [0.0, -10.85, 3.0])))
    t_s = t_f / D_D
    r23b = 1 - max(t_s - 0.055, 0) ** 0.15
    assert out.event[0] == TaskEvent.GOAL_PLANE
    assert reward == pytest.approx(0.5 * r23a + 0.5 * r23b)
    assert out.success[0] == success
    assert sum(v[0] for v in out.terms.values()) == pytest.approx(reward)


def test_chip_crossing_that_meets_dr_flies_on():
    for dr, cross in [(1, [-3.5, -10.85, 1.0]), (2, [0.0, -10.85, 2.5]), (3, [3.5, -10.85, 1.0])]:
        out, _ = one(CHIP, chip_state(dr), synthetic([0.0, 0.0, 1.0], 1.0, Event.PLANE, wall=(0.5, cross)))
        assert out.event[0] == TaskEvent.GOAL_PLANE and out.success[0]


# --- Shot-v0 rewards (SPEC §9) --------------------------------------------------------------

SHOT_STATE = [0.0, -20.0, 0.0, 0.0]


def shot(end: list[float], t_f: float, event: Event = Event.PLANE, x_k: float = 0.0):
    out, reward = one(SHOT, [*SHOT_STATE[:3], x_k], synthetic(end, t_f, event))
    assert sum(v[0] for v in out.terms.values()) == pytest.approx(reward)
    return out, reward


def test_shot_ground_and_ceiling_cost_twice_delta():
    out, reward = shot([1.0, -5.0, 0.0], 1.0, Event.GROUND)
    assert reward == pytest.approx(-2 * math.sqrt(1 + 25 + 1.22**2) / D_D)
    assert out.event[0] == TaskEvent.GROUND and not out.success[0] and out.extras["keeper_margin"][0] == math.inf
    out, reward = shot([0.0, -8.0, 12.0], 0.7, Event.CEILING)
    assert reward == pytest.approx(-2 * math.sqrt(64 + 10.78**2) / D_D)
    assert out.event[0] == TaskEvent.CEILING and not out.success[0]


@pytest.mark.parametrize(
    ("end", "expected"),
    [
        ([5.0, 0.0, 1.0], -0.068 * 5.0 + 0.75),  # wide
        ([-4.0, 0.0, 3.0], -0.068 * 4.0 + 0.75),  # wide and over the bar: wide first
        ([1.0, 0.0, 3.0], -0.14 * (3.0 - 1.22) + 1.1708),  # over the bar
    ],
)
def test_shot_off_target_branches(end, expected):
    out, reward = shot(end, 1.0)
    assert out.event[0] == TaskEvent.GOAL_PLANE and not out.success[0]
    assert reward == pytest.approx(expected) and out.terms["off_target"][0] == pytest.approx(expected)


def test_shot_saved_in_the_frame():
    # 0.5 s: the keeper (hands at (0, 1)) reaches 1 + 4 * 0.25 = 2 m; the ball crosses 0.71 m from his hands.
    out, reward = shot([0.5, 0.0, 1.5], 0.5)
    m = math.sqrt(0.5**2 + 0.5**2) - 2.0
    assert out.extras["keeper_margin"][0] == pytest.approx(m) and m < 0
    assert reward == pytest.approx(1.5 + 0.5 * math.tanh(m / 0.5)) and not out.success[0]


def test_shot_scored_past_the_keeper():
    # Keeper at x_k = -0.5; at 0.4 s he reaches 1 + 4 * 0.15 = 1.6 m; the ball crosses at (3, 2).
    out, reward = shot([3.0, 0.0, 2.0], 0.4, x_k=-0.5)
    m = math.sqrt(3.5**2 + 1.0**2) - 1.6
    assert out.extras["keeper_margin"][0] == pytest.approx(m)
    assert reward == pytest.approx(1.5 + 0.5 * math.tanh(m / 0.5)) and out.success[0]
    assert out.t_s_spm[0] == pytest.approx(0.4 / D_D)


def test_shot_exactly_at_the_keepers_reach_is_saved():
    """m = 0 is a save (``d_k <= reach``): reward 1.5, no success; a hair beyond, a goal."""
    out, reward = shot([2.0, 0.0, 1.0], 0.5)  # reach 1 + 4 * 0.25 = 2.0 m, the ball 2.0 m from his hands
    assert out.extras["keeper_margin"][0] == 0.0 and reward == 1.5 and not out.success[0]
    out, reward = shot([2.0 + 1e-6, 0.0, 1.0], 0.5)
    assert out.extras["keeper_margin"][0] > 0 and reward > 1.5 and out.success[0]


@pytest.mark.parametrize("t_f", [0.1, 0.25])
def test_shot_keeper_reaches_one_metre_until_his_reaction_time(t_f):
    """Up to T_R = 0.25 s the keeper has not moved: his reach is R_0 = 1 m, whatever the flight time."""
    out, _ = shot([1.0, 0.0, 1.0], t_f)
    assert out.extras["keeper_margin"][0] == 0.0 and not out.success[0]
    out, reward = shot([0.0, 0.0, 2.1], t_f)  # 1.1 m above his hands
    assert out.extras["keeper_margin"][0] == pytest.approx(0.1) and out.success[0]
    assert reward == pytest.approx(1.5 + 0.5 * math.tanh(0.1 / 0.5))


# --- the keeper's dive in the scene (SPEC §9) -------------------------------------------------------


def up_axis(quat: tuple[float, float, float, float]) -> np.ndarray:
    """Where a body's z axis points in the world under the rotation ``quat`` (w, x, y, z)."""
    w, x, y, z = quat
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def test_keeper_stands_still_until_his_reaction_time():
    for t in (0.0, 0.1, 0.25):
        pose = keeper_pose(0.5, t, np.array([3.0, 0.0, 2.0]))
        assert pose.pos == (0.5, 0.0, 1.0) and pose.quat == (1.0, 0.0, 0.0, 0.0)


def test_keeper_moves_straight_at_his_dive_speed_and_stops_where_his_reach_covers_the_ball():
    end = np.array([3.0, 0.0, 1.0])  # 3 m beside his hands at (0, 0, 1): a dive of 3 - 1 = 2 m
    for t, covered in [(0.35, 0.4), (0.5, 1.0), (0.75, 2.0), (3.0, 2.0)]:
        pose = keeper_pose(0.0, t, end)
        np.testing.assert_allclose(pose.pos, [covered, 0.0, 1.0], atol=1e-12)
        roll = math.pi / 2 * covered / 2.0  # lying flat towards +x at the end of the dive
        np.testing.assert_allclose(pose.quat, [math.cos(roll / 2), 0.0, math.sin(roll / 2), 0.0], atol=1e-12)
    np.testing.assert_allclose(up_axis(keeper_pose(0.0, 1.0, end).quat), [1.0, 0.0, 0.0], atol=1e-12)


def test_keeper_dives_towards_a_high_ball_on_his_left():
    end = np.array([-2.0, 0.0, 2.5])
    start, later = (np.array(keeper_pose(0.5, t, end).pos) for t in (0.3, 0.5))
    direction = (end - [0.5, 0.0, 1.0]) / np.linalg.norm(end - [0.5, 0.0, 1.0])
    np.testing.assert_allclose(later - start, 4.0 * 0.2 * direction, atol=1e-12)  # 4 m/s, straight at the ball
    final = keeper_pose(0.5, 5.0, end)
    assert np.linalg.norm(np.array(final.pos) - end) == pytest.approx(1.0)
    up = up_axis(final.quat)
    np.testing.assert_allclose(up, direction, atol=1e-12)  # his upright axis turned to the ball (above him)


def test_keeper_does_not_move_for_a_ball_inside_his_reach():
    pose = keeper_pose(0.0, 1.0, np.array([0.3, 0.0, 1.4]))
    assert pose.pos == (0.0, 0.0, 1.0) and pose.quat == (1.0, 0.0, 0.0, 0.0)


def test_scene_poses_of_the_runner_the_passer_and_the_wall():
    half = np.sqrt(0.5)  # the passer turned 90 degrees, to the kick along +y
    assert PASS.scene_poses(np.array([0, -20, 0, 6, -3.0]), 0.5, np.zeros(3)) == {
        "runner/runner": Pose((3.0, -1.5, 0.0)),
        "passer/passer": Pose((0.0, -20.0, 0.0), (pytest.approx(half), 0.0, 0.0, pytest.approx(half))),
    }
    (wall,) = CHIP.scene_poses(np.array(CHIP_STATE), 1.0, np.zeros(3)).values()
    assert wall.pos == (0.0, -10.85, 0.0)


# --- events with hand-placed kicks (real flights) -------------------------------------------


def fly_kick(task, state, vel, n=30, seed=0):
    action = kick_to_action(np.array([vel], dtype=float), np.zeros((1, 3)))
    out, _ = task.fly(np.array([state], dtype=float), action, np.random.default_rng(seed), repeats=n)
    return out


@pytest.mark.parametrize(
    ("vel", "dr", "event", "success"),
    [
        ((0, 16, 8), 2, "goal_plane", True),  # over the wall, under the bar
        ((0, 16, 8), 1, "wall", False),  # the same kick over the top breaks dr = 1
        ((0, 16, 8), 3, "wall", False),  # ... and dr = 3
        ((0, 18, 10), 2, "goal_plane", False),  # over the bar
        ((10, 20, 7), 3, "goal_plane", False),  # past the wall's +x side, then wide
        ((10, 20, 7), 1, "wall", False),  # the same kick on the wrong side
        ((10, 20, 7), 2, "wall", False),  # beside the wall is a breach of dr = 2
        ((0, 18, 4), 2, "wall", False),  # into the wall
        ((0, 14, 8), 2, "ground", False),  # drops short of the goal line
    ],
)
def test_chip_hand_placed_kicks(vel, dr, event, success):
    out = fly_kick(CHIP, chip_state(dr), vel)
    assert set(out.event_names()[0]) == {event}
    assert np.all(out.success[0] == success)


def aim_pass(state: np.ndarray, elevation_deg: float = 20.0) -> np.ndarray:
    """A kick that reaches the runner under nominal parameters: aim at where the runner
    will be, fly, and correct speed and aim point until the landing meets the destination."""
    from football_bench.physics import FastEngine

    engine, p0, vm = FastEngine(), state[:3], state[3:5]
    t_f, speed = 1.0, 20.0
    el = math.radians(elevation_deg)
    for _ in range(30):
        dest = np.array([*(vm * t_f), 0.0])
        d = dest - p0
        az = math.atan2(d[1], d[0])
        vel = speed * np.array([[math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]])
        r = engine.fly(p0[None], vel, np.zeros((1, 3)), FlightParams.nominal(1))
        t_f = float(r.t_f_s[0])
        carry = np.linalg.norm(r.end_pos_m[0, :2] - p0[:2])
        speed *= math.sqrt(np.linalg.norm(d[:2]) / carry)
    return vel[0]


@pytest.mark.parametrize(("vm", "label"), [((0, 6), "away"), ((0, -4), "toward"), ((6, 0), "across")])
def test_pass_to_a_moving_runner(vm, label):
    state = np.array([0.0, -20.0, 0.0, *vm])
    vel = aim_pass(state)
    out = fly_kick(PASS, state, vel, n=20)
    dest = np.column_stack([vm[0] * out.t_f_s[0], vm[1] * out.t_f_s[0]])
    miss = np.linalg.norm(out.end_pos_m[0, :, :2] - dest, axis=1)
    np.testing.assert_allclose(out.delta[0], miss / np.linalg.norm(np.array([0, -20]) - dest, axis=1))
    assert np.mean(out.success[0]) > 0.5, label
    # The same kick to a runner who does not run misses by the runner's run.
    still = fly_kick(PASS, np.array([0.0, -20.0, 0.0, 0.0, 0.0]), vel, n=5)
    assert not still.success.any()


# --- state samplers -------------------------------------------------------------------------


def test_pass_states_in_range_and_seeded():
    s = PASS.sample_states(np.random.default_rng(1), 100_000)
    d = np.linalg.norm(s[:, :2], axis=1)
    speed = np.linalg.norm(s[:, 3:5], axis=1)
    assert 5.0 <= d.min() < 5.01 and 29.99 < d.max() <= 30.0
    assert speed.max() <= 10.0 and np.all(s[:, 2] == 0)
    assert np.mean(speed < 10 / math.sqrt(2)) == pytest.approx(0.5, abs=0.01)  # uniform over the disc
    np.testing.assert_array_equal(s[:10], PASS.sample_states(np.random.default_rng(1), 10))


def test_chip_states_in_range_and_seeded():
    s = CHIP.sample_states(np.random.default_rng(2), 100_000)
    ball, wall = s[:, :2], s[:, 4:6]
    dist = np.linalg.norm(wall - ball, axis=1)
    assert np.all((-20 <= s[:, 0]) & (s[:, 0] <= 20) & (-25 <= s[:, 1]) & (s[:, 1] <= -15))
    assert 9.15 <= dist.min() < 9.16 and 10.99 < dist.max() <= 11.0
    # On the segment from the ball to (0, 0): collinear, and between them.
    cross = ball[:, 0] * wall[:, 1] - ball[:, 1] * wall[:, 0]
    assert np.abs(cross).max() < 1e-9
    assert np.all(np.linalg.norm(wall, axis=1) < np.linalg.norm(ball, axis=1))
    assert np.all((s[:, 1] < s[:, 5]) & (s[:, 5] < 0))  # the wall plane lies between ball and goal line
    assert set(np.unique(s[:, 3])) == {1.0, 2.0, 3.0} and np.all(s[:, 6] == 1.2)
    np.testing.assert_array_equal(s[:10], CHIP.sample_states(np.random.default_rng(2), 10))


def test_shot_states_in_range_and_seeded():
    s = SHOT.sample_states(np.random.default_rng(3), 100_000)
    assert np.all((-15 <= s[:, 0]) & (s[:, 0] <= 15) & (-30 <= s[:, 1]) & (s[:, 1] <= -18) & (s[:, 2] == 0))
    assert -1.0 <= s[:, 3].min() < -0.99 and 0.99 < s[:, 3].max() <= 1.0
    np.testing.assert_array_equal(s[:10], SHOT.sample_states(np.random.default_rng(3), 10))


# --- what every task defines ------------------------------------------------------------------


@pytest.mark.parametrize("name", list(TASKS))
def test_every_task_is_complete(name):
    """A task's parts fit together: states in its bounds, one label per reliability state, its scene and
    page, a heuristic kick law that follows the action contract, a plot view of every flight."""
    task = get_task(name)
    rng = np.random.default_rng(0)
    states = task.sample_states(rng, 500)
    rel = task.reliability_states()
    for s in (states, rel):
        assert s.shape[1] == task.obs_dim and np.all((task.obs_low <= s) & (s <= task.obs_high))
    assert len(task.reliability_labels) == len(rel) and task.scene_xml.is_file()
    assert task.doc.startswith(f"``football_bench/{task.id}``") and task.id == f"{name.capitalize()}-v{task.version}"
    kicks = task.kick_laws()["heuristic"](states)
    assert kicks.shape == (500, 6) and np.all(np.abs(kicks) <= 1.0)
    out, _ = task.fly(states, kicks, rng)
    view = task.end_view(states, out.reshape(500))
    assert view.points.shape == (500, 2) and view.placed.shape == (500,) and view.placed.any()
    random, _ = task.fly(states, rng.uniform(-1, 1, (500, 6)), rng)
    assert out.reward.mean() > random.reward.mean() + 0.2  # the law aims at the task's target
    assert task.paper is None or set(task.paper["IRRL"]) == {"Re", "R_r", "t_a"}


# --- the batched API ------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(TASKS))
def test_batched_fly_shapes_and_determinism(name):
    task = get_task(name)
    rng = np.random.default_rng(5)
    states = task.sample_states(rng, 7)
    actions = rng.uniform(-1, 1, (7, 6))
    a, flights = task.fly(states, actions, np.random.default_rng(9), repeats=3)
    b, _ = task.fly(states, actions, np.random.default_rng(9), repeats=3)
    assert a.reward.shape == a.success.shape == a.t_f_s.shape == a.t_s_spm.shape == (7, 3)
    assert a.end_pos_m.shape == (7, 3, 3) and a.params["mass_kg"].shape == (7, 3) and len(flights) == 21
    np.testing.assert_array_equal(a.reward, b.reward)
    np.testing.assert_allclose(sum(a.terms.values()), a.reward)
    assert len(np.unique(a.params["mass_kg"])) == 21  # fresh parameters for every flight


@pytest.mark.parametrize("name", list(TASKS))
def test_batched_fly_on_the_mujoco_engine_matches_fast(name):
    task = get_task(name)
    rng = np.random.default_rng(3)
    states, actions = task.sample_states(rng, 20), rng.uniform(-1, 1, (20, 6))
    fast, _ = task.fly(states, actions, np.random.default_rng(1), repeats=2, engine="fast")
    mj, _ = task.fly(states, actions, np.random.default_rng(1), repeats=2, engine="mujoco")
    np.testing.assert_array_equal(fast.event, mj.event)
    np.testing.assert_allclose(fast.end_pos_m, mj.end_pos_m, atol=1e-3)


def test_task_input_errors():
    with pytest.raises(ValueError, match=r"expected \(n, 5\)"):
        PASS.fly(np.zeros((2, 4)), np.zeros((2, 6)), np.random.default_rng())
    with pytest.raises(ValueError, match="3 actions for 2 states"):
        PASS.fly(np.zeros((2, 5)) + [0, -10, 0, 0, 0], np.zeros((3, 6)), np.random.default_rng())
    with pytest.raises(ValueError, match=r"dr .* must be 1, 2 or 3"):
        CHIP.fly(np.array([chip_state(4)]), np.zeros((1, 6)), np.random.default_rng())
    with pytest.raises(ValueError, match="v_mx is nan"):
        PASS.check_states(np.array([[0, -10, 0, np.nan, 0]]))
    with pytest.raises(ValueError, match="unknown task 'shoot'"):
        get_task("shoot")


def test_chip_mirror_fold_is_exact_and_pass_has_none():
    """Chip-v0 is symmetric in the plane x = 0: every mirrored state with the mirrored kick scores the
    same, flight for flight, on the same parameter draws; the fold mirrors dr = 3 states into dr = 1."""
    task = get_task("chip")
    rng = np.random.default_rng(1)
    # Random kicks from random states, and kicks near a hand-placed one over the wall that scores.
    states = np.vstack([task.sample_states(rng, 600), np.repeat([chip_state(2)], 200, axis=0)])
    lob = kick_to_action(np.array([[0.0, 16.0, 8.0]]), np.zeros((1, 3)))
    actions = np.vstack([rng.uniform(-1, 1, (600, 6)), lob + rng.normal(0.0, 0.02, (200, 6))])
    mirrored_states = states * [-1, 1, 1, 1, -1, 1, 1]
    mirrored_states[:, 3] = 4.0 - states[:, 3]
    one, _ = task.fly(states, actions, np.random.default_rng(2))
    two, _ = task.fly(mirrored_states, mirror_actions(actions), np.random.default_rng(2))
    np.testing.assert_array_equal(one.success, two.success)
    np.testing.assert_allclose(one.reward, two.reward, atol=1e-12)
    assert 0.05 < one.success.mean() and np.unique(one.event).size > 1  # the kicks do different things
    folded, mirrored = task.fold(states)
    np.testing.assert_array_equal(mirrored, states[:, 3] == 3)
    np.testing.assert_array_equal(folded[mirrored], mirrored_states[mirrored] * 1.0)
    np.testing.assert_array_equal(folded[~mirrored], states[~mirrored])
    assert set(np.unique(folded[:, 3])) == {1.0, 2.0}
    np.testing.assert_array_equal(mirror_actions(mirror_actions(actions)), actions)
    np.testing.assert_array_equal(mirror_actions(actions, mirrored)[~mirrored], actions[~mirrored])
    with pytest.raises(ValueError, match="Pass-v0 has no mirror fold"):
        get_task("pass").fold(get_task("pass").sample_states(np.random.default_rng(0), 2))


def test_shot_mirror_fold_is_exact():
    """Shot-v0 is symmetric in the plane x = 0 (x0 and x_k flip): a mirrored state with the mirrored kick
    scores the same, flight for flight; the fold mirrors x0 > 0 states onto x0 < 0."""
    rng = np.random.default_rng(1)
    states = SHOT.sample_states(rng, 800)
    heuristic = SHOT.kick_laws()["heuristic"](states)
    actions = np.vstack([rng.uniform(-1, 1, (400, 6)), heuristic[400:] + rng.normal(0.0, 0.02, (400, 6))])
    mirrored_states = states * [-1, 1, 1, -1]
    one, _ = SHOT.fly(states, actions, np.random.default_rng(2))
    two, _ = SHOT.fly(mirrored_states, mirror_actions(actions), np.random.default_rng(2))
    np.testing.assert_array_equal(one.success, two.success)
    np.testing.assert_allclose(one.reward, two.reward, atol=1e-12)
    assert 0.05 < one.success.mean() and np.unique(one.event).size > 1
    folded, mirrored = SHOT.fold(states)
    np.testing.assert_array_equal(mirrored, states[:, 0] > 0)
    np.testing.assert_array_equal(folded[mirrored], mirrored_states[mirrored])
    assert np.all(folded[:, 0] <= 0)
