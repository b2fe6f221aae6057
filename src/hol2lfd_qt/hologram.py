"""The Hologram data model: a field (complex, real or binary) that travels with its sampling."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import InvalidType, InvalidValue

#: BCOM wavelengths (R, G, B) in metres.
BCOM_WAVELENGTHS_M = (640e-9, 532e-9, 473e-9)

#: What a hologram's samples are: ``complex`` (complex64, the default), ``real`` (float32 or
#: float64, e.g. WUT intensity holograms, kept as read) or ``binary`` (bool, holograms stored
#: as MATLAB logical).
KINDS = ("complex", "real", "binary")
_REAL_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))


@dataclass(frozen=True, eq=False)
class Hologram:
    """A complex optical field sampled on a plane.

    Parameters
    ----------
    field : ndarray, complex64, shape (H, W, C)
        One channel per wavelength, in the order of ``wavelengths``. Row 0 is the top row;
        coordinates are centred on the array centre (row H/2, column W/2).
    pitch : (float, float)
        Sampling pitch (px, py) in metres.
    wavelengths : tuple of float
        One wavelength per channel, metres (R, G, B order for BCOM: 640, 532, 473 nm).
    name : str
        Short name used in output file names (e.g. ``dices4k``).
    source : tuple of Path
        The files it was read from (real, imag), empty for synthetic holograms.
    kind : str
        ``complex`` (the field is complex64; any other dtype is converted), ``real``
        (float32 or float64 kept; other numbers become float64) or ``binary`` (bool).
        :meth:`as_complex` gives the complex64 hologram the renderers take.
    family : str
        The NRSH dataset tag (``bcom32``, ``interfere4``, ``wut_disp``, ``emergimg_bin``...;
        docs/user_guide.md), "" when not known.

    Raises
    ------
    TypeError
        ``field`` is not a numpy array.
    ValueError
        ``field`` is not (H, W) or (H, W, C); a pitch is not positive and finite; the
        wavelengths do not match the channels or are not in metres.

    Notes
    -----
    The data model and the files it comes from are described in docs/user_guide.md.
    """

    field: np.ndarray
    pitch: tuple[float, float]
    wavelengths: tuple[float, ...]
    name: str = "hologram"
    source: tuple[Path, ...] = field(default=())
    kind: str = "complex"
    family: str = ""

    def __post_init__(self):
        f = self.field
        if not isinstance(f, np.ndarray):
            raise InvalidType("Hologram.field must be a numpy array")
        if f.ndim == 2:
            f = f[:, :, None]
            object.__setattr__(self, "field", f)
        if f.ndim != 3:
            raise InvalidValue(f"Hologram.field must have shape (H, W, C), got {f.shape}")
        if self.kind not in KINDS:
            raise InvalidValue(
                f"Hologram.kind must be one of {', '.join(KINDS)}, got {self.kind!r}"
            )
        object.__setattr__(self, "field", _as_kind(f, self.kind))
        object.__setattr__(self, "family", str(self.family))
        pitch = self.pitch
        if np.isscalar(pitch):
            pitch = (float(pitch), float(pitch))
        pitch = tuple(float(p) for p in pitch)
        if len(pitch) != 2 or not all(p > 0 and np.isfinite(p) for p in pitch):
            raise InvalidValue(f"Hologram.pitch must be two positive numbers (m), got {self.pitch}")
        object.__setattr__(self, "pitch", pitch)
        wl = tuple(float(w) for w in np.atleast_1d(self.wavelengths))
        if len(wl) != self.field.shape[2]:
            raise InvalidValue(
                f"Hologram has {self.field.shape[2]} channel(s) but {len(wl)} wavelength(s)"
            )
        if not all(0 < w < 1e-4 for w in wl):
            raise InvalidValue(f"Hologram.wavelengths must be in metres, got {wl}")
        object.__setattr__(self, "wavelengths", wl)
        object.__setattr__(self, "source", tuple(Path(s) for s in self.source))

    # -- convenience -------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) in samples."""
        return self.field.shape[0], self.field.shape[1]

    @property
    def channels(self) -> int:
        """Number of colour channels C."""
        return self.field.shape[2]

    @property
    def size_m(self) -> tuple[float, float]:
        """Physical (width, height) in metres."""
        h, w = self.shape
        return w * self.pitch[0], h * self.pitch[1]

    @property
    def dtype(self) -> np.dtype:
        """The samples' dtype (complex64, float32/float64 or bool, after ``kind``)."""
        return self.field.dtype

    @property
    def nbytes(self) -> int:
        """Bytes held by the field."""
        return self.field.nbytes

    def channel(self, c: int) -> np.ndarray:
        """The 2-D field of channel ``c`` (complex64 for a complex hologram)."""
        return self.field[:, :, c]

    def as_complex(self) -> Hologram:
        """This hologram with a complex64 field: itself when already complex; a real one
        as re + 0i; a binary one as 0 and 1 (NRSH's ``double`` of a logical array). The
        family tag, sampling, name and source stay.

        Returns
        -------
        Hologram
        """
        if self.kind == "complex":
            return self
        return replace(self, field=self.field.astype(np.complex64), kind="complex")

    def with_field(self, field: np.ndarray, **changes) -> Hologram:
        """A hologram with another field (same sampling unless ``changes`` say otherwise).

        Parameters
        ----------
        field : ndarray, shape (H, W, C)
            The new field (converted to complex64).
        **changes
            Other fields to replace (``wavelengths``, ``name``, ...).

        Returns
        -------
        Hologram
        """
        return replace(self, field=field, **changes)

    def summary(self) -> dict:
        """A JSON-friendly description (no field values; the keys views.json has always
        carried: kind and family are the source's, see io.source.HologramSource.describe)."""
        h, w = self.shape
        return {
            "name": self.name,
            "height": h,
            "width": w,
            "channels": self.channels,
            "pitch_m": list(self.pitch),
            "wavelengths_m": list(self.wavelengths),
            "size_mm": [s * 1e3 for s in self.size_m],
            "source": [str(s) for s in self.source],
        }

    def __repr__(self) -> str:  # pragma: no cover - cosmetic
        h, w = self.shape
        wl = ", ".join(f"{x * 1e9:g}" for x in self.wavelengths)
        return (
            f"Hologram({self.name!r}, {h}x{w}x{self.channels}, pitch={self.pitch[0] * 1e6:g} um,"
            f" wavelengths=[{wl}] nm)"
        )


def _as_kind(f: np.ndarray, kind: str) -> np.ndarray:
    """``f`` in the dtype of ``kind`` (no copy when it already is)."""
    if kind == "complex":
        return f if f.dtype == np.complex64 else f.astype(np.complex64)
    if np.iscomplexobj(f):
        raise InvalidValue(f"a {kind} hologram cannot hold complex values ({f.dtype})")
    if kind == "binary":
        return f if f.dtype == np.bool_ else f != 0
    return f if f.dtype in _REAL_DTYPES else f.astype(np.float64)


def memory_needed(
    shape: tuple[int, int],
    channels: int,
    *,
    zero_pad: bool = True,
    n_views: int = 48,
    spill_bytes: int = 2 * 1024**3,
) -> dict:
    """Estimate the memory of loading and reconstructing a hologram, in bytes.

    ``field``: the complex64 field. ``load_peak``: reading an EXR pair (the complex result
    plus one file's float32 channels; 1.59 copies measured at 4096²). ``reconstruct``: one
    reference-engine view: field, the padded work array, the cached transfer functions
    (the non-redundant quarter, one per colour) and the output (amplitude and image).
    ``sweep``: ``reconstruct`` plus the ``n_views`` images a sweep result holds, which go
    to temporary files beyond ``spill_bytes`` (optics.sweep.SPILL_BYTES). Checked against
    the reference benchmark: 1.50 GiB measured for one 4096² RGB view, 1.62 GiB estimated.

    Parameters
    ----------
    shape : (int, int)
        (H, W) in samples.
    channels : int
        Colour channels.
    zero_pad : bool
        Whether the reconstruction pads to 2H x 2W.
    n_views : int
        Views a sweep holds.
    spill_bytes : int
        Bytes of view images kept in memory before they spill to temporary files.

    Returns
    -------
    dict of str to int
        ``field``, ``load_peak``, ``reconstruct``, ``sweep`` in bytes.
    """
    h, w = shape
    n = h * w
    field = n * channels * 8
    pad = 4 if zero_pad else 1
    work = n * pad * 8 + n * pad // 4 * 8 * channels + n * channels * 4 * 2
    images = n * channels * 4 * n_views
    return {
        "field": field,
        "load_peak": field + n * channels * 4,
        "reconstruct": field + work,
        "sweep": field + work + min(images, spill_bytes),
    }
