"""Point-source holograms by exact summation of spherical waves."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hol2lfd_qt.errors import InvalidValue
from hol2lfd_qt.hologram import BCOM_WAVELENGTHS_M, Hologram

#: Thesis geometry for dices4k: z = 1.7 mm at 4096 samples of 0.4 µm.
THESIS_DISTANCE_M = 1.7e-3
THESIS_SIZE = 4096


def scaled_distance(size: int, *, pitch_m: float = 0.4e-6) -> float:
    """The thesis distance scaled to a hologram of ``size`` samples.

    z = 1.7 mm × (size·pitch) / (4096 · 0.4 µm), so θ ±20° with ψ = 6° still fits (the
    demo scaling of docs/user_guide.md, ``--demo-size``).

    Parameters
    ----------
    size : int
        Hologram width in samples.
    pitch_m : float
        Sampling pitch in metres.

    Returns
    -------
    float
        Reconstruction distance z in metres.

    Examples
    --------
    >>> round(scaled_distance(2048) * 1e3, 6)
    0.85
    """
    return THESIS_DISTANCE_M * (size * pitch_m) / (THESIS_SIZE * 0.4e-6)


@dataclass(frozen=True)
class PointSource:
    """A point at (x, y) metres from the hologram centre (x right, y up), depth z > 0.

    Parameters
    ----------
    x, y : float
        Lateral position in metres.
    z : float
        Depth in metres, > 0 (NRSH convention: refocuses at +z).
    amplitude : complex or sequence of complex
        One complex amplitude, or one per channel.
    """

    x: float
    y: float
    z: float
    amplitude: complex | Sequence[complex] = 1.0


def point_cloud_hologram(
    points: Sequence[PointSource],
    *,
    shape: tuple[int, int] = (512, 512),
    pitch_m: float = 0.4e-6,
    wavelengths_m: Sequence[float] = BCOM_WAVELENGTHS_M,
    antialias: bool = True,
    name: str = "points",
) -> Hologram:
    """Sum spherical waves A exp(ikr)/r of ``points`` on the hologram grid.

    Parameters
    ----------
    points : sequence of PointSource
        Depth ``z`` > 0 in metres (NRSH convention: refocuses at +z).
    shape : (H, W)
        Samples; row 0 is the top.
    pitch_m : float
        Sampling pitch (square pixels).
    wavelengths_m : sequence of float
        One channel per wavelength.
    antialias : bool
        Zero each wave where its local spatial frequency exceeds 0.95 × Nyquist (with a
        smooth edge), so the sampled field is not aliased — what a band-limited recording
        would hold.

    name : str
        Name of the hologram.

    Returns
    -------
    Hologram
        complex64 (H, W, C); each channel normalised so the strongest point has peak
        amplitude 1 at its nearest sample.

    Raises
    ------
    ValueError
        No points, or a point with depth ``z <= 0``.

    Examples
    --------
    >>> h = point_cloud_hologram([PointSource(0, 0, 2e-4)], shape=(64, 64))
    >>> h.field.shape
    (64, 64, 3)
    """
    if not points:
        raise InvalidValue("point_cloud_hologram needs at least one point")
    h, w = shape
    x = (np.arange(w) - w / 2) * pitch_m
    y = (h / 2 - np.arange(h)) * pitch_m
    xx, yy = np.meshgrid(x, y)
    field = np.zeros((h, w, len(wavelengths_m)), dtype=np.complex64)
    for c, lam in enumerate(wavelengths_m):
        k = 2 * np.pi / lam
        acc = np.zeros((h, w), dtype=np.complex128)
        sin_max = lam / (2 * pitch_m)
        for p in points:
            if p.z <= 0:
                raise InvalidValue(f"point depth must be > 0 m, got {p.z}")
            amp = np.atleast_1d(np.asarray(p.amplitude, dtype=np.complex128))
            a = amp[c] if amp.size > 1 else amp[0]
            rho2 = (xx - p.x) ** 2 + (yy - p.y) ** 2
            r = np.sqrt(rho2 + p.z**2)
            wave = a * np.exp(1j * k * r) / r
            if antialias and sin_max < 1:
                # Local frequency along x is sin(angle)/λ with sin = Δx / r, same for y.
                sx = np.abs(xx - p.x) / r
                sy = np.abs(yy - p.y) / r
                lim = 0.95 * sin_max
                wave *= _soft_step(lim - sx, 0.03 * lim) * _soft_step(lim - sy, 0.03 * lim)
            acc += wave
        field[:, :, c] = acc * (min(p.z for p in points))
    return Hologram(
        field=field, pitch=(pitch_m, pitch_m), wavelengths=tuple(wavelengths_m), name=name
    )


def _soft_step(d: np.ndarray, width: float) -> np.ndarray:
    """0 for d < −width, 1 for d > width, raised cosine in between."""
    t = np.clip((d + width) / (2 * width), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * t)
