"""The line-level half of the NRSH config reader: which keys NRSH 13 accepts, and how.

NRSH 13 (docs/nrsh_port.md part 2 §2) accepts a fixed list of numeric and string keys. A key is
accepted when it is a *substring* of one of them and is stored under the name as written
(``pitch : 5e-6`` makes an unused field ``pitch``); the *first* line of a key wins and later
ones are skipped; an empty numeric value is "not given" (the default applies) and an empty
string value is the empty string. Every other key -- the run options ``clip_min``,
``usagemode``, ``resize_fun``, ``targetres``, … included, and NRSH 6's ``recons_img_size``
-- gives NRSH's warning "<key> is not a valid field name" and is skipped.

The parser scans each line once (no regular expressions on user text, so no input makes it
slow); every number must be finite.
"""

from __future__ import annotations

import math
import warnings

from hol2lfd_qt.errors import ConfigError

#: NRSH 13's numeric config keys.
NUMERIC_KEYS = (
    "wlen",
    "pixel_pitch",
    "apod",
    "zero_pad",
    "perc_clip",
    "perc_value",
    "hist_stretch",
    "save_intensity",
    "save_as_mat",
    "save_as_image",
    "show",
    "bit_depth",
    "reffronorm",
    "ref_wave_rad",
    "dc_filter_size",
    "shift_yx_r",
    "shift_yx_g",
    "shift_yx_b",
    "segmentsnum",
    "segmentsres",
    "subsegmentsres",
    "spectrumscale",
)
#: NRSH 13's string config keys (values keep their case).
STRING_KEYS = ("method", "dc_filter_type", "img_flt", "hologramname", "format", "offaxisfilter")
#: Keys accepted although NRSH 13 takes them only as run options (the port's own writer
#: puts ``orthographic`` into configs it saves).
PORT_KEYS = ("orthographic",)
#: Methods of NRSH's print-hologram renderer (refused: nrsh_print.m does not parse).
PRINT_METHODS = ("rays",)

#: Most numbers in one list value.
MAX_LIST_ITEMS = 64


def is_number(token: str) -> bool:
    """Whether ``token`` is a decimal number ``[+-]digits[.digits][e[+-]digits]`` (one pass).

    Parameters
    ----------
    token : str
        Text without whitespace.

    Returns
    -------
    bool
        True for ``1``, ``-2.5``, ``.5``, ``3.``, ``6.4e-7``; False for ``inf``, ``nan``,
        ``1_000``, ``0x10``, ``1e``, ``.``, ``e5`` and anything else.
    """
    n = len(token)
    i = 1 if n and token[0] in "+-" else 0
    digits = 0
    while i < n and token[i].isdigit() and token[i].isascii():
        i, digits = i + 1, digits + 1
    if i < n and token[i] == ".":
        i += 1
        while i < n and token[i].isdigit() and token[i].isascii():
            i, digits = i + 1, digits + 1
    if digits == 0:
        return False
    if i < n and token[i] in "eE":
        i += 1
        if i < n and token[i] in "+-":
            i += 1
        start = i
        while i < n and token[i].isdigit() and token[i].isascii():
            i += 1
        if i == start:
            return False
    return i == n


def key_kind(key: str) -> str | None:
    """How NRSH 13 reads ``key``: "numeric", "string", or None (warned about, skipped).

    A key is accepted when it is a substring of a valid key (docs/nrsh_port.md part 2 §2 (a)); one that
    is a substring of a numeric key counts as numeric.

    Parameters
    ----------
    key : str
        Lower-cased key.

    Returns
    -------
    str or None
    """
    if not key:
        return None
    if key in PORT_KEYS:
        return "numeric"
    if any(key in k for k in NUMERIC_KEYS):
        return "numeric"
    if any(key in k for k in STRING_KEYS):
        return "string"
    return None


def invalid_key_message(key: str) -> str:
    """NRSH's warning for a key it does not accept.

    Parameters
    ----------
    key : str

    Returns
    -------
    str
    """
    valid = ", ".join(NUMERIC_KEYS + STRING_KEYS)
    return f"Warning in nrsh: {key[:80]} is not a valid field name. Valid field names are: {valid}"


def compact(text: str) -> str:
    """``text`` without any whitespace (NRSH removes all of it).

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    return "".join(text.split())


def parse_value(key: str, raw_value: str, *, path, line, kind: str = "numeric"):
    """An NRSH value as a tuple of numbers, a string, or None (an empty numeric value).

    Parameters
    ----------
    key : str
        The key (named in messages).
    raw_value : str
        The text after the first ``:``.
    path, line
        Where it came from (for messages).
    kind : str
        "numeric" or "string" (:func:`key_kind`): an empty value is None for a numeric key
        and "" for a string key.

    Returns
    -------
    tuple of float, str or None

    Raises
    ------
    ConfigError
        A space-separated or malformed list, too many numbers, a non-finite number.
    """
    tokens = raw_value.split()
    if len(tokens) > 1 and key != "method" and all(is_number(t) for t in tokens):
        raise ConfigError(
            f"'{raw_value.strip()[:80]}' looks like a space-separated list; NRSH lists are "
            "comma-separated (e.g. 640e-9, 532e-9, 473e-9)",
            path=path,
            field=key,
            line=line,
        )
    value = "".join(tokens)
    if value == "":
        return None if kind == "numeric" else ""
    items = value.strip("[]").split(",")
    numeric = [is_number(it) for it in items]
    if all(numeric):
        if len(items) > MAX_LIST_ITEMS:
            raise ConfigError(
                f"{len(items)} numbers; a list holds at most {MAX_LIST_ITEMS}",
                path=path,
                field=key,
                line=line,
            )
        nums = tuple(float(it) for it in items)
        if not all(math.isfinite(x) for x in nums):
            raise ConfigError(
                f"number out of range in '{value[:80]}'", path=path, field=key, line=line
            )
        return nums
    if len(items) > 1 and any(numeric):
        raise ConfigError(
            f"malformed number list '{raw_value.strip()[:80]}'", path=path, field=key, line=line
        )
    return value


def raw_values(text: str, path, *, max_line_chars: int) -> dict[str, tuple]:
    """key -> (parsed value, line number) of every accepted ``key : value`` line.

    The first line of a key wins (later ones warn and are skipped); a key NRSH 13 does not
    accept warns with NRSH's message and is skipped; ``method : RAYS`` is refused.

    Parameters
    ----------
    text : str
        The config's lines.
    path : Path or None
        Named in messages.
    max_line_chars : int
        Longest line accepted.

    Returns
    -------
    dict

    Raises
    ------
    ConfigError
        A line over the limit, without ``:``, with an empty key, a bad value, or the print
        method ``RAYS``.
    """
    raw: dict[str, tuple] = {}
    where = path or "<config>"
    for lineno, line in enumerate(text.splitlines(), start=1):
        if len(line) > max_line_chars:
            raise ConfigError(
                f"line of {len(line)} characters; the limit is {max_line_chars}",
                path=path,
                line=lineno,
            )
        flat = compact(line)
        if not flat or flat.startswith("#"):
            continue
        if ":" not in flat:
            raise ConfigError(
                f"line is not 'key : value': {line.strip()[:80]!r}", path=path, line=lineno
            )
        key = flat.split(":", 1)[0].lower()
        if not key:
            raise ConfigError("a line without a key before ':'", path=path, line=lineno)
        kind = key_kind(key)
        if kind is None:
            warnings.warn(
                f"{where}:{lineno}: unknown key '{key[:80]}' ignored ({invalid_key_message(key)})",
                UserWarning,
                stacklevel=3,
            )
            continue
        if key in raw:
            warnings.warn(
                f"{where}:{lineno}: key '{key[:80]}' given again; the first value (line "
                f"{raw[key][1]}) is kept, as NRSH does",
                UserWarning,
                stacklevel=3,
            )
            continue
        value = parse_value(key, line.split(":", 1)[1], path=path, line=lineno, kind=kind)
        check_method(key, value, path=path, line=lineno)
        raw[key] = (value, lineno)
    return raw


def check_method(key: str, value, *, path, line=None) -> None:
    """Refuse ``method : RAYS`` (NRSH's print-hologram renderer).

    Parameters
    ----------
    key : str
    value : tuple, str or None
        The parsed value.
    path, line
        Where it came from (for the message).

    Raises
    ------
    ConfigError
        The print method.
    """
    if key == "method" and isinstance(value, str) and value.lower() in PRINT_METHODS:
        raise ConfigError(
            f"method '{value}' is NRSH's print-hologram renderer (nrsh_print.m), which does "
            "not run in NRSH 13 (it does not parse); print holograms are not supported",
            path=path,
            field="method",
            line=line,
        )


def typed_value(key: str, value, *, path=None, kind: str = "numeric"):
    """A typed override (bool, number, list of numbers or a word) as the parser's raw value.

    The same conversion as a ``key : value`` line of it: a bool is 1 or 0, a number or a
    list a tuple of floats (at most :data:`MAX_LIST_ITEMS`, all finite), an empty list
    "not given" (None; "" for a string key), a word the text rules of :func:`parse_value`.

    Parameters
    ----------
    key : str
        The key (named in messages).
    value : bool, int, float, list of numbers or str
    path : Path or None
        Named in messages.
    kind : str
        "numeric" or "string" (:func:`key_kind`).

    Returns
    -------
    tuple of float, str or None

    Raises
    ------
    ConfigError
        Too many numbers, a number out of range, or what :func:`parse_value` refuses.
    """
    if isinstance(value, bool):
        return (1.0 if value else 0.0,)
    if isinstance(value, int | float):
        value = [value]
    if not isinstance(value, list | tuple):
        return parse_value(key, str(value), path=path, line=None, kind=kind)
    if not value:
        return None if kind == "numeric" else ""
    if len(value) > MAX_LIST_ITEMS:
        raise ConfigError(
            f"{len(value)} numbers; a list holds at most {MAX_LIST_ITEMS}", path=path, field=key
        )
    try:
        nums = tuple(float(x) for x in value)
    except OverflowError:
        nums = (math.inf,)
    if not all(math.isfinite(x) for x in nums):
        text = ",".join(repr(x) for x in value)
        raise ConfigError(f"number out of range in '{text[:80]}'", path=path, field=key)
    return nums


def override_values(values: dict, *, path=None) -> dict:
    """key -> raw value of typed overrides, by the line rules of :func:`raw_values`.

    Keys are case-insensitive; a key NRSH 13 does not accept warns with NRSH's message and
    is skipped, the first of two spellings of one key wins (warned), ``method : RAYS`` is
    refused; each value is converted by :func:`typed_value`.

    Parameters
    ----------
    values : dict
        Keys and typed values (in the order given).
    path : Path or None
        The config they override (named in messages).

    Returns
    -------
    dict

    Raises
    ------
    ConfigError
        A bad value or the print method.

    Warns
    -----
    UserWarning
        An unknown key, or one given twice.
    """
    raw: dict = {}
    where = path or "<config>"
    for k, v in values.items():
        key = compact(str(k)).lower()
        kind = key_kind(key)
        if kind is None:
            warnings.warn(
                f"{where}: unknown key '{key[:80]}' ignored ({invalid_key_message(key)})",
                UserWarning,
                stacklevel=3,
            )
            continue
        if key in raw:
            warnings.warn(
                f"{where}: key '{key[:80]}' given again; the first value is kept, as NRSH does",
                UserWarning,
                stacklevel=3,
            )
            continue
        value = typed_value(key, v, path=path, kind=kind)
        check_method(key, value, path=path)
        raw[key] = value
    return raw
