"""The small point holograms the tests share: the identical-quilt recipe (CLI, batch,
direct, window) and the one-point pair of the render/sweep CLI tests.

The recipe is a preset of a 128² RGB point hologram whose outer views (±40°) leave the hologram and are
skipped, so its 4 × 1 quilt has two black tiles.
"""

from __future__ import annotations

from pathlib import Path

from hol2lfd_qt.io.exr import write_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config
from hol2lfd_qt.synth import PointSource, point_cloud_hologram, scaled_distance

N = 128
PITCH = 0.4e-6
Z = scaled_distance(N)
QUILT = "pts_qs4x1a0.75.png"


def write_point_pair(data_dir: Path, config_dir: Path, depths: tuple[float, float]) -> None:
    """Two points of a 128² RGB hologram ``pts`` (at −6 and +8 pixels, ``depths`` × z) as
    ``pts_real.exr``/``pts_imag.exr`` in ``data_dir``, its NRSH config ``pts_000.txt``
    (zero padding, apodisation, 97 % clip, histogram stretch) in ``config_dir``."""
    holo = point_cloud_hologram(
        [PointSource(-6 * PITCH, 0, depths[0] * Z), PointSource(8 * PITCH, 0, depths[1] * Z)],
        shape=(N, N),
        pitch_m=PITCH,
        name="pts",
    )
    write_pair(holo, data_dir, name="pts")
    cfg = NRSHConfig(
        wlen=holo.wavelengths,
        pixel_pitch=(PITCH, PITCH),
        zero_pad=True,
        apod=True,
        perc_clip=True,
        perc_value=97,
        hist_stretch=True,
        name="pts_000",
    )
    save_config(cfg, config_dir / "pts_000.txt")


def write_points_preset(preset_dir: Path, data_dir: Path, *, engine: str | None = None) -> Path:
    """Write ``pts.toml`` and its config into ``preset_dir``, the EXR pair into
    ``data_dir``; return the preset's path. ``engine`` goes into its sweep when given."""
    write_point_pair(data_dir, preset_dir, (0.8, 1.25))
    engine_line = f'engine = "{engine}"\n' if engine else ""
    path = preset_dir / "pts.toml"
    path.write_text(f"""
format = 1
name = "pts"
[dataset]
name = "pts"
real = "pts_real.exr"
imag = "pts_imag.exr"
[config]
file = "pts_000.txt"
[sweep]
distance_m = {Z!r}
h_range_deg = [-40.0, 40.0]
cols = 4
rows = 1
aperture_deg = 6.0
{engine_line}skip_out_of_bounds = true
[quilt]
width = 168
height = 56
""")
    return path


def points_pair_args(d, bit_depth: int = 8) -> list[str]:
    """One point source at ``N``² written as an EXR pair and config in ``d``: the CLI's
    input flags for them."""
    h = point_cloud_hologram([PointSource(6e-6, 0, Z)], shape=(N, N), name="pts")
    real, imag = write_pair(h, d, name="pts")
    cfg = d / "pts_000.txt"
    save_config(
        NRSHConfig(
            wlen=h.wavelengths,
            pixel_pitch=(0.4e-6,),
            zero_pad=True,
            apod=True,
            perc_clip=True,
            perc_value=97,
            hist_stretch=True,
            bit_depth=bit_depth,
        ),
        cfg,
    )
    return ["--real", str(real), "--imag", str(imag), "--config", str(cfg)]


def points_config(pitch: float = PITCH, **changes) -> NRSHConfig:
    """The NRSH settings of the point-scene engine tests: BCOM's wavelengths, ASM, zero
    padding and Hann apodisation (dices4k's switches), named ``points``; ``changes``
    override any field."""
    base = dict(
        wlen=(640e-9, 532e-9, 473e-9),
        pixel_pitch=(pitch, pitch),
        method="asm",
        zero_pad=True,
        apod=True,
        name="points",
    )
    return NRSHConfig(**{**base, **changes})
