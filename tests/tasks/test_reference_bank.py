"""The tracking reference banks: their splits, their file's checksum, the rule re-checked with MuJoCo,
regeneration from the seeds, and the rule's refusals naming the bound and the first point broken."""

import json
import math
import shutil

import mujoco
import numpy as np
import pytest

from puma_gym import Puma
from puma_gym.models import JOINT_NAMES, load_model
from puma_gym.tasks import reference_bank
from puma_gym.tasks.reference_bank import (
    BANK_FILE,
    BANK_SHA256,
    FAMILIES,
    SPACES,
    SPLIT_SIZES,
    SPLITS,
    first_violation,
    load_references,
    reference_from_row,
)
from puma_gym.trajectories import JOINT, harmonic_circle, harmonic_path, to_joint_space, to_task_space

SAMPLE = 20  # references of each split of each space re-checked with MuJoCo


@pytest.fixture(scope="module")
def banks():
    return {(space, split): load_references(split, space) for space in SPACES for split in SPLITS}


def row_key(reference):
    return json.dumps(dict(reference.row), sort_keys=True)


def test_the_splits_have_their_sizes_and_families_and_never_share_a_reference(banks):
    for space in SPACES:
        keys = {}
        for split in SPLITS:
            bank = banks[space, split]
            assert len(bank) == SPLIT_SIZES[split] and bank.split == split and bank.space == space
            assert bank.version == reference_bank.BANK_VERSION and bank.sha256 == BANK_SHA256
            assert [r.index for r in bank] == list(range(len(bank)))
            families = [r.family for r in bank]
            counts = [families.count(f) for f in FAMILIES[space]]
            assert max(counts) - min(counts) <= 1  # the families in equal shares
            keys[split] = {row_key(r) for r in bank}
            assert len(keys[split]) == len(bank)  # no reference twice in a split
        assert not (keys["train"] & keys["validation"] or keys["train"] & keys["test"])
        assert not keys["validation"] & keys["test"]


def test_the_file_records_the_rule_and_its_constants(banks):
    data = json.loads(BANK_FILE.read_text())
    assert data["rule"] == reference_bank.RULE and data["seeds"] == reference_bank.SPLIT_SEEDS
    assert data["constants"] == reference_bank.constants_record()
    assert reference_bank.content_sha256(data) == data["sha256"] == BANK_SHA256
    assert banks["task", "test"].rule == reference_bank.RULE


def test_an_edited_bank_file_is_refused(tmp_path):
    edited = tmp_path / "bank.json"
    shutil.copy(BANK_FILE, edited)
    load_references("test", "joint", edited)  # a faithful copy loads
    data = json.loads(edited.read_text())
    data["spaces"]["task"]["test"][0]["radius"] = 0.01  # an easier test reference
    edited.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="fails its checksum"):
        load_references("test", "task", edited)
    with pytest.raises(ValueError, match=r"split must be one of \['train', 'validation', 'test'\], got 'holdout'"):
        load_references("holdout")
    with pytest.raises(ValueError, match=r"space must be one of \['task', 'joint'\], got 'cartesian'"):
        load_references("test", "cartesian")
    with pytest.raises(ValueError, match="no reference bank at"):
        load_references("test", "task", tmp_path / "missing.json")


def test_the_first_references_of_every_split_regenerate_from_the_seeds(tmp_path, banks):
    path = tmp_path / "bank.json"
    reference_bank.generate(path, {split: 3 for split in SPLITS}, log=lambda *_: None)
    fresh = json.loads(path.read_text())
    for space in SPACES:
        for split in SPLITS:
            assert fresh["spaces"][space][split] == [dict(r.row) for r in banks[space, split].references[:3]]


def mujoco_check(model, data, q, qd, qdd, x, xd, robot):
    """Every bound of the rule at every point, from MuJoCo: the tool site's pose and Jacobian against
    the task reference, mj_inverse's torque, the joint and velocity limits, the elbow's bend.
    Returns the largest torque as a fraction of its limit."""
    site = model.site("tool").id
    count = len(q)
    torque, pose, rate = np.empty((count, 3)), np.empty((count, 3)), np.empty((count, 3))
    jacp, jacr = np.zeros((3, 3)), np.zeros((3, 3))
    for k in range(count):
        data.qpos[:], data.qvel[:], data.qacc[:] = q[k], qd[k], qdd[k]
        mujoco.mj_inverse(model, data)  # runs the kinematics too
        torque[k] = data.qfrc_inverse
        rotation = data.site_xmat[site]
        pose[k] = data.site_xpos[site][0], data.site_xpos[site][2], math.atan2(rotation[2], rotation[0])
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        rate[k] = jacp[0] @ qd[k], jacp[2] @ qd[k], jacr[1] @ qd[k]
    np.testing.assert_allclose(pose[:, :2], x[:, :2], rtol=0, atol=1e-9)
    assert np.all(np.abs(np.remainder(pose[:, 2] - x[:, 2] + math.pi, 2 * math.pi) - math.pi) < 1e-9)
    np.testing.assert_allclose(rate, xd, rtol=0, atol=1e-8)
    worst_torque = float(np.max(np.abs(torque) / robot.torque_limits))
    assert worst_torque <= reference_bank.TORQUE_FRACTION * (1 + 1e-9)
    limits, margin = robot.joint_limits, reference_bank.JOINT_MARGIN
    assert np.all(q >= limits[:, 0] + margin) and np.all(q <= limits[:, 1] - margin)
    assert np.all(np.abs(qd) <= robot.velocity_limits)
    bend = np.abs(np.sin(q[:, 1] - robot.stretched_elbow))  # the elbow's angle from straight, as a sine
    assert np.all(bend >= math.sin(reference_bank.ELBOW_MARGIN) * (1 - 1e-12))
    return worst_torque


@pytest.mark.heavy
@pytest.mark.parametrize("space", SPACES)
def test_a_sample_of_every_split_obeys_the_rule_by_mujoco(space, banks, mj_model):
    """SAMPLE references of each split, seeded, at every point of the rule's grid: the joint image's
    pose is the task reference (MuJoCo's tool site), and mj_inverse's torque, the joint angles and
    speeds and the elbow's bend are within the rule's bounds."""
    robot, data = Puma(), mujoco.MjData(mj_model)
    rng = np.random.default_rng(11)
    worst = 0.0
    for split in SPLITS:
        bank = banks[space, split]
        for index in rng.choice(len(bank), size=SAMPLE, replace=False):
            reference = bank[int(index)].trajectory()
            joint, task = (
                (to_joint_space(reference, robot), reference)
                if space == "task"
                else (reference, to_task_space(reference, robot))
            )
            times = reference_bank.check_times(reference.duration)
            assert times[1] - times[0] == pytest.approx(0.002) and times[-1] == reference.duration == 4.0
            (q, qd, qdd), (x, xd, _) = joint.at(times), task.at(times)
            worst = max(worst, mujoco_check(mj_model, data, q, qd, qdd, x, xd, robot))
            start = reference.at(0.0)
            assert not start.qd.any() and not start.qdd.any()  # from rest
    assert worst > 0.3  # the sample loads the motors, not only the bound's checker


def test_every_test_reference_passes_the_banks_own_check(banks):
    robot = Puma()
    for space in SPACES:
        assert all(first_violation(r.trajectory(), robot) is None for r in banks[space, "test"])


def joint_path(center, harmonics):
    return harmonic_path(center, harmonics, duration=4.0, ramp=0.5, space=JOINT)


def first_broken(reference, robot, bound):
    """(time, joint, value) of the first grid point at which ``bound`` breaks, found independently
    of the bank's check (the torque by MuJoCo's mj_inverse)."""
    times = reference_bank.check_times(reference.duration)
    q, qd, qdd = reference.at(times)
    if bound == "velocity limit":
        values, limit = qd, robot.velocity_limits
    else:
        model = load_model(scene=False)
        data = mujoco.MjData(model)
        values = np.empty_like(q)
        for k in range(len(times)):
            data.qpos[:], data.qvel[:], data.qacc[:] = q[k], qd[k], qdd[k]
            mujoco.mj_inverse(model, data)
            values[k] = data.qfrc_inverse
        limit = reference_bank.TORQUE_FRACTION * robot.torque_limits
    broken = np.abs(values) > limit
    k = int(np.argmax(broken.any(axis=1)))
    j = int(np.argmax(broken[k]))
    return times[k], JOINT_NAMES[j], values[k, j], limit[j]


def test_a_reference_that_breaks_the_rule_is_named_with_its_bound_and_first_point():
    robot = Puma()
    center = [-0.5, 1.2, 0.0]
    far = harmonic_circle((1.2, 0.3), 0.1, 3.0, duration=4.0, ramp=0.5)  # the arm reaches some 1 m
    violation = first_violation(far, robot)
    assert violation.bound == "workspace" and violation.time == 0.0
    assert (
        "(x, z, alpha) = (1.3000, 0.3000, 0.0000)" in violation.message
        and "beyond the arm's reach" in violation.message
    )
    near_limit = joint_path([0.95, 1.2, 0.0], [[], [], []])  # the shoulder 0.05 rad from its limit
    violation = first_violation(near_limit, robot)
    assert violation.bound == "joint limit" and violation.time == 0.0
    assert "the shoulder angle is 0.95 rad, outside [-3.792, 0.9]" in violation.message
    straight = joint_path([-0.5, robot.stretched_elbow + 0.1, 0.0], [[], [], []])
    violation = first_violation(straight, robot)
    assert violation.bound == "singularity" and "0.1000 rad from straight, less than 0.25 rad" in violation.message
    fast = joint_path(center, [[], [], [[0.5, 10.0, 0.0]]])  # the wrist at up to 5 rad/s
    violation = first_violation(fast, robot)
    time, joint, speed, limit = first_broken(fast, robot, "velocity limit")
    assert violation.bound == "velocity limit" and violation.time == pytest.approx(time, abs=1e-12)
    assert f"t = {time:.3f} s (velocity limit)" in violation.message and joint == "wrist"
    assert f"the wrist speed is {speed:.4g} rad/s, outside [-4, 4], the velocity limits" in violation.message
    shaking = joint_path(center, [[[0.04, 40.0, 0.0]], [], []])  # the shoulder at 1.6 rad/s, 64 rad/s^2
    violation = first_violation(shaking, robot)
    time, joint, torque, limit = first_broken(shaking, robot, "torque bound")
    assert violation.bound == "torque bound" and violation.time == pytest.approx(time, abs=1e-12) and time < 0.5
    assert (
        f"t = {time:.3f} s (torque bound): the {joint} torque is {torque:.4g} N m, outside [{-limit:.4g}, {limit:.4g}]"
        in (violation.message)
    )


@pytest.mark.parametrize(
    ("row", "space", "message"),
    [
        ({"family": "spiral"}, "task", r"family must be one of \['circle', 'figure_eight', 'fourier'\], got 'spiral'"),
        ({"family": "circle"}, "joint", r"family must be one of \['fourier'\], got 'circle'"),
        ({"family": "circle", "center": [0.5, 0.4]}, "task", r"missing \['alpha', 'direction', 'period'"),
        ({"family": "fourier", "center": [0, 0, 0], "harmonics": [[], []]}, "joint", "must be 3 lists"),
        ([1, 2], "task", "a reference row must be a dict, got list"),
    ],
)
def test_bad_rows_are_refused(row, space, message):
    with pytest.raises(ValueError, match=message):
        reference_from_row(row, space)
