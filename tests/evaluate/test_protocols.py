"""The protocols are fixed: their episodes are pinned per version, their conditions are the one table."""

import dataclasses
import hashlib
import json

from puma_gym.evaluation.protocols import CONDITIONS, OVERVIEW, OVERVIEW_REFERENCES, PROTOCOLS
from puma_gym.tasks.goal_bank import load_bank
from puma_gym.tasks.reference_bank import load_references


def fingerprint(episodes):
    rows = [dataclasses.asdict(spec) if dataclasses.is_dataclass(spec) else spec for spec in episodes]
    return hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest()[:16]


def row(task, condition, seed=0, index=None, kwargs=None, options=None):
    kwargs = {**CONDITIONS[condition], **(kwargs or {})}
    return {"task": task, "condition": condition, "seed": seed, "index": index, "env_kwargs": kwargs,
            "options": options, "max_steps": None}  # fmt: skip


def test_the_tracking_protocol_v2_is_every_reference_of_both_banks_split():
    # A change to these episodes is a new protocol version: bump it and the rule written out here together.
    tracking = PROTOCOLS["tracking"]
    assert tracking.version == 2 and tracking.held_out and tracking.splits == ("validation", "test")
    for split in tracking.splits:
        spaces = {"PumaTrack-v0": "task", "PumaTrackJoint-v0": "joint"}
        sizes = {task: len(load_references(split, space)) for task, space in spaces.items()}
        assert sizes == {"PumaTrack-v0": 256, "PumaTrackJoint-v0": 256}
        expected = [row(task, c, 0, k, {"split": split}, {"index": k})
                    for task, size in sizes.items() for c in ("nominal", "friction") for k in range(size)]  # fmt: skip
        assert fingerprint(tracking.episodes(split)) == fingerprint(expected)


def test_the_min_time_protocol_v1_keeps_its_episodes():
    # Version 1's episodes as they were: every pair of the goal bank's split, reset seed 0, nominal then friction.
    for split in ("validation", "test"):
        pairs = [p.index for p in load_bank(split).pairs]
        expected = [row("PumaReachMinTime-v0", c, 0, k, {"bank": split}, {"pair": k})
                    for c in ("nominal", "friction") for k in pairs]  # fmt: skip
        assert PROTOCOLS["min_time"].version == 1
        assert fingerprint(PROTOCOLS["min_time"].episodes(split)) == fingerprint(expected)


def test_the_course_and_the_overview_are_not_held_out():
    course = PROTOCOLS["course"]
    assert not course.held_out and not OVERVIEW.held_out
    assert fingerprint(course.episodes("test")) == fingerprint(
        [row(t, c) for t in ("PumaReach-v0", "PumaCircle-v0", "PumaCircleBlend-v0") for c in ("nominal", "friction")]
    )
    overview = OVERVIEW.episodes("test")
    singles = [row(t, c) for t in ("PumaReach-v0", "PumaCircle-v0", "PumaReachMinTime-v0")
               for c in ("nominal", "friction")]  # fmt: skip
    track = [row("PumaTrack-v0", c, 0, k, {"split": "test"}, {"index": k})
             for c in ("nominal", "friction") for k in range(OVERVIEW_REFERENCES)]  # fmt: skip
    assert fingerprint(overview) == fingerprint(singles + track)


def test_every_protocol_runs_the_one_conditions_table():
    import puma_gym.compare.command as compare_command
    import puma_gym.rollout as rollout

    assert CONDITIONS == {"nominal": {}, "friction": {"friction_scale": 1.0}}
    for protocol in (*PROTOCOLS.values(), OVERVIEW):
        assert protocol.conditions == CONDITIONS
        for spec in protocol.episodes(protocol.splits[-1]):
            assert {k: v for k, v in spec.env_kwargs.items() if k in ("friction_scale",)} == CONDITIONS[spec.condition]
    assert rollout.CONDITIONS is compare_command.CONDITIONS is CONDITIONS  # imported, never written again


def test_the_validation_and_test_splits_share_no_reference():
    tracking = PROTOCOLS["tracking"]
    for space in ("task", "joint"):
        validation, test = (load_references(split, space) for split in ("validation", "test"))
        assert validation.sha256 == test.sha256  # one bank file
        rows = [{json.dumps(dict(r.row), sort_keys=True, default=list) for r in bank} for bank in (validation, test)]
        assert not rows[0] & rows[1]
    assert {s.env_kwargs["split"] for s in tracking.episodes("test")} == {"test"}
