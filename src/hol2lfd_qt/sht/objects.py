"""Objects for spherical holograms: point clouds, voxel grids and their radius.

Positions are in metres about the expansion centre (the origin, which is also the centre
of the observation sphere). Amplitudes are complex, in the convention of docs/sht.md
("Conventions"): a point ``p_j`` of amplitude ``A_j`` radiates
``A_j exp(ik|r - p_j|) / |r - p_j|``. The band limit an object needs is in
:mod:`hol2lfd_qt.sht.bandlimit`.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import SHTError
from hol2lfd_qt.io.readfile import read_limited

#: Largest point-cloud file read (bytes).
MAX_OBJECT_BYTES = 256 * 2**20

__all__ = [
    "PointCloud",
    "VoxelObject",
    "load_points_csv",
    "radius",
    "random_voxel_ball",
    "surface_points",
    "points_from_layers",
]


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class PointCloud:
    """Point sources.

    Parameters
    ----------
    positions : ndarray, shape (N, 3), float
        Positions in metres (x, y, z) about the expansion centre.
    amplitudes : ndarray, shape (N,), complex
        Complex amplitudes ``A_j``.
    name : str
        Label (file name) for messages.

    Raises
    ------
    SHTError
        Positions not of shape (N, 3), no points, amplitudes not of shape (N,), or a
        value that is not finite (the message names ``name``).

    Examples
    --------
    >>> pc = PointCloud(np.zeros((1, 3)), np.ones(1))
    >>> pc.n
    1
    """

    positions: np.ndarray
    amplitudes: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions, dtype=np.float64)
        amp = np.asarray(self.amplitudes).astype(np.complex128, copy=False)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise SHTError(
                f"{self.name or 'point cloud'}: positions must have shape (N, 3), got {pos.shape}"
            )
        if pos.shape[0] == 0:
            raise SHTError(f"{self.name or 'point cloud'}: no points")
        if amp.shape != (pos.shape[0],):
            raise SHTError(
                f"{self.name or 'point cloud'}: amplitudes must have shape "
                f"({pos.shape[0]},), got {amp.shape}"
            )
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(amp))):
            raise SHTError(f"{self.name or 'point cloud'}: positions and amplitudes must be finite")
        object.__setattr__(self, "positions", _readonly(pos))
        object.__setattr__(self, "amplitudes", _readonly(amp))

    @property
    def n(self) -> int:
        """Number of points."""
        return int(self.positions.shape[0])

    def rotated(self, matrix: np.ndarray) -> PointCloud:
        """The cloud with every position mapped ``p -> matrix @ p`` (active rotation;
        ``matrix`` (3, 3), e.g. :func:`~hol2lfd_qt.sht.transform.euler_matrix`).

        Parameters
        ----------
        matrix : array_like, shape (3, 3)
            The rotation matrix.

        Returns
        -------
        PointCloud
            Same amplitudes and name.
        """
        m = np.asarray(matrix, dtype=np.float64)
        return PointCloud(self.positions @ m.T, self.amplitudes, self.name)

    def as_point_cloud(self) -> PointCloud:
        """The cloud itself (the interface :class:`VoxelObject` shares).

        Returns
        -------
        PointCloud
        """
        return self


@dataclass(frozen=True, eq=False)
class VoxelObject:
    """A complex-valued object sampled on a regular cubic grid.

    Voxel ``values[ix, iy, iz]`` sits at ``center_m + (i - (n - 1) / 2) * pitch_m`` on each
    axis and radiates like a point of amplitude ``values[ix, iy, iz]``. Its spectrum on the
    Ewald sphere is computed by a non-uniform FFT (ducc0), which needs
    ``pitch_m <= wavelength / 2`` (checked by :func:`~hol2lfd_qt.sht.spectrum.object_spectrum`).

    Parameters
    ----------
    values : ndarray, shape (nx, ny, nz), complex
        Complex amplitude of each voxel (zero voxels are not sources).
    pitch_m : float
        Voxel pitch in metres, > 0.
    center_m : tuple of 3 floats
        Centre of the grid in metres.
    name : str
        Label (file name) for messages.

    Raises
    ------
    SHTError
        ``values`` not a 3D array, not finite or all zero, or ``pitch_m`` not > 0.
    """

    values: np.ndarray
    pitch_m: float
    center_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = ""
    _mask: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        v = np.asarray(self.values).astype(np.complex128, copy=False)
        if v.ndim != 3 or min(v.shape) < 1:
            raise SHTError(
                f"{self.name or 'voxel object'}: values must be a 3D array, got shape {v.shape}"
            )
        if not np.all(np.isfinite(v)):
            raise SHTError(f"{self.name or 'voxel object'}: values must be finite")
        if not (self.pitch_m > 0 and math.isfinite(self.pitch_m)):
            raise SHTError(
                f"{self.name or 'voxel object'}: pitch_m must be > 0, got {self.pitch_m}"
            )
        mask = v != 0
        if not mask.any():
            raise SHTError(f"{self.name or 'voxel object'}: all voxels are zero")
        object.__setattr__(self, "values", _readonly(v))
        object.__setattr__(self, "center_m", tuple(float(c) for c in self.center_m))
        object.__setattr__(self, "_mask", _readonly(mask))

    @property
    def n(self) -> int:
        """Number of non-zero voxels."""
        return int(self._mask.sum())

    def voxel_positions(self) -> np.ndarray:
        """Positions of every voxel centre.

        Returns
        -------
        ndarray, float64, shape (nx, ny, nz, 3)
            Metres.
        """
        axes = [
            (np.arange(s) - (s - 1) / 2) * self.pitch_m + c
            for s, c in zip(self.values.shape, self.center_m, strict=True)
        ]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)

    def as_point_cloud(self) -> PointCloud:
        """The non-zero voxels as a :class:`PointCloud` (for direct summation).

        Returns
        -------
        PointCloud
            One point per non-zero voxel, at its centre (metres), with its value.
        """
        pos = self.voxel_positions()[self._mask]
        return PointCloud(pos, self.values[self._mask], self.name)


def random_voxel_ball(
    *, radius_m: float, pitch_m: float, rng: np.random.Generator, shell: bool = False
) -> VoxelObject:
    """A ball (or a one-voxel-thick shell) of voxels with random complex amplitudes.

    A test and benchmark object: dense, and with a diffuse (random-phase) spectrum.

    Parameters
    ----------
    radius_m : float
        Ball radius in metres; voxels with centres within it are set.
    pitch_m : float
        Voxel pitch in metres (``<= λ/2`` for the NUFFT spectrum).
    rng : numpy.random.Generator
        Source of the amplitudes (moduli uniform in [0.5, 1.5)) and phases (uniform).
    shell : bool
        Keep only the outermost voxel layer (``radius_m - pitch_m < r <= radius_m``).

    Returns
    -------
    VoxelObject
        A cube of ``2 floor(radius_m / pitch_m) + 1`` voxels per side, centred on the origin.
    """
    n = int(math.floor(radius_m / pitch_m)) * 2 + 1
    c = (np.arange(n) - (n - 1) / 2) * pitch_m
    x, y, z = np.meshgrid(c, c, c, indexing="ij")
    r = np.sqrt(x * x + y * y + z * z)
    mask = r <= radius_m
    if shell:
        mask &= r > radius_m - pitch_m
    vals = np.zeros((n, n, n), np.complex128)
    m = int(mask.sum())
    vals[mask] = (0.5 + rng.random(m)) * np.exp(2j * np.pi * rng.random(m))
    return VoxelObject(vals, float(pitch_m), name="random voxel ball")


def surface_points(
    texture: np.ndarray,
    *,
    width_m: float,
    depth_m: float = 0.0,
    center_m: tuple[float, float] = (0.0, 0.0),
    rng: np.random.Generator | None = None,
    mask: np.ndarray | None = None,
    name: str = "surface",
) -> PointCloud:
    """A textured plane as point sources: one point per non-zero texel.

    Parameters
    ----------
    texture : array_like, float, shape (H, W)
        Amplitude per texel; row 0 at the top (+y up), column 0 at the left (−x).
    width_m : float
        Width of the texture along x in metres, > 0 (texel pitch ``width_m / W``).
    depth_m : float
        z of the plane in metres.
    center_m : tuple of 2 floats
        (x, y) of the texture's centre in metres.
    rng : numpy.random.Generator, optional
        With it, each point gets a uniform random phase (a diffuse surface); without,
        the phases are zero (a coherent plane).
    mask : array_like, bool, shape (H, W), optional
        Texels to keep (in addition to ``texture != 0``).
    name : str
        Label for messages and the cloud.

    Returns
    -------
    PointCloud
        One point per kept texel, at the texel centre.

    Raises
    ------
    SHTError
        ``texture`` not 2D, ``width_m`` not > 0, or no texel kept.
    """
    tex = np.asarray(texture, np.float64)
    if tex.ndim != 2 or min(tex.shape) < 1:
        raise SHTError(f"{name}: texture must be a 2D array, got shape {tex.shape}")
    if not (width_m > 0 and math.isfinite(width_m)):
        raise SHTError(f"width_m: must be > 0, got {width_m}")
    h, w = tex.shape
    pitch = width_m / w
    keep = tex != 0
    if mask is not None:
        keep &= np.asarray(mask, bool)
    rows, cols = np.nonzero(keep)
    if rows.size == 0:
        raise SHTError(f"{name}: the texture has no non-zero texel")
    x = center_m[0] + (cols - (w - 1) / 2) * pitch
    y = center_m[1] + ((h - 1) / 2 - rows) * pitch
    z = np.full(rows.size, float(depth_m))
    amp = tex[rows, cols].astype(np.complex128)
    if rng is not None:
        amp = amp * np.exp(2j * np.pi * rng.random(rows.size))
    return PointCloud(np.stack([x, y, z], axis=1), amp, name)


def points_from_layers(
    layers,
    *,
    width_m: float,
    samples: int = 64,
    source_pitch_m: float = 0.4e-6,
    channel: int = 0,
    rng: np.random.Generator | None = None,
) -> PointCloud:
    """The textured layers of a ``hol2lfd_qt.synth.layered`` scene as one point cloud.

    Each layer's amplitude (``channel``) is averaged down to about ``samples`` texels across
    and kept where the layer is opaque; the scene is scaled so that its width is ``width_m``
    (depth separations scaled by the same factor, centred on their mean). Occlusion
    between layers is not modelled: every point radiates freely.

    Parameters
    ----------
    layers : iterable of hol2lfd_qt.synth.Layer
        Layers of one shape (H, W); NRSH depths (> 0 m, further away = larger), which
        become ``z = -(depth - mean depth) * scale``.
    width_m : float
        Width of the scene in the cloud, metres.
    samples : int
        About this many texels across (averaging blocks of ``W // samples``).
    source_pitch_m : float
        Pixel pitch of the layers in metres (sets ``scale = width_m / (W · pitch)``).
    channel : int
        Colour channel of RGB layers.
    rng : numpy.random.Generator, optional
        Random diffuse phases (see :func:`surface_points`).

    Returns
    -------
    PointCloud
        All layers' points, named "layers".

    Raises
    ------
    SHTError
        No layers, or no opaque non-zero texel in any layer.
    """
    layers = list(layers)
    if not layers:
        raise SHTError("layers: no layers")
    n = layers[0].mask.shape[1]
    step = max(1, n // int(samples))
    scale = width_m / (n * source_pitch_m)
    mean_depth = float(np.mean([ly.depth_m for ly in layers]))
    clouds = []
    for ly in layers:
        amp = np.asarray(ly.amplitude, np.float64)
        amp = amp[..., channel] if amp.ndim == 3 else amp
        hh, ww = (amp.shape[0] // step) * step, (amp.shape[1] // step) * step
        a = amp[:hh, :ww].reshape(hh // step, step, ww // step, step).mean(axis=(1, 3))
        m = (
            np.asarray(ly.mask, bool)[:hh, :ww]
            .reshape(hh // step, step, ww // step, step)
            .mean(axis=(1, 3))
            > 0.5
        )
        if not (m & (a != 0)).any():
            continue
        clouds.append(
            surface_points(
                a,
                width_m=width_m * ww / n,
                depth_m=-(ly.depth_m - mean_depth) * scale,
                rng=rng,
                mask=m,
                name=ly.name,
            )
        )
    if not clouds:
        raise SHTError("layers: no opaque, non-zero texel in any layer")
    return PointCloud(
        np.concatenate([c.positions for c in clouds]),
        np.concatenate([c.amplitudes for c in clouds]),
        "layers",
    )


def load_points_csv(path: str | Path) -> PointCloud:
    """Read a point cloud from CSV.

    Rows are ``x,y,z,amplitude`` (real amplitude) or ``x,y,z,amplitude_re,amplitude_im``,
    positions in metres. An optional header row naming the columns, blank lines and lines
    starting with ``#`` are allowed.

    Parameters
    ----------
    path : str or Path
        The CSV file (UTF-8, optional BOM).

    Returns
    -------
    PointCloud
        Positions (N, 3) in metres and complex amplitudes (N,), named after ``path``.

    Raises
    ------
    SHTError
        Missing, empty or malformed file (the message names the file and line).
    """
    path = Path(path)
    try:
        text = read_limited(path, limit=MAX_OBJECT_BYTES, what="object file").decode("utf-8-sig")
    except FileNotFoundError:
        raise SHTError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise SHTError(f"{path}: cannot read: {err}") from None
    rows: list[list[float]] = []
    ncol = None
    for lineno, rec in enumerate(csv.reader(text.splitlines()), start=1):
        cells = [c.strip() for c in rec]
        if not cells or all(c == "" for c in cells) or cells[0].startswith("#"):
            continue
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            if not rows and ncol is None and all(c and not _is_number(c) for c in cells):
                names = [c.lower() for c in cells]
                if names[:3] != ["x", "y", "z"] or len(names) not in (4, 5):
                    raise SHTError(
                        f"{path}:{lineno}: header must be 'x,y,z,amplitude' or "
                        f"'x,y,z,amplitude_re,amplitude_im', got {','.join(cells)}"
                    ) from None
                ncol = len(names)
                continue
            raise SHTError(f"{path}:{lineno}: expected numbers, got {','.join(cells)!r}") from None
        if len(vals) not in (4, 5):
            raise SHTError(
                f"{path}:{lineno}: expected 4 columns (x,y,z,amplitude) or 5 "
                f"(x,y,z,amplitude_re,amplitude_im), got {len(vals)}"
            )
        if ncol is None:
            ncol = len(vals)
        elif len(vals) != ncol:
            raise SHTError(
                f"{path}:{lineno}: expected {ncol} columns like the rows above, got {len(vals)}"
            )
        if not all(math.isfinite(v) for v in vals):
            raise SHTError(f"{path}:{lineno}: values must be finite")
        rows.append(vals)
    if not rows:
        raise SHTError(f"{path}: no points (empty file)")
    a = np.array(rows, dtype=np.float64)
    amp = a[:, 3] + (1j * a[:, 4] if a.shape[1] == 5 else 0.0)
    return PointCloud(a[:, :3], amp, name=str(path))


def _is_number(s: str) -> bool:
    """Whether ``float(s)`` succeeds."""
    try:
        float(s)
    except ValueError:
        return False
    return True


def radius(obj: PointCloud | VoxelObject) -> float:
    """Object radius ``a``: the largest distance of a (non-zero) source from the origin.

    Parameters
    ----------
    obj : PointCloud or VoxelObject
        The object (non-zero voxels only).

    Returns
    -------
    float
        ``a`` in metres.
    """
    pos = obj.positions if isinstance(obj, PointCloud) else obj.voxel_positions()[obj._mask]
    return float(np.sqrt((pos * pos).sum(axis=1)).max())
