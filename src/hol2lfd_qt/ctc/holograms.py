"""The JPEG Pleno CTC holograms as data: one TOML file per hologram (docs/ctc.md).

Each file (shipped in ``hol2lfd_qt/data/ctc/``) carries what the CTC scripts use for one
hologram: the NRSH cfg values the renderer takes, the objective viewpoint lists
(reconstruction distances × h_pos × v_pos × pixel-mode apertures, enumerated exhaustively
in NRSH's order: distance fastest, then h, then v, then aperture), the subjective overrides
(paired element by element), the rate points, the scan path of the dynamic mode and where
to get the data. The schema is this module's own; every error names the file and the
dotted field (:class:`~hol2lfd_qt.errors.PresetError`).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from hol2lfd_qt.errors import ConfigError, ParameterError, PresetError
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.io.readfile import read_limited

#: Largest CTC hologram file read (bytes).
MAX_DOCUMENT_BYTES = 4 * 2**20

FORMAT = 1
KIND = "ctc-hologram"
FULL = "full"

#: NRSH cfg keys a [config] table may give (beside ``name``, ``file`` and ``extra``).
_CFG_KEYS = {
    "wlen": "numbers",
    "pixel_pitch": "numbers",
    "method": "str",
    "zero_pad": "bool",
    "apod": "bool",
    "perc_clip": "bool",
    "perc_value": "number",
    "hist_stretch": "bool",
    "save_intensity": "bool",
    "bit_depth": "int",
    "ref_wave_rad": "number",
}

#: The families whose NRSH processing this port does not implement (docs/ctc.md).
UNSUPPORTED_FAMILIES = {
    "wut_disp_on_axis": "NRSH's wut processing (on-axis spectrum shift, DC filter, RGB "
    "alignment, twin-image cut)",
}


@dataclass(frozen=True)
class Viewpoint:
    """One CTC view: distance (m), pixel-mode position h, v in [−1, 1] and aperture.

    ``aperture`` is NRSH's pixel-mode ``(rows, cols)``; ``(0, 0)`` means no aperture (the
    whole hologram, no window). ``FULL`` entries are resolved against the hologram size by
    :meth:`resolved`.
    """

    distance_m: float
    h_pos: float
    v_pos: float
    aperture: tuple[int | str, int | str]

    def resolved(self, shape: tuple[int, int]) -> Viewpoint:
        """The aperture with ``"full"`` replaced by the hologram's rows / cols."""
        ap = tuple(int(shape[i]) if a == FULL else int(a) for i, a in enumerate(self.aperture))
        return Viewpoint(self.distance_m, self.h_pos, self.v_pos, ap)

    @property
    def whole(self) -> bool:
        """True when NRSH uses no aperture at all (a zero in the size)."""
        return any(a == 0 for a in self.aperture)

    def label(self) -> str:
        """A short human label: ``z=10 mm h=1 v=0 [2048x2048]``."""
        ap = "x".join(str(a) for a in self.aperture)
        return f"z={self.distance_m * 1e3:g} mm h={self.h_pos:g} v={self.v_pos:g} [{ap}]"


@dataclass(frozen=True)
class ViewLists:
    """NRSH's run lists: distances (m), h and v positions, pixel-mode apertures."""

    rec_dists_m: tuple[float, ...]
    h_pos: tuple[float, ...]
    v_pos: tuple[float, ...]
    ap_sizes: tuple[tuple[int | str, int | str], ...]

    def exhaustive(self) -> list[Viewpoint]:
        """Every combination, distance fastest, then h, then v, then aperture (NRSH)."""
        return [
            Viewpoint(z, h, v, a)
            for a in self.ap_sizes
            for v in self.v_pos
            for h in self.h_pos
            for z in self.rec_dists_m
        ]

    def individual(self) -> list[Viewpoint]:
        """The lists paired element by element; a list of length 1 is repeated.

        Raises
        ------
        ParameterError
            When the lists have different lengths above 1 (NRSH would fail too).
        """
        lists = [self.rec_dists_m, self.h_pos, self.v_pos, self.ap_sizes]
        n = max(len(x) for x in lists)
        if any(len(x) not in (1, n) for x in lists):
            raise ParameterError(
                f"cannot pair lists of lengths {[len(x) for x in lists]} element by element",
                field="subjective",
            )
        return [Viewpoint(*(x[i] if len(x) > 1 else x[0] for x in lists)) for i in range(n)]


@dataclass(frozen=True)
class ScanPath:
    """The dynamic mode's path (ScanpathGen's rule, docs/ctc.md §scan paths).

    Key lists of length 1 are constant; the others share one segment structure. Segment i
    shows key i once, then ``transitions[i]`` interior points of the straight line to key
    i+1; the last key closes the path: (n−1) + Σ T_i + 1 frames.
    """

    distance_keys_m: tuple[float, ...]
    h_keys: tuple[float, ...]
    v_keys: tuple[float, ...]
    transitions: tuple[int, ...]
    aperture: tuple[int | str, int | str]
    fps: float = 10.0
    source: str = ""
    notes: str = ""

    @property
    def n_keys(self) -> int:
        return max(len(self.distance_keys_m), len(self.h_keys), len(self.v_keys))

    def segment_transitions(self) -> tuple[int, ...]:
        n = self.n_keys - 1
        return self.transitions * n if len(self.transitions) == 1 else self.transitions

    def _track(self, keys: tuple[float, ...]) -> list[float]:
        if len(keys) == 1:
            return [keys[0]] * self.n_frames
        out: list[float] = []
        for i, t in enumerate(self.segment_transitions()):
            a, b = keys[i], keys[i + 1]
            out.append(a)
            out += [a + (b - a) * (k + 1) / (t + 1) for k in range(t)]
        out.append(keys[-1])
        return out

    @property
    def n_frames(self) -> int:
        return sum(t + 1 for t in self.segment_transitions()) + 1

    def frames(self) -> list[Viewpoint]:
        """One :class:`Viewpoint` per video frame."""
        zs, hs, vs = (self._track(k) for k in (self.distance_keys_m, self.h_keys, self.v_keys))
        return [Viewpoint(z, h, v, self.aperture) for z, h, v in zip(zs, hs, vs, strict=True)]


@dataclass(frozen=True)
class CTCHologram:
    """One hologram of the CTC table (see the module docstring and docs/ctc.md)."""

    name: str
    title: str
    mat_file: str
    family: str
    config: NRSHConfig
    objective: ViewLists
    subjective: ViewLists
    cfg_file: str = ""
    resolution: tuple[int, int] | None = None
    obj_dist_m: float | None = None
    objective_rates_bpp: tuple[float, ...] = ()
    subjective_rates_bpp: tuple[float, ...] = ()
    scan: ScanPath | None = None
    url: str = ""
    files: tuple[str, ...] = ()
    notes: str = ""
    path: Path | None = field(default=None, compare=False)

    @property
    def cfg_name(self) -> str:
        """NRSH's cfg name used in file names, e.g. ``dices16k_000``."""
        return self.config.name

    @property
    def ncolors(self) -> int:
        return len(self.config.wlen)

    def object_distance_m(self) -> float:
        """The object-plane distance: (max + min)/2 of the distances, unless stated."""
        if self.obj_dist_m is not None:
            return self.obj_dist_m
        d = self.objective.rec_dists_m
        return (max(d) + min(d)) / 2

    def objective_views(self) -> list[Viewpoint]:
        """The objective test's views (exhaustive, NRSH's order)."""
        return self.objective.exhaustive()

    def subjective_views(self) -> list[Viewpoint]:
        """The subjective test's still views (individual mode)."""
        return self.subjective.individual()

    def unsupported(self) -> str:
        """Why this port cannot render the hologram as NRSH does ('' when it can)."""
        return UNSUPPORTED_FAMILIES.get(self.family, "")


# -- parsing ---------------------------------------------------------------------------


def _err(path, fld: str, msg: str) -> PresetError:
    return PresetError(msg, path=path, field=fld)


def _is_num(v) -> bool:
    if isinstance(v, bool) or not isinstance(v, int | float):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:  # an integer beyond float's range (TOML allows 10**400)
        return False


def _numbers(path, fld, v, *, min_len=1) -> tuple[float, ...]:
    if _is_num(v):
        v = [v]
    if not isinstance(v, list) or len(v) < min_len or not all(_is_num(x) for x in v):
        raise _err(path, fld, f"expected a finite number or a list of them, got {v!r}")
    return tuple(float(x) for x in v)


def _positions(path, fld, v) -> tuple[float, ...]:
    out = _numbers(path, fld, v)
    if not all(-1 <= x <= 1 for x in out):
        raise _err(path, fld, f"pixel-mode positions must lie in [-1, 1], got {list(out)}")
    return out


def _aperture(path, fld, v) -> tuple[int | str, int | str]:
    if v == FULL:
        v = [FULL, FULL]
    ok = isinstance(v, list) and len(v) == 2
    ok = ok and all(
        x == FULL or (isinstance(x, int) and not isinstance(x, bool) and x >= 0) for x in v
    )
    if not ok:
        raise _err(path, fld, f'expected [rows, cols] (integers >= 0 or "full"), got {v!r}')
    return (v[0], v[1])


def _table(path, t, fld, keys: set[str], *, required: set[str] = frozenset()) -> dict:
    """``t`` checked to be a table with only ``keys`` and all of ``required``."""
    if not isinstance(t, dict):
        raise _err(path, fld, f"expected a table, got {type(t).__name__}")
    unknown = sorted(set(t) - keys)
    if unknown:
        raise _err(path, f"{fld}.{unknown[0]}", f"unknown key (expected one of {sorted(keys)})")
    for k in sorted(required):
        if k not in t:
            raise _err(path, f"{fld}.{k}", "missing")
    return t


def _str(path, fld, v) -> str:
    if not isinstance(v, str):
        raise _err(path, fld, f"expected a string, got {v!r}")
    return v


def _view_lists(path, t: dict, fld: str, base: ViewLists | None) -> ViewLists:
    def get(key, conv, default):
        return conv(path, f"{fld}.{key}", t[key]) if key in t else default

    if base is None:
        for key in ("rec_dists_m", "h_pos", "v_pos", "ap_sizes"):
            if key not in t:
                raise _err(path, f"{fld}.{key}", "missing")
    aps = t.get("ap_sizes")
    if "ap_sizes" in t and (not isinstance(aps, list) or not aps):
        raise _err(path, f"{fld}.ap_sizes", f"expected a list of [rows, cols], got {aps!r}")
    lists = ViewLists(
        get("rec_dists_m", _numbers, base.rec_dists_m if base else ()),
        get("h_pos", _positions, base.h_pos if base else ()),
        get("v_pos", _positions, base.v_pos if base else ()),
        tuple(_aperture(path, f"{fld}.ap_sizes[{i}]", a) for i, a in enumerate(aps))
        if aps is not None
        else base.ap_sizes,
    )
    if base is not None and t:  # individual mode: lengths 1 or one common length
        lens = {len(x) for x in (lists.rec_dists_m, lists.h_pos, lists.v_pos)} - {1}
        if len(lens) > 1:
            raise _err(path, fld, f"lists must have length 1 or one common length, got {lens}")
    return lists


def _config(path, t: dict) -> NRSHConfig:
    keys = set(_CFG_KEYS) | {"name", "file", "extra"}
    t = _table(path, t, "config", keys, required={"name", "wlen", "pixel_pitch", "method"})
    kw: dict = {}
    for key, kind in _CFG_KEYS.items():
        if key not in t:
            continue
        v, fld = t[key], f"config.{key}"
        if kind == "numbers":
            kw[key] = _numbers(path, fld, v)
        elif kind == "bool":
            if not isinstance(v, bool):
                raise _err(path, fld, f"expected true or false, got {v!r}")
            kw[key] = v
        elif kind == "number":
            if not _is_num(v):
                raise _err(path, fld, f"expected a finite number, got {v!r}")
            kw[key] = float(v)
        elif kind == "int":
            if not isinstance(v, int) or isinstance(v, bool):
                raise _err(path, fld, f"expected an integer, got {v!r}")
            kw[key] = v
        else:
            kw[key] = _str(path, fld, v)
    extra = t.get("extra", {})
    if not isinstance(extra, dict):
        raise _err(path, "config.extra", f"expected a table, got {extra!r}")
    name = _str(path, "config.name", t["name"])
    try:
        return NRSHConfig(**kw, extra=dict(extra), name=name, path=None)
    except PresetError:
        raise
    except ConfigError as err:  # NRSHConfig's own, re-raised with this file
        fld = f"config.{err.field or 'config'}"
        raise err.relabel(PresetError, path=path, field=fld, line=None) from None


_TOP = {
    "format",
    "kind",
    "name",
    "title",
    "mat_file",
    "family",
    "resolution",
    "obj_dist_m",
    "notes",
    "data",
    "config",
    "objective",
    "subjective",
    "rates",
    "scan",
}


def _scan(path, t: dict, objective: ViewLists) -> ScanPath:
    keys = {"distance_keys_m", "h_keys", "v_keys", "transitions", "aperture", "fps"}
    t = _table(path, t, "scan", keys | {"source", "notes"}, required={"transitions"})
    get = {k: _numbers(path, f"scan.{k}", t.get(k, [0.0])) for k in ("h_keys", "v_keys")}
    for k in get:
        _positions(path, f"scan.{k}", list(get[k]))
    z = _numbers(
        path, "scan.distance_keys_m", t.get("distance_keys_m", list(objective.rec_dists_m[:1]))
    )
    tr = t["transitions"]
    tr = [tr] if isinstance(tr, int) and not isinstance(tr, bool) else tr
    if (
        not isinstance(tr, list)
        or not tr
        or not all(isinstance(x, int) and not isinstance(x, bool) and 0 <= x <= 10000 for x in tr)
    ):
        raise _err(
            path, "scan.transitions", f"expected integers 0..10000, got {t['transitions']!r}"
        )
    lens = {len(x) for x in (z, get["h_keys"], get["v_keys"])} - {1}
    if len(lens) > 1:
        raise _err(path, "scan", f"key lists must have length 1 or one common length, got {lens}")
    n = max(lens) if lens else 1
    if n < 2:
        raise _err(path, "scan", "a path needs at least two keys in one of its key lists")
    if len(tr) not in (1, n - 1):
        raise _err(path, "scan.transitions", f"expected 1 or {n - 1} values, got {len(tr)}")
    fps = t.get("fps", 10.0)
    if not _is_num(fps) or not 0 < fps <= 240:
        raise _err(path, "scan.fps", f"expected frames per second in (0, 240], got {fps!r}")
    return ScanPath(
        z,
        get["h_keys"],
        get["v_keys"],
        tuple(tr),
        _aperture(path, "scan.aperture", t.get("aperture", list(objective.ap_sizes[0]))),
        float(fps),
        _str(path, "scan.source", t.get("source", "")),
        _str(path, "scan.notes", t.get("notes", "")),
    )


def _rates(path, t: dict) -> tuple[tuple[float, ...], tuple[float, ...]]:
    t = _table(path, t, "rates", {"objective_bpp", "subjective_bpp"})
    out = []
    for k in ("objective_bpp", "subjective_bpp"):
        r = _numbers(path, f"rates.{k}", t[k]) if k in t else ()
        if not all(x > 0 for x in r):
            raise _err(path, f"rates.{k}", f"rates must be positive, got {list(r)}")
        out.append(r)
    return out[0], out[1]


def hologram_from_dict(data: dict, *, path: str | Path | None = None) -> CTCHologram:
    """Build a :class:`CTCHologram` from a parsed TOML table.

    Raises
    ------
    PresetError
        Unknown key, missing field, wrong type or value; the message names ``path`` and
        the dotted field.
    """
    path = Path(path) if path is not None else None
    if not isinstance(data, dict):
        raise _err(path, "(top)", "expected a table")
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise _err(path, unknown[0], f"unknown key (expected one of {sorted(_TOP)})")
    if data.get("format") != FORMAT:
        raise _err(path, "format", f"expected {FORMAT}, got {data.get('format')!r}")
    if data.get("kind") != KIND:
        raise _err(path, "kind", f"expected {KIND!r}, got {data.get('kind')!r}")
    for k in ("name", "family", "mat_file"):
        if k not in data:
            raise _err(path, k, "missing")
    name = _str(path, "name", data["name"])
    if not name or any(c in name for c in "/\\ "):
        raise _err(path, "name", f"expected a short name without spaces or slashes, got {name!r}")
    config = _config(path, data.get("config", {}))
    vkeys = {"rec_dists_m", "h_pos", "v_pos", "ap_sizes"}
    obj_t = _table(path, data.get("objective", {}), "objective", vkeys)
    obj = _view_lists(path, obj_t, "objective", None)
    subj_t = _table(path, data.get("subjective", {}), "subjective", vkeys)
    subj = _view_lists(path, subj_t, "subjective", obj)
    res = data.get("resolution")
    if res is not None and not (
        isinstance(res, list)
        and len(res) == 2
        and all(isinstance(x, int) and not isinstance(x, bool) and x > 0 for x in res)
    ):
        raise _err(path, "resolution", f"expected [rows, cols] (positive integers), got {res!r}")
    od = data.get("obj_dist_m")
    if od is not None and not _is_num(od):
        raise _err(path, "obj_dist_m", f"expected a finite number, got {od!r}")
    dt = _table(path, data.get("data", {}), "data", {"url", "files", "notes"})
    files = dt.get("files", [])
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise _err(path, "data.files", f"expected a list of file names, got {files!r}")
    orates, srates = _rates(path, data.get("rates", {}))
    scan = _scan(path, data["scan"], obj) if "scan" in data else None
    return CTCHologram(
        name=name,
        title=_str(path, "title", data.get("title", name)),
        mat_file=_str(path, "mat_file", data["mat_file"]),
        family=_str(path, "family", data["family"]),
        config=config,
        objective=obj,
        subjective=subj,
        cfg_file=_str(path, "config.file", data.get("config", {}).get("file", "")),
        resolution=tuple(res) if res is not None else None,
        obj_dist_m=float(od) if od is not None else None,
        objective_rates_bpp=orates,
        subjective_rates_bpp=srates,
        scan=scan,
        url=_str(path, "data.url", dt.get("url", "")),
        files=tuple(files),
        notes=_str(path, "notes", data.get("notes", ""))
        + (" " + _str(path, "data.notes", dt["notes"]) if "notes" in dt else ""),
        path=path,
    )


def parse_hologram(text: str, *, path: str | Path | None = None) -> CTCHologram:
    """Parse CTC hologram TOML text (errors name ``path`` and the field)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise PresetError(f"not valid TOML ({err})", path=path) from None
    return hologram_from_dict(data, path=path)


def data_dir() -> Path:
    """The folder of the shipped CTC hologram files."""
    return Path(str(resources.files("hol2lfd_qt") / "data" / "ctc"))


def list_holograms(folder: str | Path | None = None) -> list[str]:
    """Names of the CTC holograms in ``folder`` (default: the shipped ones), sorted."""
    folder = Path(folder) if folder is not None else data_dir()
    return sorted(p.stem for p in folder.glob("*.toml"))


def load_hologram(name_or_path: str | Path) -> CTCHologram:
    """A shipped CTC hologram by name (``dices16k``, case-insensitive) or a TOML path.

    Raises
    ------
    PresetError
        Unknown name (listing the known ones), unreadable file or bad content.
    """
    p = Path(name_or_path)
    if p.suffix != ".toml":
        cand = data_dir() / f"{str(name_or_path).lower()}.toml"
        if not cand.exists():
            known = ", ".join(list_holograms())
            raise PresetError(f"unknown CTC hologram {str(name_or_path)!r} (known: {known})")
        p = cand
    try:
        text = read_limited(p, limit=MAX_DOCUMENT_BYTES, what="CTC hologram file").decode()
    except FileNotFoundError:
        raise PresetError("file not found", path=p) from None
    except (OSError, UnicodeDecodeError) as err:
        raise PresetError(f"cannot read ({err})", path=p) from None
    return parse_hologram(text, path=p)
