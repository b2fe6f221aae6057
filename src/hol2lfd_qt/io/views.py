"""views.json: the sweep folder's index, validated in one place, with each file's sha256.

A sweep folder holds NRSH-named view PNGs (optionally ``.npy`` float images) and
``views.json`` (docs/nrsh_port.md, "The sweep")::

    {"format": 1, "hologram": {...}, "config": "...", "view": "perspective",
     "engine": "fast", "cols": 8, "rows": 6, "distance_m": 0.0017, "aperture_deg": 6,
     "clip": [lo, hi], "skipped": [...],
     "views": [{"index": 0, "file": "….png", "npy": null, "h_angle_deg": -20,
                "v_angle_deg": 0, "window": [r0, r1, c0, c1] or null,
                "sha256": "<hex of the PNG>", "npy_sha256": "<hex>" or null}, ...]}

:func:`validate_views` checks types, finiteness and ranges and raises
:class:`ViewsFileError` naming the file and the field; :func:`read_views` also refuses a
folder whose files are missing or do not match their recorded sha256 (a re-run
interrupted half-way, files edited by hand). :func:`write_views` records the hashes.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path

from hol2lfd_qt.errors import ConfigError, FileRefusedError
from hol2lfd_qt.io.atomic import write_text
from hol2lfd_qt.io.readfile import read_limited, require_regular

FORMAT = 1
#: The largest views.json accepted (bytes), the most views, the deepest nesting.
MAX_FILE_BYTES = 64 * 2**20
MAX_VIEWS = 100_000
MAX_DEPTH = 32
VIEW_MODELS = ("perspective", "orthographic", "nrsh-orthographic")
ENGINES = ("reference", "fast")
_HEX = re.compile(r"[0-9a-f]{64}")


class ViewsFileError(ConfigError):
    """A views.json is malformed, or its folder does not match it (names file and field)."""


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file, read in 4 MiB blocks.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    str
        64 lower-case hex digits.
    """
    h = hashlib.sha256()
    with open(require_regular(path), "rb") as fh:
        for block in iter(lambda: fh.read(4 * 2**20), b""):
            h.update(block)
    return h.hexdigest()


def _depth(x, limit: int, d: int = 0) -> int:
    if d > limit:
        return d
    if isinstance(x, dict):
        return max([_depth(v, limit, d + 1) for v in x.values()] or [d + 1])
    if isinstance(x, list):
        return max([_depth(v, limit, d + 1) for v in x] or [d + 1])
    return d


class _Checker:
    """Field checks of one document; every failure names ``path`` and the field."""

    def __init__(self, path):
        self.path = path

    def fail(self, field: str, msg: str):
        raise ViewsFileError(msg, path=self.path, field=field)

    def int_(self, v, field, lo=None, hi=None) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(field, f"expected an integer, got {_show(v)}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            self.fail(field, f"expected an integer in {lo}..{hi}, got {_show(v)}")
        return v

    def num(self, v, field, lo=-math.inf, hi=math.inf) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(field, f"expected a number, got {_show(v)}")
        try:
            f = float(v)
        except OverflowError:
            self.fail(field, f"expected a finite number, got {_show(v)}")
        if not math.isfinite(f) or not lo <= f <= hi:
            self.fail(field, f"expected a finite number in [{lo:g}, {hi:g}], got {_show(v)}")
        return f

    def str_(self, v, field, choices=None) -> str:
        if not isinstance(v, str):
            self.fail(field, f"expected a string, got {_show(v)}")
        if choices is not None and v not in choices:
            self.fail(field, f"expected one of {', '.join(choices)}, got {_show(v)}")
        return v

    def name(self, v, field) -> str:
        """A file name inside the folder (no separators, no parent references)."""
        s = self.str_(v, field)
        if not s or "/" in s or "\\" in s or s in (".", "..") or "\0" in s or len(s) > 255:
            self.fail(field, f"expected a file name inside the folder, got {_show(s)}")
        return s

    def hex_(self, v, field) -> str | None:
        if v is None:
            return None
        if not isinstance(v, str) or not _HEX.fullmatch(v):
            self.fail(field, f"expected 64 lower-case hex digits, got {_show(v)}")
        return v


def _show(v) -> str:
    try:
        r = repr(v)
    except ValueError:  # an integer with more digits than Python converts to text
        return f"an integer of about {v.bit_length() * 0.30103:.0f} digits"
    return r if len(r) <= 40 else r[:37] + "..."


def validate_views(doc, path: str | Path | None = None) -> dict:
    """Check a views.json document and return it normalised (numbers as floats).

    Parameters
    ----------
    doc : object
        The parsed JSON.
    path : str or Path or None
        The file, for the messages.

    Returns
    -------
    dict
        The document with every field checked.

    Raises
    ------
    ViewsFileError
        Naming the file and the first bad field (e.g. ``views[3].index``).
    """
    ck = _Checker(path)
    if not isinstance(doc, dict):
        ck.fail("(document)", f"expected a JSON object, got {type(doc).__name__}")
    if _depth(doc, MAX_DEPTH) > MAX_DEPTH:
        ck.fail("(document)", f"nested deeper than {MAX_DEPTH} levels")
    out = dict(doc)
    if ck.int_(doc.get("format"), "format") != FORMAT:
        ck.fail("format", f"expected {FORMAT}, got {_show(doc.get('format'))}")
    if not isinstance(doc.get("hologram", {}), dict):
        ck.fail("hologram", f"expected an object, got {_show(doc.get('hologram'))}")
    ck.str_(doc.get("config", ""), "config")
    ck.str_(doc.get("view", "perspective"), "view", VIEW_MODELS)
    ck.str_(doc.get("engine", "reference"), "engine", ENGINES)
    cols = ck.int_(doc.get("cols"), "cols", 1, 10_000)
    rows = ck.int_(doc.get("rows"), "rows", 1, 10_000)
    out["distance_m"] = ck.num(doc.get("distance_m"), "distance_m")
    a = doc.get("aperture_deg")
    if isinstance(a, list):
        if len(a) != 2:
            ck.fail("aperture_deg", f"expected two pixel sizes, got {len(a)}")
        out["aperture_deg"] = [ck.int_(x, f"aperture_deg[{i}]", 1, 2**31) for i, x in enumerate(a)]
    else:
        out["aperture_deg"] = ck.num(a, "aperture_deg", 0, 90)
    clip = doc.get("clip")
    if not isinstance(clip, list) or len(clip) != 2:
        ck.fail("clip", f"expected [lo, hi], got {_show(clip)}")
    out["clip"] = [ck.num(c, f"clip[{i}]") for i, c in enumerate(clip)]
    skipped = doc.get("skipped", [])
    if not isinstance(skipped, list):
        ck.fail("skipped", f"expected a list, got {_show(skipped)}")
    out["skipped"] = [
        ck.int_(s, f"skipped[{i}]", 0, cols * rows - 1) for i, s in enumerate(skipped)
    ]
    out["views"] = _validate_entries(ck, doc.get("views"), cols * rows)
    return out


def _validate_entries(ck: _Checker, views, n_tiles: int) -> list[dict]:
    if not isinstance(views, list):
        ck.fail("views", f"expected a list, got {_show(views)}")
    if len(views) > min(MAX_VIEWS, n_tiles):
        ck.fail("views", f"{len(views)} entries for {n_tiles} tiles")
    seen, out = set(), []
    for i, v in enumerate(views):
        f = f"views[{i}]"
        if not isinstance(v, dict):
            ck.fail(f, f"expected an object, got {_show(v)}")
        idx = ck.int_(v.get("index"), f + ".index", 0, n_tiles - 1)
        if idx in seen:
            ck.fail(f + ".index", f"index {idx} appears twice")
        seen.add(idx)
        e = dict(v)
        e["file"] = ck.name(v.get("file"), f + ".file")
        if v.get("npy") is not None:
            ck.name(v["npy"], f + ".npy")
        e["h_angle_deg"] = ck.num(v.get("h_angle_deg", 0.0), f + ".h_angle_deg", -90, 90)
        e["v_angle_deg"] = ck.num(v.get("v_angle_deg", 0.0), f + ".v_angle_deg", -90, 90)
        w = v.get("window")
        if w is not None:
            if not isinstance(w, list) or len(w) != 4:
                ck.fail(f + ".window", f"expected [r0, r1, c0, c1] or null, got {_show(w)}")
            for k, x in enumerate(w):
                ck.int_(x, f"{f}.window[{k}]", 0, 2**31)
        ck.hex_(v.get("sha256"), f + ".sha256")
        ck.hex_(v.get("npy_sha256"), f + ".npy_sha256")
        out.append(e)
    return out


def load_views_json(path: str | Path) -> dict:
    """Read and validate one views.json (size, UTF-8, strict JSON, nesting, fields).

    Raises
    ------
    ViewsFileError
        For a missing, over-large, non-UTF-8 or malformed file (naming it and the field).

    Parameters
    ----------
    path : str or Path
        The views.json.

    Returns
    -------
    dict
        The validated document (:func:`validate_views`).
    """
    path = Path(path)
    try:
        text = read_limited(path, limit=MAX_FILE_BYTES, what="views.json").decode("utf-8")
    except FileRefusedError as err:
        raise ViewsFileError(err.reason, path=path) from None
    except OSError as err:
        raise ViewsFileError(f"cannot read it ({err.strerror or err})", path=path) from err
    except UnicodeDecodeError as err:
        raise ViewsFileError(
            f"not UTF-8 text ({err.reason} at byte {err.start})", path=path
        ) from err

    def no_constant(name):
        raise ValueError(f"{name} is not a JSON number")

    try:
        doc = json.loads(text, parse_constant=no_constant)
    except RecursionError:
        raise ViewsFileError(f"nested deeper than {MAX_DEPTH} levels", path=path) from None
    except ValueError as err:
        raise ViewsFileError(f"not valid JSON ({err})", path=path) from None
    return validate_views(doc, path)


def read_views(folder: str | Path, *, verify: bool = True) -> dict:
    """The validated views.json of a sweep folder, its files checked against it.

    Parameters
    ----------
    folder : str or Path
        The sweep folder (or its views.json).
    verify : bool
        Check that every listed file exists and matches its recorded sha256 (entries
        without a hash, written before hashes were recorded, are only checked to exist).

    Returns
    -------
    dict
        The document (:func:`validate_views`).

    Raises
    ------
    ViewsFileError
        Naming the file and field: a malformed document, a missing file, or a file whose
        content does not match (``views[i].sha256``).
    """
    p = Path(folder)
    path = p if p.suffix == ".json" else p / "views.json"
    doc = load_views_json(path)
    if verify:
        for i, v in enumerate(doc["views"]):
            for key, hkey in (("file", "sha256"), ("npy", "npy_sha256")):
                if v.get(key) is None:
                    continue
                f = path.parent / v[key]
                if not f.is_file():
                    raise ViewsFileError(
                        f"{v[key]} is missing", path=path, field=f"views[{i}].{key}"
                    )
                if v.get(hkey) and sha256_file(f) != v[hkey]:
                    raise ViewsFileError(
                        f"{v[key]} does not match the sha256 recorded for it (the folder "
                        "holds files of another run)",
                        path=path,
                        field=f"views[{i}].{hkey}",
                    )
    return doc


def write_views(folder: str | Path, doc: dict, sha256: dict | None = None) -> Path:
    """Write ``doc`` as ``folder/views.json`` (atomic), recording each file's sha256.

    Parameters
    ----------
    folder : str or Path
        The sweep folder; the files the entries name must be there already.
    doc : dict
        The document without hashes (:func:`validate_views` applies).
    sha256 : dict of str to str, optional
        Hex digests already known (file name -> hex, e.g. hashed by the writer pool
        while it wrote the bytes); the other files are read and hashed.

    Returns
    -------
    Path
        The views.json written.

    Raises
    ------
    ViewsFileError
        When the document is invalid or a listed file is missing.
    """

    folder = Path(folder)
    path = folder / "views.json"
    doc = dict(doc)
    entries = []
    for i, v in enumerate(doc.get("views", [])):
        e = dict(v)
        for key, hkey in (("file", "sha256"), ("npy", "npy_sha256")):
            name = e.get(key)
            if name is None:
                e[hkey] = None
                continue
            f = folder / name
            if not f.is_file():
                raise ViewsFileError(f"{name} is missing", path=path, field=f"views[{i}].{key}")
            e[hkey] = (sha256 or {}).get(name) or sha256_file(f)
        entries.append(e)
    doc["views"] = entries
    validate_views(doc, path)
    return write_text(path, json.dumps(doc, indent=2) + "\n")


def verify_views_folder(folder: str | Path) -> dict:
    """Check a sweep folder before it is quilted: its views.json is valid and every file
    it lists is there with the recorded sha256.

    This is the check the folder -> quilt path makes (``hol2lfd quilt FOLDER``), so a
    folder mixing the files of two runs (an interrupted re-run, files replaced by hand)
    is refused instead of quilted.

    Parameters
    ----------
    folder : str or Path
        The sweep folder (holding ``views.json``), or the views.json itself.

    Returns
    -------
    dict
        The validated document; ``doc["views"]`` lists the entries in file order
        (quilt-tile index in ``entry["index"]``).

    Raises
    ------
    ViewsFileError
        Naming views.json and the field: no views.json, a malformed document, a missing
        file (``views[i].file``) or one that does not match its hash
        (``views[i].sha256``).
    """
    return read_views(folder, verify=True)
