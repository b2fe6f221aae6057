"""Byte-level damage of a valid file, for the file fuzzers (one module the fuzz tests
import; no test module imports another's)."""

from __future__ import annotations

from hypothesis import strategies as st


@st.composite
def mutation(draw, n: int, header: int = 400):
    """A list of edits of a file of ``n`` bytes: a cut, or 1–4 flipped bytes or written
    int32 values (those, and header flips, within the first ``header`` bytes)."""
    kind = draw(st.sampled_from(["flip", "int32", "cut", "header-flip"]))
    if kind == "cut":
        return [("cut", draw(st.integers(0, n - 1)))]
    edits = []
    for _ in range(draw(st.integers(1, 4))):
        hi = min(n - 4, header) if kind in ("int32", "header-flip") else n - 4
        at = draw(st.integers(0, hi))
        if kind == "int32":
            v = draw(st.sampled_from([0, -1, 1, 2**31 - 1, -(2**31), 1_999_999, 65535]))
            edits.append(("int32", at, v))
        else:
            edits.append(("byte", at, draw(st.integers(0, 255))))
    return edits


def apply(data: bytes, edits) -> bytes:
    """``data`` with the edits of :func:`mutation` made."""
    b = bytearray(data)
    for e in edits:
        if e[0] == "cut":
            del b[e[1] :]
        elif e[0] == "int32":
            b[e[1] : e[1] + 4] = int(e[2]).to_bytes(4, "little", signed=True)
        else:
            b[e[1]] = e[2]
    return bytes(b)
