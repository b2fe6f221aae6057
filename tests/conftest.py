"""Test-wide setup: headless Qt, and user folders pointed at temporary ones."""

from __future__ import annotations

import os
import tempfile

_TMP = tempfile.mkdtemp(prefix="hol2lfd-tests-")
os.environ["QT_QPA_PLATFORM"] = os.environ.get("QT_QPA_PLATFORM_TESTS", "offscreen")
os.environ["HOL2LFD_CACHE_DIR"] = os.path.join(_TMP, "cache")
os.environ["XDG_CACHE_HOME"] = os.path.join(_TMP, "xdg-cache")
os.environ["XDG_CONFIG_HOME"] = os.path.join(_TMP, "xdg-config")
os.environ["XDG_RUNTIME_DIR"] = os.path.join(_TMP, "xdg-runtime")
os.makedirs(os.environ["XDG_RUNTIME_DIR"], mode=0o700, exist_ok=True)
for _key in ("HOL2LFD_CACHE_DIR", "XDG_CACHE_HOME", "XDG_CONFIG_HOME"):
    os.makedirs(os.environ[_key], exist_ok=True)
os.environ.setdefault("MPLBACKEND", "Agg")
# GUI settings (QSettings INI): never the user's real file
os.environ["HOL2LFD_SETTINGS_FILE"] = os.path.join(_TMP, "settings.ini")
