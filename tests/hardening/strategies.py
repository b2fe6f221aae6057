"""Hypothesis strategies shared by the hardening tests: documents mutated at any depth
(a value replaced by a random one or by the same content as another type, a key deleted or
added, a value wrapped in a list), text edited at the character level.

``retype`` is what reaches "nested values of the wrong type" directly: ``{"a": 1}`` becomes
``[1]``, ``"{'a': 1}"`` or ``{"a": [1]}`` wherever it sits in the document.
"""

from __future__ import annotations

import copy

from hypothesis import strategies as st

_KEYS = sorted(
    {
        *("name", "preset", "data_dir", "real", "imag", "dataset", "config", "sweep"),
        *("quilt", "output", "colour", "device", "format", "description", "version"),
        *("distance_m", "h_range_deg", "v_range_deg", "cols", "rows", "aperture_deg"),
        *("view", "engine", "grid", "skip_out_of_bounds", "float64_phase", "file"),
        *("width", "height", "fit", "views", "npy", "wlen", "pixel_pitch", "method"),
        *("zero_pad", "apod", "perc_clip", "perc_value", "bit_depth", "reffronorm"),
        *("synthetic", "size", "seed", "channels", "sha256", "url", "jobs", "job"),
    }
)
_WORDS = st.sampled_from(
    [
        *("8x", "inf", "-inf", "nan", "", " ", "asm", "fresnel", "rgb", "R", "png", "jpg"),
        *("letterbox", "crop", "perspective", "fast", "auto", "go", "portrait", "demo"),
        *("../x", "/", ".hidden", "a/b", "x" * 300, "é", "\x00", "\u202e", "nul\x00l"),
        *("batch-report.json", "hol2lfd-manifest.json", "x.txt", "missing.toml"),
    ]
)
_SCALARS = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, 1, -1, 2, 3, 8, 16, 255, 256, 4096, 16385, 2**31, 2**63, 10**400]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 89.0, 90.0, 0.0017, 6e-7, 4e-7]),
    st.text(max_size=20),
    _WORDS,
)
_VALUES = st.recursive(
    _SCALARS,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.sampled_from(_KEYS) | st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)


def _paths(d, prefix=()):
    """Every (path, container) in a nested dict/list document."""
    out = [prefix]
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
    for k, v in items:
        out.extend(_paths(v, (*prefix, k)))
    return out


def _get(d, path):
    for k in path:
        d = d[k]
    return d


@st.composite
def mutated(draw, base: dict):
    """``base`` with 1-4 random edits: a value replaced, a key deleted or added."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(doc)
        path = draw(st.sampled_from(paths))
        op = draw(st.sampled_from(["replace", "delete", "add", "wrap", "retype"]))
        if not path:
            op = "add"
        if op == "add":
            target = _get(doc, path)
            if isinstance(target, dict):
                target[draw(st.sampled_from(_KEYS) | st.text(max_size=8))] = draw(_VALUES)
            elif isinstance(target, list):
                target.append(draw(_VALUES))
            continue
        parent, key = _get(doc, path[:-1]), path[-1]
        if op == "delete":
            del parent[key]
        elif op == "wrap":
            parent[key] = [parent[key]]
        elif op == "retype":
            parent[key] = draw(retyped(parent[key]))
        else:
            parent[key] = draw(_VALUES)
    return doc


@st.composite
def edited_text(draw, text: str):
    """``text`` with 1-4 character-level edits (insert, delete, replace a span)."""
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 12)))
        piece = draw(st.text(max_size=8) | st.sampled_from(list("[]{}=\"':,#\n\\") + ["inf"]))
        text = text[:i] + piece + text[j:]
    return text


def _toml_ready(v):
    """TOML has no null, and keys must be strings: drop the Nones."""
    if isinstance(v, dict):
        return {str(k): _toml_ready(x) for k, x in v.items() if x is not None}
    if isinstance(v, list):
        return [_toml_ready(x) for x in v if x is not None]
    return v


@st.composite
def retyped(draw, v):
    """``v``'s content as another JSON type (a table as a list or a string, a list as a
    table or its first item, a number as a string or a list, anything as null)."""
    if isinstance(v, dict):
        options = [list(v.values()), str(v), len(v), True]
    elif isinstance(v, list):
        options = [{str(i): x for i, x in enumerate(v)}, str(v), v[0] if v else 0, len(v)]
    elif isinstance(v, bool):
        options = [int(v), str(v).lower(), [v], {"value": v}]
    elif isinstance(v, int | float):
        options = [str(v), [v], {"value": v}, bool(v)]
    elif isinstance(v, str):
        options = [[v], {v[:8]: v}, len(v), v == ""]
    else:
        options = ["", 0, [], {}]
    return draw(st.sampled_from([*options, None]))


#: Public names for the tests.
KEYS, WORDS, SCALARS, VALUES = _KEYS, _WORDS, _SCALARS, _VALUES
toml_ready = _toml_ready
