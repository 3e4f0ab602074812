"""The policy the engine runs, from what the user typed: a registered name, an SB3 model zip with
its algorithm, or ``package.module:factory``.

``parse_policy`` reads the spec (no loading); ``load_builder`` loads it once per process and
returns what ``rollout.run_spec`` builds the policy with on each episode's env (None for a
registered name: the rollout builds it by name). ``takes_batches`` says whether its episodes of one
task and condition may run as one batch in the native vector env.
"""

from __future__ import annotations

import functools
import hashlib
import re
from collections.abc import Callable
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path
from typing import Any

import gymnasium as gym

from puma_gym.baselines import POLICIES
from puma_gym.baselines.registry import BUNDLED_NAMES, EXTRAS, LazyFunction, extra_installed, policy_changes

# The stable-baselines3 algorithms whose models act on a Box action space, by their --algo name.
SB3_ALGORITHMS = {"a2c": "A2C", "ddpg": "DDPG", "ppo": "PPO", "sac": "SAC", "td3": "TD3"}
REGISTERED, SB3_ZIP, FACTORY = "registered", "sb3_zip", "factory"
# What loads a zip (a residual agent of puma-gym train, or a bare SB3 model): the rl extra's.
ZIP_BUILDER = LazyFunction("puma_gym.rl.registry:zip_builder")
_FACTORY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*:[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True)
class PolicySource:
    """Where the scored policy comes from: ``kind`` is ``REGISTERED``, ``SB3_ZIP`` or ``FACTORY``."""

    spec: str
    kind: str
    algo: str | None = None

    @property
    def label(self) -> str:
        """Its name in the tables and file names: the registered name, the zip's stem, or the spec."""
        return Path(self.spec).stem if self.kind == SB3_ZIP else self.spec

    @property
    def file_label(self) -> str:
        return re.sub(r"[^A-Za-z0-9_.-]", "_", self.label)

    @property
    def takes_batches(self) -> bool:
        """Whether the policy acts on a batch of observations in one call, each row as it would alone:
        the bundled analytic and planning policies (those that need no extra). A learned network's
        batch has other round-off than its rows one at a time (a row's figures would depend on its
        batch), and a user's policy may not take batches: those run episode by episode."""
        return (
            self.kind == REGISTERED
            and self.spec in BUNDLED_NAMES
            and POLICIES[self.spec].extra is None
            and self.spec not in policy_changes()[0]
        )

    def describe(self) -> dict[str, Any]:
        """The scorecard's ``policy`` entry (a zip's sha256, so the scored file is named exactly)."""
        digest = hashlib.sha256(Path(self.spec).read_bytes()).hexdigest() if self.kind == SB3_ZIP else None
        return {"spec": self.spec, "kind": self.kind, "algo": self.algo, "label": self.label, "sha256": digest}


def parse_policy(spec: str | None, algo: str | None = None) -> PolicySource:
    """The ``PolicySource`` of ``spec``; a ValueError naming ``policy`` (or ``algo``) if it is none of the three."""
    if not spec:
        raise ValueError(
            "policy must be given: a registered name, an SB3 model zip (with algo) or package.module:factory"
        )
    if algo is not None and algo not in SB3_ALGORITHMS:
        raise ValueError(f"algo must be one of {list(SB3_ALGORITHMS)}, got {algo!r}")
    if spec.endswith(".zip"):
        if algo is None:
            raise ValueError(f"algo must name the algorithm of the model zip {spec}: one of {list(SB3_ALGORITHMS)}")
        if not Path(spec).is_file():
            raise ValueError(f"policy {spec!r} is no file")
        return PolicySource(spec, SB3_ZIP, algo)
    if algo is not None:
        raise ValueError(f"algo is for an SB3 model zip only, not the policy {spec!r}")
    if spec in POLICIES:
        reason = POLICIES[spec].why_unavailable()
        if reason is not None:
            raise ValueError(f"policy {spec!r} cannot run here: {reason}")
        return PolicySource(spec, REGISTERED)
    if _FACTORY.fullmatch(spec):
        return PolicySource(spec, FACTORY)
    raise ValueError(
        f"policy must be a registered name ({', '.join(POLICIES)}), an SB3 model zip (with algo) or "
        f"package.module:factory, got {spec!r}"
    )


@functools.lru_cache(maxsize=8)
def load_builder(source: PolicySource) -> Callable[[gym.Env], Any] | None:
    """What builds ``source``'s policy for an env (None for a registered one); loads a zip or imports
    a factory once per process. A ValueError naming the policy if it does not load."""
    if source.kind == REGISTERED:
        return None
    if source.kind == SB3_ZIP:
        if not extra_installed("rl"):
            raise ValueError(f"policy {source.spec!r} needs the rl extra: {EXTRAS['rl'][1]}")
        return ZIP_BUILDER(source.spec, source.algo, SB3_ALGORITHMS[source.algo])
    module_name, name = source.spec.split(":")
    try:
        factory = getattr(import_module(module_name), name)
    except (ImportError, AttributeError) as error:
        raise ValueError(f"policy {source.spec!r} does not load: {error}") from None
    if not callable(factory):
        raise ValueError(f"policy {source.spec!r} is not callable: a factory takes the env and returns a policy")
    return lambda env: _checked(factory(env), source)


def _checked(policy: Any, source: PolicySource) -> Any:
    if not callable(getattr(policy, "predict", None)):
        raise ValueError(
            f"policy {source.spec!r} returned {type(policy).__name__}, which has no predict(observation, state, "
            "episode_start, deterministic)"
        )
    return policy
