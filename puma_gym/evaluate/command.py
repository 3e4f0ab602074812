"""``puma-gym evaluate`` as a config and a function: ``EvaluateConfig`` (its flags), ``evaluate`` (the
run: every episode of the protocol's split, then the scorecard's files) and ``report`` (what it prints)."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from puma_gym.baselines import POLICIES
from puma_gym.baselines.policy_workers import policy_pool
from puma_gym.config import option
from puma_gym.evaluate.policies import REGISTERED, PolicySource, load_builder, parse_policy
from puma_gym.evaluate.protocols import PROTOCOLS, EpisodeSpec, Protocol, check_protocol
from puma_gym.evaluate.schema import validate
from puma_gym.evaluate.scorecard import episode_row, markdown, scorecard
from puma_gym.rollout import Episode, make_env, run_episode
from puma_gym.validation import check_count


@dataclass
class EvaluateConfig:
    """One scoring run: what ``puma-gym evaluate`` takes as flags."""

    policy: str | None = option(
        None, "a registered policy name, an SB3 model zip (with --algo), or package.module:factory (factory(env))"
    )
    algo: str | None = option(None, "the algorithm of an SB3 model zip: a2c, ddpg, ppo, sac or td3")
    protocol: str | None = option(None, f"the evaluation protocol: {' or '.join(PROTOCOLS)}")
    split: str = option("test", "the protocol's split: test (to report) or validation (to choose a model on)")
    episodes: int | None = option(
        None, "score only the first N episodes of each task and condition (a reduced protocol, marked in the scorecard)"
    )
    references: bool = option(True, "without the protocol's reference policies beside the scored one")
    out: str = option("out/evaluate", "folder for the scorecard's .json, .md and .png")
    jobs: int = option(min(2, os.cpu_count() or 1), "processes for the rollouts")

    def __post_init__(self) -> None:
        # What is given is checked here; the policy and the protocol, which have no default, when run.
        if self.policy is not None or self.algo is not None:
            parse_policy(self.policy, self.algo)
        if self.protocol is not None:
            check_protocol(self.protocol).check_split(self.split)
        if self.episodes is not None:
            self.episodes = check_count(self.episodes, "episodes")
        self.jobs = check_count(self.jobs, "jobs")
        if Path(self.out).is_file():
            raise ValueError(f"out must be a folder, {self.out} is a file")

    @property
    def source(self) -> PolicySource:
        """The policy to score; a ValueError if none was given."""
        return parse_policy(self.policy, self.algo)

    @property
    def chosen(self) -> Protocol:
        """The protocol, its split checked; a ValueError if none was given."""
        protocol = check_protocol(self.protocol)
        protocol.check_split(self.split)
        return protocol


@dataclass
class Evaluation:
    """What ``evaluate`` produced: the scorecard (as JSON data), its episodes and the files written."""

    card: dict[str, Any]
    episodes: list[Episode]
    references: dict[str, list[Episode]]
    files: dict[str, Path]

    def table(self) -> str:
        return markdown(self.card)


def selected_episodes(protocol: Protocol, split: str, episodes: int | None) -> list[EpisodeSpec]:
    """The split's episodes, or the first ``episodes`` of each (task, condition); a ValueError naming
    ``episodes`` when it exceeds every group's size."""
    specs = protocol.episodes(split)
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


def check_policy(source: PolicySource, protocol: Protocol) -> None:
    """A ValueError naming the policy if it does not load or cannot act on every task of ``protocol``."""
    builder = load_builder(source)
    for task in protocol.tasks:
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


def run_spec(source: PolicySource, spec: EpisodeSpec) -> Episode:
    """One protocol episode of ``source``'s policy, rolled out as the comparison rolls out its own."""
    return run_episode(
        spec.task,
        source.label,
        spec.seed,
        condition=spec.condition,
        env_kwargs=spec.env_kwargs or None,
        options=spec.options,
        build=load_builder(source),
    )


def run_specs(
    sources: Sequence[PolicySource], specs: Sequence[EpisodeSpec], jobs: int, progress=None
) -> dict[PolicySource, list[Episode]]:
    """Every spec's episode for every source, on ``jobs`` processes, in the specs' order."""
    progress = progress or (lambda items, total: items)
    units = [(source, spec) for source in sources for spec in specs]
    finished: list[Episode | None] = [None] * len(units)
    if jobs <= 1:
        for k, unit in enumerate(progress(units, len(units))):
            finished[k] = run_spec(*unit)
    else:
        with policy_pool(min(jobs, len(units)), [s.spec for s in sources if s.kind == REGISTERED]) as pool:
            futures = {pool.submit(run_spec, *unit): k for k, unit in enumerate(units)}
            for future in progress(as_completed(futures), len(units)):
                finished[futures[future]] = future.result()
    result: dict[PolicySource, list[Episode]] = {source: [] for source in sources}
    for (source, _), episode in zip(units, finished):
        result[source].append(episode)
    return result


def evaluate(config: EvaluateConfig, progress: Callable | None = None) -> Evaluation:
    """Score ``config.policy`` on the protocol's split; write ``<label>_<protocol>_<split>.json``,
    ``.md`` and ``.png`` to ``config.out`` once every episode has run (nothing is written on an error)."""
    from puma_gym.evaluate.plots import png_bytes, scorecard_figure

    protocol, source = config.chosen, config.source
    specs = selected_episodes(protocol, config.split, config.episodes)
    check_policy(source, protocol)
    references = []
    if config.references:
        references = [
            PolicySource(name, REGISTERED)
            for name in protocol.references
            if name != source.spec and name in POLICIES and POLICIES[name].available()
        ]
    rolled = run_specs([source, *references], specs, config.jobs, progress)
    episodes = rolled.pop(source)
    complete = len(specs) == len(protocol.episodes(config.split))
    card = scorecard(protocol, config.split, config.episodes, complete, source, specs, episodes, rolled)
    validate(card)
    reference_rows = {
        r.label: [episode_row(spec, e, protocol.objective) for spec, e in zip(specs, rolled[r])] for r in rolled
    }
    image = png_bytes(scorecard_figure(card, reference_rows))
    out = Path(config.out)
    stem = f"{source.file_label}_{protocol.name}_{config.split}"
    files = {suffix: out / f"{stem}.{suffix}" for suffix in ("json", "md", "png")}
    out.mkdir(parents=True, exist_ok=True)
    files["json"].write_text(json.dumps(card, indent=1) + "\n")
    files["md"].write_text(markdown(card))
    files["png"].write_bytes(image)
    return Evaluation(card, episodes, {r.label: rolled[r] for r in rolled}, files)


def _progress(items, total: int | None = None):
    """A progress bar on stderr (tqdm), quiet when stderr is not a terminal."""
    from tqdm import tqdm

    return tqdm(items, desc="evaluate", total=total, unit="episode", disable=not sys.stderr.isatty(), leave=False)


def report(config: EvaluateConfig) -> str:
    """``puma-gym evaluate``: score ``config`` with a progress bar; the table and where the files are."""
    result = evaluate(config, progress=_progress)
    return result.table() + f"\nscorecard written to {', '.join(str(p) for p in result.files.values())}"
