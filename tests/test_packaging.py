"""The package builds as a wheel without deprecation warnings and ships its licence and data."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BUILD = """
import sys
from setuptools import build_meta
print(build_meta.build_wheel(sys.argv[1]))
"""


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    pytest.importorskip("setuptools")
    # Built from a copy of what the sdist holds, so the checkout gets no build/ or egg-info.
    source = tmp_path_factory.mktemp("source")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    shutil.copytree(ROOT / "puma_gym", source / "puma_gym", ignore=shutil.ignore_patterns("__pycache__"))
    out = tmp_path_factory.mktemp("wheel")
    result = subprocess.run(
        [sys.executable, "-c", BUILD, str(out)], cwd=source, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr[-2000:]
    return out / result.stdout.strip().splitlines()[-1], result.stdout + result.stderr


def test_the_wheel_builds_without_deprecation_warnings(wheel):
    _, log = wheel
    assert "Deprecat" not in log, log[-3000:]


def test_the_wheel_carries_the_spdx_licence_the_models_and_the_bundled_agent(wheel):
    path, _ = wheel
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
        metadata = archive.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: MIT" in metadata
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert "puma_gym/models/puma560_planar.xml" in names and "puma_gym/models/scene.xml" in names
    assert any(n.startswith("puma_gym/rl/pretrained/") and n.endswith(".zip") for n in names)
    assert "puma_gym/evaluate/scorecard.schema.json" in names  # evaluate validates every scorecard against it
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
