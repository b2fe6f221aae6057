"""Spherical holograms as user actions (docs/sht.md): the field of a point cloud on a
sphere, its views, and their files and quilt.

``hol2lfd sht field|views`` and the GUI's SHT page call these; the numerics are
:mod:`hol2lfd_qt.sht`. :class:`SHTSpec` is the SHT counterpart of a Recipe: what to
compute, checked once.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hol2lfd_qt.app.devices import layout_for
from hol2lfd_qt.errors import SHTError
from hol2lfd_qt.io.atomic import atomic_path
from hol2lfd_qt.optics.params import AngleAperture
from hol2lfd_qt.progress import relay
from hol2lfd_qt.quilt import QuiltLayout, assemble, quilt_filename, save_quilt
from hol2lfd_qt.sht import (
    BACKENDS,
    DEFAULT_BACKEND,
    Plan,
    PointCloud,
    SHTAccuracyWarning,
    SphericalField,
    direct_field,
    equirect_maps,
    iter_views,
    load_field_npz,
    load_points_csv,
    plan,
    points_from_layers,
    radius,
    random_voxel_ball,
    rotate_field,
    save_field_maps,
    save_field_npz,
    spherical_field,
)
from hol2lfd_qt.sht.decode import default_view_pixels, map_pictures

__all__ = [
    "BACKENDS",
    "DEFAULT_BACKEND",
    "Plan",
    "PointCloud",
    "SHTAccuracyWarning",
    "SHTSpec",
    "SphericalField",
    "default_view_pixels",
    "direct_field",
    "equirect_maps",
    "iter_views",
    "load_field_npz",
    "load_points_csv",
    "map_pictures",
    "plan",
    "points_from_layers",
    "radius",
    "random_voxel_ball",
    "rotate_field",
    "save_field_maps",
    "save_field_npz",
    "sht_field",
    "sht_layout",
    "sht_plan",
    "sht_quilt",
    "sht_views",
    "spherical_field",
    "write_sht_views",
]


@dataclass(frozen=True)
class SHTSpec:
    """What a spherical hologram is computed from: the SHT counterpart of a Recipe.

    Parameters
    ----------
    wavelength_m : float
        λ, metres (> 0).
    radius_m : float
        Radius of the observation sphere, metres (> the object's radius).
    lmax : int or None
        Expansion degree (None: the band-limit rule).
    kernel : str
        ``exact`` or ``sando``.
    backend : str or None
        SH transform backend (None: :data:`DEFAULT_BACKEND`).

    Raises
    ------
    SHTError
        A wavelength or radius that is not > 0 (naming the flag).
    """

    wavelength_m: float
    radius_m: float
    lmax: int | None = None
    kernel: str = "exact"
    backend: str | None = None

    def __post_init__(self):
        if not self.wavelength_m > 0:
            raise SHTError(f"--wavelength: must be > 0 m, got {self.wavelength_m}")
        if not self.radius_m > 0:
            raise SHTError(f"--radius: must be > 0 m, got {self.radius_m}")

    def kwargs(self) -> dict:
        """The keywords of :func:`hol2lfd_qt.sht.plan` / ``spherical_field``.

        Returns
        -------
        dict
        """
        return dict(
            wavelength_m=self.wavelength_m,
            radius_m=self.radius_m,
            lmax=self.lmax,
            kernel=self.kernel,
            backend=self.backend or DEFAULT_BACKEND,
        )


def sht_plan(spec: SHTSpec, points: PointCloud) -> tuple[Plan, list[str]]:
    """The plan (degree, grid, cost) of ``points`` under ``spec``, and the accuracy
    warnings it raises (as text, for the route to show).

    Parameters
    ----------
    spec : SHTSpec
        What to compute.
    points : PointCloud
        The object.

    Returns
    -------
    (Plan, list of str)
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SHTAccuracyWarning)
        pl = plan(points, **spec.kwargs())
    return pl, [str(w.message) for w in caught]


def sht_field(spec: SHTSpec, points: PointCloud):
    """The field of ``points`` on the sphere (a generator; ``drive`` it; returns the
    :class:`SphericalField`). Accuracy warnings are left to :func:`sht_plan`.

    Parameters
    ----------
    spec : SHTSpec
        What to compute.
    points : PointCloud
        The object.

    Yields
    ------
    Progress
        The transform's events; the generator returns the SphericalField.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SHTAccuracyWarning)  # reported by sht_plan
        gen = spherical_field(points, **spec.kwargs())
    return (yield from relay(gen))


def sht_views(
    sph: SphericalField,
    *,
    h_angles_deg,
    aperture: AngleAperture,
    fov_m: float,
    n_pixels: int | None = None,
    focus_depth_m: float = 0.0,
):
    """The views of ``sph`` at ``h_angles_deg`` (a generator; returns a list of float
    images in [0, 1]); ``n_pixels`` default :func:`default_view_pixels`.

    Raises
    ------
    SHTError
        ψ not in (0, 90) degrees.

    Parameters
    ----------
    sph : SphericalField
        The field on the sphere.
    h_angles_deg : sequence of float
        One view per angle, degrees.
    aperture : AngleAperture
        ψ of each view's cap.
    fov_m : float
        Image side, metres.
    n_pixels : int, optional
        Image side, pixels.
    focus_depth_m : float
        Depth of the plane in focus along each view direction, metres.

    Yields
    ------
    Progress
        The decoder's events; the generator returns the list of views.
    """
    if not 0 < aperture.deg < 90:
        raise SHTError(f"--aperture: must be in (0, 90) degrees, got {aperture.deg:g}")
    pixels = n_pixels or default_view_pixels(
        aperture_deg=aperture.deg, fov_m=fov_m, wavelength_m=sph.wavelength_m
    )
    gen = iter_views(
        sph,
        h_angles_deg=h_angles_deg,
        aperture_deg=aperture.deg,
        fov_m=fov_m,
        n_pixels=pixels,
        focus_m=focus_depth_m,
    )
    return (yield from relay(gen))


def write_sht_views(views, h_angles_deg, out: str | Path, stem: str) -> list[Path]:
    """Write each view as a 16-bit grey PNG ``<stem>_view<i>_h<angle>.png`` (atomic).

    Parameters
    ----------
    views : list of ndarray
        Float images in [0, 1].
    h_angles_deg : sequence of float
        Their angles.
    out : path
        The folder.
    stem : str
        The file-name stem.

    Returns
    -------
    list of Path
    """
    from PIL import Image  # Pillow only when views are written

    paths = []
    for i, (ang, v) in enumerate(zip(h_angles_deg, views, strict=True)):
        path = Path(out) / f"{stem}_view{i:03d}_h{ang:+07.2f}.png"
        with atomic_path(path) as tmp:
            Image.fromarray(np.clip(np.rint(v * 65535), 0, 65535).astype(np.uint16)).save(tmp)
        paths.append(path)
    return paths


def sht_layout(
    cols: int, rows: int, *, size: tuple[int, int] | None = None, device: str | None = None
) -> QuiltLayout:
    """The SHT views' quilt layout: ``size`` (W, H) when given, else the one layout rule
    (:func:`hol2lfd_qt.app.recipe.layout_for`, following ``device``).

    Parameters
    ----------
    cols, rows : int
        The views' grid.
    size : (int, int), optional
        Quilt width and height.
    device : str, optional
        A Looking Glass model.

    Returns
    -------
    QuiltLayout
    """
    if size:
        return QuiltLayout(cols, rows, *size)
    return layout_for(cols, rows, device)


def sht_quilt(views, layout: QuiltLayout, out: str | Path, stem: str, metadata: dict) -> Path:
    """Assemble the views into ``layout`` and save the quilt in ``out``; its path.

    Parameters
    ----------
    views : list of ndarray
        In tile order.
    layout : QuiltLayout
        Its layout.
    out : path
        The folder.
    stem : str
        The name stem.
    metadata : dict
        Stored with the quilt.

    Returns
    -------
    Path
    """
    quilt = assemble(views, layout)
    return save_quilt(Path(out) / quilt_filename(stem, layout), quilt, layout, metadata)
