"""puma_gym.workers: pools of spawned workers, told the policies this process registered."""

import concurrent.futures
import os
import sys
import threading
import types

import cloudpickle
import pytest

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym.baselines import POLICIES, register_policy, unregister_policy
from puma_gym.baselines.policy_workers import policy_payload, policy_pool
from puma_gym.baselines.registry import policy_changes
from puma_gym.workers import fresh_pool


def test_the_workers_are_spawned_not_forked():
    # A forked worker would inherit MuJoCo's and torch's thread pools without their threads.
    for pool in (fresh_pool(1), policy_pool(1)):
        with pool as executor:
            assert executor._mp_context.get_start_method() == "spawn"


def test_a_worker_that_dies_is_a_value_error_that_says_what_to_do():
    died = r"a worker process died.*if __name__ == \"__main__\".*jobs=1"
    with pytest.raises(ValueError, match=died), fresh_pool(1) as pool:
        pool.submit(os._exit, 3).result()


def test_a_policy_that_a_worker_cannot_rebuild_is_reported(capfd):
    # Pickled by reference to a module the workers cannot import: the parent pickles it, a worker cannot.
    module = types.ModuleType("only_in_this_process")
    exec("def build(env):\n    return None\n", module.__dict__)
    sys.modules["only_in_this_process"] = module
    register_policy("unreachable", module.build)
    try:
        with pytest.raises(ValueError, match="a worker process died"), policy_pool(1) as pool:
            pool.submit(os.getpid).result()
    finally:
        unregister_policy("unreachable")
        del sys.modules["only_in_this_process"]
    assert "a policy registered by the parent cannot be rebuilt in this worker" in capfd.readouterr().err


def test_policy_changes_are_what_was_added_replaced_and_removed():
    assert policy_changes() == ({}, ())
    bundled = {name: POLICIES[name] for name in ("osc", "joint_pd")}
    added = register_policy("mine", lambda env: None)
    replaced = register_policy("joint_pd", lambda env: None, overwrite=True)
    try:
        unregister_policy("osc")
        assert policy_changes() == ({"mine": added, "joint_pd": replaced}, ("osc",))
    finally:
        unregister_policy("mine")
        POLICIES.update(bundled)
    assert policy_changes() == ({}, ())


def test_a_registration_that_cannot_be_pickled_is_refused_when_required_and_left_out_otherwise():
    lock = threading.Lock()
    register_policy("locked", lambda env: lock)
    try:
        refused = r"the policy 'locked' registered here cannot be sent.*jobs=1"
        with pytest.raises(ValueError, match=refused), policy_pool(2, required=["locked", "osc"]):
            pass
        with pytest.warns(UserWarning, match="'locked' registered here cannot be sent.*the workers run without it"):
            payload, removed, tasks = policy_payload(required=["osc"])
        assert cloudpickle.loads(payload) == {} and removed == () and cloudpickle.loads(tasks) == {}
    finally:
        unregister_policy("locked")
    bundled = POLICIES["joint_pd"]
    register_policy("joint_pd", lambda env: lock, overwrite=True)  # the workers would run the bundled one
    try:
        with pytest.raises(ValueError, match=r"the policy 'joint_pd' registered here cannot be sent"):
            policy_payload(required=["osc"])
    finally:
        POLICIES["joint_pd"] = bundled


@pytest.mark.parametrize("jobs", [0, -1, 1.5])
def test_a_bad_number_of_jobs_is_refused(jobs):
    with pytest.raises(ValueError, match=f"jobs must be an integer >= 1, got {jobs}"), fresh_pool(jobs):
        pass


def test_a_vector_env_left_as_garbage_here_does_not_hang_the_workers():
    # The mechanism of an old flake: a forked worker that collects the parent's garbage destroys the
    # copy of a MuJoCo batch's thread pool, whose threads it never had, and hangs on joining them.
    import gc

    import numpy as np

    from puma_gym.vector import make_vector_env

    was_enabled = gc.isenabled()
    gc.disable()
    try:
        venv = make_vector_env("PumaCircle-v0", 4)
        venv.reset(seed=0)
        venv.step(np.zeros((4, 3), np.float32))
        cycle = {"env": venv}
        cycle["itself"] = cycle
        del venv, cycle
        with policy_pool(2) as pool:
            try:
                collected = [pool.submit(gc.collect).result(timeout=120) for _ in range(4)]
            except concurrent.futures.TimeoutError:
                for process in list(pool._processes.values()):  # hung: the shutdown would wait for ever
                    process.kill()
                raise
        assert all(isinstance(count, int) for count in collected)
    finally:
        if was_enabled:
            gc.enable()
        gc.collect()
