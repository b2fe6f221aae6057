"""The sweep's files: NRSH-named view PNGs (and .npy images) and views.json.

:class:`SweepFiles` writes the views while a sweep runs (a bounded
:class:`~hol2lfd_qt.io.writer.ViewWriter`, so encoding overlaps the next views' FFTs),
then views.json with each file's sha256 (:mod:`hol2lfd_qt.io.views`); :func:`write_sweep`
writes a finished :class:`~hol2lfd_qt.optics.sweep_types.SweepResult` the same way. File names
follow NRSH (:mod:`hol2lfd_qt.io.naming`); docs/nrsh_port.md describes the folder.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np

from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.atomic import atomic_path
from hol2lfd_qt.io.naming import nrsh_name, unique_names
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.io.png import PNG_COMPRESSION, Scanlines, write_png
from hol2lfd_qt.io.readfile import read_limited
from hol2lfd_qt.io.views import MAX_FILE_BYTES as MAX_VIEWS_BYTES
from hol2lfd_qt.io.views import write_views
from hol2lfd_qt.io.writer import ViewWriter
from hol2lfd_qt.optics.kernels.postprocess import quantise
from hol2lfd_qt.optics.params import SweepParams
from hol2lfd_qt.optics.sweep_types import SweepResult, ViewResult, release_pages


class SweepFiles:
    """The files of a sweep written while it runs: a bounded writer pool of NRSH-named
    PNGs (and .npy), then views.json with their hashes.

    Parameters
    ----------
    out_dir : str or Path
        The folder (created).
    config : NRSHConfig
        Its name, prefix and bit depth name and quantise the files.
    params : SweepParams
    todo : list of ViewCheck
        The views to be rendered, in order (their angles give the names).
    npy : bool
        Also write the float images as .npy.
    png_compression : str
        A key of :data:`hol2lfd_qt.io.png.PNG_COMPRESSION` (``auto``, ``fast``, ``none``,
        ``small``).
    """

    def __init__(self, out_dir, config, params, todo, npy: bool, png_compression: str = "auto"):
        self.out = Path(out_dir)
        # the folders this sweep makes (outermost first), removed again by abort()
        self.made = [p for p in (self.out, *self.out.parents) if not p.exists()][::-1]
        self.out.mkdir(parents=True, exist_ok=True)
        self.config = config
        self.npy = npy
        self.stems = _stems(config, params, [(v.h_angle_deg, v.v_angle_deg) for v in todo])
        self.writer = ViewWriter(compress=PNG_COMPRESSION[png_compression])

    def submit(self, n: int, image: np.ndarray) -> None:
        """Queue view ``n``'s image (float32 (H, W, C) in [0, 1]); may block while the
        writer's queue is full.

        Parameters
        ----------
        n : int
            Position of the view in the sweep's render order.
        image : float32 ndarray (H, W, C)
            The clipped image in [0, 1].
        """
        stem = self.stems[n]
        self.writer.png(self.out / f"{stem}.png", image, prepare=self._quantise)
        if self.npy:
            self.writer.npy(self.out / f"{stem}.npy", image)

    def _quantise(self, image: np.ndarray):
        """The PNG scanlines of a view (in a writer thread); a spilled image's pages are
        released after it is read."""
        return png_scanlines(image, self.config.bit_depth)

    def finish(self, result: SweepResult, hologram: Hologram) -> Path:
        """Wait for the files, write views.json (with hashes); returns its path.

        Parameters
        ----------
        result : SweepResult
            The finished sweep.
        hologram : Hologram
            Its summary goes into views.json.

        Returns
        -------
        Path
            The views.json.
        """

        self.writer.close()
        files = [f"{s}.png" for s in self.stems]
        npys = [f"{s}.npy" if self.npy else None for s in self.stems]
        doc = views_document(result, hologram, self.config, files, npys)
        return write_views(self.out, doc, _digests(self.writer, self.out))

    def abort(self) -> None:
        """Stop writing and remove the files and the (then empty) folders this sweep
        created."""
        self.writer.abort()
        for folder in reversed(self.made):
            with contextlib.suppress(OSError):  # not empty: someone else's files
                folder.rmdir()


def _stems(config: NRSHConfig, params: SweepParams, angles) -> list[str]:
    prefix = str(config.extra.get("name_prefix", "") or "")
    return unique_names(
        [
            nrsh_name(
                config.name,
                h_angle_deg=h,
                v_angle_deg=v,
                aperture=params.aperture_deg,
                distance_m=params.distance_m,
                prefix=prefix,
            )
            for h, v in angles
        ]
    )


def view_stems(result: SweepResult, config: NRSHConfig) -> list[str]:
    """NRSH file stems of the views (duplicates disambiguated with ``_i<index>``).

    Parameters
    ----------
    result : SweepResult
        The sweep (its params and views' angles).
    config : NRSHConfig
        Its name and ``name_prefix``.

    Returns
    -------
    list of str
        One stem per view.
    """
    return _stems(config, result.params, [(v.h_angle_deg, v.v_angle_deg) for v in result.views])


def _digests(writer, folder: Path) -> dict[str, str]:
    """File name -> sha256 of what ``writer`` wrote into ``folder``."""
    return {p.name: h for p, h in writer.sha256.items() if p.parent == folder}


def png_scanlines(image: np.ndarray, bits: int):
    """A view's PNG scanlines, quantised (NRSH's rule) straight into them.

    Parameters
    ----------
    image : float ndarray (H, W, C)
        The clipped image; a spilled (memory-mapped) one has its pages released after.
    bits : int
        8 or 16.

    Returns
    -------
    hol2lfd_qt.io.png.Scanlines
        Ready for :func:`hol2lfd_qt.io.png.encode_png_parts`; the same bytes as
        encoding ``quantise(image, bits)``.
    """

    shape = image.shape[:2] if image.ndim == 3 and image.shape[2] == 1 else image.shape
    lines = Scanlines.empty(shape, bits)
    quantise(image.reshape(lines.samples.shape), bits, out=lines.samples)
    release_pages(image)
    return lines


def views_document(
    result: SweepResult,
    hologram: Hologram,
    config: NRSHConfig,
    files: list[str],
    npys: list[str | None],
) -> dict:
    """The views.json content (without hashes; :func:`hol2lfd_qt.io.views.write_views`
    adds them), docs/nrsh_port.md "The sweep".

    Parameters
    ----------
    result : SweepResult
        The sweep.
    hologram : Hologram
        Summarised in the document.
    config : NRSHConfig
        Its name.
    files : list of str
        PNG names, one per view.
    npys : list of str or None
        ``.npy`` names (None without).

    Returns
    -------
    dict
        The document (:mod:`hol2lfd_qt.io.views` validates it).
    """
    p = result.params
    return {
        "format": 1,
        "hologram": hologram.summary(),
        "config": config.name,
        "view": p.view,
        "engine": p.engine,
        "cols": p.cols,
        "rows": p.rows,
        "distance_m": p.distance_m,
        "aperture_deg": p.aperture_deg,
        "clip": [float(result.clip[0]), float(result.clip[1])],
        "skipped": list(result.skipped),
        "views": [
            {
                "index": v.index,
                "file": f,
                "npy": n,
                "h_angle_deg": v.h_angle_deg,
                "v_angle_deg": v.v_angle_deg,
                "window": v.window.as_list() if v.window is not None else None,
            }
            for v, f, n in zip(result.views, files, npys, strict=True)
        ],
    }


def write_sweep(
    result: SweepResult,
    hologram: Hologram,
    config: NRSHConfig,
    out_dir: str | Path,
    *,
    npy: bool = False,
    png_compression: str = "auto",
) -> Path:
    """Write the views as NRSH-named PNGs (``bit_depth`` bits, NRSH quantisation) and
    ``views.json`` (with each file's sha256) into ``out_dir``.

    The PNGs are encoded in parallel by a bounded writer pool (atomic writes, no
    timestamps, byte-identical for the same job). A result that ``run_sweep`` already
    wrote into ``out_dir`` (``result.views_json``, with the same ``npy``) is not written
    again. On an error the files this call created are removed.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    hologram : Hologram
        Summarised in views.json.
    config : NRSHConfig
        Names and bit depth.
    out_dir : str or Path
        The folder (created).
    npy : bool
        Also the float images as ``.npy``.
    png_compression : str
        A key of :data:`hol2lfd_qt.io.png.PNG_COMPRESSION`.

    Returns
    -------
    Path
        The views.json.
    """

    out = Path(out_dir)
    done = result.views_json
    if done is not None and done.parent.resolve() == out.resolve() and done.is_file():
        with_npy = any(
            v.get("npy") for v in json.loads(read_limited(done, limit=MAX_VIEWS_BYTES))["views"]
        )
        if with_npy == bool(npy) or not result.views:
            return done
    out.mkdir(parents=True, exist_ok=True)
    stems = view_stems(result, config)
    files, npys = [], []

    def quantise(image):  # in a writer thread
        return png_scanlines(image, config.bit_depth)

    with ViewWriter(compress=PNG_COMPRESSION[png_compression]) as w:
        for v, stem in zip(result.views, stems, strict=True):
            w.png(out / f"{stem}.png", v.image, prepare=quantise)
            files.append(f"{stem}.png")
            npys.append(f"{stem}.npy" if npy else None)
            if npy:
                w.npy(out / f"{stem}.npy", np.array(v.image))
        w.wait()
        doc = views_document(result, hologram, config, files, npys)
        return write_views(out, doc, _digests(w, out))


def write_view(
    view: ViewResult, config: NRSHConfig, path: str | Path, *, npy: bool = False
) -> Path:
    """Write one view as a PNG (and ``.npy`` of the float image with ``npy``); returns
    the PNG's path.

    Parameters
    ----------
    view : ViewResult
        The view.
    config : NRSHConfig
        Its bit depth.
    path : str or Path
        The PNG.
    npy : bool
        Also ``path`` with ``.npy``.

    Returns
    -------
    Path
        The PNG.
    """

    path = Path(path)
    write_png(path, png_scanlines(view.image, config.bit_depth), compress="auto")
    if npy:
        with atomic_path(path.with_suffix(".npy")) as tmp, open(tmp, "wb") as fh:
            np.save(fh, view.image)
    return path
