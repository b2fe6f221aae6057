"""The layer contracts of pyproject.toml ([tool.importlinter]), checked by import-linter.

The real tree must keep every contract, and each contract must be able to fail: a copy of
the package with one test-only probe module that breaks it is reported as broken.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")

pytestmark = pytest.mark.skipif(not LINT.exists(), reason="import-linter is not installed")


def _config(dest: Path) -> Path:
    """pyproject.toml's import-linter tables alone, written to ``dest``."""
    table = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    lines = ["[tool.importlinter]"]
    for key, value in table.items():
        if key != "contracts":
            lines.append(f"{key} = {_toml(value)}")
    for contract in table["contracts"]:
        lines.append("\n[[tool.importlinter.contracts]]")
        lines += [f"{k} = {_toml(v)}" for k, v in contract.items()]
    dest.write_text("\n".join(lines) + "\n")
    return dest


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, int):
        return str(value)
    return '"' + str(value).replace("\\", "\\\\").replace('"', '\\"') + '"'


def _lint(src: Path, config: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(src))
    return subprocess.run(
        [str(LINT), str(config), "--no-cache"],
        capture_output=True,
        text=True,
        env=env,
        cwd=config.parent,
        timeout=300,
    )


def test_the_tree_keeps_every_contract(tmp_path):
    out = _lint(ROOT / "src", _config(tmp_path / "pyproject.toml"))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "broken" not in out.stdout.lower().replace("0 broken", "")


PROBES = {
    # contract id: (probe module path inside the package, its source, text of the break)
    "layers": ("io/_layer_probe.py", "import hol2lfd_qt.gui\n", "hol2lfd_qt.io is not allowed"),
    "qt-wall": ("optics/_qt_probe.py", "import PySide6.QtCore\n", "hol2lfd_qt.optics._qt_probe"),
    "acyclic": ("quilt/_cycle_a.py", "from hol2lfd_qt.quilt import _cycle_b\n", "_cycle_"),
    # a route reaching past app/ into a compute package
    "front-door": (
        "commands/_front_probe.py",
        "from hol2lfd_qt.optics import sweep\n",
        "hol2lfd_qt.commands._front_probe -> hol2lfd_qt.optics.sweep",
    ),
}


@pytest.mark.parametrize("contract", sorted(PROBES))
def test_a_probe_module_breaks_its_contract(tmp_path, contract):
    src = tmp_path / "src"
    shutil.copytree(
        ROOT / "src" / "hol2lfd_qt",
        src / "hol2lfd_qt",
        ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "data"),
    )
    rel, code, needle = PROBES[contract]
    (src / "hol2lfd_qt" / rel).write_text(code)
    if contract == "acyclic":
        (src / "hol2lfd_qt" / "quilt" / "_cycle_b.py").write_text(
            "from hol2lfd_qt.quilt import _cycle_a\n"
        )
    out = _lint(src, _config(tmp_path / "pyproject.toml"))
    assert out.returncode != 0, out.stdout
    table = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    name = next(c["name"] for c in table["contracts"] if c["id"] == contract)
    assert f"{name} BROKEN" in out.stdout
    assert needle in out.stdout
