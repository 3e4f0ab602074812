"""Above ``envs/``, code asks an objective or a registration what it needs, never what it is called.

The rule: no branch on an objective's name and no table keyed by id names outside
``tasks/``, ``envs/`` and ``registration.py``. Read from the source with ``ast``: every comparison
(``==``, ``!=``, ``in``, ``not in``, ``is``) of the modules above ``envs/`` must compare with no
objective's name and no env id as a string, and with none of the name constants (``MIN_TIME_IDS``,
``TRACKING_IDS``, ``MIN_TIME``, ``TRACKING``); the test names each one it finds.
"""

import ast
from pathlib import Path

from puma_gym.registration import REGISTRATIONS
from puma_gym.rollout import TASK_VARIANTS
from puma_gym.tasks.objectives import OBJECTIVES

PACKAGE = Path(__file__).resolve().parents[1] / "puma_gym"
ABOVE_ENVS = ("rollout.py", "video.py", "evaluation", "compare", "evaluate", "sweep", "baselines", "rl", "cli.py")
NAMES = {*OBJECTIVES, *(objective.name for objective in OBJECTIVES.values()), *REGISTRATIONS, *TASK_VARIANTS}
CONSTANTS = {"MIN_TIME_IDS", "TRACKING_IDS", "MIN_TIME", "TRACKING"}


def files_above_envs() -> list[Path]:
    files = []
    for entry in ABOVE_ENVS:
        path = PACKAGE / entry
        files += sorted(path.rglob("*.py")) if path.is_dir() else [path]
    return files


def _named(node: ast.AST) -> str | None:
    """What a comparison operand names that it must not: a name string, or a name constant."""
    if isinstance(node, ast.Constant) and node.value in NAMES:
        return repr(node.value)
    if isinstance(node, ast.Name) and node.id in CONSTANTS:
        return node.id
    if isinstance(node, ast.Attribute) and node.attr in CONSTANTS:
        return node.attr
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        inside = [_named(element) for element in node.elts]
        return next((found for found in inside if found), None)
    return None


def name_comparisons(source: str) -> list[tuple[int, str]]:
    """(line, what) of every comparison in ``source`` with a name string or a name constant."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare):
            found += [(node.lineno, named) for named in map(_named, (node.left, *node.comparators)) if named]
    return found


def test_the_scan_sees_a_name_comparison():
    sample = (
        'a = objective == "min_time"\nb = env_id in MIN_TIME_IDS\nc = task in ("PumaReach-v0",)\n'
        "d = x.objective != tasks.TRACKING\ne = objective.arrives and env_id in REGISTRATIONS\n"
    )
    assert name_comparisons(sample) == [(1, "'min_time'"), (2, "MIN_TIME_IDS"), (3, "'PumaReach-v0'"), (4, "TRACKING")]


def test_no_module_above_envs_branches_on_an_objective_or_an_id_name():
    files = files_above_envs()
    assert len(files) > 20  # the scan reads the package, not an empty folder
    found = [
        f"{path.relative_to(PACKAGE.parent)}:{line}: compares with {named}"
        for path in files
        for line, named in name_comparisons(path.read_text())
    ]
    assert not found, "ask the objective or the registration instead:\n" + "\n".join(found)
