"""The comparison run, the evaluation engine's quick face: every policy on a few episodes of every task.

``compare(CompareConfig(...))`` runs, by default, the quick overview (``evaluation.protocols.OVERVIEW``:
the course's ids and the minimum-time task's default goal once each, a few PumaTrack-v0 test
references; nominal and with joint friction) or the given tasks from the given seeds, every
registered policy on the tasks it is for, through the engine (``puma_gym.evaluation.engine``:
batches of the vector env for a policy that takes them, on worker processes); it summarises each
(task, condition, policy) in one table (``evaluation.summaries``; written as CSV and Markdown by
``tables``) and draws the course report's figures (``plots``); ``puma-gym compare`` is ``report``,
this function with the config's fields as its flags (``command``). The full test splits are
``puma-gym evaluate``'s.
"""

from puma_gym.compare.command import (
    CompareConfig,
    Comparison,
    check_names,
    compare,
    default_policies,
    file_label,
    report,
    runs_for,
    seed_independent,
)
from puma_gym.compare.tables import COLUMNS, markdown_table, table_rows, text_table, write_tables
from puma_gym.evaluation.summaries import Summary, summarize

__all__ = [
    "COLUMNS",
    "CompareConfig",
    "Comparison",
    "Summary",
    "check_names",
    "compare",
    "default_policies",
    "file_label",
    "markdown_table",
    "report",
    "runs_for",
    "seed_independent",
    "summarize",
    "table_rows",
    "text_table",
    "write_tables",
]
