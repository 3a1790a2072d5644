"""The tasks on torch tensors: every task flies on the torch engine, and scores tensors as it scores arrays."""

from __future__ import annotations

import numpy as np
import pytest

from football_bench.tasks import TASKS, Task

pytestmark = pytest.mark.usefixtures("one_torch_thread")


@pytest.mark.parametrize("name", list(TASKS))
def test_every_task_flies_on_the_torch_engine_by_name(name):
    task = TASKS[name]
    states = task.sample_states(np.random.default_rng(0), 40)
    actions = np.random.default_rng(1).uniform(-1, 1, (40, 6))
    on_torch, _ = task.fly(states, actions, np.random.default_rng(2), engine="torch")
    on_fast, _ = task.fly(states, actions, np.random.default_rng(2), engine="fast")
    np.testing.assert_array_equal(on_torch.event, on_fast.event)
    np.testing.assert_allclose(on_torch.end_pos_m, on_fast.end_pos_m, atol=1e-4)


def as_tensors(task, n: int, seed: int):
    """``n`` kicks of ``task`` flown by the fast engine, and the same states, flights and parameters
    as CPU tensors."""
    import torch

    from football_bench.physics import FlightParams
    from football_bench.physics.torch_engine import TensorFlights, TensorParams

    rng = np.random.default_rng(seed)
    states = task.sample_states(rng, n)
    actions = rng.uniform(-1, 1, (n, 6))  # random kicks, and the heuristic's, jittered, to reach the target
    half = n // 2
    actions[:half] = np.clip(task.kick_laws()["heuristic"](states[:half]) + rng.normal(0, 0.05, (half, 6)), -1, 1)
    outcome, flights = task.fly(states, actions, np.random.default_rng(seed + 1), engine="fast")
    params = FlightParams.sample(np.random.default_rng(seed + 1), n)  # the draws fly made

    def t(a):
        return torch.from_numpy(np.asarray(a))

    fields = ("event", "plane", "t_f_s", "end_state", "cross_t_s", "cross_pos_m")
    on_tensors = task.outcome(
        t(states),
        TensorFlights(*(t(getattr(flights, f)) for f in fields)),
        TensorParams(*(t(v) for v in params.as_dict().values())),
    )
    return outcome.reshape(n), on_tensors


@pytest.mark.parametrize("name", list(TASKS))
def test_rewards_on_tensors_equal_the_numpy_ones_through_every_branch(name):
    task = TASKS[name]
    numpy_outcome, tensor_outcome = as_tensors(task, 4000, 7)
    for term, values in numpy_outcome.terms.items():
        assert np.count_nonzero(values) > 10, f"{name}: branch {term} untested"
        np.testing.assert_allclose(tensor_outcome.terms[term].numpy(), values, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(tensor_outcome.reward.numpy(), numpy_outcome.reward, rtol=1e-14, atol=1e-14)
    assert tensor_outcome.reward.dtype.is_floating_point and tensor_outcome.reward.dtype.itemsize == 8
    for field in ("event", "success"):
        np.testing.assert_array_equal(getattr(tensor_outcome, field).numpy(), getattr(numpy_outcome, field))
    assert len(np.unique(numpy_outcome.event)) >= 2


def test_chip_wall_rewards_on_tensors_take_every_rule_branch():
    import torch

    from football_bench.tasks.chip_v0 import wall_breach, wall_reward

    rng = np.random.default_rng(3)
    dr = rng.integers(1, 4, 5000).astype(float)
    x_f, z_f = rng.uniform(-8, 8, 5000), rng.uniform(0, 4, 5000)
    x_w, z_w = np.zeros(5000), np.full(5000, 1.2)
    args = (dr, x_f, z_f, x_w, z_w)
    targs = [torch.from_numpy(a) for a in args]
    np.testing.assert_array_equal(wall_breach(*targs).numpy(), wall_breach(*args))
    expected = wall_reward(*args)
    assert len(np.unique(np.round(expected, 12))) > 1000
    np.testing.assert_allclose(wall_reward(*targs).numpy(), expected, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("name", list(TASKS))
def test_states_and_parameters_drawn_on_the_device_are_seeded_and_in_range(name):
    import torch

    from football_bench.physics import constants as C
    from football_bench.physics import make_engine

    task, engine = TASKS[name], make_engine("torch")

    def draw(seed):
        g = torch.Generator().manual_seed(seed)
        return task.sample_states_on(g, 2000), engine.sample_params(g, 2000)

    (states, params), (again, params_again) = draw(5), draw(5)
    assert torch.equal(states, again) and torch.equal(params.packed(), params_again.packed())
    assert not torch.equal(states, draw(6)[0])
    s = states.numpy()
    assert s.dtype == np.float64 and np.all(s >= task.obs_low) and np.all(s <= task.obs_high)
    task.check_states(s)
    # The same map as numpy's draw: the first states of uniforms u are those of sample_states' u.
    u = np.random.default_rng(1).random((50, task.uniforms))
    on_tensors = task.states_from_uniforms(torch.from_numpy(u)).numpy()
    np.testing.assert_allclose(on_tensors, task.states_from_uniforms(u), rtol=1e-14, atol=1e-12)
    np.testing.assert_array_equal(task.sample_states(np.random.default_rng(1), 50), task.states_from_uniforms(u))
    rho = params.air_density_kgpm3.numpy()
    assert C.AIR_DENSITY_RANGE_KGPM3[0] <= rho.min() and rho.max() <= C.AIR_DENSITY_RANGE_KGPM3[1]
    assert set(params.ball_type.tolist()) == set(range(len(C.BALL_NAMES)))


def test_fly_tensors_scores_as_fly_does():
    import torch

    from football_bench.physics import make_engine

    task, engine = TASKS["chip"], make_engine("torch")
    g = torch.Generator().manual_seed(0)
    states = task.sample_states_on(g, 300)
    actions = 2.0 * torch.rand((300, 6), generator=g, dtype=torch.float64) - 1.0
    g_params = torch.Generator().manual_seed(1)
    outcome = task.fly_tensors(states, actions, g_params, engine, repeats=2)
    assert outcome.reward.shape == (300, 2) and isinstance(outcome.reward, torch.Tensor)
    params = engine.sample_params(torch.Generator().manual_seed(1), 600)
    from football_bench.physics import FlightParams

    host_params = FlightParams(*(v.numpy() for v in params.as_dict().values()))
    vel, spin = (np.repeat(k, 2, axis=0) for k in task_kicks(actions.numpy()))
    s_rep = np.repeat(states.numpy(), 2, axis=0)
    planes, stops = task.planes(s_rep)
    flights = task.engine("fast").fly(s_rep[:, :3], vel, spin, host_params, planes_y_m=planes, plane_stops=stops)
    expected = task.outcome(s_rep, flights, host_params).reshape(300, 2)
    np.testing.assert_array_equal(outcome.event.numpy(), expected.event)
    np.testing.assert_allclose(outcome.reward.numpy(), expected.reward, atol=1e-4)
    with pytest.raises(ValueError, match="actions \\(n, 6\\)"):
        task.fly_tensors(states, actions[:, :5], g_params, engine)


def task_kicks(actions):
    from football_bench.tasks import action_to_kick

    return action_to_kick(actions)


@pytest.mark.parametrize("name", [n for n, t in TASKS.items() if type(t).fold is not Task.fold])
def test_the_mirror_fold_on_tensors_is_the_numpy_one(name):
    import torch

    from football_bench.tasks import mirror_actions

    task = TASKS[name]
    states = task.sample_states(np.random.default_rng(2), 200)
    folded, mirrored = task.fold(states)
    t_folded, t_mirrored = task.fold(torch.from_numpy(states))
    assert 0 < mirrored.sum() < 200
    np.testing.assert_array_equal(t_folded.numpy(), folded)
    np.testing.assert_array_equal(t_mirrored.numpy(), mirrored)
    actions = np.random.default_rng(3).uniform(-1, 1, (200, 6))
    on_tensors = mirror_actions(torch.from_numpy(actions), t_mirrored).numpy()
    np.testing.assert_array_equal(on_tensors, mirror_actions(actions, mirrored))
