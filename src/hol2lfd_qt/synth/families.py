"""Small holograms in each JPEG Pleno family's own file layout, with their NRSH config, to
try every route without the database (``hol2lfd synth --family``).

==============  ==================================================================  ===========
family          files                                                               tag
==============  ==================================================================  ===========
``bcom``        ``<name>_real.exr`` / ``<name>_imag.exr`` (RGB float32)             bcom32
``interfere``   ``<name>.mat`` v7.3: struct ``CGH`` with ``Hol`` (RGB complex        interfere
                double), ``setup.pp`` = [p p], ``setup.wlen`` (as CGH_Biplane16k)
``emergimg``    ``<name>.mat`` v7.3: ``u1`` (mono complex), ``pitch``, ``lambda``    emergimg
``wut``         ``<name>_R.bmp``, ``_G``, ``_B``: 8-bit off-axis intensity           wut_disp
                |O + R|^2 with a tilted plane reference (WUT display layout)
``binary``      ``<name>.mat`` v7.3: ``Hbin`` (RGB logical): sign of the off-axis    bcom32_bin
                interference term (b<>com binary layout)
==============  ==================================================================  ===========

The scenes are three point sources at 0.8, 1 and 1.25 times a focus distance scaled so
that their zone plates fit the hologram (synth.points.scaled_distance for the family's
pitch); the config says the family's pitch, wavelengths and method.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.atomic import atomic_path
from hol2lfd_qt.io.exr import write_pair
from hol2lfd_qt.io.families import SYNTH_FAMILIES
from hol2lfd_qt.io.mat_write import write_mat73
from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config
from hol2lfd_qt.synth.points import PointSource, point_cloud_hologram, scaled_distance


@dataclass(frozen=True)
class FamilySpec:
    """Sampling and tag of one synthetic family."""

    tag: str
    pitch_m: float
    wavelengths_m: tuple[float, ...]
    method: str = "asm"


SPECS = {
    "bcom": FamilySpec("bcom32", 0.4e-6, (640e-9, 532e-9, 473e-9)),
    "interfere": FamilySpec("interfere", 1e-6, (633e-9, 532e-9, 460e-9)),
    "emergimg": FamilySpec("emergimg", 2.2e-6, (632.8e-9,)),
    "wut": FamilySpec("wut_disp", 3.45e-6, (637e-9, 532e-9, 457e-9)),
    "binary": FamilySpec("bcom32_bin", 0.4e-6, (640e-9, 532e-9, 473e-9)),
}


def family_field(family: str, size: int, seed: int = 0) -> tuple[np.ndarray, float]:
    """The complex object field (size x size x C) of ``family``'s scene and its focus
    distance (m)."""
    spec = SPECS[family]
    z = scaled_distance(size, pitch_m=spec.pitch_m)
    rng = np.random.default_rng(seed)
    half = size * spec.pitch_m / 2
    pts = [
        PointSource(
            float(rng.uniform(-0.4, 0.4) * half), float(rng.uniform(-0.4, 0.4) * half), z * f
        )
        for f in (0.8, 1.0, 1.25)
    ]
    holo = point_cloud_hologram(
        pts, shape=(size, size), pitch_m=spec.pitch_m, wavelengths_m=spec.wavelengths_m
    )
    return holo.field, z


def _reference(shape: tuple[int, int], wavelengths, pitch: float) -> np.ndarray:
    """A plane reference tilted along x to a quarter of the sampling frequency
    (off-axis carrier 1 / (4 pitch)), unit amplitude, (H, W, C)."""
    x = np.arange(shape[1]) - shape[1] / 2
    ramp = np.exp(2j * np.pi * x / 4)[None, :, None]
    return np.broadcast_to(ramp, (*shape, len(wavelengths)))


def write_family(family: str, out_dir: str | Path, *, size: int = 256, seed: int = 0) -> dict:
    """Write a ``size``-sample hologram of ``family`` and its NRSH config into ``out_dir``.

    Parameters
    ----------
    family : str
        One of :data:`SYNTH_FAMILIES`.
    out_dir : path
    size : int
        Samples per side (a multiple of 4: NRSH's binary holograms need it).
    seed : int
        Point positions.

    Returns
    -------
    dict
        ``files`` (the hologram files), ``config`` (its path), ``tag``, ``distance_m``,
        ``name``.
    """

    if family not in SPECS:
        raise ValueError(f"unknown family {family!r}; expected one of {', '.join(SYNTH_FAMILIES)}")
    spec = SPECS[family]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = f"{family}{size}"
    obj, z = family_field(family, size, seed)
    if family == "bcom":
        holo = Hologram(field=obj, pitch=spec.pitch_m, wavelengths=spec.wavelengths_m, name=name)
        files = list(write_pair(holo, out, name=name))
    elif family == "interfere":
        cgh = {
            "Hol": obj.astype(np.complex128),
            "setup": {"pp": np.array([spec.pitch_m] * 2), "wlen": np.array(spec.wavelengths_m)},
        }
        files = [write_mat73(out / f"{name}.mat", {"CGH": cgh})]
    elif family == "emergimg":
        data = {
            "u1": obj[:, :, 0].astype(np.complex128),
            "pitch": np.array(spec.pitch_m),
            "lambda": np.array(spec.wavelengths_m[0]),
        }
        files = [write_mat73(out / f"{name}.mat", data)]
    elif family == "wut":
        files = _write_wut(out, name, obj, spec)
    else:
        ref = _reference(obj.shape[:2], spec.wavelengths_m, spec.pitch_m)
        files = [write_mat73(out / f"{name}.mat", {"Hbin": (obj * np.conj(ref)).real > 0})]
    cfg_path = out / f"{name}_000.txt"
    cfg = NRSHConfig(
        wlen=spec.wavelengths_m,
        pixel_pitch=(spec.pitch_m, spec.pitch_m),
        method=spec.method,
        zero_pad=True,
        perc_clip=True,
        perc_value=99.0,
        hist_stretch=True,
        bit_depth=8,
        name=f"{name}_000",
        # WUT display's colour alignment divides by the reference wave's radius (the
        # database's doll: 1.06 m); the synthetic shifts are 0, so its value moves nothing
        ref_wave_rad=1.06 if family == "wut" else None,
    )
    save_config(
        cfg,
        cfg_path,
        header=f"Synthetic {family} hologram {name} (hol2lfd synth --family {family} --seed "
        f"{seed}); dataset tag {spec.tag}; focus distance {z:.6g} m",
    )
    return {"files": files, "config": cfg_path, "tag": spec.tag, "distance_m": z, "name": name}


def _write_wut(out: Path, name: str, obj: np.ndarray, spec: FamilySpec) -> list[Path]:
    """The R, G, B BMPs of an 8-bit off-axis intensity hologram |O + R|^2."""
    from PIL import Image

    ref = _reference(obj.shape[:2], spec.wavelengths_m, spec.pitch_m)
    scale = 1.0 / max(float(np.abs(obj).max()), 1e-30)
    intensity = np.abs(obj * scale + ref) ** 2
    files = []
    for c, letter in enumerate("RGB"):
        plane = intensity[:, :, c]
        img = np.round(255 * plane / max(float(plane.max()), 1e-30)).astype(np.uint8)
        target = out / f"{name}_{letter}.bmp"
        with atomic_path(target) as tmp:
            Image.fromarray(img).save(tmp, format="BMP")
        files.append(target)
    return files
