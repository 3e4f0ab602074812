"""The learned half of the policy registry: the bundled models and the policies of saved agents.

The core registry (``puma_gym.baselines.POLICIES``) lists the bundled learned policies and builds
them through ``build_bundled`` and ``bundled_present``, named as "module:function" strings, so that
the core never imports this package. Importing this module imports no torch: an agent's libraries
are imported when it is loaded.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

from puma_gym.baselines.registry import make_policy, unwrapped_puma
from puma_gym.envs.env import PumaEnv
from puma_gym.registration import REGISTRATIONS, Registration
from puma_gym.rl.agent_files import sidecar_path
from puma_gym.rl.error_view import ERROR_VIEW_BOUND, check_error_gain

PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
# A sidecar's ``acts_on`` for an agent whose action is the friction of its base's replan
# (``rl.plan_residual``), not a torque added to its base's.
PLAN = "plan"


@dataclass(frozen=True)
class Pretrained:
    """A bundled model: an SB3 zip with its sidecar JSON (sha256-checked when loaded) and the id it was
    trained on. Its description, tasks and objective are its entry's in ``puma_gym.baselines.POLICIES``."""

    path: Path
    env_id: str

    def present(self) -> bool:
        return self.path.is_file() and sidecar_path(self.path).is_file()


# residual_sac and residual_sac_osc: `python -m studies.tracking_residuals`, each the seed of three chosen
# on the bank's validation references (docs/results/tracking_residuals.md has every seed on the test
# references). residual_sac_plan: `python -m studies.min_time_plan_residual`, the seed of three chosen on
# the goal bank's validation pairs (docs/results/min_time_plan_residual.md has every seed on the test pairs).
PRETRAINED = {
    "residual_sac": Pretrained(PRETRAINED_DIR / "residual_sac_track_friction.zip", "PumaTrack-v0"),
    "residual_sac_osc": Pretrained(PRETRAINED_DIR / "residual_sac_osc_track_friction_axis.zip", "PumaTrack-v0"),
    "residual_sac_plan": Pretrained(PRETRAINED_DIR / "residual_sac_plan.zip", "PumaReachMinTime-v0"),
}


def build_bundled(name: str, env: gym.Env) -> Any:
    """The bundled learned policy ``name`` (a key of ``PRETRAINED``) for ``env``."""
    return residual_policy(PRETRAINED[name].path, env)


def bundled_present(name: str) -> bool:
    """Whether the bundled model ``name`` and its sidecar are on disk."""
    return PRETRAINED[name].present()


def residual_policy(path: str | Path, env: gym.Env) -> Any:
    """The policy of a saved residual agent for ``env``: its base policy built by name for ``env``.

    Raises:
        ValueError: when the model was trained on another task than ``env``'s, or the rl extra is
            missing (see ``residual_agent.load_agent`` for the file checks).
    """
    return residual_from(load_residual(path), env)


def load_residual(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """(agent, sidecar) of a residual agent saved by ``puma-gym train`` (its sha256 checked): load it
    once, then ``residual_from`` builds its policy for each env. A ValueError without the rl extra."""
    try:
        from puma_gym.rl.residual_agent import load_agent
    except ImportError as error:
        raise ValueError(f"a residual agent needs the rl extra (pip install -e '.[rl]'): {error}") from None
    return load_agent(path)


def compatible(trained_on: Registration, env: PumaEnv) -> bool:
    """Whether an agent trained on the id ``trained_on`` reads ``env``'s observation as it learned to:
    the same objective, and its tracking error in the same space. A tracking agent trained on the
    task-space bank (PumaTrack-v0) so runs on the course's circles too; the plan of a minimum-time
    agent is the same task's."""
    if not isinstance(env.objective, type(trained_on.objective)):
        return False
    if env.objective.arrives:
        return trained_on.task == env.task.name
    return trained_on.error_space == env.task.error_space.name


def residual_from(loaded: tuple[Any, dict[str, Any]], env: gym.Env) -> Any:
    """The ``ResidualPolicy`` of a loaded (agent, sidecar) for ``env``, its base built by name for ``env``;
    a ValueError when the agent was trained on another task than ``env``'s, or with a ``fade_radius``."""
    from puma_gym.rl.residual_agent import ResidualPolicy
    from puma_gym.rl.residual_wrapper import view_size

    agent, sidecar = loaded
    unwrapped = unwrapped_puma(env)
    trained_on = sidecar.get("env_id")
    if trained_on in REGISTRATIONS and not compatible(REGISTRATIONS[trained_on], unwrapped):
        raise ValueError(
            f"the model was trained on {trained_on} (its error in {REGISTRATIONS[trained_on].error_space} space), "
            f"not for the {unwrapped.task.name} task (its error in {unwrapped.task.error_space.name} space)"
        )
    if sidecar.get("fade_radius") is not None:  # written as null by the versions that had it
        raise ValueError(
            f"the model was trained with its residual faded near the goal (fade_radius {sidecar['fade_radius']!r}); "
            "this version has no fade, so it cannot run the policy that was trained"
        )
    if sidecar.get("acts_on") == PLAN:
        from puma_gym.rl.plan_residual import plan_residual_from

        return plan_residual_from(agent, sidecar, unwrapped)
    base_name = sidecar.get("base_policy")
    base = None if base_name in (None, "none") else make_policy(base_name, env)
    observer = _observer(sidecar, env)
    error_gain = check_error_gain(sidecar.get("error_gain"), unwrapped.observation_space.shape[0])
    bound = sidecar.get("error_bound")
    if error_gain is not None and bound is not None and float(bound) != ERROR_VIEW_BOUND:
        raise ValueError(
            f"the model saw its error view clipped to +-{bound}, this version clips to +-{ERROR_VIEW_BOUND}"
        )
    expected = unwrapped.observation_space.shape[0] + view_size(observer is not None, error_gain)
    if agent.observation_space.shape != (expected,):
        raise ValueError(
            f"the model observes {agent.observation_space.shape} entries, ({expected},) here: this env's observation"
            + (" and the disturbance" if observer is not None else "")
            + (" and the magnified error" if error_gain is not None else "")
        )
    return ResidualPolicy(
        agent=agent,
        base_policy=base,
        scale=float(sidecar["scale"]),
        action_repeat=int(sidecar["action_repeat"]),
        torque_limits=unwrapped.robot.torque_limits,
        observer=observer,
        error_gain=error_gain,
        clock=unwrapped.objective.clock,
    )


def _observer(sidecar: dict[str, Any], env: gym.Env) -> Any:
    """The disturbance observer a saved agent was trained with (None if it observed none), its feature in
    the unit the sidecar records (``disturbance_scale``, times the torque limits; ``DISTURBANCE_UNIT`` if none)."""
    from puma_gym.rl.disturbance import DISTURBANCE_UNIT
    from puma_gym.rl.residual_wrapper import disturbance_observer

    if not sidecar.get("observe_disturbance"):
        return None
    return disturbance_observer(env, float(sidecar.get("disturbance_scale") or DISTURBANCE_UNIT))


def zip_builder(spec: str, algo: str, algorithm: str) -> Callable[[gym.Env], Any]:
    """What builds the policy of the SB3 model zip ``spec`` for an env (``puma-gym evaluate``'s zip):
    a residual agent of ``puma-gym train`` as its residual policy, any other zip as the bare model of
    the stable-baselines3 class ``algorithm`` (``algo`` is its flag). A ValueError naming the zip if it
    does not load or does not fit the env."""
    if is_residual_zip(spec):
        # Its actions are corrections to its base's, at its action repeat: scored as the trained
        # policy, not as a bare agent acting on the env (which is what the zip alone would say).
        if algo != "sac":
            raise ValueError(f"policy {spec!r} is a residual agent of puma-gym train: its algo is sac, not {algo}")
        try:
            loaded = load_residual(spec)
        except ValueError as error:
            raise ValueError(f"policy {spec!r} does not load: {error}") from None
        return lambda env: residual_from(loaded, env)
    model = _load_model(spec, algo, algorithm)
    return lambda env: _fitting(model, env, spec)


def is_residual_zip(spec: str) -> bool:
    """Whether the zip ``spec`` is a residual agent saved by ``puma-gym train``: its sidecar JSON
    beside it names the base policy its actions are added to."""
    try:
        return "base_policy" in json.loads(sidecar_path(spec).read_text())
    except (OSError, ValueError):
        return False


def _load_model(spec: str, algo: str, algorithm: str) -> Any:
    try:
        import stable_baselines3
    except ImportError as error:
        raise ValueError(f"policy {spec!r} needs the rl extra (pip install -e '.[rl]'): {error}") from None
    import torch

    # One observation per call: a second thread only waits for the first (10x slower on a busy
    # machine), and the rollouts already run one per process.
    torch.set_num_threads(1)
    try:
        return getattr(stable_baselines3, algorithm).load(spec, device="cpu")
    except Exception as error:  # any reason SB3 cannot read it: a clear error, not its traceback
        reason = f"{type(error).__name__}: {error}"
        raise ValueError(f"policy {spec!r} is not a {algo} model zip that loads ({reason})") from None


def _fitting(model: Any, env: gym.Env, spec: str) -> Any:
    """``model`` if it acts on ``env``'s observations and actions, else a ValueError saying why not."""
    for what, theirs, ours in (
        ("observations", model.observation_space, env.observation_space),
        ("actions", model.action_space, env.action_space),
    ):
        if getattr(theirs, "shape", None) != ours.shape:
            raise ValueError(
                f"policy {spec!r} was trained on {what} of shape {getattr(theirs, 'shape', theirs)}, "
                f"{env.spec.id} has {ours.shape}"
            )
    return model
