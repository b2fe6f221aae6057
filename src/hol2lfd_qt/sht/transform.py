"""Complex spherical-harmonic transforms on the Gauss–Legendre grid, with three backends.

Coefficients are always held in the pyshtools complex layout: ``cilm`` complex128 of shape
``(2, lmax+1, lmax+1)``, orthonormal (``norm=4``) without the Condon–Shortley phase
(``csphase=1``); ``cilm[0, l, m]`` is order ``+m``, ``cilm[1, l, m]`` order ``-m``.
Grids are ``(lmax+1, 2 lmax+1)``: rows at the colatitudes of :func:`glq_grid`, columns at
longitudes ``2π j / (2 lmax + 1)``. The grid, the layouts and their conversion are set out
in docs/sht.md, "Band limit and grid" and "Coefficient layouts"; rotation in "Rotation".

Backends
--------
``"ducc0"``
    ducc0 directly: a complex field is two real maps (real and imaginary part), each with
    healpy-ordered ``a_lm`` (m >= 0, Condon–Shortley phase). Converted to/from ``cilm``
    in O(lmax²). Fastest (see docs/sht.md); the default.
``"pyshtools"``
    pyshtools' complex GLQ routines with its ducc backend.
``"pyshtools-fortran"``
    pyshtools' Fortran (SHTOOLS) routines.
"""

from __future__ import annotations

import math
import os
from functools import lru_cache

import numpy as np

from hol2lfd_qt.errors import SHTError

__all__ = [
    "BACKENDS",
    "DEFAULT_BACKEND",
    "glq_grid",
    "analysis",
    "synthesis",
    "evaluate",
    "apply_multiplier",
    "rotate",
    "euler_matrix",
    "cilm_to_pair",
    "pair_to_cilm",
]

BACKENDS = ("ducc0", "pyshtools", "pyshtools-fortran")
DEFAULT_BACKEND = "ducc0"


def _nthreads() -> int:
    """Worker threads for ducc0: the CPU count, at most 8."""
    return max(1, min(os.cpu_count() or 1, 8))


def _check_backend(backend: str) -> None:
    """Raise :class:`SHTError` unless ``backend`` is one of :data:`BACKENDS`."""
    if backend not in BACKENDS:
        raise SHTError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")


def _psh_module(backend: str):
    """pyshtools' backend module for "pyshtools" (ducc) or "pyshtools-fortran" (shtools)."""
    from pyshtools.backends import backend_module

    if backend == "pyshtools":
        return backend_module("ducc", nthreads=_nthreads())
    return backend_module("shtools")


@lru_cache(maxsize=16)
def _glq(lmax: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(theta, phi, cos theta, GL weights) of degree ``lmax``, read-only and cached."""
    from scipy.special import roots_legendre

    # the Gauss–Legendre nodes of pyshtools' SHGLQ (cos colatitude, north first), without
    # importing pyshtools for the ducc0 backend
    x, wx = roots_legendre(lmax + 1)
    zero, w = np.ascontiguousarray(x[::-1]), np.ascontiguousarray(wx[::-1])
    theta = np.arccos(zero)
    phi = 2 * np.pi * np.arange(2 * lmax + 1) / (2 * lmax + 1)
    for a in (zero, w, theta, phi):
        a.setflags(write=False)
    return theta, phi, zero, w


def glq_grid(lmax: int) -> tuple[np.ndarray, np.ndarray]:
    """The Gauss–Legendre grid of degree ``lmax`` (docs/sht.md, "Band limit and grid").

    Parameters
    ----------
    lmax : int
        Degree, >= 0.

    Returns
    -------
    theta : ndarray, float64, shape (lmax+1,)
        Colatitudes in radians, increasing (north first); ``cos theta`` are the roots of
        ``P_{lmax+1}`` (the nodes of pyshtools' ``SHGLQ``). Read-only.
    phi : ndarray, float64, shape (2 lmax+1,)
        Longitudes ``2π j / (2 lmax + 1)`` in radians. Read-only.

    Raises
    ------
    SHTError
        ``lmax`` not an integer >= 0.
    """
    if int(lmax) != lmax or lmax < 0:
        raise SHTError(f"lmax: must be an integer >= 0, got {lmax}")
    theta, phi, _, _ = _glq(int(lmax))
    return theta, phi


# ----------------------------------------------------------------- layout conversions
def _mstart(lmax: int) -> np.ndarray:
    """Index of ``a_{m,m}`` for each m in the healpy order: ``m (2 lmax + 1 - m) / 2``."""
    m = np.arange(lmax + 1)
    return m * (2 * lmax + 1 - m) // 2


@lru_cache(maxsize=8)
def _lm_index(lmax: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(l, m, sign (-1)^m) of every healpy-ordered a_lm (m >= 0)."""
    mm = np.repeat(np.arange(lmax + 1), np.arange(lmax + 1, 0, -1))
    ll = np.arange(mm.size) - _mstart(lmax)[mm]
    sign = np.where(mm % 2 == 1, -1.0, 1.0)
    for a in (ll, mm, sign):
        a.setflags(write=False)
    return ll, mm, sign


def cilm_to_pair(cilm: np.ndarray) -> np.ndarray:
    """pyshtools complex coefficients -> healpy ``a_lm`` of the real and imaginary maps.

    The conversion of docs/sht.md, "Coefficient layouts".

    Parameters
    ----------
    cilm : ndarray, complex, shape (2, lmax+1, lmax+1)
        Coefficients of a complex field (``norm=4, csphase=1``).

    Returns
    -------
    ndarray, complex128, shape (2, (lmax+1)(lmax+2)/2)
        Row 0: ``a_lm`` of the real part, row 1: of the imaginary part (m >= 0, healpy
        order, Condon–Shortley phase, as ducc0 takes them).
    """
    lmax = cilm.shape[1] - 1
    ll, mm, sign = _lm_index(lmax)
    p = sign * cilm[0, ll, mm]  # a^r + i a^i
    q = cilm[1, ll, mm]  # conj(a^r) + i conj(a^i)   (m > 0)
    q = np.where(mm == 0, p, q)  # m = 0: a^r, a^i real
    out = np.empty((2, ll.size), np.complex128)
    out[0] = 0.5 * (p + np.conj(q))
    out[1] = -0.5j * (p - np.conj(q))
    out[:, mm == 0] = out[:, mm == 0].real
    return out


def pair_to_cilm(pair: np.ndarray, lmax: int) -> np.ndarray:
    """Inverse of :func:`cilm_to_pair`.

    Parameters
    ----------
    pair : ndarray, complex, shape (2, (lmax+1)(lmax+2)/2)
        healpy ``a_lm`` of the real (row 0) and imaginary (row 1) maps.
    lmax : int
        Degree of the expansion.

    Returns
    -------
    ndarray, complex128, shape (2, lmax+1, lmax+1)
        pyshtools complex coefficients (``norm=4, csphase=1``).
    """
    ll, mm, sign = _lm_index(lmax)
    cilm = np.zeros((2, lmax + 1, lmax + 1), np.complex128)
    cilm[0, ll, mm] = sign * (pair[0] + 1j * pair[1])
    neg = mm > 0
    cilm[1, ll[neg], mm[neg]] = np.conj(pair[0, neg]) + 1j * np.conj(pair[1, neg])
    return cilm


# ----------------------------------------------------------------------- transforms
def analysis(grid: np.ndarray, *, backend: str = DEFAULT_BACKEND) -> np.ndarray:
    """Complex spherical-harmonic analysis of a field on the GLQ grid.

    Exact for fields of degree <= lmax (docs/sht.md, "Band limit and grid").

    Parameters
    ----------
    grid : array_like, complex, shape (lmax+1, 2 lmax+1)
        Field at the points of :func:`glq_grid` (``lmax`` is read from the shape).
    backend : {"ducc0", "pyshtools", "pyshtools-fortran"}
        Transform library (module docstring).

    Returns
    -------
    ndarray, complex128, shape (2, lmax+1, lmax+1)
        Coefficients in the pyshtools complex layout.

    Raises
    ------
    SHTError
        An unknown ``backend``, or ``grid`` not of shape (lmax+1, 2 lmax+1).
    """
    _check_backend(backend)
    grid = np.asarray(grid)
    lmax = grid.shape[0] - 1
    if grid.ndim != 2 or grid.shape[1] != 2 * lmax + 1:
        raise SHTError(f"grid: expected shape (lmax+1, 2 lmax+1), got {grid.shape}")
    grid = grid.astype(np.complex128, copy=False)
    if backend == "ducc0":
        import ducc0

        pair = np.empty((2, (lmax + 1) * (lmax + 2) // 2), np.complex128)
        for i, part in enumerate((grid.real, grid.imag)):
            ducc0.sht.analysis_2d(
                map=np.ascontiguousarray(part)[None],
                spin=0,
                lmax=lmax,
                geometry="GL",
                nthreads=_nthreads(),
                alm=pair[i : i + 1],
            )
        return pair_to_cilm(pair, lmax)
    mod = _psh_module(backend)
    _, _, zero, w = _glq(lmax)
    return mod.SHExpandGLQC(grid, w, zero, norm=4, csphase=1)


def synthesis(cilm: np.ndarray, *, backend: str = DEFAULT_BACKEND) -> np.ndarray:
    """Complex spherical-harmonic synthesis on the GLQ grid (inverse of :func:`analysis`).

    Parameters
    ----------
    cilm : ndarray, complex, shape (2, lmax+1, lmax+1)
        Coefficients in the pyshtools complex layout.
    backend : {"ducc0", "pyshtools", "pyshtools-fortran"}
        Transform library.

    Returns
    -------
    ndarray, complex128, shape (lmax+1, 2 lmax+1)
        The field at the points of :func:`glq_grid`.

    Raises
    ------
    SHTError
        An unknown ``backend``.
    """
    _check_backend(backend)
    lmax = cilm.shape[1] - 1
    if backend == "ducc0":
        import ducc0

        pair = cilm_to_pair(cilm)
        out = np.empty((lmax + 1, 2 * lmax + 1), np.complex128)
        parts = []
        for i in range(2):
            parts.append(
                ducc0.sht.synthesis_2d(
                    alm=pair[i : i + 1],
                    spin=0,
                    lmax=lmax,
                    geometry="GL",
                    ntheta=lmax + 1,
                    nphi=2 * lmax + 1,
                    nthreads=_nthreads(),
                )[0]
            )
        out.real = parts[0]
        out.imag = parts[1]
        return out
    mod = _psh_module(backend)
    _, _, zero, _ = _glq(lmax)
    return mod.MakeGridGLQC(cilm, zero, norm=4, csphase=1)


def evaluate(
    cilm: np.ndarray, theta: np.ndarray, phi: np.ndarray, *, backend: str = DEFAULT_BACKEND
) -> np.ndarray:
    """Evaluate the expansion at arbitrary directions (colatitude, longitude in radians).

    ``"ducc0"`` uses ``synthesis_general`` (a non-uniform SHT, accuracy 1e-13); the
    pyshtools backends use ``MakeGridPointC`` (exact, O(lmax²) per point).

    Parameters
    ----------
    cilm : ndarray, complex, shape (2, lmax+1, lmax+1)
        Coefficients in the pyshtools complex layout.
    theta, phi : array_like, float
        Colatitudes and longitudes in radians, broadcast together (longitudes taken
        modulo 2π).
    backend : {"ducc0", "pyshtools", "pyshtools-fortran"}
        Transform library.

    Returns
    -------
    ndarray, complex128, shape broadcast(theta, phi)
        The expansion's value at each direction.

    Raises
    ------
    SHTError
        An unknown ``backend``.
    """
    _check_backend(backend)
    theta = np.asarray(theta, np.float64)
    phi = np.asarray(phi, np.float64)
    shape = np.broadcast_shapes(theta.shape, phi.shape)
    th = np.broadcast_to(theta, shape).ravel()
    ph = np.mod(np.broadcast_to(phi, shape).ravel(), 2 * np.pi)
    lmax = cilm.shape[1] - 1
    if th.size == 0:
        return np.zeros(shape, np.complex128)
    if backend == "ducc0":
        import ducc0

        pair = cilm_to_pair(cilm)
        loc = np.ascontiguousarray(np.stack([th, ph], axis=1))
        vals = [
            ducc0.sht.synthesis_general(
                alm=pair[i : i + 1], spin=0, lmax=lmax, loc=loc, epsilon=1e-13, nthreads=_nthreads()
            )[0]
            for i in range(2)
        ]
        return (vals[0] + 1j * vals[1]).reshape(shape)
    from pyshtools.expand import MakeGridPointC

    lat = 90.0 - np.degrees(th)
    lon = np.degrees(ph)
    return np.asarray(MakeGridPointC(cilm, lat, lon, norm=4, csphase=1)).reshape(shape)


def apply_multiplier(cilm: np.ndarray, mult: np.ndarray) -> np.ndarray:
    """Multiply every order of degree l by ``M_l`` (docs/sht.md, "Propagation kernels").

    Parameters
    ----------
    cilm : ndarray, complex, shape (2, lmax+1, lmax+1)
        Coefficients in the pyshtools complex layout.
    mult : array_like, complex, shape (lmax+1,)
        Per-degree multiplier, e.g. from :mod:`hol2lfd_qt.sht.kernels`.

    Returns
    -------
    ndarray, complex128, shape (2, lmax+1, lmax+1)
        ``cilm[:, l, :] * mult[l]`` (a new array).
    """
    return cilm * np.asarray(mult)[None, :, None]


# ------------------------------------------------------------------------- rotation
def euler_matrix(alpha: float, beta: float, gamma: float) -> np.ndarray:
    """Active rotation ``R = Rz(alpha) @ Ry(beta) @ Rz(gamma)`` (radians, z-y-z).

    This is the convention of :func:`rotate`: rotating a field ``f`` gives
    ``f'(a) = f(R^T a)``, i.e. the field of the object with every point moved to ``R p``
    (docs/sht.md, "Rotation").

    Parameters
    ----------
    alpha, beta, gamma : float
        Euler angles in radians: about z, then y, then z (applied right to left).

    Returns
    -------
    ndarray, float64, shape (3, 3)
        The rotation matrix ``R``.

    Examples
    --------
    >>> np.round(euler_matrix(np.pi / 2, 0.0, 0.0) @ [1.0, 0.0, 0.0], 12).tolist()
    [0.0, 1.0, 0.0]
    """

    def rz(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def ry(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])

    return rz(alpha) @ ry(beta) @ rz(gamma)


def _rotate_bytes_pyshtools(lmax: int) -> int:
    """Memory of pyshtools' Wigner matrices at ``lmax``: about ``8 (lmax+1)^3`` bytes."""
    return 8 * (lmax + 1) ** 3


def rotate(
    cilm: np.ndarray,
    alpha: float,
    beta: float,
    gamma: float,
    *,
    backend: str = DEFAULT_BACKEND,
    memory_limit_bytes: int | None = None,
) -> np.ndarray:
    """Coefficients of ``f'(a) = f(R^T a)`` with ``R = euler_matrix(alpha, beta, gamma)``.

    ``"ducc0"`` rotates the real and imaginary maps with ``ducc0.sht.rotate_alm`` (no
    matrices). The pyshtools backends use ``SHCoeffs.rotate``, whose Wigner-d matrices need
    about ``8 (lmax+1)^3`` bytes (8.6 GB at lmax 1024): refused above the memory limit.
    See docs/sht.md, "Rotation".

    Parameters
    ----------
    cilm : ndarray, complex, shape (2, lmax+1, lmax+1)
        Coefficients in the pyshtools complex layout.
    alpha, beta, gamma : float
        Active z-y-z Euler angles in radians (:func:`euler_matrix`).
    backend : {"ducc0", "pyshtools", "pyshtools-fortran"}
        Transform library.
    memory_limit_bytes : int, optional
        Refuse the pyshtools rotation above this (default: half the available memory).

    Returns
    -------
    ndarray, complex128, shape (2, lmax+1, lmax+1)
        Coefficients of the rotated field.

    Raises
    ------
    SHTError
        An unknown ``backend``, or the pyshtools rotation would need more than the limit.
    """
    _check_backend(backend)
    lmax = cilm.shape[1] - 1
    if backend == "ducc0":
        import ducc0

        pair = cilm_to_pair(cilm)
        out = np.empty_like(pair)
        for i in range(2):
            out[i] = ducc0.sht.rotate_alm(
                pair[i].copy(), lmax, gamma, beta, alpha, nthreads=_nthreads()
            )
        return pair_to_cilm(out, lmax)
    need = _rotate_bytes_pyshtools(lmax)
    limit = _memory_limit(memory_limit_bytes)
    if need > limit:
        raise SHTError(
            f"lmax: rotating with pyshtools at lmax {lmax} needs about "
            f"{need / 2**30:.1f} GiB (limit {limit / 2**30:.1f} GiB); use the "
            "'ducc0' backend"
        )
    import pyshtools

    c = pyshtools.SHCoeffs.from_array(cilm, normalization="ortho", csphase=1, copy=True)
    be = "ducc" if backend == "pyshtools" else "shtools"
    # pyshtools' 'y' convention rotates the coordinate frame; with body=True it rotates the
    # body, matching R = Rz(alpha) Ry(beta) Rz(gamma) applied to the object (pinned by a test)
    r = c.rotate(alpha, beta, gamma, degrees=False, convention="y", body=True, backend=be)
    return r.to_array(normalization="ortho", csphase=1)


# ------------------------------------------------------------- resources and refusal
# (the run estimate and its refusal: hol2lfd_qt.sht.estimate)
def _memory_limit(memory_limit_bytes: int | None) -> int:
    """``memory_limit_bytes``, or half the memory available now (psutil)."""
    if memory_limit_bytes is not None:
        return int(memory_limit_bytes)
    try:
        import psutil

        return int(psutil.virtual_memory().available * 0.5)
    except Exception:  # pragma: no cover - psutil is a dependency
        return 4 * 2**30
