"""Persistent settings (QSettings), kept in one place.

The settings live in an INI file. Its path is ``$HOL2LFD_SETTINGS_FILE`` when set (tests
point it at a temporary folder, so they never touch the user's settings), else the
platform's per-user location for organisation ``hol2lfd_qt``, application ``hol2lfd``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from PySide6.QtCore import QSettings, QStandardPaths

ENV_VAR = "HOL2LFD_SETTINGS_FILE"
MAX_RECENT = 8


def settings_path() -> Path:
    """The INI file the settings are read from and written to."""
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env)
    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppConfigLocation)
    if not base:
        base = str(Path.home() / ".config" / "hol2lfd_qt")
    return Path(base) / "hol2lfd.ini"


def _text(value) -> str:
    """A remembered choice as text ('' for none, or for a value of another type that a
    hand-edited settings file holds)."""
    return value if isinstance(value, str) else ""


class Settings:
    """Typed access to the QSettings the window uses.

    Values are stored as JSON strings so that lists and numbers survive the INI format's
    string-only storage unchanged.
    """

    def __init__(self, path: str | Path | None = None):
        self.path = Path(path) if path is not None else settings_path()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.qsettings = QSettings(str(self.path), QSettings.Format.IniFormat)

    # -- generic ------------------------------------------------------------------------
    def get(self, key: str, default=None):
        raw = self.qsettings.value(key)
        if raw is None:
            return default
        try:
            return json.loads(raw)
        except (TypeError, ValueError):
            return default

    def set(self, key: str, value) -> None:
        self.qsettings.setValue(key, json.dumps(value))

    def sync(self) -> None:
        self.qsettings.sync()

    # -- recent files -------------------------------------------------------------------
    def recent_pairs(self) -> list[dict]:
        """Recently loaded inputs, newest first: dicts with ``real``, ``imag`` ('' for one
        hologram file), ``config``, ``variable`` and ``family`` ('' = the file's own; an
        entry saved before they were remembered gets '')."""
        items = self.get("input/recent", [])
        keep = [d for d in items if isinstance(d, dict) and d.get("real") and "imag" in d]
        return [
            {**d, "variable": _text(d.get("variable")), "family": _text(d.get("family"))}
            for d in keep
        ]

    def add_recent_pair(self, real, imag, config=None, *, variable="", family="") -> None:
        entry = {
            "real": str(real),
            "imag": str(imag or ""),
            "config": str(config) if config else "",
            "variable": str(variable or ""),
            "family": str(family or ""),
        }
        items = [
            d
            for d in self.recent_pairs()
            if (d["real"], d["imag"]) != (entry["real"], entry["imag"])
        ]
        self.set("input/recent", [entry, *items][:MAX_RECENT])

    # -- window geometry ----------------------------------------------------------------
    def save_geometry(self, data: bytes) -> None:
        self.qsettings.setValue("window/geometry", data)

    def geometry(self):
        return self.qsettings.value("window/geometry")
