"""The CTC anchors' uniform quantiser (docs/ctc.md, "Anchor quantiser").

A mid-rise quantiser with L = 2^bits levels and clip point x_poi > 0, applied per colour
channel to the real and the imaginary part separately:

    Δ = 2·x_poi / L,   q = clamp(floor(x/Δ), −L/2, L/2 − 1),   x̂ = (q + ½)·Δ,

stored as q + L/2 (uint16). The clip point is chosen "hybrid": a 50-iteration
golden-section search over [0, max|x|] for the point with the smallest squared error,
kept unless quantising with x_poi = max|x| ("no clip") gives a smaller complex error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.io.atomic import atomic_path
from hol2lfd_qt.io.readfile import require_regular

GOLDEN = (1 + math.sqrt(5)) / 2


def _check_bits(bits: int) -> int:
    if int(bits) != bits or not 1 <= int(bits) <= 16:
        raise ParameterError(f"expected an integer 1..16, got {bits}", field="bits")
    return int(bits)


def mrq_codes(x: np.ndarray, x_poi: float, bits: int = 16) -> np.ndarray:
    """Stored codes q + L/2 (uint16) of the real array ``x`` for clip point ``x_poi``."""
    bits = _check_bits(bits)
    levels = 2**bits
    if not x_poi > 0:
        return np.full(np.shape(x), levels // 2, dtype=np.uint16)
    step = 2.0 * x_poi / levels
    q = np.floor(np.asarray(x, dtype=np.float64) / step)
    np.clip(q, -levels / 2, levels / 2 - 1, out=q)
    return (q + levels / 2).astype(np.uint16)


def mrq_decode(codes: np.ndarray, x_poi: float, bits: int = 16) -> np.ndarray:
    """Dequantised values (float64): (q_stored − L/2 + ½)·Δ."""
    levels = 2 ** _check_bits(bits)
    if not x_poi > 0:
        return np.zeros(np.shape(codes))
    step = 2.0 * x_poi / levels
    return (np.asarray(codes, dtype=np.float64) - levels / 2 + 0.5) * step


def mrq(x: np.ndarray, x_poi: float, bits: int = 16) -> np.ndarray:
    """Quantise and dequantise ``x`` (float64)."""
    return mrq_decode(mrq_codes(x, x_poi, bits), x_poi, bits)


def golden_clip_point(x: np.ndarray, bits: int = 16, *, iterations: int = 50) -> float:
    """The clip point in [0, max|x|] minimising Σ(x − x̂)², by golden-section search.

    ``iterations`` fixed steps; the result is the midpoint of the final bracket.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    a, b = 0.0, float(np.max(np.abs(x))) if x.size else 0.0
    if b == 0:
        return 0.0

    def err(p: float) -> float:
        return float(np.sum((x - mrq(x, p, bits)) ** 2))

    c, d = b - (b - a) / GOLDEN, a + (b - a) / GOLDEN
    fc, fd = err(c), err(d)
    for _ in range(iterations):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - (b - a) / GOLDEN
            fc = err(c)
        else:
            a, c, fc = c, d, fd
            d = a + (b - a) / GOLDEN
            fd = err(d)
    return (a + b) / 2


@dataclass(frozen=True, eq=False)
class Quantised:
    """A quantised complex hologram: uint16 codes (H, W, C) of the real and imaginary
    parts, the clip points per colour (complex: real part's + i·imaginary part's) and the
    number of bits."""

    real: np.ndarray
    imag: np.ndarray
    clip_points: np.ndarray
    bits: int = 16

    def dequantise(self) -> np.ndarray:
        """The dequantised field, complex64 (H, W, C)."""
        out = np.empty(self.real.shape, dtype=np.complex64)
        for c, poi in enumerate(self.clip_points):
            out[:, :, c] = mrq_decode(self.real[:, :, c], poi.real, self.bits) + 1j * mrq_decode(
                self.imag[:, :, c], poi.imag, self.bits
            )
        return out


def quantise_field(field: np.ndarray, bits: int = 16, *, method: str = "hybrid") -> Quantised:
    """Quantise a complex field (H, W, C) per colour and part.

    Parameters
    ----------
    field : ndarray, complex, shape (H, W, C) or (H, W)
    bits : int
        1..16 (the CTC anchors use 16).
    method : str
        ``hybrid`` (the CTC's: golden-section search, unless no-clip is better),
        ``gss`` (golden-section search only) or ``noclip`` (x_poi = max|x|).

    Returns
    -------
    Quantised
    """
    bits = _check_bits(bits)
    if method not in ("hybrid", "gss", "noclip"):
        raise ParameterError(f"expected hybrid, gss or noclip, got {method!r}", field="method")
    f = np.asarray(field)
    if f.ndim == 2:
        f = f[:, :, None]
    re_codes = np.empty(f.shape, dtype=np.uint16)
    im_codes = np.empty(f.shape, dtype=np.uint16)
    points = np.zeros(f.shape[2], dtype=np.complex128)
    for c in range(f.shape[2]):
        re, im = f[:, :, c].real.astype(np.float64), f[:, :, c].imag.astype(np.float64)
        noclip = (float(np.max(np.abs(re))), float(np.max(np.abs(im))))
        choice = noclip
        if method != "noclip":
            gss = (golden_clip_point(re, bits), golden_clip_point(im, bits))
            choice = gss
            if method == "hybrid":

                def cerr(p, re=re, im=im):
                    return np.sum((re - mrq(re, p[0], bits)) ** 2) + np.sum(
                        (im - mrq(im, p[1], bits)) ** 2
                    )

                if cerr(gss) > cerr(noclip):
                    choice = noclip
        points[c] = choice[0] + 1j * choice[1]
        re_codes[:, :, c] = mrq_codes(re, choice[0], bits)
        im_codes[:, :, c] = mrq_codes(im, choice[1], bits)
    return Quantised(re_codes, im_codes, points, bits)


def save_quantised(q: Quantised, path) -> None:
    """Write ``q`` as an ``.npz`` (real, imag, clip_points, bits), atomically."""

    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez_compressed(
            fh, real=q.real, imag=q.imag, clip_points=q.clip_points, bits=np.int64(q.bits)
        )


MEMBERS = ("real", "imag", "clip_points", "bits")


def _member_header(zf, name: str, fh):
    """(shape, fortran, dtype) of an ``.npy`` member from its header, checked."""
    from numpy.lib import format as npf

    version = npf.read_magic(fh)
    if version == (1, 0):
        shape, fortran, dtype = npf.read_array_header_1_0(fh)
    elif version == (2, 0):
        shape, fortran, dtype = npf.read_array_header_2_0(fh)
    else:
        raise ValueError(f"member {name!r}: .npy format version {version} is not read")
    if any(d < 0 for d in shape):
        raise ValueError(f"member {name!r}: negative dimension in shape {shape}")
    if dtype.hasobject:
        raise ValueError(f"member {name!r}: holds Python objects, not numbers")
    return shape, fortran, dtype


def _read_member(zf, name: str, size_limit: int, *, header_only: bool = False):
    """One ``.npy`` member of the archive, its header checked before any data is read
    (a header promising more bytes than the member holds is refused, not allocated);
    with ``header_only`` an empty array of the member's dtype, and its shape."""
    info = zf.getinfo(name + ".npy")
    with zf.open(info) as fh:
        shape, fortran, dtype = _member_header(zf, name, fh)
        count = math.prod(shape)
        nbytes = count * dtype.itemsize
        if nbytes > min(info.file_size, size_limit):
            raise ValueError(
                f"member {name!r}: header promises {shape} {dtype} ({nbytes} bytes), "
                f"the member holds {info.file_size}"
            )
        if header_only:
            return np.empty(0, dtype=dtype), shape
        data = fh.read(nbytes)
        if len(data) != nbytes:
            raise ValueError(f"member {name!r}: cut short ({len(data)} of {nbytes} bytes)")
    arr = np.frombuffer(data, dtype=dtype, count=count)
    return arr.reshape(shape[::-1]).T if fortran else arr.reshape(shape)


def _check_members(m: dict[str, np.ndarray]) -> Quantised:
    """Type, shape and range of every member; a ValueError names the one at fault."""
    real, imag, points, bits = (m[k] for k in MEMBERS)
    if bits.shape != () or bits.dtype.kind not in "iu":
        raise ValueError(f"member 'bits': expected one integer, got {bits.dtype} {bits.shape}")
    nbits = int(bits)
    if not 1 <= nbits <= 16:
        raise ValueError(f"member 'bits': expected 1..16, got {nbits}")
    for k, a in (("real", real), ("imag", imag)):
        if a.dtype != np.uint16 or a.ndim != 3 or min(a.shape) < 1:
            raise ValueError(
                f"member {k!r}: expected uint16 codes (H, W, C), got {a.dtype} {a.shape}"
            )
        if nbits < 16 and a.size and int(a.max()) >= 2**nbits:
            raise ValueError(f"member {k!r}: code {int(a.max())} exceeds {nbits} bits")
    if real.shape != imag.shape:
        raise ValueError(f"members 'real' {real.shape} and 'imag' {imag.shape} differ in shape")
    nc = real.shape[2]
    if points.ndim != 1 or points.shape[0] != nc or points.dtype.kind not in "fc":
        raise ValueError(
            f"member 'clip_points': expected {nc} complex value(s) (one per colour), "
            f"got {points.dtype} {points.shape}"
        )
    points = points.astype(np.complex128)
    if not (np.all(np.isfinite(points)) and np.all(points.real >= 0) and np.all(points.imag >= 0)):
        raise ValueError("member 'clip_points': expected finite clip points >= 0")
    return Quantised(real, imag, points, nbits)


def _open_members(path, fn):
    """``fn(zipfile)`` on the archive, its failures as ValueError saying what (a FIFO, a
    device or a directory is refused first: FileRefusedError, an OSError)."""
    import zipfile
    import zlib

    try:
        with zipfile.ZipFile(require_regular(path, what="quantised file")) as zf:
            names = set(zf.namelist())
            missing = [k for k in MEMBERS if k + ".npy" not in names]
            if missing:
                raise ValueError(f"no member {', '.join(map(repr, missing))}")
            return fn(zf)
    except zipfile.BadZipFile as err:
        raise ValueError(f"damaged zip archive: {err}") from None
    except (zlib.error, EOFError) as err:
        raise ValueError(f"damaged compressed member: {err}") from None
    except (NotImplementedError, RuntimeError) as err:  # zip features not supported
        raise ValueError(f"unsupported zip archive: {err}") from None


def load_quantised(path, *, size_limit: int = 1 << 40) -> Quantised:
    """Read an ``.npz`` written by :func:`save_quantised`, checking every member's type,
    shape and dtype (and each member's header before its data is read).

    Raises
    ------
    OSError
        The file cannot be read.
    ValueError
        Anything wrong with its content, saying what (not a zip archive, a damaged or
        missing member, a wrong type or shape); :func:`hol2lfd_qt.ctc.files.load_field`
        turns it into a one-line error naming the file.
    """
    members = _open_members(path, lambda zf: {k: _read_member(zf, k, size_limit) for k in MEMBERS})
    return _check_members(members)


def probe_quantised(path) -> tuple[tuple[int, int, int], int]:
    """The (H, W, C) and the bit depth of a quantised ``.npz`` from its members' headers
    (the code arrays are not decompressed; the small members are read and checked).

    Raises
    ------
    OSError, ValueError
        As :func:`load_quantised`.
    """

    def heads(zf):
        out = {}
        for k in MEMBERS:
            if k in ("real", "imag"):
                empty, shape = _read_member(zf, k, 1 << 62, header_only=True)
                out[k] = (empty.dtype, tuple(shape))
            else:
                out[k] = _read_member(zf, k, 1 << 20)
        return out

    m = _open_members(path, heads)
    (rdt, shape), (idt, ishape) = m["real"], m["imag"]
    for k, dt, sh in (("real", rdt, shape), ("imag", idt, ishape)):
        if dt != np.uint16 or len(sh) != 3 or min(sh) < 1:
            raise ValueError(f"member {k!r}: expected uint16 codes (H, W, C), got {dt} {sh}")
    if ishape != shape:
        raise ValueError(f"members 'real' {shape} and 'imag' {ishape} differ in shape")
    one = np.zeros((1, 1, shape[2]), np.uint16)
    q = _check_members({**m, "real": one, "imag": one})
    return (shape[0], shape[1], shape[2]), q.bits
