"""The protocols are fixed: their episodes are pinned per version, their conditions are the documented ones."""

import dataclasses
import hashlib
import json

from puma_gym.baselines.train_config import TrainConfig
from puma_gym.compare import CompareConfig, seed_independent
from puma_gym.evaluate import PROTOCOLS
from puma_gym.rollout import CONDITIONS


def fingerprint(protocol, split):
    episodes = [dataclasses.asdict(spec) for spec in protocol.episodes(split)]
    return hashlib.sha256(json.dumps(episodes, sort_keys=True).encode()).hexdigest()[:16]


def test_the_tracking_protocol_v1_is_pinned():
    # A change to these episodes is a new protocol version: bump it and the fingerprints together.
    tracking = PROTOCOLS["tracking"]
    assert tracking.version == 1
    assert {split: fingerprint(tracking, split) for split in tracking.splits} == {
        "validation": fingerprint_of(range(100_000, 100_020)),
        "test": fingerprint_of(range(200_000, 200_020)),
    }


def fingerprint_of(seeds):
    """The fingerprint of version 1's rule, written out independently: Reach on every seed, the
    circles on the first, each nominal then with friction."""
    seeds = list(seeds)
    episodes = [
        {"task": task, "condition": condition, "seed": seed, "pair": None, "env_kwargs": {}, "options": None}
        for task, used in (("PumaReach-v0", seeds), ("PumaCircle-v0", seeds[:1]), ("PumaCircleBlend-v0", seeds[:1]))
        for condition in ("nominal", "friction")
        for seed in used
    ]
    return hashlib.sha256(json.dumps(episodes, sort_keys=True).encode()).hexdigest()[:16]


def test_conditions_are_the_rollouts_and_the_circles_do_not_depend_on_the_seed():
    for protocol in PROTOCOLS.values():
        assert protocol.conditions == {name: CONDITIONS[name] for name in protocol.conditions}
        assert set(protocol.splits) == {"validation", "test"}
    assert seed_independent("PumaCircle-v0") and seed_independent("PumaCircleBlend-v0")
    assert not seed_independent("PumaReach-v0")  # so it gets every seed


def test_the_splits_share_no_seed_with_each_other_training_or_the_comparison():
    tracking = PROTOCOLS["tracking"]
    validation, test = ({s.seed for s in tracking.episodes(split)} for split in ("validation", "test"))
    assert not validation & test
    used = (
        set(TrainConfig().eval_seeds)
        | set(range(100))
        | {s + 1000 * k for s in CompareConfig().seeds for k in range(10)}
    )
    assert not (validation | test) & used
