"""Baselines from Stable-Baselines3 on the project's vector env: DDPG and PPO as in the paper, TD3, SAC.

Nothing here re-implements a learner: the SB3 classes train as they are. What this module adds
is the wiring every algorithm shares with IRRL: the same observation scaling (a features
extractor mapping the task's bounds onto [-1, 1]), 512-384 ReLU networks, validation on the
validation seed, checkpoints and ``--resume``, the run-directory layout of ``train.py``, and
a ``policy.pt`` holding only the acting network, which ``football-bench evaluate`` loads.

PPO keeps the paper's separate learning rates (actor 5e-6, critic 1e-5, Table 4): SB3's PPO
has one optimizer, so ``TwoRatePolicy`` puts the value network in its own parameter group
and ``TwoRatePPO`` scales that group's rate by ``critic_lr_factor`` after every schedule update.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import DDPG, PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger, configure
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.save_util import load_from_zip_file, recursive_setattr
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.sac.policies import SACPolicy
from stable_baselines3.td3.policies import TD3Policy
from torch import nn

from football_bench.algorithms import BASELINES
from football_bench.algorithms.config import CONFIG_DIR, RunConfig
from football_bench.algorithms.networks import ObsScaler
from football_bench.algorithms.problem import TaskProblem
from football_bench.algorithms.train import (
    TENSORBOARD_DIR,
    Curve,
    ScalarLog,
    WandbLog,
    atomic_save,
    check_run_dir,
    check_same_settings,
    load_checkpoint,
    progress_bar,
    require_wandb,
    validate,
)
from football_bench.envs.sb3_vec_env import KickSb3VecEnv

ALGORITHMS = BASELINES


class BoxScaler(BaseFeaturesExtractor):
    """The observation mapped onto [-1, 1] by its Box bounds, as IRRL's networks see it."""

    def __init__(self, observation_space: gym.spaces.Box) -> None:
        super().__init__(observation_space, int(np.prod(observation_space.shape)))
        self.scale = ObsScaler(observation_space.low, observation_space.high)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.scale(observations)


class TwoRatePolicy(ActorCriticPolicy):
    """SB3's actor-critic policy with the value network in a parameter group of its own."""

    def __init__(self, *args: Any, critic_lr_factor: float = 1.0, **kwargs: Any) -> None:
        self.critic_lr_factor = critic_lr_factor
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        critic = [*self.mlp_extractor.value_net.parameters(), *self.value_net.parameters()]
        ids = {id(p) for p in critic}
        actor = [p for p in self.parameters() if id(p) not in ids]
        lr = lr_schedule(1)
        self.optimizer = self.optimizer_class(
            [
                {"params": actor, "lr_factor": 1.0},
                {"params": critic, "lr": lr * self.critic_lr_factor, "lr_factor": self.critic_lr_factor},
            ],
            lr=lr,
            **self.optimizer_kwargs,
        )


class TwoRatePPO(PPO):
    """SB3's PPO; after its learning-rate schedule sets every group, each group gets its factor."""

    def _update_learning_rate(self, optimizers: list[torch.optim.Optimizer] | torch.optim.Optimizer) -> None:
        super()._update_learning_rate(optimizers)
        for optimizer in optimizers if isinstance(optimizers, list) else [optimizers]:
            for group in optimizer.param_groups:
                group["lr"] *= group.get("lr_factor", 1.0)


SB3_CLASSES: dict[str, type[BaseAlgorithm]] = {"ddpg": DDPG, "ppo": TwoRatePPO, "td3": TD3, "sac": SAC}
POLICY_CLASSES: dict[str, type[BasePolicy]] = {
    "ddpg": TD3Policy,
    "ppo": TwoRatePolicy,
    "td3": TD3Policy,
    "sac": SACPolicy,
}
CRITIC_PREFIXES = ("critic", "actor_target", "value_net", "mlp_extractor.value_net", "vf_features_extractor")
"""State-dict keys of the networks that only training needs; ``policy.pt`` leaves them out."""


@dataclass
class BaselineConfig(RunConfig):
    """A baseline run's settings (and ``RunConfig``'s). ``configs/<algorithm>.toml`` holds each algorithm's.

    The ``sb3`` table is passed as it is to the SB3 constructor (``stable_baselines3.DDPG`` etc.;
    see their documentation for each key); the other fields are this project's. SB3's learners
    fly each training state once (K = 1).
    """

    KIND: ClassVar[str] = "baseline"

    algorithm: str = "ddpg"
    """One of ``ddpg``, ``ppo``, ``td3``, ``sac``."""
    n_envs: int = 64
    """Kicks flown per vector-env step (one engine call)."""
    action_noise_std: float = 0.1
    """DDPG and TD3: std of the Gaussian exploration noise on the normalized action."""
    critic_lr_factor: float = 1.0
    """PPO: the value network's learning rate over the policy's (Table 4: 1e-5 / 5e-6 = 2)."""
    sb3: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of the SB3 class, e.g. ``learning_rate``, ``gamma``, ``batch_size``."""

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"unknown baseline {self.algorithm!r}; choose one of {', '.join(ALGORITHMS)}.")
        reserved = {"policy", "env", "seed", "device", "policy_kwargs", "action_noise", "verbose"} & set(self.sb3)
        if reserved:
            raise ValueError(f"[sb3] may not set {sorted(reserved)}: this project sets them (see BaselineConfig).")

    @classmethod
    def for_algorithm(cls, algorithm: str, **overrides: Any) -> BaselineConfig:
        path = CONFIG_DIR / f"{algorithm}.toml"
        if not path.is_file():
            raise ValueError(f"no baseline config {path.name}; baselines: {', '.join(ALGORITHMS)}.")
        return cls.from_toml(path, **overrides)


def policy_kwargs(algorithm: str, hidden: list[int], critic_lr_factor: float = 1.0) -> dict[str, Any]:
    """SB3 ``policy_kwargs``: 512-384 ReLU networks on the scaled observation."""
    kwargs: dict[str, Any] = {"features_extractor_class": BoxScaler, "activation_fn": nn.ReLU}
    if algorithm == "ppo":
        return {**kwargs, "net_arch": {"pi": list(hidden), "vf": list(hidden)}, "critic_lr_factor": critic_lr_factor}
    kwargs["net_arch"] = {"pi": list(hidden), "qf": list(hidden)}
    if algorithm == "ddpg":
        kwargs["n_critics"] = 1
    return kwargs


def build_model(config: BaselineConfig, env: KickSb3VecEnv) -> BaseAlgorithm:
    extra: dict[str, Any] = {}
    if config.algorithm in ("ddpg", "td3"):
        extra["action_noise"] = NormalActionNoise(np.zeros(6), np.full(6, config.action_noise_std))
    return SB3_CLASSES[config.algorithm](
        "MlpPolicy" if config.algorithm != "ppo" else TwoRatePolicy,
        env,
        seed=config.seed,
        device="cpu",
        verbose=0,
        policy_kwargs=policy_kwargs(config.algorithm, config.hidden, config.critic_lr_factor),
        **extra,
        **config.sb3,
    )


REPLAY_FIELDS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
"""The off-policy replay memory, saved as plain arrays (``replay.npz``), never pickled."""
MODEL_COUNTERS = ("num_timesteps", "_n_updates", "_episode_num", "_current_progress_remaining")
"""The SB3 model's training state beyond its tensors."""


def restore_model(config: BaselineConfig, env: KickSb3VecEnv, run_dir: Path, counters: dict[str, Any]) -> BaseAlgorithm:
    """The model rebuilt from its config with the checkpoint's tensors, counters and replay memory.

    SB3's own ``load`` unpickles the objects it saved (cloudpickle); this reads tensors only
    (``load_data=False``: torch's ``weights_only`` loader) and arrays with ``allow_pickle=False``.
    """
    model = build_model(config, env)
    _, params, variables = load_from_zip_file(run_dir / "checkpoint.zip", device="cpu", load_data=False)
    model.set_parameters(params, exact_match=True, device="cpu")
    for name, value in (variables or {}).items():
        if value is not None:
            recursive_setattr(model, f"{name}.data", value.data)
    for name, value in counters.items():
        setattr(model, name, value)
    if isinstance(model, OffPolicyAlgorithm):
        buf = model.replay_buffer
        with np.load(run_dir / "replay.npz", allow_pickle=False) as saved:
            for name in REPLAY_FIELDS:
                getattr(buf, name)[...] = saved[name]
            buf.pos, buf.full = int(saved["pos"]), bool(saved["full"])
    return model


def acting_weights(model: BaseAlgorithm, config: BaselineConfig) -> dict[str, Any]:
    """What an agent needs: the acting network's weights (no critics, no optimizer state)."""
    state = {k: v for k, v in model.policy.state_dict().items() if not k.startswith(CRITIC_PREFIXES)}
    return {
        "algorithm": config.algorithm,
        "hidden": list(config.hidden),
        "task": config.task,
        "samples": int(model.num_timesteps),
        "state_dict": state,
    }


def load_acting_policy(
    saved: dict[str, Any], observation_space: gym.spaces.Box, action_space: gym.spaces.Box
) -> BasePolicy:
    """Rebuild the SB3 policy of a ``policy.pt`` written by ``acting_weights``."""
    algorithm = saved["algorithm"]
    policy = POLICY_CLASSES[algorithm](
        observation_space,
        action_space,
        lambda _: 0.0,
        **policy_kwargs(algorithm, saved["hidden"]),
    )
    missing, unexpected = policy.load_state_dict(saved["state_dict"], strict=False)
    stray = [k for k in missing if not k.startswith(CRITIC_PREFIXES)] + list(unexpected)
    if stray:
        raise ValueError(f"{algorithm} policy weights do not fit the network: {stray[:4]}")
    policy.set_training_mode(False)
    return policy


def network_params(model: BaseAlgorithm) -> int:
    """Parameters of every network the learner keeps (actor, critics, target copies)."""
    return sum(p.numel() for p in model.policy.parameters())


class Sb3Log:
    """SB3's own logger, its TensorBoard output in the run's ``tensorboard/``: at each validation point the run's
    scalars join what SB3 recorded since the last (its ``train/`` losses and rates), and all are written."""

    def __init__(self, logger: Logger) -> None:
        self.logger = logger

    def write(self, step: int, scalars: dict[str, float]) -> None:
        for name, value in scalars.items():
            self.logger.record(name, value)
        self.logger.dump(step)

    def close(self) -> None:
        self.logger.close()


class _RunCallback(BaseCallback):
    """Validation points, checkpoints, progress and the time budget, inside SB3's ``learn``."""

    def __init__(self, run: BaselineRun) -> None:
        super().__init__()
        self.run = run
        c = run.config
        self.next_eval = (run.model.num_timesteps // c.eval_every_samples + 1) * c.eval_every_samples
        self.successes = self.kicks = 0

    def _on_step(self) -> bool:
        run, c = self.run, self.run.config
        self.successes += sum(info["is_success"] for info in self.locals["infos"])
        self.kicks += len(self.locals["infos"])
        run.bar.update(c.n_envs)
        if self.num_timesteps >= self.next_eval:
            run.record({"train_success": self.successes / max(self.kicks, 1)})
            run.save()
            self.successes = self.kicks = 0
            self.next_eval += c.eval_every_samples
            run.bar.set_postfix(run.curve.postfix())
        return run.curve.elapsed_s < c.time_budget_s


class BaselineRun:
    """One baseline training run in its directory (see ``train.py`` for the layout)."""

    def __init__(
        self, config: BaselineConfig, run_dir: Path, resume: bool, progress: bool, wandb: bool = False
    ) -> None:
        if wandb:
            require_wandb()
        self.config, self.run_dir = config, run_dir
        self.meta = check_run_dir(run_dir, resume)
        self.problem = TaskProblem(config.task, config.engine)
        self.env = KickSb3VecEnv(config.task, config.n_envs, config.engine)
        rows: list[dict[str, float]] = []
        elapsed = 0.0
        if resume:
            saved = load_checkpoint(self.meta)
            check_same_settings(run_dir, saved["config"], config)
            self.model = restore_model(config, self.env, run_dir, saved["counters"])
            rows, elapsed = saved["curve"], saved["elapsed_s"]
            torch.set_rng_state(saved["torch_rng"])
            rng = saved["numpy_rng"]  # SB3 samples its replay with the legacy RNG
            np.random.set_state(("MT19937", rng["keys"].numpy().astype(np.uint32), *rng["rest"]))  # noqa: NPY002
            self.env.seed(config.seed + self.model.num_timesteps)  # SB3 resets the env on resuming
        else:
            self.model = build_model(config, self.env)
        # ``record`` reads the critic's loss from it before each validation point writes it out
        self.model.set_logger(configure(str(run_dir / TENSORBOARD_DIR), ["tensorboard"]))
        (run_dir / "config.json").write_text(json.dumps(dataclasses.asdict(config), indent=1) + "\n")
        logs: list[ScalarLog] = [Sb3Log(self.model.logger)]
        if wandb:
            logs.append(WandbLog(run_dir, dataclasses.asdict(config)))
        name = config.algorithm.upper()
        self.curve = Curve(run_dir, f"{name} (SB3) on {self.problem.task.id}", rows, elapsed, logs)
        self.bar = progress_bar(config.total_samples, self.model.num_timesteps, progress, name)

    def act(self, states: np.ndarray) -> np.ndarray:
        return self.model.predict(states.astype(np.float32), deterministic=True)[0]

    def record(self, stats: dict[str, float]) -> None:
        logged = self.model.logger.name_to_value
        loss = logged.get("train/critic_loss", logged.get("train/value_loss", math.nan))
        val = validate(self.act, self.problem, self.config.n_validation_states, self.config.validation_seed)
        self.curve.record(int(self.model.num_timesteps), val, {**stats, "critic_loss": loss})

    def save(self) -> None:
        """The SB3 model (and replay memory), then the meta file that makes the checkpoint whole."""
        self.model.save(self.run_dir / ".checkpoint.tmp.zip")
        (self.run_dir / ".checkpoint.tmp.zip").replace(self.run_dir / "checkpoint.zip")
        if isinstance(self.model, OffPolicyAlgorithm):
            buf = self.model.replay_buffer
            with open(self.run_dir / ".replay.tmp.npz", "wb") as f:
                np.savez(f, pos=buf.pos, full=buf.full, **{k: getattr(buf, k) for k in REPLAY_FIELDS})
            (self.run_dir / ".replay.tmp.npz").replace(self.run_dir / "replay.npz")
        _, keys, *rest = np.random.get_state()  # noqa: NPY002
        atomic_save(
            {
                "config": dataclasses.asdict(self.config),
                "curve": self.curve.rows,
                "elapsed_s": self.curve.elapsed_s,
                "counters": {k: getattr(self.model, k) for k in MODEL_COUNTERS if hasattr(self.model, k)},
                "torch_rng": torch.get_rng_state(),
                "numpy_rng": {"keys": torch.from_numpy(keys.astype(np.int64)), "rest": [*rest]},
            },
            self.meta,
        )

    def train(self) -> dict[str, Any]:
        c = self.config
        if not self.curve.rows:
            self.record({})
        remaining = c.total_samples - self.model.num_timesteps
        if remaining > 0 and self.curve.elapsed_s < c.time_budget_s:
            # log_interval=None: SB3 would otherwise dump its logger after every one-step episode
            self.model.learn(remaining, callback=_RunCallback(self), log_interval=None, reset_num_timesteps=False)
        self.bar.close()
        if self.curve.rows[-1]["samples"] != self.model.num_timesteps:
            self.record({})
        self.save()
        torch.save(acting_weights(self.model, c), self.run_dir / "policy.pt")
        return self.curve.summary(
            algorithm=c.algorithm,
            task=self.problem.task.id,
            setting="sb3",
            repeats=1,
            target_networks=c.algorithm != "ppo",
            seed=c.seed,
            network_params=network_params(self.model),
        )


def train_baseline(
    config: BaselineConfig, run_dir: str | Path, resume: bool = False, progress: bool = True, wandb: bool = False
) -> dict:
    """Train an SB3 baseline under ``config`` into ``run_dir`` (``wandb``: its scalars to Weights & Biases too);
    returns the run's summary."""
    return BaselineRun(config, Path(run_dir), resume, progress, wandb).train()
