"""NRSH reconstruction configs (``key : value`` text files), parsed as NRSH 13 does.

Rules (docs/nrsh_port.md): one ``key : value`` a line; blank lines and lines starting with
``#`` are skipped; all whitespace in a line is removed, then the line is split at the first
``:``; keys are case-insensitive; numeric values are a number or a comma-separated list.
A space-separated list is not NRSH syntax (NRSH would glue the numbers together) and is
rejected. Mandatory keys: ``wlen``, ``pixel_pitch``, ``method``. The key rules of NRSH 13
(:mod:`~hol2lfd_qt.io.nrsh_config_parse`): a key is accepted when it is a substring of a
valid key, the first line of a key wins, an empty numeric value is "not given", and any
other key (the run options ``clip_min``, ``usagemode``, ``resize_fun``, ``targetres``,
NRSH 6's ``recons_img_size``…) gives NRSH's warning naming the file, line and key and is
skipped; ``method : RAYS`` (print holograms) is refused. The config carries no distance,
angle or aperture: those are run parameters.

The parser scans each line once (no regular expressions on user text, so no input makes
it slow), and refuses files over :data:`MAX_CONFIG_BYTES`, lines over
:data:`MAX_LINE_CHARS` characters and lists over :data:`MAX_LIST_ITEMS` numbers; every
number must be finite.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

from hol2lfd_qt.errors import ConfigError, FileRefusedError
from hol2lfd_qt.io.atomic import write_text
from hol2lfd_qt.io.nrsh_config_parse import MAX_LIST_ITEMS, is_number, override_values, raw_values
from hol2lfd_qt.io.readfile import read_limited

__all__ = [
    "MAX_CONFIG_BYTES",
    "MAX_LINE_CHARS",
    "MAX_LIST_ITEMS",
    "METHODS",
    "NRSHConfig",
    "format_config",
    "is_number",
    "load_config",
    "override",
    "parse_config",
    "save_config",
]

METHODS = ("asm", "fresnel", "fourier-fresnel")

#: Boolean switches and their NRSH 13 defaults.
_BOOL_DEFAULTS = {
    "zero_pad": False,
    "apod": False,
    "perc_clip": False,
    "hist_stretch": False,
    "save_intensity": False,
    "save_as_mat": False,
    "save_as_image": True,
    "show": False,
    "orthographic": False,
}

_ORDER = (
    "wlen",
    "pixel_pitch",
    "method",
    "zero_pad",
    "apod",
    "perc_clip",
    "perc_value",
    "hist_stretch",
    "save_as_mat",
    "show",
    "save_as_image",
    "bit_depth",
    "save_intensity",
    "orthographic",
    "ref_wave_rad",
    "reffronorm",
)

#: Largest config file read (bytes).
MAX_CONFIG_BYTES = 1024 * 1024
#: Longest line of a config (characters).
MAX_LINE_CHARS = 4096


@dataclass(frozen=True)
class NRSHConfig:
    """An NRSH reconstruction config (docs/nrsh_port.md).

    Parameters
    ----------
    wlen : tuple of float
        One wavelength per colour channel, metres.
    pixel_pitch : (float, float)
        Hologram pitch (px, py), metres (one value means square pixels).
    method : str
        ``asm``, ``fresnel`` or ``fourier-fresnel``.
    zero_pad, apod, perc_clip, hist_stretch, save_intensity : bool
        NRSH switches (default False, as NRSH 13).
    perc_value : float
        Clip percentile, 0..100.
    save_as_mat, save_as_image, show, orthographic : bool
        Further NRSH switches (kept for writing back).
    bit_depth : int
        8 or 16 bits per PNG sample.
    ref_wave_rad : float or None
        Reference-wave radius (m) of Fourier holograms; needed by ``fourier-fresnel``.
    reffronorm : tuple of float or None
        Reference normalisation, one finite value per wavelength (None: 1 each).
    extra : dict
        Other NRSH keys, kept verbatim.
    name : str
        Config name used in NRSH output names (the file stem, e.g. ``dices4k_000``).
    path : Path or None
        The file it was read from.

    Raises
    ------
    ConfigError
        A value out of range (wavelengths, pitches, method, percentile, bit depth,
        reffronorm count, a missing ref_wave_rad), naming the field.
    """

    wlen: tuple[float, ...]
    pixel_pitch: tuple[float, float]
    method: str = "asm"
    zero_pad: bool = False
    apod: bool = False
    perc_clip: bool = False
    perc_value: float = 100.0
    hist_stretch: bool = False
    save_intensity: bool = False
    save_as_mat: bool = False
    save_as_image: bool = True
    show: bool = False
    bit_depth: int = 8
    orthographic: bool = False
    ref_wave_rad: float | None = None
    reffronorm: tuple[float, ...] | None = None
    extra: dict = field(default_factory=dict, compare=True)
    name: str = "config"
    path: Path | None = field(default=None, compare=False)

    def __post_init__(self):
        src = self.path
        if not self.wlen or not all(0 < w < 1e-4 for w in self.wlen):
            raise ConfigError(
                f"wavelengths must be positive and in metres, got {self.wlen}",
                path=src,
                field="wlen",
            )
        pp = tuple(self.pixel_pitch)
        if len(pp) == 1:
            pp = (pp[0], pp[0])
        if len(pp) != 2 or not all(0 < p < 1e-2 for p in pp):
            raise ConfigError(
                f"expected one or two positive pitches in metres, got {pp}",
                path=src,
                field="pixel_pitch",
            )
        object.__setattr__(self, "pixel_pitch", (float(pp[0]), float(pp[1])))
        m = str(self.method).lower()
        if m not in METHODS:
            raise ConfigError(
                f"unknown method '{self.method}', expected one of {', '.join(METHODS)}",
                path=src,
                field="method",
            )
        object.__setattr__(self, "method", m)
        if not 0 <= self.perc_value <= 100:
            raise ConfigError(
                f"percentile must be within 0..100, got {self.perc_value}",
                path=src,
                field="perc_value",
            )
        if self.bit_depth not in (8, 16):
            raise ConfigError(
                f"expected 8 or 16, got {self.bit_depth}", path=src, field="bit_depth"
            )
        if self.ref_wave_rad is not None and not math.isfinite(self.ref_wave_rad):
            raise ConfigError(
                f"expected a finite radius in metres, got {self.ref_wave_rad}",
                path=src,
                field="ref_wave_rad",
            )
        if self.reffronorm is not None and (
            len(self.reffronorm) != len(self.wlen)
            or not all(math.isfinite(x) for x in self.reffronorm)
        ):
            raise ConfigError(
                f"expected one finite value per wavelength ({len(self.wlen)}), got "
                f"{len(self.reffronorm)}: {self.reffronorm}",
                path=src,
                field="reffronorm",
            )
        if m == "fourier-fresnel" and self.ref_wave_rad is None:
            raise ConfigError(
                "method fourier-fresnel needs ref_wave_rad", path=src, field="ref_wave_rad"
            )

    @property
    def reffronorm_values(self) -> tuple[float, ...]:
        """Per-channel reference normalisation (NRSH default 1 per channel)."""
        return self.reffronorm if self.reffronorm is not None else (1.0,) * len(self.wlen)

    def with_overrides(self, **values) -> NRSHConfig:
        """A copy with ``values`` overriding the file's (as in NRSH); validated again.

        Parameters
        ----------
        **values
            Field names and their new values.

        Returns
        -------
        NRSHConfig

        Raises
        ------
        ConfigError
            The changed config is not valid.
        """
        return replace(self, **values)

    def to_dict(self) -> dict:
        """Every field as plain data (``path`` as a string or None).

        Returns
        -------
        dict
            Field names to values (tuples stay tuples).
        """
        d = asdict(self)
        d["path"] = str(self.path) if self.path else None
        return d


def _as_bool(key, v, *, path, line) -> bool:
    if isinstance(v, tuple) and len(v) == 1 and v[0] in (0.0, 1.0):
        return bool(v[0])
    if isinstance(v, str) and v.lower() in ("true", "false"):
        return v.lower() == "true"
    raise ConfigError(f"expected 0 or 1, got {v!r}", path=path, field=key, line=line)


def _as_scalar(key, v, *, path, line) -> float:
    if isinstance(v, tuple) and len(v) == 1:
        return v[0]
    raise ConfigError(f"expected one number, got {v!r}", path=path, field=key, line=line)


def _typed(key: str, v, loc: dict, kw: dict, extra: dict) -> None:
    """Store one raw value, checked for its key, in ``kw`` (fields) or ``extra``."""
    if key in ("wlen", "pixel_pitch", "reffronorm"):
        if not isinstance(v, tuple):
            raise ConfigError(
                f"expected a number or a comma-separated list, got {v[:80]!r}", field=key, **loc
            )
        kw[key] = v
    elif key == "method":
        if not isinstance(v, str):
            raise ConfigError(f"expected one of {', '.join(METHODS)}, got {v!r}", field=key, **loc)
        kw[key] = v.lower()
    elif key in _BOOL_DEFAULTS:
        kw[key] = _as_bool(key, v, **loc)
    elif key in ("perc_value", "ref_wave_rad"):
        kw[key] = _as_scalar(key, v, **loc)
    elif key == "bit_depth":
        b = _as_scalar(key, v, **loc)
        if b not in (8.0, 16.0):
            raise ConfigError(f"expected 8 or 16, got {b:g}", field=key, **loc)
        kw[key] = int(b)
    else:  # the other NRSH 13 keys (DC/twin filter, colour shifts, offaxisfilter, print
        # keys) and the substring names NRSH accepts, kept verbatim; optics.nrsh13 reads them
        extra[key] = v


def parse_config(
    text: str, *, path: str | Path | None = None, name: str | None = None
) -> NRSHConfig:
    """Parse NRSH config text.

    Parameters
    ----------
    text : str
        The config's lines.
    path : path, optional
        The file it came from: named in messages, its stem the default ``name``.
    name : str, optional
        Config name used in NRSH output names.

    Returns
    -------
    NRSHConfig

    Raises
    ------
    ConfigError
        A line without ``:``, over :data:`MAX_LINE_CHARS`, a space-separated or malformed
        list, a non-finite number, a missing mandatory key, a value of the wrong kind or
        out of range; the message names the file, the line and the key.

    Warns
    -----
    UserWarning
        A key NRSH 13 does not accept in a config (skipped, with NRSH's message), or a key
        given again (the first value is kept, as NRSH does).
    """
    path = Path(path) if path is not None else None
    raw = raw_values(text, path, max_line_chars=MAX_LINE_CHARS)
    raw = {k: v for k, v in raw.items() if v[0] is not None}  # empty numeric: not given
    for key in ("wlen", "pixel_pitch", "method"):
        if key not in raw:
            raise ConfigError(f"mandatory key '{key}' is missing", path=path, field=key)
    kw: dict = {}
    extra: dict = {}
    for key, (v, lineno) in raw.items():
        _typed(key, v, {"path": path, "line": lineno}, kw, extra)
    if len(kw["pixel_pitch"]) not in (1, 2):
        raise ConfigError(
            f"expected one or two values, got {len(kw['pixel_pitch'])}",
            path=path,
            field="pixel_pitch",
            line=raw["pixel_pitch"][1],
        )
    if name is None:
        name = path.stem if path is not None else "config"
    return NRSHConfig(**kw, extra=extra, name=name, path=path)


def override(
    base: NRSHConfig | None, values: dict, *, path: str | Path | None = None, name: str = "config"
) -> NRSHConfig:
    """``base`` with typed NRSH keys overridden, by the parser's key rules and checks.

    The result is the config :func:`parse_config` makes of ``base``'s lines with those
    keys' lines replaced by ``key : value`` lines of ``values`` (the same checks, errors
    and warnings, without the line numbers), made without writing any text: each value is
    converted as its line would be (:func:`~hol2lfd_qt.io.nrsh_config_parse.typed_value`),
    an empty list removes the key (the default applies), and the config is built again.

    Parameters
    ----------
    base : NRSHConfig or None
        The config overridden; None: a config of ``values`` alone.
    values : dict
        NRSH keys and their values (bool, number, list of numbers or a word).
    path : path, optional
        Without a base: the config's path (named in messages).
    name : str
        Without a base: the config's name.

    Returns
    -------
    NRSHConfig

    Raises
    ------
    ConfigError
        What the parser refuses in those lines, a missing mandatory key, a value out of
        range; names the key.

    Warns
    -----
    UserWarning
        A key NRSH 13 does not accept in a config (skipped), or one given twice.
    """
    src = base.path if base is not None else (Path(path) if path is not None else None)
    raw = override_values(values, path=src)
    kw: dict = {}
    extra: dict = {}
    if base is not None:
        kw = {f.name: getattr(base, f.name) for f in fields(base)}
        extra = dict(kw.pop("extra"))
        kw.pop("path"), kw.pop("name")
    for key in raw:
        kw.pop(key, None)
        extra.pop(key, None)
    given = {k: v for k, v in raw.items() if v is not None}  # empty numeric: not given
    for key in ("wlen", "pixel_pitch", "method"):
        if key not in kw and key not in given:
            raise ConfigError(f"mandatory key '{key}' is missing", path=src, field=key)
    for key, v in given.items():
        _typed(key, v, {"path": src, "line": None}, kw, extra)
    if "pixel_pitch" in given and len(kw["pixel_pitch"]) not in (1, 2):
        raise ConfigError(
            f"expected one or two values, got {len(kw['pixel_pitch'])}",
            path=src,
            field="pixel_pitch",
        )
    name = base.name if base is not None else name
    return NRSHConfig(**kw, extra=extra, name=name, path=src)


def load_config(path: str | Path) -> NRSHConfig:
    """Read an NRSH config file.

    Parameters
    ----------
    path : path
        A UTF-8 text file of at most :data:`MAX_CONFIG_BYTES` bytes.

    Returns
    -------
    NRSHConfig
        Named after the file's stem.

    Raises
    ------
    ConfigError
        File missing, unreadable, too large or not UTF-8, malformed line, missing
        mandatory key, bad value; the message names the file, the line and the key.
    """
    path = Path(path)
    try:
        data = read_limited(path, limit=MAX_CONFIG_BYTES, what="config")
    except FileRefusedError as err:
        raise err.relabel(ConfigError, path=path) from None
    except FileNotFoundError:
        raise ConfigError("config file not found", path=path) from None
    except OSError as err:
        raise ConfigError(f"cannot read config ({err.strerror or err})", path=path) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"not UTF-8 text (byte {err.start})", path=path) from None
    return parse_config(text, path=path)


def _fmt_num(x: float) -> str:
    if float(x).is_integer() and abs(x) < 1e6:
        return str(int(x))
    return repr(float(x)).replace("e-0", "e-").replace("e+0", "e+")


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, tuple | list):
        return ", ".join(_fmt_num(x) if not isinstance(x, str) else x for x in v)
    if isinstance(v, int | float):
        return _fmt_num(v)
    return str(v)


def format_config(cfg: NRSHConfig, *, header: str | None = None) -> str:
    """Render ``cfg`` in NRSH's ``key : value`` format (round-trips through parse_config).

    Parameters
    ----------
    cfg : NRSHConfig
    header : str, optional
        Written first as ``#`` comment lines.

    Returns
    -------
    str
    """
    lines = []
    if header:
        lines += [f"# {h}" for h in header.splitlines()]
    values = {f.name: getattr(cfg, f.name) for f in fields(cfg)}
    for key in _ORDER:
        v = values[key]
        if v is None:
            continue
        if key == "pixel_pitch" and v[0] == v[1]:
            v = (v[0],)
        if key == "orthographic" and not v:
            continue
        lines.append(f"{key} : {_fmt(v)}")
    for key, v in sorted(cfg.extra.items()):
        lines.append(f"{key} : {_fmt(v)}")
    return "\n".join(lines) + "\n"


def save_config(cfg: NRSHConfig, path: str | Path, *, header: str | None = None) -> Path:
    """Write ``cfg`` to ``path`` in NRSH format (atomically).

    Parameters
    ----------
    cfg : NRSHConfig
    path : path
    header : str, optional
        Comment lines written first.

    Returns
    -------
    Path
        ``path``.
    """
    return write_text(path, format_config(cfg, header=header))
