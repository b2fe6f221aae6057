"""NRSH 13's pre-filter of binary (boolean) holograms (docs/nrsh_port.md part 2 §5, step B1).

The 0/1 hologram is modulated by a quarter-band carrier along the filtered axis, its centred
spectrum is cut to the middle half along that axis, and it is transformed back: a complex
field of half the samples along that axis (the pixel pitch is left as it was, as NRSH does),
normalised per channel to Frobenius norm ``reffronorm[c]``. Single precision, as NRSH.
"""

from __future__ import annotations

import numpy as np

from hol2lfd_qt.errors import ParameterError


def carrier(n: int) -> np.ndarray:
    """m[k] = exp(i φ_k), φ_k = ((2π·c_k)·N)/4, c_k = ((k − N/2) + 0.5)/N, all float32.

    Parameters
    ----------
    n : int
        N, the length of the filtered axis.

    Returns
    -------
    complex64 ndarray (n,)
    """
    k = np.arange(n, dtype=np.float64)
    c = (((k - n / 2) + 0.5) / n).astype(np.float32)
    phi = ((np.float32(2 * np.pi) * c) * np.float32(n)) / np.float32(4)
    return (np.cos(phi) + 1j * np.sin(phi)).astype(np.complex64)


def check_binary_shape(shape: tuple[int, ...], offaxisfilter: str = "h") -> None:
    """Refuse a filtered axis whose length is not a multiple of 4 (NRSH: subscript error).

    Parameters
    ----------
    shape : tuple
        (R, C[, ch]).
    offaxisfilter : str
        ``v`` filters the columns, anything else the rows.

    Raises
    ------
    ParameterError
    """
    axis = 1 if str(offaxisfilter).lower() == "v" else 0
    n = shape[axis]
    if n % 4:
        what = "columns" if axis else "rows"
        raise ParameterError(
            f"a binary hologram filtered along its {what} ({'v' if axis else 'h'}) needs a "
            f"multiple of 4 {what}, got {n} (NRSH: non-integer subscript)",
            field="offaxisfilter",
        )


def prefilter(hologram: np.ndarray, *, offaxisfilter: str = "h", reffronorm=None) -> np.ndarray:
    """The complex field NRSH makes of a boolean hologram.

    Parameters
    ----------
    hologram : bool ndarray (R, C) or (R, C, ch)
        The binary hologram.
    offaxisfilter : str
        ``v``: modulate along the columns and keep half of them; anything else (``h``, the
        default): the rows.
    reffronorm : sequence of float, optional
        Frobenius norm of each channel after the filter (default 1 each).

    Returns
    -------
    complex64 ndarray
        (R/2, C[, ch]) for ``h``, (R, C/2[, ch]) for ``v``.

    Raises
    ------
    ParameterError
        The filtered axis is not a multiple of 4.
    """
    x = np.asarray(hologram).astype(np.float32)
    check_binary_shape(x.shape, offaxisfilter)
    axis = 1 if str(offaxisfilter).lower() == "v" else 0
    n = x.shape[axis]
    m = carrier(n)
    m = m[None, :] if axis else m[:, None]
    if x.ndim == 3:
        m = m[:, :, None]
    ax = (0, 1)
    import scipy.fft as sfft  # scipy stays out of the CLI's start-up

    s = sfft.ifftshift(sfft.fft2(sfft.fftshift(x * m, axes=ax), axes=ax), axes=ax)
    keep = slice(n // 4, 3 * n // 4)
    s = s[:, keep] if axis else s[keep]
    out = sfft.ifftshift(sfft.ifft2(sfft.fftshift(s, axes=ax), axes=ax), axes=ax)
    out = out.astype(np.complex64, copy=False)
    nch = out.shape[2] if out.ndim == 3 else 1
    norms = (1.0,) * nch if reffronorm is None else tuple(float(v) for v in reffronorm)
    if len(norms) != nch:
        raise ParameterError(
            f"reffronorm needs one value per channel ({nch}), got {len(norms)}",
            field="reffronorm",
        )
    planes = [out] if out.ndim == 2 else [out[:, :, c] for c in range(nch)]
    for c, plane in enumerate(planes):
        norm = np.float32(np.linalg.norm(plane))
        if norm > 0:
            plane *= np.float32(norms[c]) / norm
    return out
