"""One relay helper (issue 21 item 7): the hand-written "drive a sub-generator and relay
its progress" loop (``except StopIteration as stop``) lives in ``progress.py`` only
(``drive`` and ``relay``); every other module calls them."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "hol2lfd_qt"


def relays(tree: ast.AST) -> list[int]:
    """Lines of ``except StopIteration as <name>`` handlers in ``tree``."""
    return [
        node.lineno
        for node in ast.walk(tree)
        if isinstance(node, ast.ExceptHandler)
        and isinstance(node.type, ast.Name)
        and node.type.id == "StopIteration"
        and node.name
    ]


def test_hand_written_relays_are_progress_drive_and_relay_only():
    found = {
        str(p.relative_to(SRC)): relays(ast.parse(p.read_text(encoding="utf-8")))
        for p in sorted(SRC.rglob("*.py"))
    }
    found = {k: v for k, v in found.items() if v}
    assert list(found) == ["progress.py"] and len(found["progress.py"]) == 2


def test_the_relay_check_can_fail():
    probe = "while True:\n    try:\n        ev = next(g)\n    except StopIteration as stop:\n        break\n"
    probe += "try:\n    next(g)\nexcept StopIteration:\n    pass\n"
    assert relays(ast.parse(probe)) == [4]
