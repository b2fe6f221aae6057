"""The wall between compute and GUI: core packages never import Qt."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import hol2lfd_qt

QT_ALLOWED = ("hol2lfd_qt.gui", "hol2lfd_qt.lgp.window", "hol2lfd_qt.commands.gui")


def _core_modules() -> list[str]:
    names = []
    for mod in pkgutil.walk_packages(hol2lfd_qt.__path__, "hol2lfd_qt."):
        if not mod.name.startswith(QT_ALLOWED):
            names.append(mod.name)
    return names


def test_core_packages_do_not_import_qt():
    mods = _core_modules()
    assert "hol2lfd_qt.io.exr" in mods
    code = (
        "import importlib, sys\n"
        f"for m in {mods!r}:\n"
        "    importlib.import_module(m)\n"
        "bad = sorted(k for k in sys.modules if k.startswith(('PySide6', 'shiboken6')))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"Qt imported by core modules: {out.stdout}"


def test_cli_help_is_fast_to_import():
    # --help must not pull in the heavy numerics or Qt
    code = (
        "import sys\n"
        "from hol2lfd_qt import cli\n"
        "cli.build_parser()\n"
        "heavy = [m for m in ('scipy', 'pyshtools', 'PySide6', 'dask', 'pynng') if m in sys.modules]\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
