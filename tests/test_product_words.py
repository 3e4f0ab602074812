"""The product speaks of the user's world: no page, script or docstring quotes the team's tracker.

A user has no issue 19 and no "item 5": a figure is said in the robot's and the task's terms
("half of time_optimal's gap with friction, +18.1 %"), not as an item of an issue. The errata's
items (docs/errata.md, which the user has) may be cited: "errata item 3".
"""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# What the user reads: the README, the docs, the scripts that write the pages, the package, the studies.
FOLDERS = ("benchmarks", "experiments", "puma_gym", "studies")
TEXT_SUFFIXES = {".py", ".md", ".txt", ".xml", ".json", ".toml", ".cfg", ".yaml", ".yml", ".sh"}
LARGEST = 2_000_000  # bytes: larger files are data (the banks), not words
TEAM_WORDS = re.compile(
    r"\b[Ii]tem [0-9]+('s)? target"  # "item 5's target"
    r"|\b[Ii]ssues? #?[0-9]+"  # "Issue 19", "issue #3"
    r"|\bthe issue('s)?\s"  # "the investigation"
    r"|\b\w+(-\w+)+ issue\b"  # "the one-step issue", "(outside-clients issue)"
    r"|(?<![Ee]rrata )\b[Ii]tem [0-9]"  # "item 5", but "errata item 3" is the user's errata page
)


def product_files() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("**/*.md"))]
    for folder in FOLDERS:
        if (ROOT / folder).is_dir():  # studies/ once it exists
            files += sorted(
                path
                for path in (ROOT / folder).rglob("*")
                if path.is_file()
                and path.suffix in TEXT_SUFFIXES
                and "__pycache__" not in path.parts
                and path.stat().st_size <= LARGEST
            )
    return files


def team_words(files: list[Path], root: Path = ROOT) -> list[str]:
    """``file:line: text`` of every line that quotes the team's tracker, the file relative to ``root``."""
    found = []
    for path in files:
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if TEAM_WORDS.search(line):
                found.append(f"{path.relative_to(root)}:{number}: {line.strip()[:160]}")
    return found


def test_no_page_script_or_docstring_quotes_the_teams_tracker():
    found = team_words(product_files())
    assert not found, "say what the figure means for the robot and the task, not its issue:\n" + "\n".join(found)


def test_the_scan_finds_what_it_is_for(tmp_path):
    lines = {
        "a.md": "friction +2.4 % (item 5's target +18.1 %)",
        "b.py": "# Issue 19's item 5: the fraction that must arrive",
        "c.md": "What was measured (in the issue's investigation):",
        "d.py": '"""Target (the one-step issue): 1.25x Reacher-v5."""',
        "e.md": "Item 5 with friction: met by 3 of 3 seeds.",
        "ok.md": "The deceleration mirrors the acceleration (errata item 3); 3 seeds, target 30 ms.",
    }
    for name, text in lines.items():
        (tmp_path / name).write_text(f"first line\n{text}\n")
    found = team_words(sorted(tmp_path.iterdir()), tmp_path)
    assert found == [f"{name}:2: {text}" for name, text in lines.items() if name != "ok.md"]


def test_the_scan_covers_the_studies_once_they_exist():
    studies = ROOT / "studies"
    scanned = product_files()
    assert ROOT / "README.md" in scanned and ROOT / "benchmarks" / "_common.py" in scanned
    if studies.is_dir():
        assert any(studies in path.parents for path in scanned if path.suffix == ".py")
