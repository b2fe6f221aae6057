"""The field of an object on a sphere of radius R, by the spherical-harmonic method.

Convention (docs/sht.md, "Conventions"): ``f(R a) = Σ_j A_j exp(ik|R a - p_j|) / |R a - p_j|``
for unit vectors ``a = (sinθ cosφ, sinθ sinφ, cosθ)``. Steps: the object spectrum on the
Ewald sphere on a GLQ grid (:mod:`.spectrum`), its complex SH analysis (:mod:`.transform`),
a per-degree multiplier (:mod:`.kernels`), a synthesis on the same grid; why this gives the
field: docs/sht.md, "Spectrum and field".

References for the tests: :func:`direct_field` (direct summation of spherical waves) and
:func:`sando_direct` (brute-force quadrature of the hemisphere surface integral).
"""

from __future__ import annotations

import math
import numbers
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hol2lfd_qt.errors import SHTError
from hol2lfd_qt.progress import CancelToken, Progress, ProgressGen, check, drive
from hol2lfd_qt.sht import estimate as es
from hol2lfd_qt.sht import kernels
from hol2lfd_qt.sht import transform as tr
from hol2lfd_qt.sht.bandlimit import SHTAccuracyWarning, lmax_for, lmax_rule, near_field_error
from hol2lfd_qt.sht.objects import (
    PointCloud,
    VoxelObject,
    radius,
)
from hol2lfd_qt.sht.spectrum import directions, object_spectrum, spectrum_at

__all__ = [
    "SphericalField",
    "spherical_field",
    "compute_spherical_field",
    "plan",
    "Plan",
    "direct_field",
    "sphere_points",
    "sando_direct",
    "KERNELS",
]

KERNELS = ("exact", "sando")


@dataclass(frozen=True, eq=False)
class SphericalField:
    """A field sampled on the GLQ grid of a sphere of radius ``radius_m``.

    Parameters
    ----------
    theta : ndarray (lmax+1,)
        Colatitudes, radians, increasing.
    phi : ndarray (2 lmax+1,)
        Longitudes ``2π j / (2 lmax+1)``, radians.
    field : ndarray complex128 (lmax+1, 2 lmax+1)
        ``f(R a(θ_i, φ_j))``.
    lmax : int
        Expansion degree.
    wavelength_m, radius_m : float
        Wavelength λ and sphere radius R, metres.
    coefficients : ndarray complex128 (2, lmax+1, lmax+1)
        SH coefficients of ``field`` (pyshtools layout, ``norm=4, csphase=1``).
    kernel : str
        "exact" or "sando".
    timings : dict
        Seconds per stage ("spectrum", "sht"), for reports.
    """

    theta: np.ndarray
    phi: np.ndarray
    field: np.ndarray
    lmax: int
    wavelength_m: float
    radius_m: float
    coefficients: np.ndarray
    kernel: str = "exact"
    timings: dict = field(default_factory=dict, compare=False)

    @property
    def wavenumber(self) -> float:
        """``k = 2π/λ`` in rad/m."""
        return 2 * np.pi / self.wavelength_m

    def object_coefficients(self) -> np.ndarray:
        """The object spectrum's coefficients ``O_lm = f_lm / M_l``.

        Divides by the *exact* multiplier, never the hemisphere one, whose eigenvalues can
        vanish (docs/sht.md, "Propagation kernels").

        Returns
        -------
        ndarray, complex128, shape (2, lmax+1, lmax+1)
            In the layout of ``coefficients``.
        """
        m = kernels.exact_multiplier(
            self.lmax, wavelength_m=self.wavelength_m, radius_m=self.radius_m
        )
        return self.coefficients / m[None, :, None]

    def points(self) -> np.ndarray:
        """Cartesian sample positions ``R a`` of the field's grid.

        Returns
        -------
        ndarray, float64, shape (lmax+1, 2 lmax+1, 3)
            Metres.
        """
        return sphere_points(self.theta, self.phi, self.radius_m)


def sphere_points(theta: np.ndarray, phi: np.ndarray, radius_m: float) -> np.ndarray:
    """The points ``R a(θ, φ)`` of a (θ, φ) grid on the sphere of radius ``radius_m``.

    Parameters
    ----------
    theta : array_like, float, shape (nθ,)
        Colatitudes in radians.
    phi : array_like, float, shape (nφ,)
        Longitudes in radians.
    radius_m : float
        Sphere radius R in metres.

    Returns
    -------
    ndarray, float64, shape (nθ, nφ, 3)
        Cartesian positions in metres.
    """
    return radius_m * directions(np.asarray(theta), np.asarray(phi))


@dataclass(frozen=True)
class Plan:
    """The checked parameters of a run, available before it starts (GUI/CLI preview).

    Parameters
    ----------
    wavelength_m, radius_m, object_radius_m : float
        λ, the sphere radius R and the object radius a, metres.
    ka : float
        ``k a`` (dimensionless).
    lmax, lmax_rule : int
        The degree used and the band-limit rule's (docs/sht.md, "Band limit and grid").
    kernel, backend : str
        As given to :func:`plan`.
    estimate : Estimate
        Predicted memory and time.
    predicted_error : float
        Predicted relative L2 error of the exact kernel (0 for "sando").
    """

    wavelength_m: float
    radius_m: float
    object_radius_m: float
    ka: float
    lmax: int
    lmax_rule: int
    kernel: str
    backend: str
    estimate: es.Estimate
    predicted_error: float

    def describe(self) -> str:
        """One line for the user: k·a, lmax, R/a, kernel, backend, memory and time.

        Returns
        -------
        str
        """
        return (
            f"k·a = {self.ka:.1f}, lmax {self.lmax} (rule {self.lmax_rule}), "
            f"R/a = {self.radius_m / self.object_radius_m:.3g}, kernel {self.kernel}, "
            f"backend {self.backend}: {self.estimate.describe()}"
        )


def _estimate(obj, lm: int, ka: float, backend: str, method: str, limit: int | None):
    """The run's :class:`~hol2lfd_qt.sht.estimate.Estimate`, refused above ``limit``."""
    vox = isinstance(obj, VoxelObject)
    est = es.estimate(
        lm,
        n_sources=obj.n,
        voxels=vox,
        backend=backend,
        ka=ka,
        voxel_shape=obj.values.shape if vox else None,
        spectrum_method=method,
    )
    es.check_resources(est, memory_limit_bytes=limit)
    return est


def plan(
    obj: PointCloud | VoxelObject,
    *,
    wavelength_m: float,
    radius_m: float,
    lmax: int | None = None,
    kernel: str = "exact",
    backend: str = tr.DEFAULT_BACKEND,
    memory_limit_bytes: int | None = None,
    rtol: float = 1e-6,
    spectrum_method: str = "auto",
) -> Plan:
    """Validate a run and say what it needs, before anything is computed.

    Parameters
    ----------
    obj : PointCloud or VoxelObject
        The object, positions in metres about the sphere's centre.
    wavelength_m, radius_m : float
        Wavelength λ and sphere radius R in metres (R > object radius).
    lmax : int, optional
        Expansion degree; default :func:`~hol2lfd_qt.sht.bandlimit.lmax_for`.
    kernel, backend, spectrum_method : str
        As in :func:`spherical_field` (the spectrum method for the estimate only).
    memory_limit_bytes : int, optional
        Refuse runs needing more (default: half the available memory).
    rtol : float
        Relative error promised by the exact kernel (docs/sht.md, "Near-field accuracy");
        predicted above it: :class:`SHTAccuracyWarning` (low ``lmax``, or R too near a).

    Returns
    -------
    Plan

    Raises
    ------
    SHTError
        A parameter out of range (named), R inside the object, or too much memory needed.
    """
    if not isinstance(obj, PointCloud | VoxelObject):
        raise SHTError(f"object: expected a PointCloud or VoxelObject, got {type(obj).__name__}")
    if not (
        isinstance(wavelength_m, numbers.Real) and wavelength_m > 0 and math.isfinite(wavelength_m)
    ):
        raise SHTError(f"wavelength_m: must be a positive number of metres, got {wavelength_m}")
    if not (isinstance(radius_m, numbers.Real) and radius_m > 0 and math.isfinite(radius_m)):
        raise SHTError(f"radius_m: must be a positive number of metres, got {radius_m}")
    if kernel not in KERNELS:
        raise SHTError(f"kernel: expected 'exact' or 'sando', got {kernel!r}")
    if backend not in tr.BACKENDS:
        raise SHTError(f"backend: expected one of {', '.join(tr.BACKENDS)}, got {backend!r}")
    a = radius(obj)
    if radius_m <= a:
        raise SHTError(
            f"radius_m: the observation sphere (R = {radius_m:g} m) must lie "
            f"outside the object (object radius a = {a:g} m)"
        )
    k = 2 * np.pi / wavelength_m
    rule = lmax_rule(k * a)
    if lmax is None:
        lm = lmax_for(k, a, radius_m=radius_m, rtol=rtol)
    else:
        if int(lmax) != lmax or lmax < 0:
            raise SHTError(f"lmax: must be an integer >= 0, got {lmax}")
        lm = int(lmax)
    est = _estimate(obj, lm, k * a, backend, spectrum_method, memory_limit_bytes)
    err = near_field_error(lm, k=k, a=a, radius_m=radius_m) if kernel == "exact" else 0.0
    if kernel == "exact" and err > rtol:
        why = (
            f"lmax {lm} is below the band limit {rule}"
            if lm < rule
            else f"R = {radius_m / a:.3g} a is too close to the object"
        )
        warnings.warn(
            f"predicted relative error {err:.1e} > {rtol:.0e}: {why}; the SHT "
            "field is accurate to 1e-6 for R >= 1.5 a with lmax from the rule",
            SHTAccuracyWarning,
            stacklevel=3,
        )
    return Plan(float(wavelength_m), float(radius_m), a, k * a, lm, rule, kernel, backend, est, err)


def spherical_field(
    obj: PointCloud | VoxelObject,
    *,
    wavelength_m: float,
    radius_m: float,
    lmax: int | None = None,
    kernel: str = "exact",
    backend: str = tr.DEFAULT_BACKEND,
    spectrum_method: str = "auto",
    memory_limit_bytes: int | None = None,
    cancel: CancelToken | None = None,
) -> ProgressGen[SphericalField]:
    """The field on the sphere of radius ``radius_m``, as a progress generator.

    Parameters are validated at once (errors raise here, not at the first ``next``); the
    returned generator yields :class:`~hol2lfd_qt.progress.Progress` events (stages
    "spectrum", "sht") and returns a :class:`SphericalField`.

    Parameters
    ----------
    obj : PointCloud or VoxelObject
    wavelength_m, radius_m : float
        Wavelength and observation radius in metres (``radius_m`` > object radius).
    lmax : int, optional
        Expansion degree; default :func:`~hol2lfd_qt.sht.bandlimit.lmax_for`.
    kernel : {"exact", "sando"}
        Exact spherical-Hankel multiplier, or Sando's hemisphere kernel (the paper's
        method; differs from the radiated field by ~ -P_l(0)/R per degree).
    backend : {"ducc0", "pyshtools", "pyshtools-fortran"}
        Transform library (:mod:`hol2lfd_qt.sht.transform`).
    spectrum_method : {"auto", "direct", "nufft"}
        How the spectrum is sampled (:func:`~hol2lfd_qt.sht.spectrum.spectrum_at`).
    memory_limit_bytes : int, optional
        Refuse runs needing more (default: half the available memory).
    cancel : CancelToken, optional
        Checked between steps; a cancelled run raises ``Cancelled``.

    Returns
    -------
    generator of Progress, returning SphericalField
        Drive it with :func:`~hol2lfd_qt.progress.drive` or :func:`compute_spherical_field`.

    Raises
    ------
    SHTError
        As :func:`plan` (here, before the generator is returned).

    Warns
    -----
    SHTAccuracyWarning
        As :func:`plan`.

    Examples
    --------
    >>> pc = PointCloud([[0.0, 0.0, 1e-6]], [1.0])
    >>> sph = compute_spherical_field(pc, wavelength_m=0.5e-6, radius_m=5e-6)
    >>> sph.field.shape == (sph.lmax + 1, 2 * sph.lmax + 1)
    True
    """
    p = plan(
        obj,
        wavelength_m=wavelength_m,
        radius_m=radius_m,
        lmax=lmax,
        kernel=kernel,
        backend=backend,
        memory_limit_bytes=memory_limit_bytes,
        spectrum_method=spectrum_method,
    )
    return _run(obj, p, spectrum_method, cancel)


def _run(obj, p: Plan, spectrum_method: str, cancel) -> ProgressGen[SphericalField]:
    """The steps of :func:`spherical_field` for a checked plan: spectrum, analysis,
    multiplier, synthesis (docs/sht.md, "Method")."""
    t0 = time.perf_counter()
    spec = yield from object_spectrum(
        obj, wavelength_m=p.wavelength_m, lmax=p.lmax, method=spectrum_method, cancel=cancel
    )
    t1 = time.perf_counter()
    check(cancel)
    yield Progress("sht", 0, 3, "analysis")
    coef = tr.analysis(spec, backend=p.backend)
    del spec
    check(cancel)
    yield Progress("sht", 1, 3, f"{p.kernel} kernel")
    mult = kernels.multiplier(p.kernel, p.lmax, wavelength_m=p.wavelength_m, radius_m=p.radius_m)
    coef = tr.apply_multiplier(coef, mult)
    check(cancel)
    yield Progress("sht", 2, 3, "synthesis")
    grid = tr.synthesis(coef, backend=p.backend)
    t2 = time.perf_counter()
    es.note_run(p.backend)
    yield Progress("sht", 3, 3, "done")
    theta, phi = tr.glq_grid(p.lmax)
    return SphericalField(
        theta,
        phi,
        grid,
        p.lmax,
        p.wavelength_m,
        p.radius_m,
        coef,
        p.kernel,
        {"spectrum": t1 - t0, "sht": t2 - t1},
    )


def compute_spherical_field(
    obj: PointCloud | VoxelObject,
    *,
    on_progress: Callable[[Progress], None] | None = None,
    **kwargs,
) -> SphericalField:
    """:func:`spherical_field` run to completion.

    Parameters
    ----------
    obj : PointCloud or VoxelObject
        The object.
    on_progress : callable, optional
        Called with each :class:`~hol2lfd_qt.progress.Progress` event.
    **kwargs
        The keyword parameters of :func:`spherical_field` (``wavelength_m``,
        ``radius_m`` required).

    Returns
    -------
    SphericalField

    Raises
    ------
    SHTError
        As :func:`plan`.
    """
    return drive(spherical_field(obj, **kwargs), on_progress)


def direct_field(
    obj: PointCloud | VoxelObject,
    points: np.ndarray,
    *,
    wavelength_m: float,
    cancel: CancelToken | None = None,
) -> np.ndarray:
    """Direct summation ``Σ_j A_j exp(ik|r - p_j|)/|r - p_j|`` at ``points`` (..., 3).

    The reference the spherical method is checked against.

    Parameters
    ----------
    obj : PointCloud or VoxelObject
        The sources (voxels as points).
    points : array_like, float, shape (..., 3)
        Observation points in metres.
    wavelength_m : float
        Wavelength λ in metres, > 0.
    cancel : CancelToken, optional
        Checked between chunks.

    Returns
    -------
    ndarray, complex128, shape points.shape[:-1]
        The field at each point.

    Raises
    ------
    SHTError
        ``wavelength_m`` not > 0, or an observation point on a source.
    """
    if not (wavelength_m > 0 and math.isfinite(wavelength_m)):
        raise SHTError(f"wavelength_m: must be > 0, got {wavelength_m}")
    pc = obj.as_point_cloud()
    pts = np.asarray(points, np.float64)
    shape = pts.shape[:-1]
    r = pts.reshape(-1, 3)
    k = 2 * np.pi / wavelength_m
    out = np.zeros(r.shape[0], np.complex128)
    chunk = max(1, int(2_000_000 // max(pc.n, 1)))
    pos = pc.positions
    for s in range(0, r.shape[0], chunk):
        check(cancel)
        rr = r[s : s + chunk]
        # |r - p|² = |r|² + |p|² - 2 r·p, accurate enough for R ≳ a (relative ~1e-15)
        d2 = (rr * rr).sum(1)[:, None] + (pos * pos).sum(1)[None, :] - 2 * rr @ pos.T
        d = np.sqrt(np.maximum(d2, 0.0))
        if np.any(d == 0):
            raise SHTError("points: an observation point coincides with a source")
        kd = k * d
        e = np.empty(d.shape, np.complex128)
        np.cos(kd, out=e.real)
        np.sin(kd, out=e.imag)
        e /= d
        out[s : s + chunk] = e @ pc.amplitudes
    return out.reshape(shape)


def sando_direct(
    obj: PointCloud | VoxelObject,
    a_dirs: np.ndarray,
    *,
    wavelength_m: float,
    radius_m: float,
    nodes_per_panel: int = 20,
    n_azimuth: int | None = None,
) -> np.ndarray:
    """Brute-force quadrature of Sando's surface integral at unit vectors ``a_dirs`` (M, 3).

    ``f(a) = (i/λ) ∫_{b·a > 0} O_s(b) exp(i k R b·a) dΩ_b``, with ``O_s`` by direct sums;
    polar angle on composite Gauss–Legendre panels, azimuth by the periodic trapezoid rule.
    Slow (M × nodes × points); for tests and benchmarks (docs/sht.md, "Propagation
    kernels").

    Parameters
    ----------
    obj : PointCloud or VoxelObject
        The sources (voxels as points).
    a_dirs : array_like, float, shape (M, 3) or (..., 3)
        Observation directions (normalised here).
    wavelength_m, radius_m : float
        Wavelength λ and sphere radius R in metres.
    nodes_per_panel : int
        Gauss–Legendre nodes per panel of the polar angle.
    n_azimuth : int, optional
        Azimuth samples; default ``2 ceil(k a) + 32``.

    Returns
    -------
    ndarray, complex128, shape (M,)
        Sando's field at ``radius_m · a_dirs``.
    """
    pc = obj.as_point_cloud()
    a_dirs = np.asarray(a_dirs, np.float64).reshape(-1, 3)
    k = 2 * np.pi / wavelength_m
    ka = k * radius(pc)
    nodes, weights = kernels._panel_nodes(np.pi / 2, k * radius_m + ka + 1, nodes_per_panel)
    nchi = n_azimuth or int(2 * math.ceil(ka) + 32)
    chi = 2 * np.pi * np.arange(nchi) / nchi
    out = np.zeros(a_dirs.shape[0], np.complex128)
    for i, av in enumerate(a_dirs):
        av = av / np.linalg.norm(av)
        helper = np.array([1.0, 0.0, 0.0]) if abs(av[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        e1 = np.cross(helper, av)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(av, e1)
        so, co = np.sin(nodes)[:, None], np.cos(nodes)[:, None]
        b = co[..., None] * av + so[..., None] * (
            np.cos(chi)[None, :, None] * e1 + np.sin(chi)[None, :, None] * e2
        )
        ob = drive(
            spectrum_at(pc, b.reshape(-1, 3), wavelength_m=wavelength_m, method="direct")
        ).reshape(b.shape[:2])
        integrand = ob * np.exp(1j * k * radius_m * co) * so
        out[i] = (integrand.sum(axis=1) * (2 * np.pi / nchi) * weights).sum()
    return (1j / wavelength_m) * out
