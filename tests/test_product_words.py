"""The product speaks of the user's world: no page, script or docstring quotes the team's tracker.

A user has no issue 19 and no "item 5": a figure is said in the robot's and the task's terms
("half of time_optimal's gap with friction, +18.1 %"), not as an item of an issue. The errata's
items (docs/errata.md, which the user has) may be cited: "errata item 3".

Nor has a user the targets the team set itself ("target 30 ms: missed", "target (us)", "Targets:",
"(ok)"): a timing is said beside the anchor measured in the same run (MuJoCo's bare calls,
Reacher-v5, toppra), as a ratio to it. The robot's own targets stay: the point the tool is to
reach ("the current target drawn"), SAC's entropy target, a variable named target.
"""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# What the user reads: the README, the docs, the scripts that write the pages, the package, the studies.
FOLDERS = ("benchmarks", "puma_gym", "studies")
TEXT_SUFFIXES = {".py", ".md", ".txt", ".xml", ".json", ".toml", ".cfg", ".yaml", ".yml", ".sh"}
LARGEST = 2_000_000  # bytes: larger files are data (the banks), not words
TEAM_WORDS = re.compile(
    r"\b[Ii]tem( [0-9]+)?('s)? target"  # "item 5's target", "it meets the item's target"
    r"|\b[Ii]ssues? #?[0-9]+"  # "Issue 19", "issue #3"
    r"|\bthe issue('s)?\s"  # "the investigation"
    r"|\b\w+(-\w+)+ issue\b"  # "the one-step issue", "(outside-clients issue)"
    r"|(?<![Ee]rrata )\b[Ii]tem [0-9]"  # "item 5", but "errata item 3" is the user's errata page
    # A target set for the team, as a budget or a verdict:
    r"|\bTargets?:"  # "Targets: warm <= 30 ms", "Target: PumaCircle-v0 steps at least 1.25x"
    r"|\b[Tt]argets?\s*(?:[<>]=?|\+?[0-9])"  # "target 30 ms", "(target >= 0.85", "target +18.1 %"
    r"|\b[Tt]argets?\b[^.|()]{0,12}\((?:us|ms|s)\)"  # a column: "target (us)", "target, one (us)"
    r"|\b[Tt]argets?\b[^.|]{0,40}[<>]="  # "Target for time_optimal on the default goal: <= 3 %"
    r"|\b[Tt]argets?:\s*(?:within|at most|at least|under)\b"  # "the target: within 0.1 %"
    r"|\b[A-Z_]*TARGETS?(?:_(?:US|MS|S))?\s*="  # a budget constant: "TARGET_MS = 20.0", "GAP_TARGET = 0.03"
    r"|\((?:ok|met|missed)[:)]"  # a verdict: "10 (ok)", "(missed: 2159.9 ms)"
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
        "e2.md": "A model-based controller, it meets the item's target, as the learned residual does.",
        "f.md": "Headline: a frame takes 382.3 ms in fast mode (target 20 ms), 3308.7 ms pretty",
        "g.md": "| quantity | Puma (us) | target (us) | MuJoCo mj_forward + read (us) |",
        "h.md": "| local, 2 workers | 48 | 3.54 | 1.63x of 1 worker (target >= 1.8: missed) |",
        "i.py": '"""Targets: predict at most 30 us per call on one observation."""',
        "j.md": "Target for time_optimal on the default goal: <= 3 % (ok).",
        "k.md": "the duration from the same problem solved to 1e-8 (the target: within 0.1 %)",
        "l.py": "TARGET_MS = 20.0",
        "m.py": "WARM_TARGET, COLD_TARGET, ACCURACY_TARGET = 0.030, 0.3, 1e-3  # s, s, relative",
        "n.md": "| joint_pd | 11.2 | 0.63 | 30 (ok) |",
        "o.md": "| policy | one observation (us) | batch of 256 | target, one (us) |",
        "p.md": "Targets: warm <= 30 ms (missed: 2159.9 ms), cold <= 0.3 s",
        "ok.md": "The deceleration mirrors the acceleration (errata item 3); 3 seeds, 1.34x Reacher-v5.",
        # The robot's own targets: the point the tool is to reach, SAC's entropy target, a variable.
        "ok_site.md": "frame = env.render()  # (480, 480, 3) with the reference path and the current target drawn",
        "ok_circle.md": "(at beta = pi/2 the target is at the top, (0.6, 0.55)); the blend decelerates",
        "ok_marker.py": '"""The frame, with the reference path (blue) and the current target (green)."""',
        "ok_entropy.md": "The entropy target of -3.2 (`puma_gym.rl.plan_training`) was chosen on seed 0",
        "ok_sb3.py": 'else "SB3\'s default entropy target, -1"',
        "ok_code.py": "    target: float,",
        "ok_constant.py": "TARGET_ENTROPY = -3.2",
        "ok_render.py": "_PATH_Y, _TARGET_Y = -0.05, -0.06",
        "ok_goal.md": "a minimum-time goal: below half of time_optimal's gap, +18.1 % [+17.4, +18.7]",
    }
    for name, text in lines.items():
        (tmp_path / name).write_text(f"first line\n{text}\n")
    found = team_words(sorted(tmp_path.iterdir()), tmp_path)
    assert found == [f"{name}:2: {text}" for name, text in sorted(lines.items()) if not name.startswith("ok")]


def test_the_scan_covers_the_studies_once_they_exist():
    studies = ROOT / "studies"
    scanned = product_files()
    assert ROOT / "README.md" in scanned and ROOT / "benchmarks" / "_common.py" in scanned
    if studies.is_dir():
        assert any(studies in path.parents for path in scanned if path.suffix == ".py")
