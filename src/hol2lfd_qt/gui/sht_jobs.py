"""The SHT page's work, as Qt-free functions run in worker threads: the example objects,
loading a point cloud, the field and its maps, rotation, views and quilt, saving.

The numerics are all in :mod:`hol2lfd_qt.sht` and :mod:`hol2lfd_qt.quilt`; these only
arrange the calls.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hol2lfd_qt.app.quilts import assemble
from hol2lfd_qt.app.sht import (
    PointCloud,
    equirect_maps,
    iter_views,
    load_points_csv,
    map_pictures,
    points_from_layers,
    random_voxel_ball,
    rotate_field,
    save_field_maps,
    save_field_npz,
)
from hol2lfd_qt.app.synth import demo_layers
from hol2lfd_qt.errors import InvalidValue
from hol2lfd_qt.progress import Progress, check

#: (label, key) of the object sources
SOURCES = [
    ("three points at different depths", "three"),
    ("random voxel ball (pitch λ/2)", "ball"),
    ("layered dice scene (points)", "layers"),
    ("CSV file (x, y, z, amplitude in m)", "csv"),
]
KERNEL_CHOICES = [("exact (spherical Hankel)", "exact"), ("Sando hemisphere (paper)", "sando")]
#: the three example points, in units of the object size a: behind, centre, in front
THREE_POINTS = ((-0.55, 0.55, -0.55), (0.0, 0.0, 0.0), (0.55, -0.55, 0.55))


def example_object(kind: str, *, size_m: float, wavelength_m: float, cancel=None):
    """A built-in example object of about radius ``size_m`` (metres).

    ``"three"``: three unit points at depths -0.55 a, 0, +0.55 a (and different x, y, so
    each has its own place in a view); ``"ball"``: a solid :func:`random_voxel_ball` of
    radius ``size_m`` with pitch λ/2 (seeded); ``"layers"``: the demo dice scene
    (:func:`hol2lfd_qt.synth.layered.demo_layers`, 128²) as points, 1.4 a wide, zero
    phases (coherent surfaces: the dice stay recognisable in the views, where random
    phases would give speckle at this sampling).
    """

    if kind == "three":
        pos = np.asarray(THREE_POINTS, np.float64) * size_m
        return PointCloud(pos, np.ones(len(pos)), name="three points")
    if kind == "ball":
        return random_voxel_ball(
            radius_m=size_m, pitch_m=wavelength_m / 2, rng=np.random.default_rng(0)
        )
    if kind == "layers":
        n, pitch = 128, 0.4e-6
        # depths 0.8, 1.0, 1.25 z: z = n·pitch / 0.9 makes the depth range half the width
        layers = demo_layers(n, focus_m=n * pitch / 0.9)
        return points_from_layers(
            layers, width_m=1.4 * size_m, samples=32, source_pitch_m=pitch, rng=None
        )
    raise InvalidValue(f"unknown example object {kind!r}")


def load_object(path, cancel=None):
    return load_points_csv(path)


def field_and_maps(gen, cancel=None):
    """Drive a :func:`spherical_field` generator, then resample the maps: returns
    ``(sph, amplitude, phase)`` (pictures from :func:`hol2lfd_qt.sht.decode.map_pictures`)."""

    sph = yield from gen
    check(cancel)
    yield Progress("maps", 0, 1, "equirectangular maps")
    f, _, _ = equirect_maps(sph)
    amp, phase = map_pictures(f)
    return sph, amp, phase


def rotate_and_maps(
    sph, *, alpha_deg: float, beta_deg: float, gamma_deg: float, backend: str, cancel=None
):
    """:func:`rotate_field` (degrees at this edge) and the maps of the result."""

    out = rotate_field(
        sph,
        alpha_rad=math.radians(alpha_deg),
        beta_rad=math.radians(beta_deg),
        gamma_rad=math.radians(gamma_deg),
        backend=backend,
    )
    f, _, _ = equirect_maps(out)
    return (out, *map_pictures(f))


def views_and_quilt(
    sph, *, h_angles_deg, layout, fit: str = "letterbox", cancel=None, **view_kwargs
):
    """Decode the views (:func:`iter_views`; its events carry each raw view) and assemble
    them into a quilt: returns ``(views, quilt)``."""

    views = yield from iter_views(sph, h_angles_deg=h_angles_deg, cancel=cancel, **view_kwargs)
    check(cancel)
    yield Progress("quilt", len(views), len(views), "assembling the quilt")
    return views, assemble(views, layout, fit=fit)


def save_field(sph, path, cancel=None) -> list[Path]:
    """Write ``path`` (npz) and ``<stem>_amplitude.png`` / ``<stem>_phase.png`` beside it."""

    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    npz = save_field_npz(sph, path)
    maps = save_field_maps(sph, path.with_suffix(""))
    return [npz, *maps]
