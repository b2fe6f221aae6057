"""The embedded demo hologram: made on first use, cached in the user cache folder.

The scene (:func:`~hol2lfd_qt.synth.layered.demo_layers`) and its distance scaling are
described in docs/user_guide.md (``--demo``, ``--demo-size``).
"""

from __future__ import annotations

from pathlib import Path

from hol2lfd_qt.hologram import BCOM_WAVELENGTHS_M, Hologram
from hol2lfd_qt.io.exr import read_pair, write_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config
from hol2lfd_qt.paths import cache_dir
from hol2lfd_qt.synth.layered import demo_layers, layered_hologram
from hol2lfd_qt.synth.points import scaled_distance

DEMO_VERSION = 1
DEMO_PITCH_M = 0.4e-6


def demo_geometry(size: int = 2048) -> dict:
    """The demo's parameters at ``size``²: the thesis geometry scaled to the size.

    Parameters
    ----------
    size : int
        Hologram side in samples.

    Returns
    -------
    dict
        ``size``, ``pitch_m`` (m), ``wavelengths_m`` (the BCOM RGB wavelengths, m),
        ``distance_m`` (z of :func:`~hol2lfd_qt.synth.points.scaled_distance`, m) and
        ``layer_depths_m`` (name -> depth in m of each layer).
    """
    z = scaled_distance(size, pitch_m=DEMO_PITCH_M)
    return {
        "size": size,
        "pitch_m": DEMO_PITCH_M,
        "wavelengths_m": BCOM_WAVELENGTHS_M,
        "distance_m": z,
        "layer_depths_m": {"die3": 0.8 * z, "die5": 1.0 * z, "table": 1.25 * z},
    }


def demo_name(size: int = 2048, seed: int = 0) -> str:
    """The demo's file-name stem.

    Parameters
    ----------
    size : int
        Hologram side in samples.
    seed : int
        Random-phase seed.

    Returns
    -------
    str
        ``demo<size>``, or ``demo<size>s<seed>`` for a non-zero seed.
    """
    return f"demo{size}" if seed == 0 else f"demo{size}s{seed}"


def make_demo_hologram(size: int = 2048, seed: int = 0) -> Hologram:
    """Compute the demo scene (no cache): about 10–30 s at 2048² on 2 cores.

    Parameters
    ----------
    size : int
        Hologram side in samples.
    seed : int
        Seed of the diffuser phases and textures (same seed, same hologram).

    Returns
    -------
    Hologram
        complex64 (size, size, 3) at 0.4 µm pitch, BCOM wavelengths.
    """
    geo = demo_geometry(size)
    layers = demo_layers(size, focus_m=geo["distance_m"], rng_seed=seed)
    return layered_hologram(
        layers,
        pitch_m=DEMO_PITCH_M,
        wavelengths_m=BCOM_WAVELENGTHS_M,
        seed=seed,
        name=demo_name(size, seed),
    )


def demo_files(
    size: int = 2048, seed: int = 0, *, folder: Path | None = None
) -> tuple[Path, Path, Path]:
    """Paths (real EXR, imag EXR, NRSH config) of the cached demo; made when missing.

    Parameters
    ----------
    size : int
        Hologram side in samples.
    seed : int
        Random-phase seed.
    folder : Path, optional
        Where the files live; default ``<user cache>/demo-v<DEMO_VERSION>``.

    Returns
    -------
    tuple of 3 Path
        ``<name>_real.exr``, ``<name>_imag.exr``, ``<name>.txt`` in ``folder``.
    """

    folder = Path(folder) if folder is not None else cache_dir() / f"demo-v{DEMO_VERSION}"
    name = demo_name(size, seed)
    real, imag, cfg = (
        folder / f"{name}_real.exr",
        folder / f"{name}_imag.exr",
        folder / f"{name}.txt",
    )
    if not (real.exists() and imag.exists() and cfg.exists()):
        holo = make_demo_hologram(size, seed)
        write_pair(holo, folder, name=name)
        save_config(
            demo_config(name),
            cfg,
            header=f"Synthetic demo hologram {name} (hol2lfd_qt.synth), BCOM dices4k parameters",
        )
    return real, imag, cfg


def demo_config(name: str = "demo2048"):
    """The NRSH config of the demo: the dices4k settings.

    Parameters
    ----------
    name : str
        The config's ``name`` (the NRSH output-name stem).

    Returns
    -------
    NRSHConfig
        BCOM wavelengths, 0.4 µm pitch, ASM with zero padding and apodisation, 97 %
        percentile clip, histogram stretch, 16-bit output.
    """

    return NRSHConfig(
        wlen=BCOM_WAVELENGTHS_M,
        pixel_pitch=(DEMO_PITCH_M, DEMO_PITCH_M),
        method="asm",
        zero_pad=True,
        apod=True,
        perc_clip=True,
        perc_value=97,
        hist_stretch=True,
        show=False,
        save_as_image=True,
        bit_depth=16,
        name=name,
    )


def demo_hologram(size: int = 2048, seed: int = 0) -> Hologram:
    """The demo hologram, read from the cache (made and cached on first use).

    Parameters
    ----------
    size : int
        Hologram side in samples.
    seed : int
        Random-phase seed.

    Returns
    -------
    Hologram
        complex (size, size, 3) at 0.4 µm pitch, BCOM wavelengths.
    """

    real, imag, _ = demo_files(size, seed)
    return read_pair(
        real, imag, pitch=DEMO_PITCH_M, wavelengths=BCOM_WAVELENGTHS_M, name=demo_name(size, seed)
    )
