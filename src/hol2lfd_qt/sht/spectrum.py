"""The object spectrum on the Ewald sphere, ``O_s(b) = Σ_j A_j exp(-i k b·p_j)``.

Sampled on the Gauss–Legendre grid of :func:`~hol2lfd_qt.sht.transform.glq_grid`:

* point clouds by direct sums (chunked), or for large clouds by ducc0's type-3
  non-uniform FFT;
* voxel objects by ducc0's type-2 non-uniform FFT (uniform grid -> the grid directions),
  which is where the spherical method pays (docs/sht.md, "Cost" and "Measured speed").

The spectrum and why it determines the field: docs/sht.md, "Spectrum and field".
"""

from __future__ import annotations

import math

import numpy as np

from hol2lfd_qt.errors import SHTError
from hol2lfd_qt.progress import CancelToken, Progress, ProgressGen, check
from hol2lfd_qt.sht.objects import PointCloud, VoxelObject
from hol2lfd_qt.sht.transform import _nthreads, glq_grid

__all__ = ["directions", "object_spectrum", "spectrum_at", "NUFFT_EPSILON"]

#: Accuracy asked of the non-uniform FFTs (relative, double precision).
NUFFT_EPSILON = 1e-12


def directions(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Unit vectors ``(sinθ cosφ, sinθ sinφ, cosθ)`` of a (θ, φ) grid.

    Parameters
    ----------
    theta : ndarray, float, shape (nθ,)
        Colatitudes in radians.
    phi : ndarray, float, shape (nφ,)
        Longitudes in radians.

    Returns
    -------
    ndarray, float64, shape (nθ, nφ, 3)
        ``out[i, j]`` is the direction of ``(theta[i], phi[j])``.
    """
    st = np.sin(theta)[:, None]
    return np.stack(
        np.broadcast_arrays(
            st * np.cos(phi)[None, :], st * np.sin(phi)[None, :], np.cos(theta)[:, None]
        ),
        axis=-1,
    )


def _direct_sum(
    pc: PointCloud, b: np.ndarray, k: float, cancel: CancelToken | None, stage: str
) -> ProgressGen[np.ndarray]:
    """``Σ_j A_j exp(-i k b·p_j)`` for unit vectors ``b`` (M, 3), chunked over points."""
    m = b.shape[0]
    out = np.zeros(m, np.complex128)
    chunk = max(1, int(4_000_000 // max(m, 1)))
    pos = pc.positions * k
    for s in range(0, pc.n, chunk):
        check(cancel)
        ph = -(b @ pos[s : s + chunk].T)  # (M, c)
        e = np.empty(ph.shape, np.complex128)
        np.cos(ph, out=e.real)
        np.sin(ph, out=e.imag)
        out += e @ pc.amplitudes[s : s + chunk]
        yield Progress(stage, min(s + chunk, pc.n), pc.n, "spectrum (direct sums)")
    return out


def _nufft_points(pc: PointCloud, b: np.ndarray, k: float) -> np.ndarray:
    """``O_s`` at ``b`` (M, 3) by ducc0's type-3 NUFFT (points -> directions)."""
    from ducc0.nufft.experimental import nu2nu

    return nu2nu(
        points_in=np.ascontiguousarray(pc.amplitudes),
        coord_in=np.ascontiguousarray(pc.positions * k),
        coord_out=np.ascontiguousarray(b),
        forward=True,
        epsilon=NUFFT_EPSILON,
        nthreads=_nthreads(),
    )


def _nufft_voxels(vo: VoxelObject, b: np.ndarray, k: float) -> np.ndarray:
    """Type-2 NUFFT: voxel index n_i = j_i - N_i//2 (ducc0 centred order)."""
    from ducc0.nufft import u2nu

    shape = np.array(vo.values.shape)
    offset = (shape // 2 - (shape - 1) / 2) * vo.pitch_m + np.array(vo.center_m)
    coord = np.ascontiguousarray(b * (k * vo.pitch_m))
    vals = u2nu(
        grid=np.ascontiguousarray(vo.values),
        coord=coord,
        forward=True,
        epsilon=NUFFT_EPSILON,
        nthreads=_nthreads(),
    )
    return vals * np.exp(-1j * k * (b @ offset))


def _nufft_pays(pc: PointCloud, n_dirs: int, k: float) -> bool:
    """Whether ducc0's type-3 NUFFT beats direct sums for a point cloud.

    Its fine grid has about (2.4 k a)^3 cells whatever the number of points (measured:
    1.8 GB and 2.6 s at k a = 200, 12 GB and 25 s at k a = 400, 2 cores), while direct sums
    cost about 50 ns per point and direction. Used only when faster and under 1 GiB.
    """
    ka = k * float(np.sqrt((pc.positions**2).sum(axis=1)).max())
    return nufft_pays(ka, pc.n, n_dirs)


def nufft_pays(ka: float, n: int, n_dirs: int) -> bool:
    """:func:`_nufft_pays` from the sizes alone: ``k a``, points and directions
    (also used by the run's estimate, :mod:`hol2lfd_qt.sht.estimate`).

    Parameters
    ----------
    ka : float
        Wavenumber times the object's radius.
    n : int
        Point sources.
    n_dirs : int
        Directions (grid points) the spectrum is evaluated at.

    Returns
    -------
    bool
        True when the NUFFT is predicted at most half the direct sums' time and its grid
        under 1 GiB.
    """
    t_nufft = 2.6 * (ka / 200.0) ** 3 + 1e-7 * (n + n_dirs)
    mem_nufft = 16 * (2.4 * ka) ** 3
    t_direct = 5e-8 * n * n_dirs
    return t_nufft < 0.5 * t_direct and mem_nufft < 2**30


def spectrum_at(
    obj: PointCloud | VoxelObject,
    b: np.ndarray,
    *,
    wavelength_m: float,
    method: str = "auto",
    cancel: CancelToken | None = None,
    stage: str = "spectrum",
) -> ProgressGen[np.ndarray]:
    """The object spectrum ``O_s(b) = Σ_j A_j exp(-i k b·p_j)`` at arbitrary directions.

    Parameters
    ----------
    obj : PointCloud or VoxelObject
        The object (positions in metres).
    b : array_like, float, shape (M, 3) or (..., 3)
        Unit vectors (flattened to (M, 3)).
    wavelength_m : float
        Wavelength λ in metres, > 0.
    method : {"auto", "direct", "nufft"}
        "direct" (chunked sums), "nufft" (ducc0), or "auto" (NUFFT for voxel objects, and
        for point clouds where it is predicted faster and under 1 GiB; see
        :func:`_nufft_pays`). Voxel objects always use the NUFFT unless "direct".
    cancel : CancelToken, optional
        Checked between chunks.
    stage : str
        Stage name of the progress events.

    Returns
    -------
    ndarray, complex128, shape (M,)
        The spectrum at each direction (the generator's return value).

    Yields
    ------
    Progress
        Points done of all (direct sums), or one event for a NUFFT.

    Raises
    ------
    SHTError
        An unknown ``method``, ``wavelength_m`` not > 0, or ``obj`` of another type.
    Cancelled
        ``cancel`` was set.
    """
    if method not in ("auto", "direct", "nufft"):
        raise SHTError(f"method: expected 'auto', 'direct' or 'nufft', got {method!r}")
    if not (wavelength_m > 0 and math.isfinite(wavelength_m)):
        raise SHTError(f"wavelength_m: must be > 0, got {wavelength_m}")
    b = np.ascontiguousarray(np.asarray(b, np.float64).reshape(-1, 3))
    k = 2 * np.pi / wavelength_m
    if isinstance(obj, VoxelObject):
        if method == "direct":
            return (yield from _direct_sum(obj.as_point_cloud(), b, k, cancel, stage))
        check(cancel)
        out = _nufft_voxels(obj, b, k)
        yield Progress(stage, 1, 1, "spectrum (voxel NUFFT)")
        return out
    if not isinstance(obj, PointCloud):
        raise SHTError(f"object: expected a PointCloud or VoxelObject, got {type(obj).__name__}")
    if method == "nufft" or (method == "auto" and _nufft_pays(obj, b.shape[0], k)):
        check(cancel)
        out = _nufft_points(obj, b, k)
        yield Progress(stage, 1, 1, "spectrum (point NUFFT)")
        return out
    return (yield from _direct_sum(obj, b, k, cancel, stage))


def _direct_sum_rings(
    pc: PointCloud, theta: np.ndarray, phi: np.ndarray, k: float, cancel: CancelToken | None
) -> ProgressGen[np.ndarray]:
    """Direct sums on a grid symmetric about the equator (GLQ), half the exponentials.

    Rings θ and π − θ share ``sinθ``: ``exp(-ik b·p) = exp(-ik sinθ (x cosφ + y sinφ))
    exp(∓ik cosθ z)``, so each ring pair needs one (points × nφ) exponential.
    """
    nt, nphi = theta.size, phi.size
    out = np.zeros((nt, nphi), np.complex128)
    chunk = max(1, int(2_000_000 // nphi))
    cphi, sphi = np.cos(phi), np.sin(phi)
    n_pairs = (nt + 1) // 2
    total = pc.n * n_pairs
    done = 0
    for s in range(0, pc.n, chunk):
        pos = pc.positions[s : s + chunk]
        amp = pc.amplitudes[s : s + chunk]
        rho_c = k * (pos[:, 0:1] * cphi[None, :] + pos[:, 1:2] * sphi[None, :])  # (c, nφ)
        kz = k * pos[:, 2]
        ph = np.empty_like(rho_c)
        e = np.empty(rho_c.shape, np.complex128)
        for i in range(n_pairs):
            check(cancel)
            j = nt - 1 - i
            np.multiply(rho_c, -np.sin(theta[i]), out=ph)
            np.cos(ph, out=e.real)
            np.sin(ph, out=e.imag)
            ct = np.cos(theta[i])
            out[i] += (amp * np.exp(-1j * kz * ct)) @ e
            if j != i:
                out[j] += (amp * np.exp(1j * kz * ct)) @ e
            done += pos.shape[0]
            if i % 16 == 15 or i == n_pairs - 1:
                yield Progress("spectrum", done, total, "spectrum (direct sums)")
    return out


def object_spectrum(
    obj: PointCloud | VoxelObject,
    *,
    wavelength_m: float,
    lmax: int,
    method: str = "auto",
    cancel: CancelToken | None = None,
) -> ProgressGen[np.ndarray]:
    """The object spectrum ``O_s`` sampled on the GLQ grid of degree ``lmax``.

    Point clouds by direct sums use the ring-pair sharing of :func:`_direct_sum_rings`
    unless the NUFFT is chosen (see :func:`spectrum_at`).

    Parameters
    ----------
    obj : PointCloud or VoxelObject
        The object (positions in metres).
    wavelength_m : float
        Wavelength λ in metres, > 0.
    lmax : int
        Degree of the grid (:func:`~hol2lfd_qt.sht.transform.glq_grid`).
    method : {"auto", "direct", "nufft"}
        As in :func:`spectrum_at`.
    cancel : CancelToken, optional
        Checked between chunks and rings.

    Returns
    -------
    ndarray, complex128, shape (lmax+1, 2 lmax+1)
        ``out[i, j] = O_s(b(θ_i, φ_j))`` (the generator's return value).

    Yields
    ------
    Progress
        Stage "spectrum".

    Raises
    ------
    SHTError
        As :func:`spectrum_at`, or ``lmax`` not an integer >= 0.
    Cancelled
        ``cancel`` was set.
    """
    theta, phi = glq_grid(lmax)
    if isinstance(obj, PointCloud) and method in ("auto", "direct") and wavelength_m > 0:
        k = 2 * np.pi / wavelength_m
        if not (method == "auto" and _nufft_pays(obj, theta.size * phi.size, k)):
            return (yield from _direct_sum_rings(obj, theta, phi, k, cancel))
    b = directions(theta, phi).reshape(-1, 3)
    vals = yield from spectrum_at(obj, b, wavelength_m=wavelength_m, method=method, cancel=cancel)
    return vals.reshape(theta.size, phi.size)
