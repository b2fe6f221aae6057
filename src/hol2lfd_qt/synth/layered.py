"""Layered scenes: textured planes with random phase, propagated with occlusion.

Each layer is an opaque textured plane (amplitude texture, mask of where it is opaque) at
a known depth. The field is built from the back layer forwards: the field arriving at a
layer is blocked where that layer is opaque, the layer's own diffuse field (texture ×
random phase, band-limited to a cone of directions) is added, and the sum travels on to
the next layer and finally to the hologram plane. Computed on a 2× zero-padded grid so
light leaving the hologram area does not wrap back into it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hol2lfd_qt.errors import InvalidValue
from hol2lfd_qt.hologram import BCOM_WAVELENGTHS_M, Hologram


@dataclass(frozen=True, eq=False)
class Layer:
    """An opaque textured plane at ``depth_m`` (> 0, NRSH convention).

    Parameters
    ----------
    depth_m : float
        Distance from the hologram plane in metres, > 0.
    amplitude : ndarray, float, shape (H, W, C) or (H, W)
        Reflectance per channel in [0, 1].
    mask : ndarray, bool, shape (H, W)
        Where the plane is opaque (blocks light from behind).
    name : str
        Label.
    """

    depth_m: float
    amplitude: np.ndarray
    mask: np.ndarray
    name: str = "layer"


def _freq_sq(shape, pitch):
    """``fx² + fy²`` (1/m²) of the FFT grid of ``shape`` at ``pitch`` metres."""
    fy = np.fft.fftfreq(shape[0], pitch)
    fx = np.fft.fftfreq(shape[1], pitch)
    return fx[None, :] ** 2 + fy[:, None] ** 2


def _propagate(u: np.ndarray, f2: np.ndarray, wavelength: float, distance: float) -> np.ndarray:
    """Free-space propagation by ``distance`` in the exp(+ikz) convention (float64 phase)."""
    import scipy.fft as sfft

    arg = 1.0 / wavelength**2 - f2
    prop = arg > 0
    kz = np.sqrt(np.where(prop, arg, 0.0))
    tf = np.where(prop, np.exp(2j * np.pi * distance * kz), 0).astype(np.complex64)
    spec = sfft.fft2(u, workers=-1)
    spec *= tf
    return sfft.ifft2(spec, workers=-1, overwrite_x=True)


def layered_hologram(
    layers: Sequence[Layer],
    *,
    pitch_m: float = 0.4e-6,
    wavelengths_m: Sequence[float] = BCOM_WAVELENGTHS_M,
    max_angle_deg: float = 35.0,
    seed: int = 0,
    name: str = "layered",
    pad: int = 2,
) -> Hologram:
    """The hologram of ``layers`` (any order; sorted back to front internally).

    Parameters
    ----------
    layers : sequence of Layer
        All with the hologram's shape (H, W).
    pitch_m, wavelengths_m : float, sequence of float
        Sampling pitch (square pixels) and one channel per wavelength, metres.
    max_angle_deg : float
        Half-angle of the cone each diffuse surface scatters into (also capped at 0.95 of
        each colour's Nyquist angle), so the hologram is alias-free.
    seed : int
        Seed of the random diffuser phases; the same seed gives the same hologram.
    pad : int
        Zero-padding factor of the computation grid; ``name`` names the hologram.

    Returns
    -------
    Hologram
        complex64 (H, W, C), scaled so the largest amplitude over all channels is 1.

    Raises
    ------
    ValueError
        No layer, layers of different shapes, or a depth <= 0 m.
    """
    if not layers:
        raise InvalidValue("layered_hologram needs at least one layer")
    shape = layers[0].mask.shape
    for lay in layers:
        if lay.mask.shape != shape or lay.amplitude.shape[:2] != shape:
            raise InvalidValue("all layers must have the same (H, W) shape")
        if lay.depth_m <= 0:
            raise InvalidValue(f"layer depth must be > 0 m, got {lay.depth_m}")
    h, w = shape
    ph, pw = pad * h, pad * w
    r0, c0 = (ph - h) // 2, (pw - w) // 2
    f2 = _freq_sq((ph, pw), pitch_m)
    rng = np.random.default_rng(seed)
    order = sorted(layers, key=lambda lay: -lay.depth_m)  # back first
    out = np.zeros((h, w, len(wavelengths_m)), dtype=np.complex64)
    for c, lam in enumerate(wavelengths_m):
        sin_cut = min(np.sin(np.radians(max_angle_deg)), 0.95 * lam / (2 * pitch_m))
        pupil = (f2 <= (sin_cut / lam) ** 2).astype(np.complex64)
        u = None
        prev_depth = None
        for lay in order:
            amp = lay.amplitude if lay.amplitude.ndim == 2 else lay.amplitude[:, :, c]
            if u is not None:
                u = _propagate(u, f2, lam, prev_depth - lay.depth_m)
                u[r0 : r0 + h, c0 : c0 + w][lay.mask] = 0
            src = np.zeros((ph, pw), dtype=np.complex64)
            phase = rng.uniform(0, 2 * np.pi, size=shape)
            src[r0 : r0 + h, c0 : c0 + w] = (amp * lay.mask) * np.exp(1j * phase)
            import scipy.fft as sfft

            spec = sfft.fft2(src, workers=-1)
            spec *= pupil
            src = sfft.ifft2(spec, workers=-1, overwrite_x=True)
            u = src if u is None else u + src
            prev_depth = lay.depth_m
        u = _propagate(u, f2, lam, prev_depth)
        out[:, :, c] = u[r0 : r0 + h, c0 : c0 + w]
    peak = float(np.abs(out).max())
    if peak > 0:
        out /= peak
    return Hologram(
        field=out, pitch=(pitch_m, pitch_m), wavelengths=tuple(wavelengths_m), name=name
    )


def _die_face(n: int, pips: int, *, pip_radius: float = 0.09) -> np.ndarray:
    """An n×n die face texture (1 = face, 0 = pip), ``pips`` in 1..6."""
    yy, xx = (np.mgrid[0:n, 0:n] + 0.5) / n
    spots = {
        1: [(0.5, 0.5)],
        2: [(0.27, 0.27), (0.73, 0.73)],
        3: [(0.25, 0.25), (0.5, 0.5), (0.75, 0.75)],
        4: [(0.27, 0.27), (0.27, 0.73), (0.73, 0.27), (0.73, 0.73)],
        5: [(0.25, 0.25), (0.25, 0.75), (0.5, 0.5), (0.75, 0.25), (0.75, 0.75)],
        6: [(0.25, 0.27), (0.5, 0.27), (0.75, 0.27), (0.25, 0.73), (0.5, 0.73), (0.75, 0.73)],
    }[pips]
    face = np.ones((n, n))
    for sy, sx in spots:
        face[(yy - sy) ** 2 + (xx - sx) ** 2 < pip_radius**2] = 0.0
    return face


def demo_layers(size: int, *, focus_m: float, rng_seed: int = 0) -> list[Layer]:
    """The demo scene at ``size``²: two dice faces and a checkered table behind them.

    Depths relative to ``focus_m`` (the scaled thesis distance): front die 0.8·z,
    middle die 1.0·z (in focus at the preset distance), table 1.25·z.

    Parameters
    ----------
    size : int
        Side of every layer in samples.
    focus_m : float
        The reconstruction distance z in metres (e.g. :func:`scaled_distance`).
    rng_seed : int
        Seed of the dice texture noise.

    Returns
    -------
    list of Layer
        Table (RGB, opaque everywhere), die5, die3: amplitudes (size, size, 3).
    """
    n = size
    rng = np.random.default_rng(rng_seed)
    layers = []
    # Back: checkered table with a soft vignette.
    yy, xx = (np.mgrid[0:n, 0:n] + 0.5) / n
    check = ((np.floor(xx * 8) + np.floor(yy * 8)) % 2).astype(float)
    vign = np.clip(1.2 - 1.6 * ((xx - 0.5) ** 2 + (yy - 0.5) ** 2), 0, 1)
    table = (0.25 + 0.35 * check) * vign
    tex = np.stack([table * 0.55, table * 0.75, table * 1.0], axis=-1)
    layers.append(Layer(1.25 * focus_m, tex, np.ones((n, n), bool), "table"))

    def place(side_frac, cx_frac, cy_frac, pips, colour, pip_colour):
        side = int(round(side_frac * n))
        face = _die_face(side, pips)
        amp = np.zeros((n, n, 3))
        mask = np.zeros((n, n), bool)
        r = int(round((0.5 - cy_frac) * n - side / 2))
        c = int(round((0.5 + cx_frac) * n - side / 2))
        body = face[:, :, None] * np.asarray(colour) + (1 - face[:, :, None]) * np.asarray(
            pip_colour
        )
        body *= 0.85 + 0.15 * rng.random((side, side, 1))
        amp[r : r + side, c : c + side] = body
        mask[r : r + side, c : c + side] = True
        return amp, mask

    amp, mask = place(0.30, 0.10, 0.06, 5, (0.95, 0.92, 0.85), (0.05, 0.05, 0.08))
    layers.append(Layer(1.0 * focus_m, amp, mask, "die5"))
    amp, mask = place(0.22, -0.17, -0.14, 3, (0.90, 0.12, 0.10), (0.95, 0.95, 0.95))
    layers.append(Layer(0.8 * focus_m, amp, mask, "die3"))
    return layers
