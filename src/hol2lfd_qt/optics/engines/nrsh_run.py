"""One NRSH 13 run on the reference engine: its views in the usage mode's order, clip
levels over the run, PNGs named as NRSH names them, and the dynamic and complex modes
(docs/nrsh_port.md part 2 §8–§10).

* ``exhaustive``: every combination (distance fastest, then h, v, aperture).
* ``individual``: view k takes entry k of each list (length-1 lists repeat).
* ``dynamic``: like individual; frames ``<prefix>fID0001.png``…, the log
  ``<prefix>_VideoLog.txt`` and an mp4 made with NRSH's ffmpeg command. Unlike NRSH, only the
  frames this run wrote are deleted afterwards (NRSH deletes every ``f*`` file of the folder).
* ``complex``: per distance, the propagation only (``direction`` forward or inverse), saved
  as ``<prefix><cfg>_<z>.mat`` with ``save_as_mat`` (variable ``u``).
"""

from __future__ import annotations

import math
import shutil
import subprocess
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import ApertureOutOfBounds, Hol2LFDError, ParameterError
from hol2lfd_qt.io.naming import fmt_aperture, fmt_g, nrsh_name
from hol2lfd_qt.optics.engines.reference import ReferenceEngine
from hol2lfd_qt.optics.engines.reference_nrsh13 import check_steps, prepare_hologram, steps_for
from hol2lfd_qt.optics.kernels import emergimg, lowres
from hol2lfd_qt.optics.kernels import fresnel as fres
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.aperture import is_pixel_aperture
from hol2lfd_qt.optics.kernels.nrsh13 import RunOptions
from hol2lfd_qt.optics.kernels.postprocess import RunClipLevels, apply_clip, quantise, write_png

_LIST_NAMES = ("rec_dists", "ap_sizes", "h_pos", "v_pos")


@dataclass
class RunResult:
    """What an NRSH run made.

    Attributes
    ----------
    paths : list of Path
        The images (or the video and its log, or the .mat files), in run order.
    views : list of (z, h, v, aperture)
    clip_min, clip_max : list of float
        The levels NRSH returns.
    images : list of ndarray
        The quantised images (not in complex mode).
    names : list of str
        Their NRSH file names.
    field : ndarray or None
        The last complex field (complex mode).
    """

    paths: list = field(default_factory=list)
    views: list = field(default_factory=list)
    clip_min: list = field(default_factory=list)
    clip_max: list = field(default_factory=list)
    images: list = field(default_factory=list)
    names: list = field(default_factory=list)
    field: np.ndarray | None = None


def _as_list(v) -> list:
    if isinstance(v, tuple) and len(v) == 2 and all(isinstance(x, int | np.integer) for x in v):
        return [v]  # one pixel aperture
    if isinstance(v, list | tuple):
        return list(v)
    return [v]


def view_table(mode: str, distances, apertures, h_pos, v_pos) -> list[tuple]:
    """The run's views (z, h, v, aperture) in NRSH's order for ``mode``.

    Parameters
    ----------
    mode : str
        exhaustive, individual or dynamic.
    distances, apertures, h_pos, v_pos : value or list

    Returns
    -------
    list of tuple

    Raises
    ------
    ParameterError
        individual/dynamic lists of different lengths (NRSH's "mismatch in parameter list
        lengths, wrt. <list>.").
    """
    lists = [_as_list(x) for x in (distances, apertures, h_pos, v_pos)]
    zs, aps, hs, vs = lists
    if mode == "exhaustive":
        return [(z, h, v, a) for a in aps for v in vs for h in hs for z in zs]
    n = max(len(x) for x in lists)
    for name, x in zip(_LIST_NAMES, lists, strict=True):
        if len(x) not in (1, n):
            raise ParameterError(
                f"Error in nrsh: mismatch in parameter list lengths, wrt. {name}.", field=name
            )
    pick = [x * n if len(x) == 1 else x for x in lists]
    return [(pick[0][k], pick[2][k], pick[3][k], pick[1][k]) for k in range(n)]


def _dynamic(steps, o: RunOptions) -> str | None:
    """The ffmpeg of a dynamic run (its fps checked), None for other modes."""
    if steps.usagemode != "dynamic":
        return None
    if isinstance(o.fps, bool) or not isinstance(o.fps, int) or o.fps <= 0:
        raise ParameterError(f"fps must be a positive integer, got {o.fps!r}", field="fps")
    return _ffmpeg()


def _ffmpeg() -> str:
    exe = shutil.which("ffmpeg")
    if exe:
        return exe
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # noqa: BLE001 - any failure means: no ffmpeg
        raise ParameterError(
            "Please ensure that ffmpeg is installed and in the path.", field="usagemode"
        ) from None


def _dr_apertures(views, hologram, steps):
    """DR with angle apertures: NRSH's warning, then pixel mode [R, C] at h = v = 0."""
    if steps.lowresmode == "disable":
        return views
    if all(is_pixel_aperture(a) for *_, a in views):
        if steps.lowresmode == "aperture" and any(int(a[0]) <= 0 for *_, a in views):
            raise ParameterError(
                "resize_fun DR with the default full aperture [0 0] gives NRSH an empty "
                "image; give a pixel aperture (--aperture RxC)",
                field="resize_fun",
            )
        return views
    warnings.warn(
        "Warning in nrsh: in diffraction-limited resizing mode, angle-based apertures are ignored.",
        UserWarning,
        stacklevel=3,
    )
    full = tuple(hologram.shape)
    return [(z, 0.0, 0.0, full) for z, *_ in views]


def _targetres(views, hologram, config, steps, o):
    """targetres mode (B3): every view takes the computed aperture; (views, ratio)."""
    if steps.lowresmode != "targetres":
        return views, None
    ap, ratio = lowres.targetres_setup(
        shape=hologram.shape,
        wlen=hologram.wavelengths,
        pixel_pitch=hologram.pitch,
        targetres=o.targetres,
        distances=[z for z, *_ in views],
    )
    return [(z, h, v, ap) for z, h, v, _ in views], ratio


def _engines(prepared, config, steps, o, ratio, float64_phase):
    """engine(z): the reference engine of distance z (one kept at a time)."""
    run_steps = replace(steps, binary=False, on_axis=False)  # B1/B2 are done once
    cache: dict = {}

    def engine(z):
        if z not in cache:
            cache.clear()
            cache[z] = ReferenceEngine(
                prepared,
                config,
                distance_m=z,
                float64_phase=float64_phase,
                steps=run_steps,
                options=o,
                resize_ratio=ratio,
            )
        return cache[z]

    return engine


def _check_views(engines, views, skip: bool) -> None:
    if skip:
        return
    bad = []
    for k, (z, h, v, a) in enumerate(views):
        win = engines(z).window(h_angle_deg=h, v_angle_deg=v, aperture_deg=a)
        if win is not None and not win.valid:
            bad.append((k, win.reason))
    if bad:
        k, why = bad[0]
        raise ApertureOutOfBounds(
            f"{len(bad)} of {len(views)} views do not fit in the hologram (view {k}: {why})",
            views=bad,
        )


def nrsh_run(
    hologram,
    config,
    *,
    distances,
    apertures=0.0,
    h_pos=0.0,
    v_pos=0.0,
    options: RunOptions | None = None,
    out_dir: str | Path | None = ".",
    float64_phase: bool = False,
) -> RunResult:
    """Run NRSH 13 on ``hologram`` with the reference engine and write what NRSH writes.

    Parameters
    ----------
    hologram : Hologram
    config : NRSHConfig
    distances, apertures, h_pos, v_pos : value or list
        NRSH's rec_dists, ap_sizes (degrees or (rows, cols)), h_pos, v_pos.
    options : RunOptions, optional
    out_dir : path or None
        Where the files go (NRSH: ``<outfolderpath>/<cfg>/``); None: no PNG is written
        (the images and their names are returned).
    float64_phase : bool

    Returns
    -------
    RunResult

    Raises
    ------
    ParameterError, ApertureOutOfBounds
        Before any work.
    """
    o = options or RunOptions()
    steps = steps_for(hologram, config, o)
    check_steps(hologram, config, steps)
    out = Path(out_dir) if out_dir is not None else None
    if out is None and steps.usagemode in ("complex", "dynamic"):
        raise ParameterError(f"{steps.usagemode} mode needs an output folder", field="out")
    if steps.usagemode == "complex":
        return _complex_run(hologram, config, _as_list(distances), steps, o, out)
    views = view_table(steps.usagemode, distances, apertures, h_pos, v_pos)
    ffmpeg = _dynamic(steps, o)
    views, ratio = _targetres(_dr_apertures(views, hologram, steps), hologram, config, steps, o)
    engine = _engines(prepare_hologram(hologram, steps), config, steps, o, ratio, float64_phase)
    _check_views(engine, views, skip=steps.lowresmode == "targetres")
    levels = RunClipLevels(
        o.clip_min, o.clip_max, len(views), use_first_frame_reference=o.use_first_frame_reference
    )
    res = RunResult(views=views)
    lr = "_LR" if steps.lowresmode != "disable" else ""
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    for k, (z, h, v, a) in enumerate(views):
        img = engine(z).view_image(h_angle_deg=h, v_angle_deg=v, aperture_deg=a).image
        lv = levels.levels(k, img, config)
        q = quantise(apply_clip(img, lv, config), config.bit_depth)
        q = q[:, :, 0] if q.shape[2] == 1 else q
        if steps.usagemode == "dynamic":
            name = f"{o.name_prefix}fID{k + 1:04d}.png"
        else:
            stem = nrsh_name(
                config.name,
                h_angle_deg=h,
                v_angle_deg=v,
                aperture=a,
                distance_m=z,
                prefix=o.name_prefix,
            )
            name = stem + lr + ".png"
        res.names.append(name)
        res.images.append(q)
        if out is not None:
            res.paths.append(write_png(out / name, q))
    res.clip_min, res.clip_max = list(levels.clip_min), list(levels.clip_max)
    if ffmpeg:
        _video(res, config, o, out, ffmpeg, lr)
    return res


def _video(res: RunResult, config, o: RunOptions, out: Path, ffmpeg: str, lr: str) -> None:
    """NRSH's dynamic mode: the log, ffmpeg's mp4, then the frames are removed."""
    n = len(res.views)
    lines = []
    for k in range(1, n + 1):  # NRSH indexes the 4×n table linearly: view ceil(k/4)
        j = math.ceil(k / 4) - 1
        z, h, v, a = res.views[j]
        lines.append(f"fID{k:04d}_{config.name}_{fmt_g(h)}_{fmt_g(v)}_{fmt_aperture(a)}_{fmt_g(z)}")
    log = out / f"{o.name_prefix}_VideoLog.txt"
    log.write_text("\n".join(lines) + "\n", encoding="utf-8")
    mp4 = out / f"{o.name_prefix}{config.name}_nFrames{n}_at{o.fps}FPS{lr}.mp4"
    pattern = str(out / f"{o.name_prefix}fID%04d.png")
    cmd = [
        ffmpeg,
        "-y",
        "-r",
        str(o.fps),
        "-i",
        pattern,
        "-c:v",
        "libx264",
        "-qp",
        "0",
        "-r",
        str(o.fps),
        "-f",
        "mp4",
        str(mp4),
    ]
    done = subprocess.run(cmd, capture_output=True, check=False)
    if done.returncode != 0:
        tail = done.stderr.decode("utf-8", "replace").strip().splitlines()[-1:] or ["?"]
        raise ParameterError(f"{mp4}: ffmpeg failed ({tail[0][:200]})", field="usagemode")
    for p in res.paths:
        Path(p).unlink(missing_ok=True)
    res.paths = [mp4, log]


def _complex_field(hologram, config, z: float, steps, c: int) -> np.ndarray:
    f = hologram.channel(c)
    lam = hologram.wavelengths[c]
    inverse = steps.direction == "inverse"
    if config.method == "asm":
        return prop.asm(
            f,
            pitch=hologram.pitch,
            wavelength_m=lam,
            distance_m=-z if inverse else z,
            zero_pad=False,
        )
    if config.method == "fresnel":
        if not steps.emergimg_fresnel:
            raise ParameterError(
                "complex mode with method fresnel needs the emergimg dataset tag (NRSH 13's "
                "plain fresnel fails at run time)",
                field="method",
            )
        return emergimg.emergimg_fresnel(
            f, pixel_pitch=hologram.pitch[0], wavelength_m=lam, distance_m=z, inverse=inverse
        )

    if not inverse:
        return fres.fourier_fresnel(
            f,
            pitch=hologram.pitch,
            wavelength_m=lam,
            distance_m=z,
            ref_wave_rad=float(config.ref_wave_rad),
        )
    return _fourier_fresnel_inverse(f, hologram.pitch, lam, z, float(config.ref_wave_rad))


def _fourier_fresnel_inverse(f, pitch, lam, z, r) -> np.ndarray:
    """U = ifft2(ifftshift(X)), then U·exp(+ik(x²+y²)/(2z_eff)) when z ≠ r."""
    u = np.fft.ifft2(np.fft.ifftshift(np.asarray(f, dtype=np.complex128)))
    if z != r:
        h, w = u.shape
        z_eff = r * z / (r - z)
        x = (np.arange(w) - w // 2) * pitch[0]
        y = (np.arange(h) - h // 2) * pitch[1]
        k = 2 * math.pi / lam
        u = u * np.exp(1j * k * (y[:, None] ** 2 + x[None, :] ** 2) / (2 * z_eff))
    return u


def _complex_run(hologram, config, distances, steps, o, out: Path) -> RunResult:
    """Per distance only step 2 (zero_pad off); the last field is returned."""

    config = replace(config, zero_pad=False)
    hologram = prepare_hologram(hologram, steps)
    res = RunResult(
        clip_min=list(np.atleast_1d(o.clip_min)), clip_max=list(np.atleast_1d(o.clip_max))
    )
    for z in distances:
        u = np.stack(
            [
                _complex_field(hologram, config, float(z), steps, c)
                for c in range(hologram.channels)
            ],
            axis=2,
        )
        res.field = u
        res.views.append((z, 0.0, 0.0, 0.0))
        if config.save_as_mat:
            from scipy.io import savemat

            out.mkdir(parents=True, exist_ok=True)
            p = out / f"{o.name_prefix}{config.name}_{fmt_g(z)}.mat"
            try:
                savemat(p, {"u": u[:, :, 0] if u.shape[2] == 1 else u})
            except OSError as err:
                raise Hol2LFDError(f"{p}: cannot write ({err.strerror or err})") from None
            res.paths.append(p)
    return res
