"""The compare page, computed from its records alone.

``render(records)`` gives the page's headline and body: the table `puma-gym compare` prints, of the
summaries of every task's, condition's and policy's episodes.
"""

from __future__ import annotations

from typing import Any

from benchmarks import pages
from puma_gym.compare import markdown_table, summarize


def _episode(record: dict[str, Any]) -> dict[str, Any]:
    """An episode's record as ``summarize`` takes it: the records file's "inf" read back as a float."""
    return {k: pages.figure(v) if v in ("inf", "-inf") else v for k, v in record.items()}


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: the table of the episodes' summaries, as `puma-gym compare` prints it."""
    summaries = [summarize([_episode(e) for e in group["episodes"]]) for group in records["groups"]]
    rows = {(s.task, s.condition, s.policy): s for s in summaries}
    body = "\n".join(
        [
            f"`puma-gym compare` with its defaults ({records['runs']} runs, {records['jobs']} processes, "
            f"{records['seconds']:.1f} s without figures).",
            "",
            markdown_table(summaries),
        ]
    )
    # After the start transient (the same for every policy): what the friction costs each of them.
    # A bundled model (its label names its seed) is one seed on one episode here: the table has it, the
    # headline does not; its seeds and their interval on held-out references are the tracking study's.
    circle = [(name, rows.get(("PumaCircle-v0", "friction", name))) for name, label in records["headline_policies"]
              if label == name]  # fmt: skip
    parts = [f"{name} {s.rms_after_start:.3f} mm" for name, s in circle if s is not None]
    headline = (
        "RMS tracking error on the course's circle (PumaCircle-v0, one episode) with the unmodelled joint friction, "
        f"after the first {records['start_transient']:g} s: " + ", ".join(parts) + "; the bundled learned "
        "policies are in the table, their seeds on held-out references in tracking_residuals.md"
    )
    return headline, body
