"""The residual SAC agent (stable-baselines3): building, saving with a sidecar, checked loading, policy.

Needs the ``rl`` extra (``pip install -e ".[rl]"``). SB3 model files are zips of pickles, and
unpickling an untrusted file can run arbitrary code: ``load_agent`` therefore refuses a zip whose
sha256 does not match the one recorded in its sidecar JSON. The sidecar proves integrity, not
origin: only load models you trust, such as the one bundled with this package.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import platform
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC

from puma_gym.baselines.protocol import PredictsTorque, RowMemory, clock_readings, observation_clock
from puma_gym.rl.agent_files import sidecar_path
from puma_gym.rl.disturbance import DisturbanceObserver, DisturbanceState
from puma_gym.rl.hyperparameters import HYPERPARAMETERS, INITIAL_STD
from puma_gym.rl.residual_wrapper import agent_view, base_action, combine, view_size
from puma_gym.tasks.objectives import Clock
from puma_gym.validation import check_rows


def make_agent(env: gym.Env, seed: int, *, initial_std: float = INITIAL_STD, **overrides: Any) -> SAC:
    """SAC on ``env`` (a ``ResidualWrapper``) whose untrained deterministic action is exactly 0.

    The actor's last layer (the mean) is zero-initialised, so an untrained residual agent IS
    its base controller, and the log-std layer starts at log(``initial_std``) for every state.
    """
    torch.set_num_threads(1)
    settings = copy.deepcopy({**HYPERPARAMETERS, **overrides})  # SB3 fills in policy_kwargs in place
    model = SAC("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **settings)
    actor = model.policy.actor
    with torch.no_grad():
        actor.mu.weight.zero_()
        actor.mu.bias.zero_()
        actor.log_std.weight.zero_()
        actor.log_std.bias.fill_(math.log(initial_std))
    return model


def sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def versions() -> dict[str, str]:
    names = ("puma_gym", "stable-baselines3", "torch", "gymnasium", "mujoco", "numpy")
    found = {"python": platform.python_version()}
    for name in names:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "unknown"
    return found


def save_agent(model: SAC, path: str | Path, info: dict[str, Any]) -> Path:
    """Save ``model`` as an SB3 zip and ``info`` (env id and kwargs, base, scale, ...) beside it.

    The sidecar also records the versions of the libraries and the zip's sha256. It is strict JSON:
    a number that is not finite (a tracking run's NaN gap, say) is written as null.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    sidecar = {**info, "versions": versions(), "sha256": sha256(path)}
    text = json.dumps(_finite_or_null(sidecar), indent=2, sort_keys=True, allow_nan=False)
    sidecar_path(path).write_text(text + "\n")
    return path


def _finite_or_null(value: Any) -> Any:
    """``value`` with every float that is not finite, at any depth, replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _finite_or_null(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_null(item) for item in value]
    return value


def load_agent(path: str | Path) -> tuple[SAC, dict[str, Any]]:
    """Load a model saved by ``save_agent`` after checking its sha256 against the sidecar.

    Raises:
        ValueError: when the zip or its sidecar is missing, or the zip does not match the sidecar's
            sha256 (a tampered or replaced file is never unpickled).
    """
    path = Path(path)
    sidecar_file = sidecar_path(path)
    if not path.is_file() or not sidecar_file.is_file():
        raise ValueError(
            f"a model needs both {path.name} and its sidecar {sidecar_file.name}; missing in {path.parent}"
        )
    sidecar = json.loads(sidecar_file.read_text())
    actual = sha256(path)
    if actual != sidecar.get("sha256"):
        raise ValueError(
            f"refusing to load {path}: its sha256 {actual} does not match the sidecar's {sidecar.get('sha256')} "
            "(SB3 zips are unpickled, so a modified file could run code)"
        )
    torch.set_num_threads(1)
    return SAC.load(path, device="cpu"), sidecar


class ResidualState(NamedTuple):
    """What a ``ResidualPolicy`` carries from one control step to the next, one row per env.

    steps: (n,) control steps since each env's episode started; residual: (n, 3) the agent's
    latest residual, held between its decisions; observed: the disturbance observer's memory
    (``disturbance.DisturbanceState``), None without one; clock: (n,) the last observation's time
    (the objective's ``Clock``), s, NaN before it.
    """

    steps: np.ndarray
    residual: np.ndarray
    observed: DisturbanceState | None
    clock: np.ndarray


@dataclass
class ResidualPolicy(RowMemory, PredictsTorque):
    """A trained residual agent and its base, run control step by control step as in the wrapper.

    The agent decides on an env's first control step and every ``action_repeat`` steps after,
    and its residual is held in between; the base acts on every observation: exactly what
    ``ResidualWrapper`` does during training. What it holds between steps is its memory
    (``puma_gym.baselines.protocol``'s convention): kept in the policy, one ``ResidualState`` row
    per observation, started afresh where a row begins an episode (``episode_start``, or
    ``clock``) and for a batch of another size; ``predict`` returns it as ``state``, and a state
    given back is the memory it continues. ``clock`` None: the built-in objective's whose
    observation the env's is (``observation_size``).
    """

    agent: Any
    base_policy: Any | None
    scale: float
    action_repeat: int
    torque_limits: np.ndarray
    # With an observer (the wrapper's observe_disturbance) the agent also sees its feature, as in training.
    observer: DisturbanceObserver | None = None
    # With an error gain (the wrapper's error_gain) the agent also sees the magnified error, as in training.
    error_gain: float | None = None
    clock: Clock | None = None

    memory_type = ResidualState

    def __post_init__(self) -> None:
        if self.clock is None:
            self.clock = observation_clock(self.observation_size)

    @property
    def observation_size(self) -> int:
        """The env's observation size: the agent's, less the observer's and the error view's entries."""
        return self.agent.observation_space.shape[0] - view_size(self.observer is not None, self.error_gain)

    def initial_state(self, count: int) -> ResidualState:
        """The state of ``count`` envs at the start of their episodes."""
        observed = None if self.observer is None else self.observer.initial_state(count)
        return ResidualState(np.zeros(count, dtype=np.int64), np.zeros((count, 3)), observed, np.full(count, np.nan))

    def predict_torque(
        self,
        observation: np.ndarray,
        state: ResidualState | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, ResidualState, np.ndarray]:
        """``predict``'s action and state, and the torque asked for before the motors clip it:
        (base + scale * residual) times the torque limits, (3,) or (n, 3) N m."""
        batch, single = check_rows(observation, "observation", self.observation_size)
        state = self._recall(batch, state, episode_start)
        steps, residual, observed = state.steps.copy(), state.residual.copy(), state.observed
        if self.observer is not None:  # the step that led here, as the wrapper adds it after env.step
            observed = self.observer.observe(observed, batch)
        deciding = steps % self.action_repeat == 0
        if deciding.any():
            feature = None
            if self.observer is not None:
                feature, observed = self.observer.take(observed, deciding)
                feature = feature[deciding]
            seen = agent_view(batch[deciding], feature, self.error_gain)
            decided = self.agent.predict(seen, deterministic=deterministic)[0]
            residual[deciding] = np.asarray(decided, dtype=np.float64).reshape(-1, 3)
        # One observation takes the base's float path, a batch its vectorised one.
        base = base_action(self.base_policy, batch[0] if single else batch)
        held = residual[0] if single else residual
        applied, requested, _ = combine(base, held, self.scale)
        if self.observer is not None:
            torque = np.asarray(applied, dtype=np.float64).reshape(-1, 3) * self.observer.torque_limits
            observed = self.observer.act(observed, batch, torque)
        memory = ResidualState(steps + 1, residual, observed, clock_readings(self.clock, batch))
        return applied, self._remember(memory), requested * self.torque_limits
