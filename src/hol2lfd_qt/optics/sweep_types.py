"""The sweep's result types: one rendered view, one view's check, the sweep's check and result.

They live apart from :mod:`hol2lfd_qt.optics.sweep` so that its file writers
(:mod:`hol2lfd_qt.optics.sweep_files`) use them without importing the sweep itself.
"""

from __future__ import annotations

import mmap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hol2lfd_qt.optics.kernels import aperture as ap
from hol2lfd_qt.optics.params import SweepParams


@dataclass(frozen=True, eq=False)
class ViewResult:
    """One rendered view.

    ``amplitude``: float32 (H, W, C) before clipping (in a :class:`SweepResult` only with
    ``keep_amplitudes``; always in the "view" event's payload and from ``render_view``);
    ``image``: float32 after clip and stretch, in [0, 1] (possibly a read-only np.memmap
    for big sweeps); ``window``: the NRSH aperture window (``None``: whole hologram or the
    physical orthographic view).
    """

    index: int
    h_angle_deg: float
    v_angle_deg: float
    amplitude: np.ndarray | None
    image: np.ndarray
    window: ap.Window | None = None
    output_pitch_m: tuple[float, float] | None = None


@dataclass(frozen=True)
class ViewCheck:
    """Whether one view of a sweep fits.

    Parameters
    ----------
    index : int
        Quilt-tile index.
    h_angle_deg, v_angle_deg : float
        View angles, degrees.
    valid : bool
        The aperture fits.
    reason : str
        Why not, when it does not.
    window : Window or None
        The NRSH aperture window (None: whole hologram or orthographic).
    """

    index: int
    h_angle_deg: float
    v_angle_deg: float
    valid: bool
    reason: str = ""
    window: ap.Window | None = None


@dataclass(frozen=True)
class SweepCheck:
    """Per-view validity of a sweep and the largest angle that fits.

    ``max_angle_deg``: the largest |θ| (horizontal, at the sweep's vertical angles) whose
    aperture fits; ``max_v_angle_deg`` the same vertically; ``None`` when nothing fits.
    """

    views: tuple[ViewCheck, ...]
    max_angle_deg: float | None
    max_v_angle_deg: float | None = None

    @property
    def valid(self) -> bool:
        """Every view fits."""
        return all(v.valid for v in self.views)

    @property
    def invalid(self) -> list[ViewCheck]:
        """The views that do not fit."""
        return [v for v in self.views if not v.valid]

    def message(self) -> str:
        """One line saying which views do not fit and the largest angle that does.

        Returns
        -------
        str
            ``"all views fit"`` or the problem.
        """
        bad = self.invalid
        if not bad:
            return "all views fit"
        first = bad[0]
        idx = ", ".join(str(v.index) for v in bad[:8]) + (" …" if len(bad) > 8 else "")
        msg = (
            f"{len(bad)} of {len(self.views)} view(s) fall outside the hologram (views "
            f"{idx}; e.g. view {first.index} at h={first.h_angle_deg:g}°, "
            f"v={first.v_angle_deg:g}°: {first.reason})"
        )
        if self.max_angle_deg is None:
            msg += "; no angle fits at this distance and aperture"
        else:
            msg += f"; largest horizontal angle that fits: ±{self.max_angle_deg:g}°"
        return msg


@dataclass(frozen=True, eq=False)
class SweepResult:
    """The views of a sweep in quilt-tile order.

    Attributes
    ----------
    params : SweepParams
    views : list of ViewResult
    clip : (float, float)
        The first view's clip levels, used for every view.
    skipped : list of int
        Tile indices of out-of-bounds views that were skipped.
    views_json : Path or None
        The views.json written while the sweep ran (``run_sweep(..., out_dir=…)``).
    sha256 : dict of Path to str
        The hex SHA-256 of each file the sweep wrote (by path), hashed from the bytes as
        they were written; a staged folder's record reuses them instead of reading the
        files again.
    """

    params: SweepParams
    views: list[ViewResult]
    clip: tuple[float, float]
    skipped: list[int] = field(default_factory=list)
    views_json: Path | None = None
    sha256: dict[Path, str] = field(default_factory=dict)


def release_pages(image: np.ndarray) -> None:
    """Drop the resident pages of a spilled (np.memmap) view image from this process.

    The data stay in the page cache and on disk and come back when read; a 16K sweep's
    48 spilled views then do not count as 19 GiB of resident memory. Other arrays are
    left alone.

    Parameters
    ----------
    image : ndarray
        A view image (only np.memmap images are affected).
    """
    raw = getattr(image, "_mmap", None) if isinstance(image, np.memmap) else None
    if raw is not None and hasattr(mmap, "MADV_DONTNEED"):
        raw.madvise(mmap.MADV_DONTNEED)
