"""Which NRSH 13 steps beyond the BCOM path a run takes (docs/nrsh_port.md part 2 §1–§3, §8–§10).

:class:`RunOptions` holds NRSH's run options (never config keys: ``usagemode``, the
``clip_min``/``clip_max`` lists, ``use_first_frame_reference``, ``dataset``, ``direction``,
``resize_fun``, ``targetres``, ``fps``, ``name_prefix``); :func:`resolve_steps` combines them
with the config's keys (``config.extra``: ``dc_filter_type``, ``dc_filter_size``, ``img_flt``,
``shift_yx_r/g/b``, ``offaxisfilter``) and the dataset tag exactly as NRSH does, raising
NRSH's validation errors as one line before any work. :func:`reference_reason` says whether
a run needs the reference engine, and why.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.kernels import wut
from hol2lfd_qt.optics.kernels.dc_filter import filter_size

USAGE_MODES = ("exhaustive", "individual", "dynamic", "complex")
DIRECTIONS = ("forward", "inverse")
WUT_TAGS = ("wut_disp", "wut_disp_on_axis", "wut_disp_on_axis_bin")


@dataclass(frozen=True)
class RunOptions:
    """NRSH 13's run options (name/value options of the call, not config keys).

    Parameters
    ----------
    dataset : str
        The dataset (family) tag, e.g. ``bcom32``, ``wut_disp``, ``emergimg``.
    usagemode : str
        exhaustive, individual, dynamic or complex.
    clip_min, clip_max : tuple of float
        Absolute clip levels, one value or one per view (−1: percentile path).
    use_first_frame_reference : bool
        View 0's levels replace every later view's (NRSH's default).
    direction : str
        forward or inverse (complex mode only).
    resize_fun : str, callable or None
        None (off), ``DR`` or a function of the amplitude.
    targetres : (int, int) or None
        Target resolution of DR mode.
    fps : int
        Frame rate of the dynamic mode's video.
    name_prefix : str
        Prefix of every output name.
    """

    dataset: str = ""
    usagemode: str = "exhaustive"
    clip_min: tuple[float, ...] = (-1.0,)
    clip_max: tuple[float, ...] = (-1.0,)
    use_first_frame_reference: bool = True
    direction: str = "forward"
    resize_fun: str | Callable | None = None
    targetres: tuple[int, int] | None = None
    fps: int = 10
    name_prefix: str = ""


@dataclass(frozen=True)
class Steps:
    """The resolved switches of one run.

    Attributes
    ----------
    tag : str
        The dataset tag after NRSH's ``_on_axis`` removal.
    binary, on_axis, wut, emergimg_fresnel : bool
        Steps B1, B2, 2a + 3a, §11.
    offaxisfilter : str
        'h' or 'v'.
    reffronorm : tuple of float or None
    dc_filter_type : str
    dc_filter_size : float
    img_flt : str
        '', 'R' or 'L'.
    shift_yx_r, shift_yx_g : (float, float)
    lowresmode : str
        disable, custom, aperture or targetres.
    usagemode, direction : str
    """

    tag: str = ""
    binary: bool = False
    on_axis: bool = False
    wut: bool = False
    emergimg_fresnel: bool = False
    offaxisfilter: str = "h"
    reffronorm: tuple[float, ...] | None = None
    dc_filter_type: str = "wut"
    dc_filter_size: float = 0.5
    img_flt: str = ""
    shift_yx_r: tuple[float, float] = (0.0, 0.0)
    shift_yx_g: tuple[float, float] = (0.0, 0.0)
    lowresmode: str = "disable"
    usagemode: str = "exhaustive"
    direction: str = "forward"

    @property
    def beyond_bcom(self) -> bool:
        """Whether any step outside the BCOM path runs."""
        return (
            self.binary
            or self.on_axis
            or self.wut
            or self.emergimg_fresnel
            or self.lowresmode != "disable"
            or self.usagemode == "complex"
        )


def _string(config, key: str, default: str) -> str:
    v = config.extra.get(key, default)
    if isinstance(v, tuple):  # a numeric-looking string value, e.g. '0'
        return ",".join(f"{x:g}" for x in v)
    return str(v)


def _pair(config, key: str) -> tuple[float, float]:
    v = config.extra.get(key, (0.0, 0.0))
    if not isinstance(v, tuple | list) or len(v) != 2:
        raise ParameterError(f"{key} must be two numbers (y, x) in metres, got {v!r}", field=key)
    return float(v[0]), float(v[1])


def _choice(value: str, allowed: tuple[str, ...], what: str) -> str:
    v = str(value).lower()
    if v not in allowed:
        listed = ", ".join(f"'{a}'" for a in allowed)
        raise ParameterError(
            f"Error in nrsh: expected {what} to be one of the following char. array: {listed}.",
            field=what,
        )
    return v


def _lowresmode(options: RunOptions, method: str) -> str:
    rf = options.resize_fun
    if rf is None or (isinstance(rf, str) and rf == ""):
        return "disable"
    if callable(rf):
        return "custom"
    if isinstance(rf, str) and rf.lower() == "dr":
        if "fourier" in method.lower():
            warnings.warn("DR not meaningful for Fourier holograms. -> Skip.", UserWarning, 3)
            return "disable"
        return "targetres" if options.targetres is not None else "aperture"
    raise ParameterError(
        "Error in nrsh: expected resize_fun to be empty, a function handle or 'DR'.",
        field="resize_fun",
    )


def _tag(dataset: str, usagemode: str) -> tuple[str, bool]:
    tag = str(dataset or "")
    if len(tag) == 4:  # NRSH's _bin test indexes from the end and crashes on 4 characters
        raise ParameterError(
            f"dataset tag '{tag}': NRSH 13 fails on 4-character tags (index 0 error)",
            field="dataset",
        )
    on_axis = "_on_axis" in tag
    if on_axis:
        tag = tag.replace("_on_axis", "")
    return tag, on_axis and usagemode != "complex"


def resolve_steps(config, options: RunOptions | None = None, *, binary: bool = False) -> Steps:
    """The steps NRSH 13 takes for ``config``, ``options`` and the hologram kind.

    Parameters
    ----------
    config : NRSHConfig
    options : RunOptions, optional
    binary : bool
        The hologram is boolean (``islogical``).

    Returns
    -------
    Steps

    Raises
    ------
    ParameterError
        NRSH's validation errors (usagemode, direction, offaxisfilter with a ``bin`` tag,
        img_flt, dc_filter_size, resize_fun, a 4-character tag), one line each.
    """
    o = options or RunOptions()
    mode = _choice(o.usagemode, USAGE_MODES, "usagemode")
    direction = _choice(o.direction, DIRECTIONS, "direction") if mode == "complex" else "forward"
    raw = o.dataset or ""
    tag, on_axis = _tag(raw, mode)
    off = _string(config, "offaxisfilter", "h")
    if "bin" in raw.lower():
        off = _choice(off, ("v", "h"), "offaxisfilter")
    off = "v" if off.lower() == "v" else "h"
    is_wut = raw.lower() in WUT_TAGS
    kw: dict = {}
    if is_wut:
        kw["dc_filter_type"] = _string(config, "dc_filter_type", "wut")
        size = config.extra.get("dc_filter_size", (0.5,))
        kw["dc_filter_size"] = filter_size(float(size[0] if isinstance(size, tuple) else size))
        kw["img_flt"] = wut.check_img_flt(_string(config, "img_flt", ""))
        kw["shift_yx_r"] = _pair(config, "shift_yx_r")
        kw["shift_yx_g"] = _pair(config, "shift_yx_g")
    return Steps(
        tag=tag,
        binary=bool(binary) and mode != "complex",
        on_axis=on_axis,
        wut=tag.lower() == "wut_disp" and mode != "complex",
        emergimg_fresnel="emergimg" in tag and config.method == "fresnel",
        offaxisfilter=off,
        reffronorm=config.reffronorm,
        lowresmode=_lowresmode(o, config.method) if mode != "complex" else "disable",
        usagemode=mode,
        direction=direction,
        **kw,
    )


def reference_reason(steps: Steps) -> str | None:
    """Why a run needs the reference engine (None: the fast engine does it).

    The fast engine factorises the propagation per view; the binary pre-filter and the
    on-axis conversion change the hologram once per run and commute with it, but the DC
    filter (a mask on the full propagated field), the WUT colour alignment and twin filter,
    the DR resize, the EmergImg kernel and the complex mode are not part of its
    factorisation.

    Parameters
    ----------
    steps : Steps

    Returns
    -------
    str or None
    """
    why = []
    if steps.wut:
        why.append("the WUT DC filter, colour alignment and twin filter (dataset wut_disp)")
    if steps.emergimg_fresnel:
        why.append("the EmergImg Fresnel kernel")
    if steps.lowresmode != "disable":
        why.append(f"the low-resolution mode ({steps.lowresmode})")
    if steps.usagemode == "complex":
        why.append("complex mode (the propagated field is saved)")
    if not why:
        return None
    return "the reference engine runs " + "; ".join(why)
