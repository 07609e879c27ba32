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


def learning_code_version(task: str | None = None) -> str:
    """The digest of the code a trained policy of ``task`` depends on, in training and when
    it runs: what :func:`~smc_gym.agents.core.rollout.code_version` covers, the modules that
    train it and load it back (:data:`~smc_gym.agents.core.provenance.LEARNING_ROOTS` and what
    they import) and the versions of torch and stable-baselines3. Other tasks' code, the
    verdict statistics and the plots are not part of it. A run folder records it
    (``versions.json``, ``code``)."""
    from smc_gym.agents.core.provenance import LEARNING_ROOTS
    from smc_gym.agents.core.rollout import code_version

    return code_version(task, roots=LEARNING_ROOTS, extra_versions=learning_versions())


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

    if code is None:
        code = learning_code_version(read_run_config(run_dir).get("task"))
    h = hashlib.sha256(code.encode())
    for name in POLICY_FILES:
        f = Path(run_dir) / name
        if f.is_file():
            h.update(f"{name}:".encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _plain_actor(policy: Any) -> list[Any] | None:
    """The actor of an SB3 MLP policy (flatten, then Linear and Tanh/ReLU layers, then the
    action layer) as the torch functions its modules' ``forward`` call, in order; ``None`` for
    anything else. Calling the functions skips ``nn.Module.__call__`` (hooks, dispatch), which
    costs more than a 64-unit layer on a few hundred rows; the arithmetic is the same calls."""
    import functools

    import torch
    from gymnasium import spaces
    from stable_baselines3.common.preprocessing import is_image_space
    from stable_baselines3.common.torch_layers import FlattenExtractor, MlpExtractor
    from torch import nn

    fe, mlp = policy.pi_features_extractor, policy.mlp_extractor
    if not (isinstance(policy.observation_space, spaces.Box)
            and not is_image_space(policy.observation_space)
            and type(fe) is FlattenExtractor and type(fe.flatten) is nn.Flatten
            and type(mlp) is MlpExtractor and type(mlp.policy_net) is nn.Sequential
            and type(policy.action_net) is nn.Linear):
        return None
    if fe._forward_hooks or fe._forward_pre_hooks:
        return None
    out = [functools.partial(torch.flatten, start_dim=fe.flatten.start_dim,
                             end_dim=fe.flatten.end_dim)]
    for m in [*mlp.policy_net, policy.action_net]:
        if m._forward_hooks or m._forward_pre_hooks:
            return None
        if type(m) is nn.Linear:
            out.append(functools.partial(torch.nn.functional.linear, weight=m.weight,
                                         bias=m.bias))
        elif type(m) is nn.Tanh:
            out.append(torch.tanh)
        elif type(m) is nn.ReLU and not m.inplace:
            out.append(torch.relu)
        else:
            return None
    return out


class DeterministicPredictor:
    """``policy.predict(obs, deterministic=True)[0]`` of an SB3 policy for a batch of
    observations, bit for bit, without the per-call work that does not change the result.

    ``BasePolicy.predict`` switches every module to evaluation mode on each call (a walk over
    the module tree), checks the observation's shape and builds an action distribution only to
    take its mode. Here the mode switch happens only when something switched the policy back
    to training mode (SB3's ``train`` does, between validations), the batch shape is the
    caller's, and a Gaussian actor-critic policy (PPO's, A2C's) returns its mean action
    directly: ``action_net(mlp_extractor.forward_actor(features))``, which is what
    ``DiagGaussianDistribution.mode()`` returns. Other policies go through their own
    ``_predict``. The output is post-processed as ``predict`` does (unscaled if squashed,
    else clipped to the action space). ``tests/test_eval_engine.py`` holds the equality.
    """

    def __init__(self, policy: Any) -> None:
        from gymnasium import spaces
        from stable_baselines3.common.distributions import DiagGaussianDistribution
        from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy

        self.policy = policy
        self.act_shape = tuple(policy.action_space.shape)
        self.obs_shape = tuple(policy.observation_space.shape)
        box = isinstance(policy.action_space, spaces.Box)
        self.squash = box and bool(policy.squash_output)
        self.bounds = ((policy.action_space.low, policy.action_space.high)
                       if box and not self.squash else None)
        cls = type(policy)
        gaussian_mean = (isinstance(policy, ActorCriticPolicy)
                         and cls._predict is ActorCriticPolicy._predict
                         and cls.get_distribution is ActorCriticPolicy.get_distribution
                         and type(policy.action_dist) is DiagGaussianDistribution
                         and not policy.use_sde)
        layers = _plain_actor(policy) if gaussian_mean else None
        if layers is not None:
            def forward(obs):
                x = obs.float()  # preprocess_obs of a Box that is not an image
                for f in layers:
                    x = f(x)
                return x
        elif gaussian_mean:
            def forward(obs):
                features = BasePolicy.extract_features(policy, obs, policy.pi_features_extractor)
                return policy.action_net(policy.mlp_extractor.forward_actor(features))
        else:
            def forward(obs):
                return policy._predict(obs, deterministic=True)
        self._forward = forward

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        import torch

        policy = self.policy
        if policy.training:
            policy.set_training_mode(False)
        obs = np.asarray(obs).reshape((-1, *self.obs_shape))
        with torch.no_grad():
            actions = self._forward(torch.as_tensor(obs, device=policy.device))
        actions = actions.cpu().numpy().reshape((-1, *self.act_shape))
        if self.squash:
            return policy.unscale_action(actions)
        if self.bounds is not None:
            return np.clip(actions, *self.bounds)
        return actions


def _predictor(model: Any) -> Any:
    """``obs -> action`` of a model: :class:`DeterministicPredictor` of an SB3 policy, else the
    model's own ``predict(obs, deterministic=True)`` (any object with SB3's ``predict``)."""
    from stable_baselines3.common.policies import BasePolicy

    policy = getattr(model, "policy", None)
    if isinstance(policy, BasePolicy):
        return DeterministicPredictor(policy)
    return lambda obs: model.predict(obs, deterministic=True)[0]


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
        self._predict: Any = None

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
            if self._predict is None:
                self._predict = _predictor(self.model)
            action = self._predict(o)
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


