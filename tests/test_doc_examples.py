"""The README and docs/ as a user meets them: their code runs, their commands parse, their links and
figures are the code's and the scripts'."""

import importlib.util
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def blocks(path, language):
    return re.findall(rf"```{language}\n(.*?)```", path.read_text(), flags=re.DOTALL)


@pytest.mark.heavy
@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_python_examples_run(path, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    for block in blocks(path, "python"):
        # As a script runs: its `if __name__ == "__main__":` work included.
        exec(compile(block, str(path), "exec"), {"__name__": "__main__"})


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_shell_commands_are_valid(path):
    from puma_gym.cli import build_parser

    for block in blocks(path, "bash"):
        for line in block.splitlines():
            line = line.split(" #")[0].strip().rstrip("&").strip()
            for command in line.split("&&"):
                words = shlex.split(command)
                if words and words[0].endswith("puma-gym"):
                    build_parser().parse_args(words[1:])  # exits on an unknown command or flag
                elif words and words[0].endswith("python") and len(words) > 1 and words[1].endswith(".py"):
                    assert (ROOT / words[1]).is_file(), words[1]
                elif words and words[0].endswith("python") and words[1:2] == ["-m"] and len(words) > 2:
                    assert importlib.util.find_spec(words[2]) is not None, words[2]  # e.g. benchmarks.bench_envs


def test_ci_runs_exactly_the_readme_commands():
    install, test = (line for line in blocks(ROOT / "README.md", "bash")[0].splitlines() if line and line[0] != "#")
    ci = (ROOT / ".ci" / "run").read_text()
    assert install in ci and test in ci


def test_readme_is_short():
    assert len((ROOT / "README.md").read_bytes()) < 10_000


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_local_links_exist(path):
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", path.read_text()):
        if "://" not in target:
            assert (path.parent / target).exists(), f"{path.name} links to a missing {target}"


# The results blocks of README and docs/ against the pages and their records: tests/benchmarks/test_pages.py.


def test_environment_pages_are_generated_from_the_code():
    from puma_gym.envs.docs import BEGIN, END, environments_document

    text = (ROOT / "docs" / "environments.md").read_text()
    generated = text.split(BEGIN, 1)[1].split(END, 1)[0]
    assert generated == "\n" + environments_document(), "run: python -m puma_gym.envs.docs docs/environments.md"


def test_no_doc_or_comment_cites_a_file_outside_the_repository():
    files = [*PAGES, *ROOT.glob("puma_gym/**/*.py"), *ROOT.glob("puma_gym/**/*.md"), *ROOT.glob("tests/**/*.py")]
    files += [*ROOT.glob("benchmarks/*.py"), *ROOT.glob("studies/**/*.py")]
    pattern = re.compile("shared/" + "|DESIGN" + r"\.md|seed-report")
    offenders = [str(f.relative_to(ROOT)) for f in files if f != Path(__file__) and pattern.search(f.read_text())]
    assert offenders == []
