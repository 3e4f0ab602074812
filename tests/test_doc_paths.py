"""Every repository path the pages and the sources name exists: a moved file cannot leave its old
name behind in a page, a README beside the files, a docstring or a comment.

A page's backticked token is a path when it holds a ``/`` or ends in a file type the repository
keeps; it may be relative to the repository, to the package or to the page's own folder. A source
file's paths are its mentions of a file or folder under a top-level folder of the repository,
quoted or not, and the backticked paths of its module docstring. Not paths: a task variant
(``PumaCircle-v0/min_time``), a template's placeholder (only its literal folder is checked),
the commands' output folders that .gitignore keeps out of the repository (``out/compare/``), and
the bare names of the files those commands write, which the package must spell as they are spelled
on the page (``comparison.csv``).
"""

import ast
import re
from pathlib import Path

import pytest

import puma_gym

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "puma_gym"
FILE_TYPES = (".py", ".md", ".xml", ".json", ".toml", ".csv", ".zip", ".png")
TOP_FOLDERS = ("puma_gym", "tests", "docs", "benchmarks", "studies", ".ci")

PAGES = [ROOT / "README.md", *sorted(p for f in TOP_FOLDERS for p in ROOT.glob(f"{f}/**/*.md"))]
SOURCES = sorted(p for f in TOP_FOLDERS for p in ROOT.glob(f"{f}/**/*.py"))
# A mention of a path under a top-level folder, in a source file's docstrings and comments.
SOURCE_PATH = re.compile(rf"(?<![\w/.-])(?:\.\./)*(?:{'|'.join(re.escape(f) for f in TOP_FOLDERS)})/[\w./<>-]*")


def output_folders() -> tuple[str, ...]:
    """The root-anchored folders .gitignore keeps out of the repository (what the commands write)."""
    lines = (ROOT / ".gitignore").read_text().splitlines()
    return tuple(line.strip("/") + "/" for line in lines if line.startswith("/") and line.endswith("/"))


def written_names() -> set[str]:
    """Bare file names the package spells in its source: the names of the files it writes."""
    text = "\n".join(p.read_text() for p in PACKAGE.rglob("*.py"))
    return set(re.findall(r"[\w-]+\.(?:csv|md|json|png|sqlite|mp4)", text))


def page_paths(text: str) -> list[tuple[int, str]]:
    """(line, token) of each backticked token of a page that looks like a path."""
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        for token in re.findall(r"`([^`\s]+)`", line):
            if "/" in token or token.endswith(FILE_TYPES):
                found.append((number, token))
    return found


def source_paths(text: str) -> list[tuple[int, str]]:
    """(line, path) of each mention of a path under a top-level folder in a source file, and of each
    backticked path of its module docstring (its line counted from the docstring's first)."""
    mentions = [
        (number, match.rstrip(".,;:"))
        for number, line in enumerate(text.splitlines(), 1)
        for match in SOURCE_PATH.findall(line)
    ]
    return mentions + page_paths(ast.get_docstring(ast.parse(text), clean=False) or "")


def exists(token: str, folder: Path) -> bool:
    """Whether ``token`` names something in the repository, relative to it, the package or ``folder``."""
    if token.split("/")[0] in puma_gym.ENV_IDS:
        return True  # a task variant, not a path
    if token.startswith(output_folders()):
        return True  # written by a command, not kept in the repository
    if "<" in token:  # a template: its literal folder must exist
        token = token[: token.index("<")].rpartition("/")[0]
        if not token:
            return True
    if "/" not in token and token in written_names():
        return True
    return any((base / token).exists() for base in (ROOT, PACKAGE, folder))


def missing(paths: list[tuple[int, str]], folder: Path) -> list[str]:
    return [f"line {number}: {token}" for number, token in paths if not exists(token, folder)]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_backticked_path_of_a_page_exists(page):
    assert missing(page_paths(page.read_text()), page.parent) == []


def test_every_path_a_source_file_names_exists():
    offenders = [
        f"{source.relative_to(ROOT)} {problem}"
        for source in SOURCES
        if source != Path(__file__)
        for problem in missing(source_paths(source.read_text()), source.parent)
    ]
    assert offenders == []


def test_the_check_finds_made_up_paths_and_passes_real_ones():
    page = (
        "See `puma_gym/robot.py`, `docs/robot.md`, `scene.xml` (beside the model), "
        "`puma_gym/models/` and `docs/results/<name>.md`; the run writes `comparison.csv` into "
        "`out/compare/`, and `PumaCircle-v0/min_time` is a variant. Stale: "
        "`tests/test_made_up.py`, `docs/made_up/`, `made_up.csv`, `made_up/<name>.md`."
    )
    assert missing(page_paths(page), PACKAGE / "models") == [
        "line 1: tests/test_made_up.py",
        "line 1: docs/made_up/",
        "line 1: made_up.csv",
        "line 1: made_up/<name>.md",
    ]
    source = (
        '"""Checked in tests/test_robot.py; writes ``docs/results/<name>.md`` with ``made_up.py``."""\n'
        "# shown by tests/test_made_up.py, and benchmarks/made_up/.\n"
    )
    assert missing(source_paths(source), ROOT / "tests") == [
        "line 2: tests/test_made_up.py",
        "line 2: benchmarks/made_up/",
        "line 1: made_up.py",
    ]
