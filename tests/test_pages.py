"""Results pages are what their renderers compute from their records: a hand edit of a page or of a block fails."""

from __future__ import annotations

import json

import pytest

from benchmarks import pages

RENDERER = '''
def render(records):
    mean = sum(records["errors"]) / len(records["errors"])
    return f"osc {mean:.3f} mm", "| episode | error |\\n|---|---|\\n" + "".join(
        f"| {k} | {e:.3f} |\\n" for k, e in enumerate(records["errors"])
    )
'''


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A repository's documents in a temporary folder: README.md quoting docs/results/demo.md."""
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
    assert "osc 2.500 mm (" in readme.read_text() and "[details](docs/results/demo.md)" in readme.read_text()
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
