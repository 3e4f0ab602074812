"""register_policy: a user's policy joins POLICIES, make_policy, the comparison and the sweeps."""

import json
import sqlite3
import sys

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym.baselines import POLICIES, make_policy, nominal_robot, register_policy, unregister_policy


class GravityHold:
    """A user's policy: gravity compensation from the nominal model only, tau = G(q)."""

    def __init__(self, robot):
        self.robot = robot

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        q = np.atleast_2d(observation)[:, 0:3]
        tau = np.array([self.robot.gravity(row) for row in q]) / self.robot.torque_limits
        action = np.clip(tau, -1, 1).astype(np.float32)
        return (action if np.ndim(observation) == 2 else action[0]), state


@pytest.fixture
def gravity_hold():
    spec = register_policy(
        "gravity_hold", lambda env: GravityHold(nominal_robot(env)), description="tau = G(q), nothing else"
    )
    yield spec
    unregister_policy("gravity_hold")
    assert "gravity_hold" not in POLICIES


def hand_rollout(env_id, steps=None, **kwargs):
    """The joint errors of GravityHold on ``env_id`` from reset(seed=0), rolled out here by hand."""
    env = gym.make(env_id, **kwargs)
    policy = GravityHold(env.unwrapped.nominal_robot)
    observation, _ = env.reset(seed=0)
    errors = []
    for _ in range(steps or env.unwrapped.episode_steps):
        observation, _, terminated, truncated, info = env.step(policy.predict(observation)[0])
        errors.append(info["joint_error"])
        if terminated or truncated:
            break
    return np.array(errors)


def test_a_registered_policy_is_listed_and_built_by_make_policy(gravity_hold):
    assert POLICIES["gravity_hold"] is gravity_hold and gravity_hold.description == "tau = G(q), nothing else"
    assert gravity_hold.runs_on("PumaReach-v0") and not gravity_hold.runs_on("PumaReachMinTime-v0")
    policy = make_policy("gravity_hold", gym.make("PumaReach-v0"))
    assert isinstance(policy, GravityHold)
    with pytest.raises(ValueError, match="is for the tracking tasks, not a min_time one"):
        make_policy("gravity_hold", gym.make("PumaReachMinTime-v0"))


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_registered_policy_runs_in_compare(gravity_hold, tmp_path, jobs):
    # jobs=2: the workers are spawned, and the registration (a lambda of this module) is sent to them.
    from puma_gym.compare import CompareConfig, compare

    config = CompareConfig(tasks=["PumaReach-v0"], policies=["gravity_hold", "joint_pd"], conditions=["nominal"],
                           seeds=[0], max_steps=50, out=str(tmp_path), plots=False, jobs=jobs)  # fmt: skip
    summary, _ = compare(config).summaries
    errors = hand_rollout("PumaReach-v0", steps=50)
    assert summary.policy == "gravity_hold" and summary.episodes == 1
    assert summary.rms_error == pytest.approx(1e3 * np.sqrt(np.mean(errors**2)), rel=1e-12)
    assert "| PumaReach-v0 | nominal | gravity_hold |" in (tmp_path / "comparison.md").read_text()


@pytest.mark.parametrize(("engine", "workers"), [("local", 1), ("local", 2), ("ray", 2)])
def test_a_registered_policy_runs_in_a_sweep(gravity_hold, tmp_path, engine, workers):
    # More than one worker: spawned processes or Ray tasks, each sent the registration.
    if engine == "ray":
        pytest.importorskip("ray", reason="the ray extra is not installed (pip install -e '.[ray]')")
        # Ray's workers do not have pytest's sys.path: this module's GravityHold travels by value.
        import cloudpickle

        cloudpickle.register_pickle_by_value(sys.modules[__name__])
    from puma_gym.sweep import SweepConfig, run

    policies = ["gravity_hold", "joint_pd"]
    spec = {"tasks": ["PumaReach-v0"], "policies": policies, "seeds": [0], "conditions": [{"payload": 1.0}]}
    path = tmp_path / "one.json"
    path.write_text(json.dumps(spec))
    config = SweepConfig(config=str(path), store=str(tmp_path / "s.sqlite"), workers=workers, engine=engine,
                         plots=False, quiet=True)  # fmt: skip
    try:
        result = run(config)
    finally:
        if engine == "ray":
            cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert result.cells == result.done == 2
    with sqlite3.connect(tmp_path / "s.sqlite") as connection:
        (rms,) = connection.execute("SELECT rms_error FROM episodes WHERE policy = 'gravity_hold'").fetchone()
    errors = hand_rollout("PumaReach-v0", payload=1.0)
    assert rms == pytest.approx(1e3 * np.sqrt(np.mean(errors**2)), rel=1e-12)


def test_an_unpicklable_registration_not_compared_does_not_stop_the_workers(gravity_hold, tmp_path):
    import threading

    from puma_gym.compare import CompareConfig, compare

    lock = threading.Lock()
    register_policy("locked", lambda env: lock)
    try:
        config = CompareConfig(tasks=["PumaReach-v0"], policies=["gravity_hold", "joint_pd"], conditions=["nominal"],
                               seeds=[0], max_steps=50, out=str(tmp_path), plots=False, jobs=2)  # fmt: skip
        with pytest.warns(UserWarning, match="'locked' registered here cannot be sent"):
            summary, _ = compare(config).summaries
    finally:
        unregister_policy("locked")
    errors = hand_rollout("PumaReach-v0", steps=50)
    assert summary.rms_error == pytest.approx(1e3 * np.sqrt(np.mean(errors**2)), rel=1e-12)


def test_a_replaced_bundled_policy_is_the_replacement_in_the_workers(tmp_path):
    from puma_gym.compare import CompareConfig, compare

    bundled = POLICIES["joint_pd"]
    register_policy("joint_pd", lambda env: GravityHold(nominal_robot(env)), overwrite=True)
    try:
        config = CompareConfig(tasks=["PumaReach-v0"], policies=["joint_pd", "osc"], conditions=["nominal"],
                               seeds=[0], max_steps=50, out=str(tmp_path), plots=False, jobs=2)  # fmt: skip
        summary, _ = compare(config).summaries
    finally:
        POLICIES["joint_pd"] = bundled
    errors = hand_rollout("PumaReach-v0", steps=50)
    assert summary.rms_error == pytest.approx(1e3 * np.sqrt(np.mean(errors**2)), rel=1e-12)


def test_a_taken_name_is_refused_unless_overwritten(gravity_hold):
    with pytest.raises(ValueError, match="'gravity_hold' is registered already: pass overwrite=True"):
        register_policy("gravity_hold", lambda env: None)
    with pytest.raises(ValueError, match="'osc' is registered already"):
        register_policy("osc", lambda env: None)
    replaced = register_policy("gravity_hold", gravity_hold.build, description="again", overwrite=True)
    assert POLICIES["gravity_hold"] is replaced and replaced.description == "again"


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"name": "my policy"}, "name must start with a letter"),
        ({"name": "a/b"}, "name must start with a letter"),
        ({"name": ""}, "name must start with a letter"),
        ({"name": 3}, "name must start with a letter"),
        ({"name": "none"}, r"not \('none',\)"),
        ({"factory": "osc"}, "factory must be callable"),
        ({"objective": "fastest"}, r"objective must be one of \('tracking', 'min_time'\)"),
        ({"available": True}, "available must be None or callable"),
        ({"tasks": []}, "tasks must be None or a non-empty sequence of env ids"),
        ({"tasks": ["PumaReachMinTime-v0"]}, r"tasks \['PumaReachMinTime-v0'\] are not tracking tasks"),
    ],
)
def test_bad_registrations_are_refused_and_register_nothing(arguments, message):
    before = dict(POLICIES)
    with pytest.raises(ValueError, match=message):
        register_policy(**{"name": "mine", "factory": lambda env: None, **arguments})
    assert dict(POLICIES) == before


def test_a_factory_that_builds_no_policy_is_reported_by_make_policy():
    register_policy("broken_factory", lambda env: "not a policy")
    try:
        with pytest.raises(ValueError, match="'broken_factory''s factory returned str, which has no predict"):
            make_policy("broken_factory", gym.make("PumaReach-v0"))
    finally:
        unregister_policy("broken_factory")
    with pytest.raises(ValueError, match="no policy named 'broken_factory' is registered"):
        unregister_policy("broken_factory")
