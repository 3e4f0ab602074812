"""Results pages are what their renderers compute from their records: a hand edit of a page or of a block fails."""

from __future__ import annotations

import json
import re

import pytest

from benchmarks import pages

RENDERER = """
def render(records):
    mean = sum(records["errors"]) / len(records["errors"])
    return f"osc {mean:.3f} mm", "| episode | error |\\n|---|---|\\n" + "".join(
        f"| {k} | {e:.3f} |\\n" for k, e in enumerate(records["errors"])
    )
"""


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A repository's documents in a temporary folder: a README quoting the results page "demo"."""
    (tmp_path / "docs" / "results").mkdir(parents=True)
    (tmp_path / "README.md").write_text("- Demo: <!-- results:demo --><!-- /results:demo -->\n")
    (tmp_path / "demo_renderer.py").write_text(RENDERER)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def _write(tree):
    return pages.write_page("demo", "A demo page", {"errors": [1.0, 2.0, 4.5]}, "demo_renderer:render", root=tree)


def test_a_page_is_its_records_rendered_and_its_block_quotes_its_headline(tree):
    page = _write(tree)
    text = page.read_text()
    assert "Headline: osc 2.500 mm" in text and "| 2 | 4.500 |" in text
    assert text.splitlines()[2].startswith("Measured ") and "cores" in text and "Python" in text
    assert "mujoco" in text and "numpy" in text
    readme = tree / "README.md"
    link = "/".join(("docs", "results", "demo.md"))  # relative to the temporary README
    assert "osc 2.500 mm (" in readme.read_text() and f"[details]({link})" in readme.read_text()
    assert pages.page_problems(page, [readme]) == []


def test_a_hand_edit_of_a_page_fails(tree):
    page = _write(tree)
    page.write_text(page.read_text().replace("osc 2.500 mm", "osc 9.999 mm"))
    assert pages.page_problems(page) == ["demo.md: differs from what its records render"]


def test_a_hand_edit_of_a_block_fails(tree):
    page = _write(tree)
    readme = tree / "README.md"
    readme.write_text(readme.read_text().replace("osc 2.500 mm", "osc 1.000 mm"))
    assert pages.page_problems(page, [readme]) == ["README.md: its results:demo block differs from demo.md's headline"]


def test_an_edit_of_the_records_and_the_page_together_is_what_the_records_now_say(tree):
    # The records are the data: a changed record changes the page the test recomputes.
    page = _write(tree)
    document = json.loads(page.with_suffix(".json").read_text())
    document["records"]["errors"][0] = 2.0
    page.with_suffix(".json").write_text(json.dumps(document))
    assert pages.page_problems(page) == ["demo.md: differs from what its records render"]
    assert "osc 2.833 mm" in pages.render_page(document)[0]


def test_records_are_strict_json(tree):
    with pytest.raises(ValueError, match="non-finite"):
        pages.write_page("demo", "A demo page", {"errors": [float("nan")]}, "demo_renderer:render", root=tree)
    assert not (tree / "docs" / "results" / "demo.json").exists()


def test_a_page_without_records_is_reported(tmp_path):
    page = tmp_path / "lonely.md"
    page.write_text("## A page\n")
    assert pages.page_problems(page) == ["lonely.md: no records file lonely.json beside it"]


QUOTING = pages.documents()


def results_pages() -> list:
    """docs/results/*.md, and the studies' pages that have records beside them."""
    studies = sorted((pages.ROOT / "studies").glob("**/*.md"))
    return sorted(pages.RESULTS_DIR.glob("*.md")) + [p for p in studies if p.with_suffix(".json").is_file()]


RECORDED = [page for page in results_pages() if page.with_suffix(".json").is_file()]


@pytest.mark.parametrize("page", RECORDED, ids=lambda page: page.stem)
def test_every_page_is_what_its_records_render_and_every_block_quotes_it(page):
    problems = pages.page_problems(page, QUOTING)
    assert problems == [], (
        f"{problems}: python -m benchmarks.pages {page.stem} renders it again from its records (after a "
        "renderer's wording changed); its script measures it again"
    )


def test_every_page_has_its_records():
    assert [page.stem for page in results_pages() if page not in RECORDED] == []


def test_every_block_quotes_a_page_and_the_readme_and_docs_quote_several():
    # A block may wait empty for its page's first run (write_page fills the blocks that exist).
    names = {p.stem for p in results_pages()}
    quoted = [(d, n) for d in QUOTING for n in re.findall(r"<!-- results:(\w+) -->", d.read_text())]
    waiting = {(d.name, n) for d, n in quoted if pages.block_pattern(n).search(d.read_text()).group(2) == ""}
    assert {(d.name, n) for d, n in quoted if n not in names} <= waiting
    readme = [n for d, n in quoted if d == pages.README]
    assert readme and len(quoted) > len(readme)  # the docs pages quote figures too


def test_a_hand_edit_of_a_recorded_page_of_the_repository_fails(tmp_path):
    # A copy of a real page and its records: as written it is their render; a figure typed over is not.
    page = tmp_path / "robot.md"
    for suffix in (".md", ".json"):
        (tmp_path / f"robot{suffix}").write_text((pages.RESULTS_DIR / f"robot{suffix}").read_text())
    assert pages.page_problems(page) == []
    text = page.read_text()
    figure = re.search(r"\| gravity \| ([0-9.]+) \|", text).group(1)
    page.write_text(text.replace(f"| gravity | {figure} |", f"| gravity | {float(figure) / 2:.2f} |"))
    assert pages.page_problems(page) == ["robot.md: differs from what its records render"]
    # And a README quoting it, edited: its block no longer quotes the headline the records give.
    readme = tmp_path / "README.md"
    document = json.loads(page.with_suffix(".json").read_text())
    headline = pages.render_page(document)[1]
    line = pages.block_line("robot", headline, document["measured"]["date"], readme, tmp_path)
    readme.write_text(f"- <!-- results:robot -->{line}<!-- /results:robot -->\n")
    page.write_text(pages.render_page(document)[0])
    assert pages.page_problems(page, [readme]) == []
    readme.write_text(readme.read_text().replace("gravity ", "gravity 1"))
    assert pages.page_problems(page, [readme]) == [
        "README.md: its results:robot block differs from robot.md's headline"
    ]
