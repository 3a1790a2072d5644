"""The tasks on torch tensors: every task flies on the torch engine, and scores tensors as it scores arrays."""

from __future__ import annotations

import numpy as np
import pytest

from football_bench.tasks import TASKS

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
