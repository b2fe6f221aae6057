"""Decoding a spherical hologram: maps of the field, views for chosen directions, rotation.

Views (docs/sht.md, "Angle-based views", where the formulas below are derived): the object
spectrum ``O_lm = f_lm / M_l`` (exact multiplier)
is evaluated on the cap of half-angle ψ about a view direction ``d`` with tangent basis
``(e1, e2)``, at ``b = λu e1 + λv e2 + sqrt(1 - λ²(u² + v²)) d`` for ``λ|(u, v)| <= sin ψ``,
``(u, v)`` on a grid of spacing ``1/fov``; zero-padded to ``n_pixels`` and inverse-FFT'd,
its intensity is the image of the object seen from ``d``. A point ``p`` appears at
``x' = p·e1``, ``y' = p·e2``.

Image convention: ``img[r, c]`` is at ``x' = (c - n//2) · fov/n``, ``y' = (n//2 - r) · fov/n``
(row 0 at the top, +y up, +x right: as seen by a viewer on the +d axis looking back at
the object). For horizontal angles θ (a turn about the y axis),
``d = (sin θ, 0, cos θ)``, ``e1 = (cos θ, 0, -sin θ)``, ``e2 = (0, 1, 0)``, so a point
moves to ``x' = x cos θ - z sin θ``, ``y' = y``.
"""

from __future__ import annotations

import math
import zipfile
import zlib
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import SHTError
from hol2lfd_qt.io.atomic import atomic_path
from hol2lfd_qt.io.readfile import require_regular
from hol2lfd_qt.progress import CancelToken, Progress, ProgressGen, check, drive
from hol2lfd_qt.sht import transform as tr
from hol2lfd_qt.sht.field import SphericalField

__all__ = [
    "view_basis",
    "h_angle_bases",
    "view_pixel_coords",
    "iter_views",
    "decode_views",
    "equirect_maps",
    "map_pictures",
    "default_view_pixels",
    "save_field_maps",
    "save_field_npz",
    "load_field_npz",
    "rotate_field",
]


def view_basis(direction: np.ndarray) -> np.ndarray:
    """Tangent basis rows ``(e1, e2, d)`` for a view direction, with "up" = +y.

    ``e2`` is +y made orthogonal to ``d``; ``e1 = e2 × d``. For ``d`` along ±y the
    up vector falls back to -z.

    Parameters
    ----------
    direction : array_like, float, shape (3,)
        View direction (any non-zero length; normalised here).

    Returns
    -------
    ndarray, float64, shape (3, 3)
        Rows ``e1`` (image right), ``e2`` (image up), ``d``: orthonormal, right-handed.

    Raises
    ------
    SHTError
        ``direction`` not a finite non-zero 3-vector.
    """
    d = np.asarray(direction, np.float64)
    n = np.linalg.norm(d)
    if d.shape != (3,) or not (n > 0 and np.isfinite(n)):
        raise SHTError(f"directions: each must be a non-zero 3-vector, got {direction!r}")
    d = d / n
    up = np.array([0.0, 1.0, 0.0]) if abs(d[1]) < 1 - 1e-9 else np.array([0.0, 0.0, -1.0])
    e2 = up - (up @ d) * d
    e2 /= np.linalg.norm(e2)
    e1 = np.cross(e2, d)
    return np.stack([e1, e2, d])


def h_angle_bases(h_angles_deg) -> np.ndarray:
    """View bases for horizontal view angles (a turn about the y axis).

    Parameters
    ----------
    h_angles_deg : array_like of float
        Angles θ in degrees (flattened); 0 looks along +z, positive turns towards +x.

    Returns
    -------
    ndarray, float64, shape (n, 3, 3)
        Rows ``e1 = (cos θ, 0, −sin θ)``, ``e2 = (0, 1, 0)``, ``d = (sin θ, 0, cos θ)``
        per angle.
    """
    t = np.radians(np.asarray(h_angles_deg, np.float64).ravel())
    c, s = np.cos(t), np.sin(t)
    z = np.zeros_like(t)
    e1 = np.stack([c, z, -s], axis=1)
    e2 = np.stack([z, z + 1.0, z], axis=1)
    d = np.stack([s, z, c], axis=1)
    return np.stack([e1, e2, d], axis=1)


def view_pixel_coords(n_pixels: int, fov_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The view-plane coordinates of the pixels of a decoded view.

    Parameters
    ----------
    n_pixels : int
        Image side in pixels.
    fov_m : float
        Image side in metres.

    Returns
    -------
    x : ndarray, float64, shape (n_pixels,)
        ``x'`` of each column, ``(c − n//2) · fov/n`` metres.
    y : ndarray, float64, shape (n_pixels,)
        ``y'`` of each row, ``(n//2 − r) · fov/n`` metres (row 0 at the top).
    """
    dx = fov_m / n_pixels
    i = np.arange(n_pixels)
    return (i - n_pixels // 2) * dx, (n_pixels // 2 - i) * dx


def _bases(directions, h_angles_deg) -> np.ndarray:
    """(n, 3, 3) view bases from exactly one of ``directions`` and ``h_angles_deg``."""
    if (directions is None) == (h_angles_deg is None):
        raise SHTError("directions: give either directions or h_angles_deg")
    if h_angles_deg is not None:
        return h_angle_bases(h_angles_deg)
    arr = np.asarray(directions, np.float64)
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim == 2 and arr.shape[1] == 3:
        return np.stack([view_basis(d) for d in arr])
    if arr.ndim == 3 and arr.shape[1:] == (3, 3):
        if not np.allclose(arr @ arr.transpose(0, 2, 1), np.eye(3), atol=1e-9):
            raise SHTError("directions: bases (e1, e2, d) must be orthonormal")
        return arr
    raise SHTError(f"directions: expected (n, 3) vectors or (n, 3, 3) bases, got {arr.shape}")


def iter_views(
    sph: SphericalField,
    directions=None,
    *,
    h_angles_deg=None,
    aperture_deg: float,
    fov_m: float,
    n_pixels: int,
    focus_m: float = 0.0,
    normalize: bool = True,
    backend: str = tr.DEFAULT_BACKEND,
    cancel: CancelToken | None = None,
) -> ProgressGen[list[np.ndarray]]:
    """Progress-generator form of :func:`decode_views`: one event per view.

    Parameters
    ----------
    sph, directions, h_angles_deg, aperture_deg, fov_m, n_pixels, focus_m, normalize, backend
        As in :func:`decode_views` (and its ``SHTError``); ``cancel``: checked per view.

    Yields
    ------
    Progress
        Stage "view", payload that view's raw float64 intensity; returns the list as above.
    """
    bases = _bases(directions, h_angles_deg)
    if not (0 < aperture_deg < 90):
        raise SHTError(
            f"aperture_deg: the cap half-angle must be in (0, 90) degrees, got {aperture_deg}"
        )
    if not (fov_m > 0 and math.isfinite(fov_m)):
        raise SHTError(f"fov_m: must be > 0, got {fov_m}")
    if int(n_pixels) != n_pixels or n_pixels < 8:
        raise SHTError(f"n_pixels: must be an integer >= 8, got {n_pixels}")
    n_pixels = int(n_pixels)
    lam = sph.wavelength_m
    k = 2 * np.pi / lam
    s_psi = math.sin(math.radians(aperture_deg))
    m_max = int(math.floor(s_psi * fov_m / lam))
    if 2 * m_max + 1 > n_pixels:
        raise SHTError(
            f"n_pixels: the aperture of {aperture_deg}° over a {fov_m:g} m field "
            f"of view needs at least {2 * m_max + 1} pixels (pixel <= "
            f"λ/(2 sin ψ) = {lam / (2 * s_psi):.3g} m), got {n_pixels}"
        )
    ms = np.arange(-m_max, m_max + 1)
    u = ms / fov_m
    uu, vv = np.meshgrid(u, u, indexing="xy")  # rows: v, columns: u
    rho2 = (lam * lam) * (uu * uu + vv * vv)
    inside = rho2 <= s_psi * s_psi
    w = np.sqrt(np.maximum(0.0, 1.0 - rho2[inside]))
    lu, lv = lam * uu[inside], lam * vv[inside]
    ri = (np.broadcast_to(ms[:, None], uu.shape)[inside]) % n_pixels  # row index from v
    ci = (np.broadcast_to(ms[None, :], uu.shape)[inside]) % n_pixels  # column from u
    ocoef = sph.object_coefficients()
    rows = (2 * (n_pixels // 2) - np.arange(n_pixels)) % n_pixels
    shift = n_pixels // 2
    out: list[np.ndarray] = []
    for i, (e1, e2, d) in enumerate(bases):
        check(cancel)
        b = lu[:, None] * e1 + lv[:, None] * e2 + w[:, None] * d
        theta = np.arccos(np.clip(b[:, 2], -1.0, 1.0))
        phi = np.arctan2(b[:, 1], b[:, 0])
        vals = tr.evaluate(ocoef, theta, phi, backend=backend)
        if focus_m:
            vals = vals * np.exp(1j * k * w * focus_m)
        spec = np.zeros((n_pixels, n_pixels), np.complex128)
        spec[ri, ci] = vals
        img = np.fft.ifft2(spec)
        img = np.roll(img, (shift, shift), axis=(0, 1))[rows]
        inten = (img.real**2 + img.imag**2).astype(np.float64)
        out.append(inten)
        yield Progress("view", i + 1, len(bases), f"view {i + 1}/{len(bases)}", payload=inten)
    if normalize:
        peak = max(float(v.max()) for v in out)
        if peak > 0:
            out = [(v / peak).astype(np.float32) for v in out]
        else:
            out = [v.astype(np.float32) for v in out]
    return out


def decode_views(
    sph: SphericalField,
    directions=None,
    *,
    h_angles_deg=None,
    aperture_deg: float,
    fov_m: float,
    n_pixels: int,
    focus_m: float = 0.0,
    normalize: bool = True,
    backend: str = tr.DEFAULT_BACKEND,
) -> list[np.ndarray]:
    """Images of the object seen from view directions, decoded from a spherical field.

    Parameters
    ----------
    sph : SphericalField
    directions : array (n, 3) or (n, 3, 3), optional
        View directions (basis from :func:`view_basis`) or explicit bases rows
        ``(e1, e2, d)``.
    h_angles_deg : sequence of float, optional
        Horizontal view angles instead (turn about y; see :func:`h_angle_bases`).
    aperture_deg : float
        Half-angle ψ of the synthetic aperture (cap) on the sphere, degrees in (0, 90).
    fov_m : float
        Side of the square image in metres (periodic: the object must fit in it).
    n_pixels : int
        Image side in pixels, >= 8 and at least ``2 floor(sin ψ fov / λ) + 1``
        (:func:`default_view_pixels` gives a comfortable size).
    focus_m : float
        Depth along each view direction of the plane in focus, metres (0: through the
        origin).
    normalize : bool
        Divide every view by the largest intensity of all views (float32 in [0, 1]).
    backend : {"ducc0", "pyshtools", "pyshtools-fortran"}
        How the spectrum is evaluated at the cap points
        (:func:`~hol2lfd_qt.sht.transform.evaluate`).

    Returns
    -------
    list of ndarray (n_pixels, n_pixels)
        Intensities (row 0 at the top; see the module docstring), float32 in [0, 1] when
        ``normalize``, else float64; ready for :func:`hol2lfd_qt.quilt.assemble`.

    Raises
    ------
    SHTError
        Both or neither of ``directions`` and ``h_angles_deg``, bad directions or bases,
        ``aperture_deg`` outside (0, 90), ``fov_m`` not > 0, or ``n_pixels`` too small.
    """
    return drive(
        iter_views(
            sph,
            directions,
            h_angles_deg=h_angles_deg,
            aperture_deg=aperture_deg,
            fov_m=fov_m,
            n_pixels=n_pixels,
            focus_m=focus_m,
            normalize=normalize,
            backend=backend,
        )
    )


# ---------------------------------------------------------------------------- maps
def equirect_maps(
    sph: SphericalField, *, n_lat: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The field resampled (exactly, from its SH coefficients) on an equirectangular grid.

    A ducc0 synthesis on Fejér rings (docs/sht.md, "Decoding").

    Parameters
    ----------
    sph : SphericalField
        The field on the sphere.
    n_lat : int, optional
        Rows of the map, >= lmax + 1; default ``max(2 (lmax + 1), 16)``.

    Returns
    -------
    field : ndarray, complex128, shape (n_lat, 2 n_lat)
        The field at each (colatitude, longitude).
    colatitude : ndarray, float64, shape (n_lat,)
        ``(i + 1/2) π / n_lat`` radians (row 0 near the north pole).
    longitude : ndarray, float64, shape (2 n_lat,)
        ``2π j / (2 n_lat)`` radians.

    Raises
    ------
    SHTError
        ``n_lat`` below lmax + 1.
    """
    import ducc0

    lmax = sph.lmax
    n_lat = int(n_lat or max(2 * (lmax + 1), 16))
    if n_lat < lmax + 1:
        raise SHTError(f"n_lat: must be >= lmax + 1 = {lmax + 1} to hold the field, got {n_lat}")
    pair = tr.cilm_to_pair(sph.coefficients)
    parts = [
        ducc0.sht.synthesis_2d(
            alm=pair[i : i + 1],
            spin=0,
            lmax=lmax,
            geometry="F1",
            ntheta=n_lat,
            nphi=2 * n_lat,
            nthreads=tr._nthreads(),
        )[0]
        for i in range(2)
    ]
    colat = (np.arange(n_lat) + 0.5) * np.pi / n_lat
    lon = 2 * np.pi * np.arange(2 * n_lat) / (2 * n_lat)
    return parts[0] + 1j * parts[1], colat, lon


def map_pictures(field: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two display pictures of a complex map (e.g. from :func:`equirect_maps`).

    Parameters
    ----------
    field : ndarray, complex, shape (n_lat, n_lon)
        The field on an equirectangular grid.

    Returns
    -------
    amplitude, phase : ndarray, float32, shape (n_lat, n_lon)
        ``|f| / max |f|`` (zeros stay zeros) and ``(arg f + π) / 2π``, both in [0, 1]:
        the scaling :func:`save_field_maps` writes as 8-bit PNGs (docs/sht.md).
    """
    amp = np.abs(field)
    peak = float(amp.max()) if amp.size else 0.0
    amp = amp / peak if peak > 0 else amp
    phase = (np.angle(field) + np.pi) / (2 * np.pi)
    return amp.astype(np.float32), phase.astype(np.float32)


def default_view_pixels(*, aperture_deg: float, fov_m: float, wavelength_m: float) -> int:
    """The view size used when none is given: at least 256 and twice the aperture's samples.

    Parameters
    ----------
    aperture_deg : float
        Half-angle ψ of the cap each view is decoded from, degrees.
    fov_m : float
        Field of view of the view, metres.
    wavelength_m : float
        Wavelength λ of the field, metres.

    Returns
    -------
    int
        ``max(256, 2 (2 floor(sin ψ · fov / λ) + 1))``: twice the smallest ``n_pixels``
        that :func:`iter_views` accepts for this aperture (docs/sht.md).
    """
    need = 2 * int(math.floor(math.sin(math.radians(aperture_deg)) * fov_m / wavelength_m)) + 1
    return max(256, 2 * need)


def save_field_maps(
    sph: SphericalField, prefix: str | Path, *, n_lat: int | None = None
) -> tuple[Path, Path]:
    """Write ``<prefix>_amplitude.png`` (|f| / max |f|) and ``<prefix>_phase.png``
    (arg f from -π -> 0 to π -> 255), 8-bit grey, equirectangular; atomic.

    Parameters
    ----------
    sph : SphericalField
        The field on the sphere.
    prefix : str or Path
        Path prefix of the two files (its folder is created if missing).
    n_lat : int, optional
        Map rows, as in :func:`equirect_maps` (the maps are n_lat × 2 n_lat pixels).

    Returns
    -------
    tuple of 2 Path
        The amplitude and phase PNGs written.

    Raises
    ------
    SHTError
        ``n_lat`` below lmax + 1.
    """
    from PIL import Image

    f, _, _ = equirect_maps(sph, n_lat=n_lat)
    amp, ph = map_pictures(f)
    prefix = Path(prefix)
    paths = (
        prefix.with_name(prefix.name + "_amplitude.png"),
        prefix.with_name(prefix.name + "_phase.png"),
    )
    for path, img in zip(paths, (amp, ph), strict=True):
        with atomic_path(path) as tmp:
            Image.fromarray(np.clip(np.rint(img * 255), 0, 255).astype(np.uint8)).save(tmp)
    return paths


def save_field_npz(sph: SphericalField, path: str | Path) -> Path:
    """Write ``theta``, ``phi``, ``field`` (the convention of docs/sht.md, "Conventions")
    plus ``lmax``, ``wavelength_m``, ``radius_m``, ``kernel`` to an npz file, atomically.

    Parameters
    ----------
    sph : SphericalField
        The field on the sphere (the coefficients are not stored; they follow from
        ``field`` by analysis).
    path : str or Path
        The npz file to write (replaced if present).

    Returns
    -------
    Path
        ``path``.
    """

    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez(
            fh,
            theta=sph.theta,
            phi=sph.phi,
            field=sph.field,
            lmax=sph.lmax,
            wavelength_m=sph.wavelength_m,
            radius_m=sph.radius_m,
            kernel=np.array(sph.kernel),
        )
    return path


def load_field_npz(path: str | Path, *, backend: str = tr.DEFAULT_BACKEND) -> SphericalField:
    """Read a file written by :func:`save_field_npz` (coefficients by analysis).

    Parameters
    ----------
    path : str or Path
        The npz file.
    backend : {"ducc0", "pyshtools", "pyshtools-fortran"}
        Transform library for the analysis.

    Returns
    -------
    SphericalField
        The field, its coefficients, and the stored λ, R (metres) and kernel ("exact"
        when the file has none).

    Raises
    ------
    SHTError
        Missing file, not a spherical-field npz, or a field whose shape does not match
        its ``lmax`` (the message names the file).
    """
    path = Path(path)
    try:
        require_regular(path, what="spherical-field file")
        with np.load(path, allow_pickle=False) as z:
            theta, phi, fld = z["theta"], z["phi"], z["field"]
            lmax = int(z["lmax"])
            lam, rad = float(z["wavelength_m"]), float(z["radius_m"])
            kernel = str(z["kernel"]) if "kernel" in z else "exact"
    except FileNotFoundError:
        raise SHTError(f"{path}: no such file") from None
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as err:
        raise SHTError(f"{path}: not a spherical-field npz ({err})") from None
    except (NotImplementedError, RuntimeError) as err:  # zipfile: damaged method/flag bits
        raise SHTError(f"{path}: not a spherical-field npz ({err})") from None
    if fld.shape != (lmax + 1, 2 * lmax + 1):
        raise SHTError(f"{path}: field shape {fld.shape} does not match lmax {lmax}")
    coef = tr.analysis(fld, backend=backend)
    return SphericalField(theta, phi, fld, lmax, lam, rad, coef, kernel)


# ------------------------------------------------------------------------ rotation
def rotate_field(
    sph: SphericalField,
    *,
    alpha_rad: float,
    beta_rad: float,
    gamma_rad: float,
    backend: str = tr.DEFAULT_BACKEND,
    memory_limit_bytes: int | None = None,
) -> SphericalField:
    """The spherical hologram of the object rotated by ``R = Rz(α) Ry(β) Rz(γ)``.

    ``f'(a) = f(R^T a)``: the field the object would give with every point moved to
    ``R p`` (active z-y-z Euler angles, radians; :func:`~hol2lfd_qt.sht.transform.euler_matrix`).
    Decoding the result along ``(e1, e2, d)`` equals decoding ``sph`` along
    ``(R^T e1, R^T e2, R^T d)``. The pyshtools backends need ~8 (lmax+1)³ bytes (refused
    above the memory limit); ducc0 rotates without matrices (docs/sht.md, "Rotation").

    Parameters
    ----------
    sph : SphericalField
        The field on the sphere.
    alpha_rad, beta_rad, gamma_rad : float
        Euler angles in radians.
    backend : {"ducc0", "pyshtools", "pyshtools-fortran"}
        Transform library for the rotation and the synthesis.
    memory_limit_bytes : int, optional
        Refuse the pyshtools rotation above this (default: half the available memory).

    Returns
    -------
    SphericalField
        Same grid, λ, R and kernel; rotated field and coefficients.

    Raises
    ------
    SHTError
        An unknown ``backend``, or the pyshtools rotation would need more than the limit.
    """
    coef = tr.rotate(
        sph.coefficients,
        alpha_rad,
        beta_rad,
        gamma_rad,
        backend=backend,
        memory_limit_bytes=memory_limit_bytes,
    )
    grid = tr.synthesis(coef, backend=backend)
    return SphericalField(
        sph.theta, sph.phi, grid, sph.lmax, sph.wavelength_m, sph.radius_m, coef, sph.kernel
    )
