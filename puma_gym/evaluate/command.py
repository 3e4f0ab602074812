"""``puma-gym evaluate`` as a config and a function: ``EvaluateConfig`` (its flags), ``evaluate`` (the
run: every episode of the protocol's split through the engine, then the scorecard's files) and
``report`` (what it prints)."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from puma_gym.baselines import POLICIES
from puma_gym.config import option
from puma_gym.evaluate.schema import SCHEMA_VERSION, validate
from puma_gym.evaluate.scorecard import check_comparable, load_scorecard, markdown, scorecard
from puma_gym.evaluation.engine import Request, run
from puma_gym.evaluation.policies import REGISTERED, PolicySource, load_builder, parse_policy
from puma_gym.evaluation.protocols import PROTOCOLS, EpisodeSpec, Protocol, check_protocol
from puma_gym.evaluation.scheduler import policy_entry
from puma_gym.evaluation.store import Store, check_writable
from puma_gym.rollout import make_env
from puma_gym.validation import check_count


@dataclass
class EvaluateConfig:
    """One scoring run: what ``puma-gym evaluate`` takes as flags."""

    policy: list[str] | None = option(
        None,
        "a registered policy name, an SB3 model zip (with --algo), or package.module:factory (factory(env)); "
        "several files of one policy are its training seeds",
    )
    algo: str | None = option(None, "the algorithm of an SB3 model zip: a2c, ddpg, ppo, sac or td3")
    protocol: str | None = option(None, f"the evaluation protocol: {' or '.join(PROTOCOLS)}")
    split: str = option("test", "the protocol's split: test (to report) or validation (to choose a model on)")
    episodes: int | None = option(
        None, "score only the first N episodes of each task and condition (a reduced protocol, marked in the scorecard)"
    )
    tasks: list[str] | None = option(
        None, "score only these of the protocol's tasks (a reduced protocol, marked in the scorecard; default: all)"
    )
    policy_seeds: list[int] | None = option(None, "the training seed of each --policy file (default: 0, 1, ...)")
    label: str | None = option(None, "the scorecard's name for a policy of several seeds (default: the first's)")
    references: bool = option(True, "without the protocol's reference policies beside the scored one")
    beside: list[str] | None = option(None, "scorecard JSON files of the same protocol to put beside it")
    store: str | None = option(None, "an SQLite store of the episodes: resumed if it exists (default: none)")
    out: str = option("out/evaluate", "folder for the scorecard's .json, .md and .png")
    jobs: int = option(min(2, os.cpu_count() or 1), "processes for the rollouts")

    def __post_init__(self) -> None:
        # What is given is checked here; the policy and the protocol, which have no default, when run.
        if isinstance(self.policy, str):
            self.policy = [self.policy]
        if self.policy is not None or self.algo is not None:
            self.sources  # noqa: B018 (parses every file, raising on a bad one)
        if self.protocol is not None:
            protocol = check_protocol(self.protocol)
            protocol.check_split(self.split)
            if self.tasks is not None and (not self.tasks or not set(self.tasks) <= set(protocol.tasks)):
                raise ValueError(
                    f"tasks must be a non-empty selection of the {protocol.name} protocol's {list(protocol.tasks)}, "
                    f"got {self.tasks}"
                )
        if self.episodes is not None:
            self.episodes = check_count(self.episodes, "episodes")
        self.jobs = check_count(self.jobs, "jobs")
        if Path(self.out).is_file():
            raise ValueError(f"out must be a folder, {self.out} is a file")
        if self.store is not None:
            check_writable(self.store)

    @property
    def sources(self) -> list[tuple[PolicySource, int | None]]:
        """The policy to score, each file with its training seed (None for one); a ValueError if none was given."""
        specs = self.policy or [None]
        sources = [parse_policy(spec, self.algo) for spec in specs]
        if len(sources) == 1:
            if self.policy_seeds is not None:
                raise ValueError("policy_seeds are for a policy given as several training seeds' files")
            return [(sources[0], None)]
        if len({source.kind for source in sources}) != 1 or any(s.kind == REGISTERED for s in sources):
            raise ValueError("several policies are one policy's training seeds: give its model zips or factories")
        seeds = list(range(len(sources))) if self.policy_seeds is None else list(self.policy_seeds)
        if len(seeds) != len(sources) or len(set(seeds)) != len(seeds):
            raise ValueError(f"policy_seeds must be {len(sources)} distinct seeds, one per policy, got {seeds}")
        return list(zip(sources, seeds))

    @property
    def chosen(self) -> Protocol:
        """The protocol, its split checked; a ValueError if none was given."""
        protocol = check_protocol(self.protocol)
        protocol.check_split(self.split)
        return protocol


@dataclass
class Evaluation:
    """What ``evaluate`` produced: the scorecard (as JSON data), its records, the references' and the files."""

    card: dict[str, Any]
    records: list[dict[str, Any]]
    references: dict[str, list[dict[str, Any]]]
    files: dict[str, Path]

    def table(self) -> str:
        return markdown(self.card)


def selected_episodes(
    protocol: Protocol, split: str, episodes: int | None, tasks: Sequence[str] | None = None
) -> list[EpisodeSpec]:
    """The split's episodes (of ``tasks`` only, if given), or the first ``episodes`` of each (task,
    condition); a ValueError naming ``episodes`` when it exceeds every group's size."""
    specs = [spec for spec in protocol.episodes(split) if tasks is None or spec.task in tasks]
    if episodes is None:
        return specs
    sizes: dict[tuple[str, str], int] = {}
    for spec in specs:
        sizes[spec.group] = sizes.get(spec.group, 0) + 1
    largest = max(sizes.values())
    if episodes > largest:
        raise ValueError(
            f"episodes must be an integer in [1, {largest}] for the {protocol.name} protocol, got {episodes}"
        )
    kept, seen = [], dict.fromkeys(sizes, 0)
    for spec in specs:
        if seen[spec.group] < episodes:
            kept.append(spec)
            seen[spec.group] += 1
    return kept


def check_policy(source: PolicySource, protocol: Protocol, tasks: Sequence[str]) -> None:
    """A ValueError naming the policy if it does not load or cannot act on every task of ``tasks``."""
    builder = load_builder(source)
    for task in tasks:
        if source.kind == REGISTERED:
            if not POLICIES[source.spec].runs_on(task):
                raise ValueError(
                    f"policy {source.spec!r} is a {POLICIES[source.spec].objective} policy, not for {task} "
                    f"(the {protocol.name} protocol)"
                )
            continue
        env = make_env(task)
        try:
            builder(env)
        finally:
            env.close()


def policy_card_entry(sources: Sequence[tuple[PolicySource, int | None]], label: str | None) -> dict[str, Any]:
    """The scorecard's ``policy`` entry: the first file's, and each seed's file for several."""
    entry = dict(policy_entry(sources[0][0]))
    source = sources[0][0]
    # The model of the plant a registered policy is built on; a zip's or a factory's is not known.
    entry["model"] = POLICIES[source.spec].model if source.kind == REGISTERED else None
    if len(sources) == 1:
        return entry | {"seeds": None}
    seeds = [{"seed": seed, "spec": s.spec, "sha256": policy_entry(s)["sha256"]} for s, seed in sources]
    return entry | {"label": label or entry["label"], "seeds": seeds}


def evaluate(config: EvaluateConfig, quiet: bool = True) -> Evaluation:
    """Score ``config.policy`` on the protocol's split; write ``<label>_<protocol>_<split>.json``,
    ``.md`` and ``.png`` to ``config.out`` once every episode has run (nothing is written on an error)."""
    from puma_gym.evaluate.plots import png_bytes, scorecard_figure

    protocol, sources = config.chosen, config.sources
    beside = [load_scorecard(path) for path in config.beside or []]
    # Refused before anything runs: a scorecard beside this one must be of its protocol, version and split.
    check_comparable({"scorecard_version": SCHEMA_VERSION, "protocol": {"name": protocol.name,
                      "version": protocol.version, "split": config.split}}, *beside)  # fmt: skip
    tasks = [task for task in protocol.tasks if config.tasks is None or task in config.tasks]
    specs = selected_episodes(protocol, config.split, config.episodes, tasks)
    for source, _ in sources:
        check_policy(source, protocol, tasks)
    scored = {source.spec for source, _ in sources}
    references = []
    if config.references:
        references = [
            PolicySource(name, REGISTERED)
            for name in protocol.references
            if name not in scored and name in POLICIES and POLICIES[name].available()
        ]
    requests = [Request(source, specs, policy_seed=seed) for source, seed in sources]
    requests += [Request(reference, specs) for reference in references]
    store = Store(config.store) if config.store is not None else None
    try:
        results = run(requests, config.jobs, store=store, description="evaluate", quiet=quiet)
    finally:
        if store is not None:
            store.close()
    if results.failed:
        raise ValueError(f"{results.failed} episodes failed")
    records = [record for rows in results.records[: len(sources)] for record in rows]
    rolled = dict(zip((r.label for r in references), results.records[len(sources) :]))
    complete = len(specs) == len(protocol.episodes(config.split))
    entry = policy_card_entry(sources, config.label)
    reference_entries = [(policy_entry(r) | {"seeds": None}, rolled[r.label]) for r in references]
    card = scorecard(protocol, config.split, config.episodes, complete, entry, records, reference_entries)
    validate(card)
    reference_cards = [scorecard(protocol, config.split, config.episodes, complete, e, rows) for e, rows in
                       reference_entries]  # fmt: skip
    image = png_bytes(scorecard_figure(card, [*reference_cards, *beside]))
    out = Path(config.out)
    label = "".join(c if c.isalnum() or c in "_.-" else "_" for c in entry["label"])
    stem = f"{label}_{protocol.name}_{config.split}"
    files = {suffix: out / f"{stem}.{suffix}" for suffix in ("json", "md", "png")}
    out.mkdir(parents=True, exist_ok=True)
    files["json"].write_text(json.dumps(card, indent=1) + "\n")
    files["md"].write_text(markdown(card, beside))
    files["png"].write_bytes(image)
    return Evaluation(card, records, rolled, files)


def report(config: EvaluateConfig) -> str:
    """``puma-gym evaluate``: score ``config`` with a progress bar; the table and where the files are."""
    result = evaluate(config, quiet=False)
    return result.table() + f"\nscorecard written to {', '.join(str(p) for p in result.files.values())}"
