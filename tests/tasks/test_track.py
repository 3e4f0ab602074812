"""The track ids: episodes drawn from the bank's splits, reset options, a user's own reference, the
joint image against the task reference, the start at rest, and osc tracking held-out references."""

import math
import pickle

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym import Puma
from puma_gym.baselines import make_policy
from puma_gym.tasks.reference_bank import SPLIT_SIZES, load_references
from puma_gym.trajectories import harmonic_circle, harmonic_path, to_joint_space
from puma_gym.trajectories.base import JOINT

IDS = {"PumaTrack-v0": "task", "PumaTrackJoint-v0": "joint"}


def feasible_circle():
    return harmonic_circle((0.55, 0.4), 0.1, 2.0, start_angle=0.3, alpha=0.1, duration=3.0, ramp=0.4)


@pytest.mark.parametrize(("env_id", "space"), IDS.items())
def test_each_reset_draws_a_reference_of_the_split_from_the_seed(env_id, space):
    env = gym.make(env_id, split="validation")
    bank = load_references("validation", space)
    indices = []
    for seed in range(12):
        _, info = env.reset(seed=seed)
        k = info["reference_index"]
        assert isinstance(k, int) and 0 <= k < SPLIT_SIZES["validation"]
        assert info["reference_split"] == "validation" and info["reference_family"] == bank[k].family
        assert env.unwrapped.episode.info["reference_index"] == k
        indices.append(k)
    assert len(set(indices)) > 8  # drawn, not fixed
    assert gym.make(env_id, split="validation").reset(seed=3)[1]["reference_index"] == indices[3]  # seeded
    assert gym.make(env_id).reset(seed=3)[1]["reference_split"] == "train"  # the default split


@pytest.mark.parametrize(("env_id", "space"), IDS.items())
def test_an_index_picks_the_reference_and_the_arm_starts_at_rest_on_it(env_id, space):
    robot = Puma()
    bank = load_references("test", space)
    env = gym.make(env_id, split="test", index=17)
    for seed in (0, 1):
        observation, info = env.reset(seed=seed)
        assert info["reference_index"] == 17 and env.unwrapped.seed_independent
    primary = bank[17].trajectory()
    joint = to_joint_space(primary, robot) if space == "task" else primary
    start = joint.at(0.0)
    np.testing.assert_allclose(observation[0:3], start.q, rtol=0, atol=1e-12)  # on the reference
    assert not observation[3:6].any()  # at rest
    assert not observation[15:21].any() and not observation[24:30].any()  # so is the reference
    _, info = env.reset(options={"index": 200})  # a reset option overrides the fixed index
    assert info["reference_index"] == 200 and info["reference_family"] == bank[200].family
    clone = pickle.loads(pickle.dumps(env.unwrapped))  # the kwargs travel with the env
    assert clone.reset(seed=5)[1]["reference_index"] == 17 and clone.reset(seed=5)[1]["reference_split"] == "test"


@pytest.mark.parametrize(
    ("kwargs", "options", "message"),
    [
        ({"split": "holdout"}, None, r"split must be one of \['train', 'validation', 'test'\], got 'holdout'"),
        ({"index": 256, "split": "test"}, None, r"index must be an integer in \[0, 255\] \(the test split's"),
        ({"index": -1}, None, r"index must be an integer in \[0, 1999\]"),
        ({"index": True}, None, r"index must be an integer in \[0, 1999\]"),
        ({"space": "cartesian"}, None, r"space must be one of \['task', 'joint'\], got 'cartesian'"),
        ({"reset_noise_scale": 0.2}, None, r"reset_noise_scale must be a number in \[0, 0.1\] rad"),
        ({"success_tolerance": 0.0}, None, r"success_tolerance must be a number in \(0, 1\] m or rad"),
        ({}, {"index": 2000}, r"reset option 'index' must be an integer in \[0, 1999\] \(the train split's"),
        ({}, {"index": 1, "reference": {}}, r"reset options must be one of 'index' or 'reference'"),
        ({}, {"pair": 1}, r"reset options must be one of 'index' or 'reference', got \['pair'\]"),
        ({}, {"reference": "circle"}, "reset option 'reference' must be a task-space Trajectory or a dict"),
    ],
)
def test_bad_arguments_and_options_are_refused_by_name(kwargs, options, message):
    with pytest.raises(ValueError, match=message):
        env = gym.make("PumaTrack-v0", **kwargs)
        env.reset(seed=0, options=options)


def test_a_users_own_reference_is_tracked_once_it_passes_the_rule():
    env = gym.make("PumaTrack-v0")
    ring = feasible_circle()
    observation, info = env.reset(seed=0, options={"reference": ring})
    assert (info["reference_index"], info["reference_family"], info["reference_split"]) == (-1, "user", "user")
    assert env.unwrapped.task_reference is ring and env.unwrapped.episode_steps == 2000  # a shorter one holds its end
    np.testing.assert_allclose(observation[6:9], ring.at(0.0).q, rtol=0, atol=1e-12)
    row = dict(load_references("test", "task")[5].row)
    _, info = env.reset(options={"reference": row})  # a row of the bank's format
    assert (info["reference_index"], info["reference_family"]) == (-1, row["family"])
    np.testing.assert_array_equal(
        env.unwrapped.task_reference.at(1.0).q, load_references("test")[5].trajectory().at(1.0).q
    )
    joint_env = gym.make("PumaTrackJoint-v0")
    curve = harmonic_path([-0.5, 1.0, 0.2], [[[0.2, 2.0, 0.0]], [], []], duration=4.0, ramp=0.5, space=JOINT)
    _, info = joint_env.reset(options={"reference": curve})
    assert info["reference_index"] == -1 and joint_env.unwrapped.joint_reference is curve
    with pytest.raises(ValueError, match="must be a joint-space Trajectory for this task, got a task-space one"):
        joint_env.reset(options={"reference": ring})
    too_long = harmonic_circle((0.55, 0.4), 0.1, 2.0, duration=5.0, ramp=0.5)
    with pytest.raises(ValueError, match=r"lasts 5 s, longer than the episode, 4 s"):
        env.reset(options={"reference": too_long})


@pytest.mark.parametrize(
    ("env_id", "reference", "bound", "point"),
    [
        (
            "PumaTrack-v0",
            harmonic_circle((0.95, 0.3), 0.15, 3.0, duration=4.0, ramp=0.5),
            "workspace",
            "t = 0.000 s (workspace): the pose (x, z, alpha) = (1.1000, 0.3000, 0.0000) needs the wrist",
        ),
        ("PumaTrack-v0", harmonic_circle((0.55, 0.4), 0.2, 0.8, duration=4.0, ramp=0.5), "torque bound", "torque is"),
        (
            "PumaTrackJoint-v0",
            harmonic_path([0.5, 1.0, 0.0], [[[0.5, 1.0, 0.0]], [], []], duration=4.0, ramp=0.5, space=JOINT),
            "joint limit",
            "the shoulder angle is 0.9",
        ),
    ],
)
def test_a_users_infeasible_reference_is_refused_naming_the_bound_and_the_point(env_id, reference, bound, point):
    env = gym.make(env_id)
    with pytest.raises(
        ValueError, match=rf"reset option 'reference' breaks the rule at t = \d\.\d{{3}} s \({bound}\): "
    ) as error:
        env.reset(seed=0, options={"reference": reference})
    assert point in str(error.value)
    with pytest.raises(gym.error.ResetNeeded):  # no episode to step on
        env.step(np.zeros(3, dtype=np.float32))
    env.reset(seed=0)  # and the env goes on


@pytest.mark.parametrize(("env_id", "space"), IDS.items())
def test_the_joint_image_puts_the_tool_on_the_task_reference(env_id, space, mj_model, mj_data):
    """MuJoCo's tool site at the joint reference is the task reference, and its Jacobian maps the joint
    velocity onto the task one, along three references of the test split."""
    env = gym.make(env_id, split="test").unwrapped
    site = mj_model.site("tool").id
    jacp, jacr = np.zeros((3, 3)), np.zeros((3, 3))
    times = np.linspace(0.0, 4.0, 81)
    for index in (0, 101, 255):
        env.reset(options={"index": index})
        (q, qd, _), (x, xd, _) = env.joint_reference.at(times), env.task_reference.at(times)
        for k in range(len(times)):
            mj_data.qpos[:] = q[k]
            mujoco.mj_kinematics(mj_model, mj_data)
            mujoco.mj_comPos(mj_model, mj_data)
            tool = mj_data.site_xpos[site]
            rotation = mj_data.site_xmat[site].reshape(3, 3)
            np.testing.assert_allclose([tool[0], tool[2]], x[k, :2], rtol=0, atol=1e-12)
            assert abs(math.remainder(math.atan2(rotation[0, 2], rotation[0, 0]) - x[k, 2], 2 * math.pi)) < 1e-12
            mujoco.mj_jacSite(mj_model, mj_data, jacp, jacr, site)
            np.testing.assert_allclose(np.vstack([jacp[0], jacp[2], jacr[1]]) @ qd[k], xd[k], rtol=0, atol=1e-12)


def test_the_joint_ids_error_and_success_are_in_joint_space():
    env = gym.make("PumaTrackJoint-v0", split="test", index=4)
    env.reset(seed=0)
    observation, *_, info = env.step(np.zeros(3, dtype=np.float32))
    reference = env.unwrapped.joint_reference.at(info["time"]).q
    np.testing.assert_allclose(observation[30:33], observation[0:3] - reference, rtol=0, atol=1e-12)
    assert info["joint_error"] == pytest.approx(np.linalg.norm(observation[0:3] - reference), abs=1e-12)


@pytest.mark.heavy
def test_osc_tracks_held_out_references_within_a_few_millimetres():
    env = gym.make("PumaTrack-v0", split="test")
    policy = make_policy("osc", env.unwrapped)
    for index in (0, 1, 2):  # one of each family (the families take turns)
        observation, info = env.reset(seed=0, options={"index": index})
        assert info["reference_family"] == ("circle", "figure_eight", "fourier")[index]
        errors = []
        for k in range(env.unwrapped.episode_steps):
            action, _ = policy.predict(observation, deterministic=True, episode_start=np.array([k == 0]))
            observation, _, terminated, truncated, info = env.step(action)
            if info["time"] >= 0.2 - 1e-9:
                errors.append(info["position_error"])
            if terminated or truncated:
                break
        assert truncated and info["is_success"], index
        assert math.sqrt(np.mean(np.square(errors))) < 5e-3, index
