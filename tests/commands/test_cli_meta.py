"""The CLI's version comes from the package metadata."""

from __future__ import annotations

from importlib.metadata import version

import pytest

from hol2lfd_qt.cli import main


def test_version_is_the_package_metadata(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"hol2lfd {version('hol2lfd_qt')}"
