"""The numpydoc Examples of the core packages run: every ``>>>`` line in optics/, quilt/,
sht/, io/, app/ and progress.py is executed and its output compared (doctest)."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

PACKAGES = ("optics", "quilt", "sht", "io", "app")


def _modules() -> list[str]:
    names = ["hol2lfd_qt.progress"]
    for pkg in PACKAGES:
        mod = importlib.import_module(f"hol2lfd_qt.{pkg}")
        names.append(mod.__name__)
        names += [m.name for m in pkgutil.walk_packages(mod.__path__, mod.__name__ + ".")]
    return sorted(names)


def _with_examples() -> list[str]:
    finder = doctest.DocTestFinder(exclude_empty=True)
    return [
        name
        for name in _modules()
        if any(t.examples for t in finder.find(importlib.import_module(name)))
    ]


def test_the_core_packages_have_examples_to_run():
    # the numpydoc Examples exist (a finder that found none would pass anything)
    assert len(_with_examples()) >= 10


@pytest.mark.parametrize("name", _with_examples())
def test_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(
        module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, report=False
    )
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
