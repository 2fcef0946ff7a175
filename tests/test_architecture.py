"""The layers one way down (pyproject.toml's [tool.importlinter]) and ruff's rules, as CI checks them."""
from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ["plc", "rig", "networks", "drive_sim", "job", "hmi", "life", "discovery", "camdrum"]


def _tool(name: str) -> str:
    """The console script beside this interpreter (the venv's), else on PATH; skip if neither."""
    here = Path(sys.executable).parent / name
    if here.exists():
        return str(here)
    found = shutil.which(name)
    if found is None:
        pytest.skip(f"{name} is not installed (pip install '.[test]' installs it)")
    return found


def test_the_import_contracts_are_kept():
    done = subprocess.run([_tool("lint-imports"), "--no-cache"], cwd=REPO, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    assert "0 broken" in done.stdout, done.stdout[-4000:]


def test_the_contracts_cover_every_package_and_plc_imports_nothing_of_the_project():
    config = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]
    assert sorted(config["root_packages"]) == sorted(PACKAGES)
    found = sorted(p for p in PACKAGES if (REPO / p / "__init__.py").exists())
    assert found == sorted(PACKAGES), "a top-level package was added or removed: update the contracts"
    by_type = {}
    for c in config["contracts"]:
        by_type.setdefault(c["type"], []).append(c)
    layered = {name.strip() for layer in by_type["layers"][0]["layers"] for name in layer.split("|")}
    assert layered == set(PACKAGES)
    forbidden = by_type["forbidden"][0]
    assert forbidden["source_modules"] == ["plc"] and set(forbidden["forbidden_modules"]) == set(PACKAGES) - {"plc"}
    assert [sorted(c["modules"]) for c in by_type["independence"]] == [["drive_sim", "networks"],
                                                                       ["discovery", "hmi", "life"]]


def test_ruff_finds_nothing():
    done = subprocess.run([_tool("ruff"), "check", "--no-cache", "."], cwd=REPO, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
