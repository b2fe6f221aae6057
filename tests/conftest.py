"""Test-wide setup: headless Qt, and user folders pointed at temporary ones.

The environment is changed by one session fixture (through :class:`pytest.MonkeyPatch`,
so it is restored when the run ends), not at import: a test never reads or writes the
person's cache, configuration or GUI settings, and subprocesses inherit the same folders.
"""

from __future__ import annotations

import os

import pytest


@pytest.fixture(autouse=True, scope="session")
def user_folders(tmp_path_factory):
    """The folders a run of hol2lfd uses, all under one temporary folder.

    Returns
    -------
    Path
        The folder (``cache``, ``xdg-cache``, ``xdg-config``, ``xdg-runtime`` and the
        GUI's ``settings.ini`` are inside it).
    """
    tmp = tmp_path_factory.mktemp("user")
    folders = {
        "HOL2LFD_CACHE_DIR": tmp / "cache",
        "XDG_CACHE_HOME": tmp / "xdg-cache",
        "XDG_CONFIG_HOME": tmp / "xdg-config",
        "XDG_RUNTIME_DIR": tmp / "xdg-runtime",
    }
    for key, folder in folders.items():
        folder.mkdir(mode=0o700 if key == "XDG_RUNTIME_DIR" else 0o777)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("QT_QPA_PLATFORM", os.environ.get("QT_QPA_PLATFORM_TESTS", "offscreen"))
        for key, folder in folders.items():
            mp.setenv(key, str(folder))
        mp.setenv("MPLBACKEND", os.environ.get("MPLBACKEND", "Agg"))
        mp.setenv("HOL2LFD_SETTINGS_FILE", str(tmp / "settings.ini"))  # never the user's
        yield tmp
