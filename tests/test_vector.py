"""The native vector env under Gymnasium's vector conventions: its three autoreset modes, the
``_key`` masks of ``info``, Gymnasium's own vector wrappers, the sync/async fallback, rendering,
and a CleanRL-style DDPG loop over ``gym.make_vec``."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.spaces import Box
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.wrappers import vector as wrappers
from torch import nn

import football_bench  # noqa: F401  (registers the ids)
from football_bench.envs import KickVectorEnv, env_id
from football_bench.envs.gym_env import RENDER_TILES
from football_bench.tasks import TASKS, get_task

IDS = [env_id(task) for task in TASKS.values()]
MODES = list(AutoresetMode)
N = 8


def native(mode: AutoresetMode = AutoresetMode.SAME_STEP, task_id: str = IDS[1], n: int = N, **kwargs):
    envs = gym.make_vec(task_id, n, autoreset_mode=mode, **kwargs)
    assert isinstance(envs, KickVectorEnv) and envs.metadata["autoreset_mode"] is mode
    return envs


def sync(mode: AutoresetMode, task_id: str = IDS[1], n: int = N) -> SyncVectorEnv:
    return gym.make_vec(task_id, n, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode})


def structure(info: dict) -> dict:
    """Keys, nested, with each entry's shape: what Gymnasium's layout fixes, whatever the values.
    (``SyncVectorEnv``'s ``final_obs`` is an object array of rows, the native env's one float32 array.)"""
    return {
        k: structure(v) if isinstance(v, dict) else np.shape(np.stack(list(v)) if k == "final_obs" else v)
        for k, v in info.items()
    }


def play(envs, steps: int = 4, seed: int = 3) -> list[tuple]:
    """``steps`` steps of random kicks; under DISABLED a ``reset`` of the ended sub-envs between them."""
    envs.reset(seed=seed)
    envs.action_space.seed(seed)
    out = []
    for _ in range(steps):
        out.append(copy.deepcopy(envs.step(envs.action_space.sample())))  # wrappers reuse their arrays
        if envs.metadata["autoreset_mode"] is AutoresetMode.DISABLED:
            envs.reset(options={"reset_mask": out[-1][2] | out[-1][3]})
    return out


@pytest.mark.parametrize("task_id", IDS)
def test_same_step_is_the_default_and_every_step_is_a_kick(task_id):
    envs = gym.make_vec(task_id, N)
    assert isinstance(envs, KickVectorEnv) and envs.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    obs, _ = envs.reset(seed=3)
    actions = envs.action_space.sample()
    next_obs, reward, terminated, truncated, info = envs.step(actions)
    assert terminated.all() and not truncated.any() and (reward != 0).all()
    np.testing.assert_array_equal(info["final_obs"], obs)
    assert not np.array_equal(next_obs, obs)  # already the next states
    final = info["final_info"]
    np.testing.assert_allclose(sum(v for k, v in final.items() if k.startswith("reward_")), reward)
    again = gym.make_vec(task_id, N)
    again.reset(seed=3)
    np.testing.assert_array_equal(again.step(actions)[1], reward)


@pytest.mark.parametrize("mode", MODES)
def test_each_mode_steps_as_gymnasiums_sync_vector_env_does(mode):
    """Same pattern of kicks and resets, same ``info`` layout (keys, ``_key`` masks, shapes) as
    ``SyncVectorEnv`` over the single env in the same mode."""
    ours, theirs = play(native(mode)), play(sync(mode))
    for (o, r, te, tr, info), (o2, r2, te2, tr2, info2) in zip(ours, theirs, strict=True):
        assert o.shape == o2.shape and o.dtype == o2.dtype
        np.testing.assert_array_equal(r == 0, r2 == 0)
        np.testing.assert_array_equal(te, te2)
        np.testing.assert_array_equal(tr, tr2)
        assert structure(info) == structure(info2)
    kicked = [step[2].all() for step in ours]
    assert kicked == ([True, False] * 2 if mode is AutoresetMode.NEXT_STEP else [True] * 4)


def test_info_masks_are_what_gymnasiums_add_info_builds():
    for mode in MODES:
        envs = native(mode)
        envs.reset(seed=0)
        info = envs.step(envs.action_space.sample())[4]
        flat = info.get("final_info", info)
        built: dict = {}
        for i in range(N):
            per_env = {k: v[i] for k, v in flat.items() if not k.startswith("_")}
            if mode is AutoresetMode.SAME_STEP:
                per_env = {"final_obs": info["final_obs"][i], "final_info": per_env}
            built = envs._add_info(built, per_env, i)
        assert structure(built) == structure(info)
        for key, theirs in built.get("final_info", built).items():
            np.testing.assert_array_equal(np.asarray(list(theirs)), flat[key], err_msg=key)
        assert all(info[k].all() for k in info if k.startswith("_"))


def test_next_step_reset_step_ignores_the_actions_and_draws_new_states():
    envs = native(AutoresetMode.NEXT_STEP)
    obs, _ = envs.reset(seed=1)
    flown, reward, terminated, _, info = envs.step(envs.action_space.sample())
    np.testing.assert_array_equal(flown, obs)
    assert terminated.all() and "final_obs" not in info and info["_is_success"].all()
    bad = np.full((N, 6), np.nan, dtype=np.float32)  # ignored: nothing is flown on this step
    fresh, reward, terminated, truncated, info = envs.step(bad)
    assert not np.array_equal(fresh, obs) and (reward == 0).all() and not (terminated | truncated).any()
    assert info == {}
    assert envs.step(envs.action_space.sample())[2].all()


def test_disabled_mode_wants_a_reset_between_kicks():
    envs = native(AutoresetMode.DISABLED)
    envs.reset(seed=0)
    terminated = envs.step(envs.action_space.sample())[2]
    with pytest.raises(RuntimeError, match=r"DISABLED and sub-environments \[0, 1, .*reset_mask"):
        envs.step(envs.action_space.sample())
    half = terminated.copy()
    half[::2] = False
    envs.reset(options={"reset_mask": half})
    with pytest.raises(RuntimeError, match=r"sub-environments \[0, 2, 4, 6\] ended"):
        envs.step(envs.action_space.sample())
    envs.reset(options={"reset_mask": ~half})
    assert envs.step(envs.action_space.sample())[2].all()


def test_bad_modes_masks_and_order_are_refused_clearly():
    with pytest.raises(ValueError, match=r"autoreset_mode='same'; choose one of NEXT_STEP \('NextStep'\)"):
        gym.make_vec(IDS[0], 2, autoreset_mode="same")
    assert gym.make_vec(IDS[0], 2, autoreset_mode="NextStep").autoreset_mode is AutoresetMode.NEXT_STEP
    envs = native(AutoresetMode.NEXT_STEP)
    with pytest.raises(RuntimeError, match="call reset"):
        envs.step(envs.action_space.sample())
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"bool array of shape \(8,\)"):
        envs.reset(options={"reset_mask": np.ones(3, dtype=bool)})
    envs.step(envs.action_space.sample())
    with pytest.raises(ValueError, match="every ended sub-environment or none"):
        envs.reset(options={"reset_mask": np.arange(N) < 3})


def test_vector_env_rejects_bad_actions():
    envs = gym.make_vec(IDS[0], num_envs=4)
    envs.reset(seed=0)
    bad = np.zeros((4, 6), dtype=np.float32)
    bad[2, 5] = np.nan
    with pytest.raises(ValueError, match=r"action\[2, 5\] is nan"):
        envs.step(bad)


def unit(obs: np.ndarray) -> np.ndarray:
    """Chip-v0's states scaled onto [0, 1] by its bounds."""
    task = get_task("chip")
    return ((obs - task.obs_low) / (task.obs_high - task.obs_low)).astype(np.float32)


OBSERVATION_WRAPPERS = {
    "NormalizeObservation": lambda e: wrappers.NormalizeObservation(e),
    "TransformObservation": lambda e: wrappers.TransformObservation(e, unit, single_observation_space=Box(0, 1, (7,))),
    "DtypeObservation": lambda e: wrappers.DtypeObservation(e, np.float64),
    "FlattenObservation": lambda e: wrappers.FlattenObservation(e),
}
ACCEPTS = {  # gymnasium 1.4's rule: every observation wrapper refuses SAME_STEP, NormalizeObservation DISABLED too
    "NormalizeObservation": {AutoresetMode.NEXT_STEP},
    "TransformObservation": {AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED},
    "DtypeObservation": {AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED},
    "FlattenObservation": {AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED},
}


@pytest.mark.parametrize("name", OBSERVATION_WRAPPERS)
@pytest.mark.parametrize("mode", MODES)
def test_gymnasium_observation_wrappers(name, mode):
    """Each wrapper works in the modes it accepts, transforming what the env returns; in the others
    Gymnasium's own error names the mode to pass."""
    wrap = OBSERVATION_WRAPPERS[name]
    if mode not in ACCEPTS[name]:
        with pytest.raises(ValueError, match=r"NEXT_STEP.*got AutoresetMode"):
            wrap(native(mode))
        return
    bare, wrapped = native(mode), wrap(native(mode))
    (raw, *_), (seen, reward, terminated, *_) = play(bare, steps=1)[0], play(wrapped, steps=1)[0]
    assert wrapped.observation_space.contains(seen) and terminated.all()
    np.testing.assert_array_equal(reward, play(bare, steps=1)[0][1])
    if name == "NormalizeObservation":
        assert np.all(np.abs(seen) < 10) and not np.allclose(seen, raw)
    elif name == "TransformObservation":
        np.testing.assert_allclose(seen, unit(raw))
    elif name == "DtypeObservation":
        assert seen.dtype == np.float64
        np.testing.assert_array_equal(seen, raw)
    else:
        np.testing.assert_array_equal(seen, raw.reshape(N, -1))


@pytest.mark.parametrize("mode", MODES)
def test_record_episode_statistics_counts_one_step_episodes(mode):
    envs = wrappers.RecordEpisodeStatistics(native(mode))
    steps = play(envs, steps=4)
    kicks = [(r, info) for _, r, te, _, info in steps if te.all()]
    assert len(kicks) == (2 if mode is AutoresetMode.NEXT_STEP else 4)
    for reward, info in kicks:
        np.testing.assert_array_equal(info["episode"]["r"], reward)
        assert (info["episode"]["l"] == 1).all() and info["_episode"].all()
    assert envs.episode_count == len(kicks) * N


def test_sync_fallback_alternates_kicks_and_resets_unless_told_same_step():
    """``vectorization_mode="sync"`` wraps the single env in ``SyncVectorEnv``, whose default NEXT_STEP
    spends every other step on resets: reward 0, not terminated. Passing SAME_STEP makes each step a kick."""
    default = gym.make_vec(IDS[0], N, vectorization_mode="sync")
    assert default.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    rewards, terminated = zip(*[(r, te) for _, r, te, _, _ in play(default)], strict=True)
    assert [bool(te.all()) for te in terminated] == [True, False, True, False]
    assert (rewards[1] == 0).all() and (rewards[3] == 0).all() and (rewards[0] != 0).all()
    same = play(sync(AutoresetMode.SAME_STEP))
    assert all(te.all() and (r != 0).all() and "final_info" in info for _, r, te, _, info in same)


@pytest.mark.slow
def test_async_fallback_behaves_as_sync():
    """Under ``spawn``: the fast engine's OpenMP threads, once started here, make forked workers abort."""
    for mode in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        kwargs = {"autoreset_mode": mode, "context": "spawn"}
        envs = gym.make_vec(IDS[0], 1, vectorization_mode="async", vector_kwargs=kwargs)
        try:
            kicked = [bool(te.all()) for _, _, te, _, _ in play(envs)]
        finally:
            envs.close()
        assert kicked == ([True, False] * 2 if mode is AutoresetMode.NEXT_STEP else [True] * 4)


@pytest.mark.slow
def test_vector_env_renders_a_montage_of_the_last_kicks(monkeypatch):
    from football_bench.render import SceneRenderer

    drawn = []
    frame = SceneRenderer.frame
    monkeypatch.setattr(SceneRenderer, "frame", lambda self, *a, **kw: drawn.append(1) or frame(self, *a, **kw))
    envs = native(n=RENDER_TILES + 1, render_mode="rgb_array")
    assert native().render() is None
    with pytest.raises(ValueError, match="render_mode='human'"):
        native(render_mode="human")
    envs.reset(seed=0)
    before = envs.render()
    assert before.shape == (2 * 480, 2 * 640, 3) and before.dtype == np.uint8  # the first 4 of 5, tiled 2 x 2
    envs.step(envs.action_space.sample())
    after = envs.render()
    assert after.shape == before.shape and not np.array_equal(after, before)
    np.testing.assert_array_equal(envs.render(), after)
    assert len(drawn) == 2 * RENDER_TILES  # one frame per tile and step, none for the repeated call
    tiles = [after[r * 480 : (r + 1) * 480, c * 640 : (c + 1) * 640] for r in (0, 1) for c in (0, 1)]
    assert all(t.std() > 5 for t in tiles) and not np.array_equal(tiles[0], tiles[1])


@pytest.mark.slow
def test_cleanrl_style_ddpg_loop_over_make_vec(one_torch_thread):
    """CleanRL's DDPG (ddpg_continuous_action.py) cut down: NormalizeObservation needs NEXT_STEP, so the
    loop leaves the reset step after each episode's end out of the buffer, as Gymnasium's autoreset guide does."""
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    n, steps, batch = 16, 200, 64
    envs = wrappers.RecordEpisodeStatistics(wrappers.NormalizeObservation(native(AutoresetMode.NEXT_STEP, n=n)))
    obs_dim, act_dim = envs.single_observation_space.shape[0], envs.single_action_space.shape[0]
    actor = nn.Sequential(nn.Linear(obs_dim, 32), nn.ReLU(), nn.Linear(32, act_dim), nn.Tanh())
    qf = nn.Sequential(nn.Linear(obs_dim + act_dim, 32), nn.ReLU(), nn.Linear(32, 1))
    actor_target, qf_target = copy.deepcopy(actor), copy.deepcopy(qf)
    q_opt, a_opt = torch.optim.Adam(qf.parameters(), 1e-3), torch.optim.Adam(actor.parameters(), 3e-4)
    rb = {k: [] for k in ("obs", "act", "rew", "next", "done")}
    obs, _ = envs.reset(seed=0)
    autoreset, returns, q_losses = np.zeros(n, dtype=bool), [], []
    for step in range(steps):
        with torch.no_grad():
            actions = actor(torch.as_tensor(obs, dtype=torch.float32)).numpy()
        actions = np.clip(actions + rng.normal(0, 0.1, actions.shape), -1, 1).astype(np.float32)
        assert envs.action_space.contains(actions)
        next_obs, rewards, terminations, truncations, infos = envs.step(actions)
        keep = ~autoreset  # NEXT_STEP: the step after an episode's end only resets
        for key, value in zip(rb, (obs, actions, rewards, next_obs, terminations), strict=True):
            rb[key].extend(value[keep])
        if "episode" in infos:
            returns.extend(infos["episode"]["r"][infos["_episode"]])
        autoreset, obs = terminations | truncations, next_obs
        if step >= 10:
            idx = rng.integers(0, len(rb["obs"]), batch)
            s, a, r, s2, d = (torch.as_tensor(np.asarray(rb[k])[idx], dtype=torch.float32) for k in rb)
            with torch.no_grad():
                target = r + 0.99 * (1 - d) * qf_target(torch.cat([s2, actor_target(s2)], 1)).squeeze(1)
            q_loss = nn.functional.mse_loss(qf(torch.cat([s, a], 1)).squeeze(1), target)
            q_opt.zero_grad(), q_loss.backward(), q_opt.step()
            q_losses.append(q_loss.item())
            if step % 2 == 0:
                a_loss = -qf(torch.cat([s, actor(s)], 1)).mean()
                a_opt.zero_grad(), a_loss.backward(), a_opt.step()
                for net, tgt in ((actor, actor_target), (qf, qf_target)):
                    for p, tp in zip(net.parameters(), tgt.parameters(), strict=True):
                        tp.data.mul_(0.995).add_(0.005 * p.data)
    stored = np.asarray(rb["rew"])
    assert len(stored) == steps // 2 * n and np.all(rb["done"])  # the kicks alone, not the reset steps
    np.testing.assert_array_equal(np.asarray(returns), stored)  # the task's rewards, as the stats saw them
    assert np.isfinite(q_losses).all() and np.mean(q_losses[-20:]) < 0.25 * np.mean(q_losses[:20])
    task_mean = get_task("chip").sample_states(rng, 20_000).mean(axis=0)
    scale = np.sqrt(envs.env.obs_rms.var)
    assert np.all(np.abs(envs.env.obs_rms.mean - task_mean) < 0.1 * scale + 1e-6)
