"""Sweep parameters: one frozen dataclass, validated in one place.

The GUI edits one, the CLI parses into one, presets load into one. Angles are in degrees
(they are user-facing), distances in metres.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.fields import ENGINES, SWEEP_FIELDS, VIEW_MODELS, check  # noqa: F401 (re-exported)


@dataclass(frozen=True)
class AngleAperture:
    """A synthetic aperture given as the half-angle ψ in degrees (0: the whole hologram).

    >>> AngleAperture(6).engine_value, AngleAperture(0).whole
    (6.0, True)
    """

    deg: float

    def __post_init__(self):
        object.__setattr__(self, "deg", check("aperture_deg", self.deg, where="aperture"))

    @property
    def whole(self) -> bool:
        """True for ψ = 0 (no aperture)."""
        return self.deg == 0

    @property
    def engine_value(self) -> float:
        """What the engines' ``aperture_deg`` takes: ψ in degrees."""
        return self.deg

    def __str__(self) -> str:
        return f"{self.deg:g}"


@dataclass(frozen=True)
class PixelAperture:
    """NRSH's pixel-mode aperture: a window of ``rows`` x ``cols`` hologram samples,
    placed by a :class:`PixelPosition`.

    >>> PixelAperture(2048, 1024).engine_value, str(PixelAperture(8, 8))
    ((2048, 1024), '8x8')
    """

    rows: int
    cols: int

    def __post_init__(self):
        for name in ("rows", "cols"):
            object.__setattr__(
                self, name, check("aperture_px", getattr(self, name), where=f"aperture {name}")
            )

    whole = False

    @property
    def engine_value(self) -> tuple[int, int]:
        """What the engines' ``aperture_deg`` takes in pixel mode: ``(rows, cols)``."""
        return (self.rows, self.cols)

    def __str__(self) -> str:
        return f"{self.rows}x{self.cols}"


#: An aperture: an angle, or a pixel window.
Aperture = AngleAperture | PixelAperture


@dataclass(frozen=True)
class ViewAngles:
    """Where a view looks from: θ (horizontal, positive right) and φ (vertical, positive
    up), degrees."""

    h_deg: float = 0.0
    v_deg: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "h_deg", check("h_angle_deg", self.h_deg, where="h_angle"))
        object.__setattr__(self, "v_deg", check("v_angle_deg", self.v_deg, where="v_angle"))

    @property
    def engine_value(self) -> tuple[float, float]:
        """The engines' ``(h_angle_deg, v_angle_deg)``."""
        return (self.h_deg, self.v_deg)


@dataclass(frozen=True)
class PixelPosition:
    """Where a pixel-mode window sits: h (positive right) and v (positive up) in [−1, 1]."""

    h: float = 0.0
    v: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "h", check("h_pos", self.h, where="h_pos"))
        object.__setattr__(self, "v", check("v_pos", self.v, where="v_pos"))

    @property
    def engine_value(self) -> tuple[float, float]:
        """The engines' ``(h_angle_deg, v_angle_deg)`` arguments, which in pixel mode hold
        the position (NRSH's convention)."""
        return (self.h, self.v)


#: Where one view is: angles, or a pixel-mode position.
Viewpoint = ViewAngles | PixelPosition


def aperture_of(value) -> Aperture:
    """The tagged aperture of a legacy value: degrees, or ``(rows, cols)``.

    >>> aperture_of(6), aperture_of((8, 16))
    (AngleAperture(deg=6.0), PixelAperture(rows=8, cols=16))

    Parameters
    ----------
    value : float, (int, int), AngleAperture or PixelAperture
        ψ in degrees, or NRSH's ``(rows, cols)``.

    Returns
    -------
    AngleAperture or PixelAperture
    """
    if isinstance(value, AngleAperture | PixelAperture):
        return value
    if isinstance(value, tuple | list) and len(value) == 2:
        return PixelAperture(*value)
    return AngleAperture(value)


def resolve_engine(engine: str, view: str = "perspective", aperture=0.0) -> str:
    """``auto`` → ``fast``, except where only the reference engine applies:
    ``nrsh-orthographic`` (NRSH parity) and pixel-mode apertures ``(h_px, w_px)``.

    Parameters
    ----------
    engine : str
        "auto", "fast" or "reference".
    view : str
        "perspective", "orthographic" or "nrsh-orthographic".
    aperture : AngleAperture, PixelAperture, float or (int, int)
        The aperture (degrees or pixel window).

    Returns
    -------
    str
        "fast" or "reference".
    """
    if engine != "auto":
        return engine
    if isinstance(aperture, PixelAperture):
        return "reference"
    if isinstance(aperture, AngleAperture):
        aperture = aperture.deg
    if view == "nrsh-orthographic" or not isinstance(aperture, int | float):
        return "reference"
    return "fast"


@dataclass(frozen=True)
class SweepParams:
    """The Hol2LFD angle sweep.

    Parameters
    ----------
    distance_m : float
        Reconstruction distance z (NRSH sign convention: BCOM scenes are at z > 0).
    h_range_deg, v_range_deg : (float, float)
        θmin, θmax (horizontal, positive to the right) and φmin, φmax (vertical, positive up).
    cols, rows : int
        Quilt layout N_h × N_v; the number of views is N_h · N_v.
    aperture_deg : float
        Synthetic-aperture half-angle ψ; 0 uses the whole hologram.
    view : str
        ``perspective`` (NRSH default), ``orthographic`` (physical) or ``nrsh-orthographic``.
    engine : str
        ``reference`` (NRSH-exact), ``fast``, or ``auto`` (the default): ``fast`` unless the
        view model is ``nrsh-orthographic``, which needs the reference engine.
    grid : bool
        False: one sweep θ_i = linspace(θmin, θmax, N), φ_i = linspace(φmin, φmax, N)
        (the Portrait has horizontal parallax only). True: θ over columns, φ over rows.
    skip_out_of_bounds : bool
        Skip views whose aperture leaves the hologram instead of refusing the sweep.
    float64_phase : bool
        Reference engine: evaluate the ASM phase in float64 instead of NRSH's float32.
    """

    distance_m: float
    h_range_deg: tuple[float, float] = (-20.0, 20.0)
    v_range_deg: tuple[float, float] = (0.0, 0.0)
    cols: int = 8
    rows: int = 6
    aperture_deg: float = 6.0
    view: str = "perspective"
    engine: str = "auto"
    grid: bool = False
    skip_out_of_bounds: bool = False
    float64_phase: bool = False

    def __post_init__(self):
        for f in SWEEP_FIELDS:
            if f.name == "engine":
                continue
            object.__setattr__(self, f.name, f.check(getattr(self, f.name)))
        object.__setattr__(self, "engine", resolve_engine(self.engine, self.view))
        if self.engine not in ENGINES:
            raise ParameterError(
                f"expected one of {', '.join(ENGINES)}, got {self.engine!r}", field="engine"
            )

    @property
    def aperture(self) -> AngleAperture:
        """ψ as a tagged :class:`AngleAperture` (a sweep's aperture is an angle)."""
        return AngleAperture(self.aperture_deg)

    @property
    def n_views(self) -> int:
        """Number of views, cols × rows."""
        return self.cols * self.rows

    def angles_deg(self) -> list[tuple[float, float]]:
        """(θ_i, φ_i) for quilt tile i = 0 … N−1 (tile 0 bottom-left, row-major from the bottom).

        Returns
        -------
        list of (float, float)
            (θ, φ) per tile, degrees.
        """
        n = self.n_views
        if not self.grid:
            h = np.linspace(*self.h_range_deg, n)
            v = np.linspace(*self.v_range_deg, n)
            return [(float(a), float(b)) for a, b in zip(h, v, strict=True)]
        h = np.linspace(*self.h_range_deg, self.cols)
        v = np.linspace(*self.v_range_deg, self.rows)
        return [(float(h[i % self.cols]), float(v[i // self.cols])) for i in range(n)]

    def replace(self, **changes) -> SweepParams:
        """A copy with ``changes`` applied (``__post_init__`` validates it).

        Parameters
        ----------
        **changes : keyword arguments
            Field values.

        Returns
        -------
        SweepParams
            The copy.
        """
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """The fields as a JSON-ready dict (tuples as lists).

        Returns
        -------
        dict
            Field -> value.
        """
        d = asdict(self)
        d["h_range_deg"] = list(self.h_range_deg)
        d["v_range_deg"] = list(self.v_range_deg)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> SweepParams:
        """The inverse of :meth:`to_dict`; unknown fields and a missing distance are refused.

        Parameters
        ----------
        d : dict
            Field -> value.

        Returns
        -------
        SweepParams
            The parameters.
        Raises
        ------
        ParameterError
            Naming the field.
        """
        known = {f for f in cls.__dataclass_fields__}
        unknown = set(d) - known
        if unknown:
            raise ParameterError(
                f"unknown sweep parameter(s): {', '.join(sorted(unknown))}",
                field=sorted(unknown)[0],
            )
        if "distance_m" not in d:
            raise ParameterError("missing", field="distance_m")
        d = dict(d)
        for k in ("h_range_deg", "v_range_deg"):
            if k in d:
                d[k] = tuple(d[k])
        return cls(**d)
