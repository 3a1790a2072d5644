"""IRRL, the paper's immediate-return RL algorithm (Algorithm 1), in torch.

A deterministic actor mu(s) and a critic Q(s, a), no target networks. Each iteration draws
states, acts ``mu(s) + noise``, flies every (s, a) ``K`` times with fresh physical parameters,
stores ``(s, a, mean reward)`` in the replay memory, fits the critic to the stored mean reward
by MSE on random minibatches, and every ``actor_delay``-th critic update moves the actor along
``grad_a Q(s, mu(s))``. In a one-step problem the critic's target is the reward itself: no
bootstrapping, hence no need for target networks.

On the host (the default) states, exploration, flights (the fast engine) and the replay memory are
numpy arrays. With a problem on a torch device (``problem.DeviceTaskProblem``, ``--device cuda``)
all of it stays on that device: torch generators draw the states, the noise and the flights'
parameters, the torch engine flies, the task scores tensors and the replay memory is tensors.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import torch

from football_bench.algorithms.config import RunConfig, irrl_config_path, irrl_settings
from football_bench.algorithms.networks import Actor, Critic
from football_bench.algorithms.problem import OneStepProblem
from football_bench.tasks import action_to_kick, kick_to_action, mirror_actions
from football_bench.tasks.xp import array_namespace, is_tensor


@dataclass
class IRRLConfig(RunConfig):
    """IRRL's hyperparameters (and ``RunConfig``'s). ``configs/irrl_<task>.toml`` holds each task's defaults."""

    KIND: ClassVar[str] = "IRRL"

    setting: str = "fast"
    """A label: ``fast`` (many states per iteration), ``paper`` (one state per step, Table 4) or ``scratch``
    (a task's fast setting without its start agent, for a task whose fast setting has one)."""
    repeats: int = 3
    """K: flights per (state, action), averaged into the critic's target. 1 is the no-averaging ablation."""
    states_per_iteration: int = 256
    """New states drawn, acted on and flown per iteration."""
    critic_updates_per_iteration: int = 32
    """Critic minibatch updates per iteration."""
    actor_delay: int = 2
    """d: one actor update every d critic updates."""
    batch_size: int = 256
    """Minibatch size of both updates."""
    actor_lr: float = 1e-4
    critic_lr: float = 1e-4
    """Adam learning rates (Table 4: 1e-4 for both)."""
    lr_final_fraction: float = 1.0
    """Both learning rates decay linearly to this fraction of their value at ``total_samples`` (1: constant).
    The schedule follows ``total_samples``: resuming a run with a larger total stretches it."""
    noise_start: float = 0.3
    noise_end: float = 0.02
    noise_decay_samples: int = 200_000
    """Gaussian exploration noise on the normalized action: std decays exponentially from start to end."""
    actor_head: str = "cube"
    """The actor's output head (``networks.ACTOR_HEADS``): ``cube`` (tanh per entry, as in the paper) or
    ``ball`` (only actions the task does not rescale to its speed and spin caps). With ``ball`` the
    explored actions are stored in the same canonical form: a noisy action past a cap is stored as the
    action of the kick it gives."""
    spin_free_after_samples: int = 0
    """The actor kicks without spin, and exploration adds none, for this many states (at or above
    ``total_samples``: the whole run); then spin is free, starting from zero (the actor's spin outputs are
    zero-initialized and held there). 0: spin from the start, as in the paper. With spin free, IRRL on
    the passing task ran to a fast, flat, full-spin optimum from every start we tried, some 20 points of
    success below the spinless one (docs/probes.md)."""
    warmup_samples: int = 2_048
    """States acted on uniformly at random before the actor takes over."""
    start_agent: str = ""
    """Not in the paper: an agent whose kicks the actor is fitted to, by MSE on freshly drawn states, before
    training: a kick law of ``football_bench.kicks`` by name (``"curl"``) or an agent file (the submission
    contract), relative to the working directory. "" starts from the random initialization, as the paper does."""
    start_fit_steps: int = 3_000
    start_fit_lr: float = 1e-3
    """Adam steps (of ``batch_size`` states each) and learning rate of that fit."""
    actor_hold_samples: int = 0
    """Not in the paper: the actor is not updated until this many states are in the replay memory, so
    that the critic first learns the neighbourhood of the actor's start (the target networks still follow)."""
    mirror: bool = False
    """Not in the paper: the learner sees the states of one side of the task's mirror symmetry mirrored
    onto the other (``Task.fold``) and mirrors its kicks back, so one policy
    and one critic serve both sides, with the data of both. Exact: a mirrored state with the mirrored kick
    scores the same, flight for flight."""
    replay_size: int = 1_000_000
    target_networks: bool = False
    """Ablation: act with, and train the actor against, Polyak-averaged copies of actor and critic."""
    tau: float = 0.01
    """Polyak rate of the target networks (Table 4's DDPG tau)."""
    device: str = "cpu"
    """Where training runs: ``cpu`` (numpy and the fast engine, on the host), ``cuda`` / ``cuda:N`` (the whole loop
    on that GPU: torch engine, tensors, torch's random streams) or ``auto`` (``cuda`` where there is one)."""

    @classmethod
    def for_task(cls, task: str, setting: str = "fast", **overrides: Any) -> IRRLConfig:
        """The task's default config of ``setting`` (``config.irrl_config_path``)."""
        path = irrl_config_path(task, setting)
        if not path.is_file():
            settings = ", ".join(irrl_settings(task)) or "none (train it with --config FILE)"
            raise ValueError(f"no IRRL config {path.name}; the settings of {task!r}: {settings}.")
        return cls.from_toml(path, **overrides)

    def noise_std(self, samples: int) -> float:
        frac = min(samples / max(self.noise_decay_samples, 1), 1.0)
        return self.noise_start * (self.noise_end / self.noise_start) ** frac


SPIN = slice(3, 6)
"""The spin entries of the normalized action (SPEC §3)."""
SPIN_OFF = torch.ones(6)
SPIN_OFF[SPIN] = 0.0
"""Multiplies a batch of actions to zero their spin entries."""


class Replay:
    """Replay memory of (state, action, mean reward)."""

    def __init__(self, obs_dim: int, action_dim: int, size: int) -> None:
        self.s = np.zeros((size, obs_dim), np.float32)
        self.a = np.zeros((size, action_dim), np.float32)
        self.r = np.zeros(size, np.float32)
        self.count = 0
        self.pos = 0

    def add(self, s: np.ndarray, a: np.ndarray, r: np.ndarray) -> None:
        for start in range(0, len(s), len(self.r)):
            chunk = slice(start, start + len(self.r))
            idx = (self.pos + np.arange(len(s[chunk]))) % len(self.r)
            self.s[idx], self.a[idx], self.r[idx] = s[chunk], a[chunk], r[chunk]
            self.pos = int((self.pos + len(idx)) % len(self.r))
            self.count = min(self.count + len(idx), len(self.r))

    def sample(self, rng: np.random.Generator, n: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        idx = rng.integers(0, self.count, n)
        return torch.from_numpy(self.s[idx]), torch.from_numpy(self.a[idx]), torch.from_numpy(self.r[idx])

    def state_dict(self) -> dict[str, Any]:
        n = self.count  # tensors, not arrays: a checkpoint loads with torch.load(weights_only=True)
        return {
            "s": torch.tensor(self.s[:n]),
            "a": torch.tensor(self.a[:n]),
            "r": torch.tensor(self.r[:n]),
            "pos": self.pos,
        }

    def load_state_dict(self, d: dict[str, Any]) -> None:
        n = len(d["r"])
        self.s[:n], self.a[:n], self.r[:n] = (np.asarray(d[k]) for k in ("s", "a", "r"))
        self.count, self.pos = n, int(d["pos"])


class TensorReplay(Replay):
    """:class:`Replay` as float32 tensors on a device, sampled with a torch generator there."""

    def __init__(self, obs_dim: int, action_dim: int, size: int, device: torch.device) -> None:
        self.device = device
        self.s = torch.zeros((size, obs_dim), dtype=torch.float32, device=device)
        self.a = torch.zeros((size, action_dim), dtype=torch.float32, device=device)
        self.r = torch.zeros(size, dtype=torch.float32, device=device)
        self.count = 0
        self.pos = 0

    def add(self, s: torch.Tensor, a: torch.Tensor, r: torch.Tensor) -> None:  # type: ignore[override]
        size = len(self.r)
        for start in range(0, len(s), size):
            chunk = slice(start, start + size)
            idx = (self.pos + torch.arange(len(s[chunk]), device=self.device)) % size
            self.s[idx], self.a[idx], self.r[idx] = s[chunk], a[chunk], r[chunk]
            self.pos = int((self.pos + len(idx)) % size)
            self.count = min(self.count + len(idx), size)

    def sample(self, rng: torch.Generator, n: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:  # type: ignore[override]
        idx = torch.randint(0, self.count, (n,), generator=rng, device=self.device)
        return self.s[idx], self.a[idx], self.r[idx]

    def state_dict(self) -> dict[str, Any]:
        n = self.count
        return {"s": self.s[:n].cpu(), "a": self.a[:n].cpu(), "r": self.r[:n].cpu(), "pos": self.pos}

    def load_state_dict(self, d: dict[str, Any]) -> None:
        n = len(d["r"])
        self.s[:n], self.a[:n], self.r[:n] = (torch.as_tensor(d[k], device=self.device) for k in ("s", "a", "r"))
        self.count, self.pos = n, int(d["pos"])


def torch_generators(seed: int, n: int, device: torch.device) -> list[torch.Generator]:
    """``n`` independent torch generators on ``device``, seeded from ``seed``'s ``SeedSequence``."""
    seeds = (int(s.generate_state(1, np.uint64)[0]) for s in np.random.SeedSequence(seed).spawn(n))
    return [torch.Generator(device=device).manual_seed(s) for s in seeds]


class IRRL:
    """The learner: networks, optimizers, replay memory and random streams of one run.

    A problem with a ``device`` (a torch device) puts the whole loop on it; else it runs on the host.
    """

    def __init__(self, config: IRRLConfig, problem: OneStepProblem) -> None:
        self.config, self.problem = config, problem
        self.device: torch.device | None = getattr(problem, "device", None)
        torch.manual_seed(config.seed)
        low, high = problem.obs_low, problem.obs_high
        self.actor = Actor(low, high, tuple(config.hidden), config.actor_head)
        self.critic = Critic(low, high, tuple(config.hidden))
        if self.device is not None:
            self.actor.to(self.device)
            self.critic.to(self.device)
        self._spin_off = SPIN_OFF.to(self.device or "cpu")  # moved once, not at every actor step
        if config.spin_free_after_samples > 0:
            with torch.no_grad():
                self.actor.net[-1].weight[SPIN].zero_()
                self.actor.net[-1].bias[SPIN].zero_()
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=config.actor_lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=config.critic_lr)
        self.target_actor = copy.deepcopy(self.actor) if config.target_networks else None
        self.target_critic = copy.deepcopy(self.critic) if config.target_networks else None
        streams = np.random.SeedSequence(config.seed).spawn(4)
        self.rng_states, self.rng_noise, self.rng_flights, self.rng_start = (np.random.default_rng(s) for s in streams)
        self.gens: list[torch.Generator] = []
        """On a device: the streams of states, noise and flights there (``rng_start`` stays on the host)."""
        if self.device is None:
            self.replay = Replay(len(low), 6, config.replay_size)
        else:
            self.replay = TensorReplay(len(low), 6, config.replay_size, self.device)
            self.gens = torch_generators(config.seed, 3, self.device)
        self.samples = 0
        self.critic_updates = 0

    def act(self, states: np.ndarray) -> np.ndarray:
        """The greedy policy mu(s) (the target actor's, with target networks), on the states as drawn (numpy,
        on the host, wherever the learner runs)."""
        folded, mirrored = self._fold(states)
        actions = self._act(folded)
        return mirror_actions(actions.cpu().numpy() if is_tensor(actions) else actions, mirrored)

    def _tensor(self, x: Any) -> torch.Tensor:
        """``x`` as the networks' float32 input, on their device."""
        return torch.as_tensor(x, dtype=torch.float32, device=self.device)

    def _act(self, folded: Any) -> Any:
        """mu(folded states): numpy on the host, a tensor on a device."""
        with torch.no_grad():
            out = (self.target_actor or self.actor)(self._tensor(folded))
        return out if self.device is not None else out.numpy()

    def _fold(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The states the networks see (``mirror``: folded), and which were mirrored."""
        if self.config.mirror:
            return self.problem.fold(states)
        return states, np.zeros(len(states), dtype=bool)

    def fit_actor(self, act: Callable[[np.ndarray], np.ndarray]) -> float:
        """Fit the actor (and any target actor) to the kicks ``act`` gives (``start_agent``); returns the last
        minibatch's MSE. The kicks are stored in canonical form as the explored ones are (``actor_head``)."""
        c = self.config
        opt = torch.optim.Adam(self.actor.parameters(), lr=c.start_fit_lr)
        loss = torch.zeros(())
        for _ in range(c.start_fit_steps):
            states = self.problem.sample_states(self.rng_start, c.batch_size)
            kicks = np.asarray(act(states.astype(np.float32)), dtype=np.float64)
            states, mirrored = self._fold(states)
            kicks = mirror_actions(kicks, mirrored)  # the folded states' kicks: the mirror is its own inverse
            if c.actor_head == "ball":
                kicks = kick_to_action(*action_to_kick(kicks))
            loss = torch.nn.functional.mse_loss(self.actor(self._tensor(states)), self._tensor(kicks))
            opt.zero_grad()
            loss.backward()
            opt.step()
        if self.target_actor is not None:
            self.target_actor.load_state_dict(self.actor.state_dict())
        return loss.item()

    def iteration(self) -> dict[str, float]:
        """Draw, act, fly K times, store, update. Returns the iteration's training statistics."""
        c = self.config
        rng_states, rng_flights = (self.gens[0], self.gens[2]) if self.gens else (self.rng_states, self.rng_flights)
        states = self.problem.sample_states(rng_states, c.states_per_iteration)
        folded, mirrored = self._fold(states)
        spin_held = self.spin_held
        if self.samples < c.warmup_samples:
            actions = self._uniform_actions(len(states))
        else:
            noise = self._noise(len(states), c.noise_std(self.samples))
            actions = _float32(array_namespace(noise).clip(self._act(folded) + noise, -1.0, 1.0))
        if spin_held:
            actions[:, SPIN] = 0.0
        if c.actor_head == "ball":
            actions = _float32(kick_to_action(*action_to_kick(_float64(actions))))
        if self.device is None or c.mirror:
            kicks = _float64(mirror_actions(actions, mirrored))
        else:
            kicks = _float64(actions)  # nothing mirrored: no mask to apply
        rewards, success = self.problem.score(states, kicks, rng_flights, c.repeats)
        scale = 1.0 - (1.0 - c.lr_final_fraction) * min(self.samples / max(c.total_samples, 1), 1.0)
        for opt, lr in ((self.actor_opt, c.actor_lr), (self.critic_opt, c.critic_lr)):
            for group in opt.param_groups:
                group["lr"] = lr * scale
        self.replay.add(_float32(folded), actions, _float32(rewards.mean(1)))
        self.samples += len(states)
        critic_loss = actor_q = torch.zeros(())
        for _ in range(c.critic_updates_per_iteration):
            critic_loss = self._critic_step()
            if self.critic_updates % c.actor_delay == 0:
                if self.samples >= c.actor_hold_samples:
                    actor_q = self._actor_step(spin_held)
                if self.target_actor is not None:
                    self._polyak(self.actor, self.target_actor)
                    self._polyak(self.critic, self.target_critic)
        return {
            "critic_loss": float(critic_loss),
            "actor_q": float(actor_q),
            "train_success": float(success.sum()) / len(success.reshape(-1)),
            "train_reward": float(rewards.mean()),
        }

    def _uniform_actions(self, n: int) -> Any:
        """Warm-up actions, uniform in [-1, 1]^6, float32."""
        if self.device is None:
            return self.rng_noise.uniform(-1, 1, (n, 6)).astype(np.float32)
        u = torch.rand((n, 6), generator=self.gens[1], dtype=torch.float64, device=self.device)
        return (2.0 * u - 1.0).float()

    def _noise(self, n: int, std: float) -> Any:
        """Gaussian exploration noise ``(n, 6)`` of ``std`` (float64)."""
        if self.device is None:
            return self.rng_noise.normal(0.0, std, (n, 6))
        return std * torch.randn((n, 6), generator=self.gens[1], dtype=torch.float64, device=self.device)

    @property
    def spin_held(self) -> bool:
        """Whether the next iteration holds spin at zero (``spin_free_after_samples``)."""
        return self.samples < self.config.spin_free_after_samples

    @property
    def _rng_replay(self) -> np.random.Generator | torch.Generator:
        return self.gens[0] if self.gens else self.rng_states

    def _critic_step(self) -> torch.Tensor:
        """One critic update; returns its loss (a tensor: read on the host only when reported)."""
        s, a, r = self.replay.sample(self._rng_replay, self.config.batch_size)
        loss = torch.nn.functional.mse_loss(self.critic(s, a), r)
        self.critic_opt.zero_grad()
        loss.backward()
        self.critic_opt.step()
        self.critic_updates += 1
        return loss.detach()

    def _actor_step(self, spin_held: bool) -> torch.Tensor:
        s, _, _ = self.replay.sample(self._rng_replay, self.config.batch_size)
        critic = self.target_critic or self.critic
        action = self.actor(s)
        if spin_held:
            action = action * self._spin_off  # no gradient reaches the spin outputs
        q = critic(s, action).mean()
        self.actor_opt.zero_grad()
        (-q).backward()
        self.actor_opt.step()
        return q.detach()

    def _polyak(self, online: torch.nn.Module, target: torch.nn.Module) -> None:
        with torch.no_grad():
            for p, tp in zip(online.parameters(), target.parameters(), strict=True):
                tp.mul_(1.0 - self.config.tau).add_(p, alpha=self.config.tau)

    def state_dict(self) -> dict[str, Any]:
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "target_actor": self.target_actor.state_dict() if self.target_actor else None,
            "target_critic": self.target_critic.state_dict() if self.target_critic else None,
            "replay": self.replay.state_dict(),
            "rngs": [g.bit_generator.state for g in self._rngs],
            "device_rngs": [g.get_state() for g in self.gens],
            "torch_rng": torch.get_rng_state(),
            "samples": self.samples,
            "critic_updates": self.critic_updates,
        }

    def load_state_dict(self, d: dict[str, Any]) -> None:
        self.actor.load_state_dict(d["actor"])
        self.critic.load_state_dict(d["critic"])
        self.actor_opt.load_state_dict(d["actor_opt"])
        self.critic_opt.load_state_dict(d["critic_opt"])
        if self.target_actor is not None:
            self.target_actor.load_state_dict(d["target_actor"])
            self.target_critic.load_state_dict(d["target_critic"])
        self.replay.load_state_dict(d["replay"])
        for g, state in zip(self._rngs, d["rngs"], strict=True):
            g.bit_generator.state = state
        for gen, state in zip(self.gens, d.get("device_rngs", []), strict=True):
            gen.set_state(state)
        torch.set_rng_state(d["torch_rng"])
        self.samples, self.critic_updates = int(d["samples"]), int(d["critic_updates"])

    @property
    def _rngs(self) -> tuple[np.random.Generator, ...]:
        return self.rng_states, self.rng_noise, self.rng_flights, self.rng_start

    def network_params(self) -> int:
        """Parameters of every network the learner keeps (actor, critic and any target copies)."""
        nets = [n for n in (self.actor, self.critic, self.target_actor, self.target_critic) if n is not None]
        return sum(p.numel() for n in nets for p in n.parameters())

    def policy_weights(self) -> dict[str, Any]:
        """What a reference agent needs: the (greedy) actor's weights and architecture."""
        actor = self.target_actor or self.actor
        return {
            "state_dict": actor.state_dict(),
            "hidden": list(self.config.hidden),
            "head": self.config.actor_head,
            "mirror": self.config.mirror,
            "task": self.config.task,
            "samples": self.samples,
        }


def _float32(x: Any) -> Any:
    return x.float() if is_tensor(x) else np.asarray(x).astype(np.float32)


def _float64(x: Any) -> Any:
    return x.double() if is_tensor(x) else x
