"""A trained policy as a controller: a run folder's model and normaliser, batched like the
baselines (:class:`PolicyController`). ``smc_gym.agents.learning.refs`` turns any reference
(baseline name, run folder, outside policy) into a controller factory.

Observations are normalised with the statistics saved at training time (``vecnormalize.pkl``)
and actions are the policy's deterministic output, clipped to [-1, 1].
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from smc_gym.config import ConfigError

#: what a run folder holds (smc_gym.agents.learning.train writes them)
MODEL = "model.zip"
BEST_MODEL = "best_model.zip"
NORM = "vecnormalize.pkl"
BEST_NORM = "best_vecnormalize.pkl"
CONFIG = "config.yaml"
#: the files a trained policy's episodes depend on, besides the code
POLICY_FILES = (CONFIG, BEST_MODEL, BEST_NORM, MODEL, NORM)


def learning_code_version() -> str:
    """The digest of the code a trained policy's episodes and training depend on: the
    physics, envs, metrics and controllers of ``code_version``, the rollout and learning code
    (``smc_gym.agents.core``, ``smc_gym.agents.learning``) and the versions of torch and
    stable-baselines3. A run folder records it (``versions.json``, ``code``)."""
    from smc_gym.agents.core.rollout import code_version

    agents = Path(__file__).resolve().parent.parent
    return code_version(agents / "core", agents / "learning", extra_versions=learning_versions())


def learning_versions() -> dict[str, str]:
    """The versions of the learning libraries a run depends on (torch, stable-baselines3)."""
    import stable_baselines3
    import torch

    return {"torch": torch.__version__, "stable_baselines3": stable_baselines3.__version__}


def run_version(run_dir: str | Path, code: str | None = None) -> str:
    """What a run folder's episodes depend on, as one digest: :func:`learning_code_version`
    (or ``code``, computed once by a caller) and the content of its config and model files. A
    stored result with another version is computed again, not reused."""
    import hashlib

    h = hashlib.sha256((code or learning_code_version()).encode())
    for name in POLICY_FILES:
        f = Path(run_dir) / name
        if f.is_file():
            h.update(f"{name}:".encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


class PolicyController:
    """``act(obs)`` = clip(policy(normalise(obs)), -1, 1), batched over ``num_envs``."""

    def __init__(self, model: Any, normalizer: Any | None, task: str, num_envs: int,
                 history: int = 0) -> None:
        self.model, self.normalizer = model, normalizer
        self.task, self.num_envs = task, num_envs
        self.k = history
        # a recurrent policy (sb3-contrib's RecurrentPPO) carries its LSTM state per env,
        # restarted where an episode starts, as in training
        self.recurrent = type(model).__name__ == "RecurrentPPO"
        self._state: Any = None
        self._starts = np.ones(num_envs, dtype=bool)
        self._history: Any = None
        self._last: np.ndarray | None = None
        self._fresh = np.ones(num_envs, dtype=bool)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """The rows of ``mask`` start a new episode at their next observation: a new
        observation history, a new LSTM state (an MLP policy alone is stateless)."""
        rows = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        self._fresh[rows] = True
        self._starts[rows] = True

    def _with_history(self, o: np.ndarray) -> np.ndarray:
        # the observation the training env's smc_gym.history wrapper gave the policy, rebuilt
        # from what this controller saw and did
        from smc_gym.history import History

        if self._history is None:
            act_dim = int(np.prod(self.model.action_space.shape))
            self._history = History(self.num_envs, o.shape[1], act_dim, self.k)
        if self._last is not None:
            self._history.push(self._last, o)
        if self._fresh.any():
            self._history.start(o, self._fresh)
        self._fresh[:] = False
        return self._history.observation()

    def act(self, obs: np.ndarray) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32)
        if self.k:
            o = self._with_history(o)
        if self.normalizer is not None:
            o = self.normalizer.normalize_obs(o)
        if self.recurrent:
            action, self._state = self.model.predict(o, state=self._state,
                                                     episode_start=self._starts,
                                                     deterministic=True)
            self._starts = np.zeros(self.num_envs, dtype=bool)
        else:
            action, _ = self.model.predict(o, deterministic=True)
        action = np.asarray(action, dtype=np.float64).reshape(o.shape[0], -1)
        if not np.all(np.isfinite(action)):
            raise FloatingPointError("the policy produced a non-finite action; the model or "
                                     "its normalisation statistics are corrupt")
        action = np.clip(action, -1.0, 1.0)
        self._last = action
        return action

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {}


def load_normalizer(path: Path) -> Any | None:
    """The saved ``VecNormalize`` (statistics only, no env) or ``None`` if there is none."""
    if not path.exists():
        return None
    try:
        with path.open("rb") as f:
            norm = pickle.load(f)  # noqa: S301 - a file this project wrote into the run folder
    except Exception as exc:  # a truncated or foreign file
        raise ConfigError(f"cannot read normalisation statistics {str(path)!r}: {exc}") from None
    norm.training = False
    norm.norm_reward = False
    return norm


def read_run_config(run_dir: str | Path) -> dict[str, Any]:
    p = Path(run_dir)
    cfg_path = p / CONFIG
    if not cfg_path.is_file():
        raise ConfigError(f"{str(p)!r} is not a run folder (no {CONFIG}); give a run folder "
                          f"such as runs/<name>/<seed> or a baseline name")
    try:
        cfg = yaml.safe_load(cfg_path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"cannot read {str(cfg_path)!r}: {exc}") from None
    if not isinstance(cfg, dict) or "task" not in cfg or "algo" not in cfg:
        raise ConfigError(f"{str(cfg_path)!r} is not a run config")
    return cfg


def algo_class(name: str) -> type:
    """The stable-baselines3 (or sb3-contrib) class of a config's ``algo.name``."""
    from stable_baselines3 import PPO, SAC, TD3

    if name == "recurrent_ppo":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    return {"ppo": PPO, "sac": SAC, "td3": TD3}[name]


def load_model(run_dir: str | Path, which: str = "best",
               custom_objects: dict[str, Any] | None = None) -> tuple[Any, Any | None]:
    """The model and normalizer of a run: ``which`` = ``"best"`` (by validation cost; the
    final model if no validation ran) or ``"final"``. ``custom_objects`` go to SB3's ``load``
    (a team's own policy class, whose pickled module path may predate a move)."""
    p = Path(run_dir)
    cfg = read_run_config(p)
    algo = algo_class(cfg["algo"]["name"])
    model_path, norm_path = p / MODEL, p / NORM
    if which == "best" and (p / BEST_MODEL).is_file():
        model_path, norm_path = p / BEST_MODEL, p / BEST_NORM
    if not model_path.is_file():
        raise ConfigError(f"run folder {str(p)!r} has no trained model ({MODEL}); finish or "
                          f"resume its training first")
    try:
        model = algo.load(model_path, device="cpu", custom_objects=custom_objects)
    except Exception as exc:
        raise ConfigError(f"cannot load model {str(model_path)!r}: {exc}") from None
    return model, load_normalizer(norm_path)


