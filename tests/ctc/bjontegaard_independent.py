"""An independent Bjontegaard computation for the tests, written from the published
definition (G. Bjontegaard, VCEG-M33, 2001; the CTC's ``bjontegaard2.m``), by another
route than the product's code: numpy's ``Polynomial.fit`` (scaled domain) for the
least-squares cubic, a greedy largest-residual-norm column choice written out by hand
(Gram-Schmidt) for MATLAB's basic solution below four points, and numerical quadrature
(scipy ``quad``) for the integrals."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad


def _basic_cubic(x: np.ndarray, y: np.ndarray):
    """MATLAB's ``V\\y`` for fewer points than coefficients: pick columns of the
    Vandermonde matrix greedily by the norm of what is left of them after removing the
    columns already picked (QR with column pivoting), solve on those, zero the others."""
    v = np.vander(x, 4)
    left = v.copy()
    picked: list[int] = []
    for _ in range(len(x)):
        norms = [np.linalg.norm(left[:, j]) if j not in picked else -1.0 for j in range(4)]
        j = int(np.argmax(norms))
        picked.append(j)
        q = left[:, j] / np.linalg.norm(left[:, j])
        left = left - np.outer(q, q @ left)
    coef = np.zeros(4)
    coef[picked] = np.linalg.solve(v[:, picked], y)
    return np.poly1d(coef)


def cubic(x, y):
    """The CTC's cubic of y against x, as a callable."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.size >= 4:
        return np.polynomial.Polynomial.fit(x, y, 3)
    return _basic_cubic(x, y)


def bd_psnr(r1, d1, r2, d2) -> float:
    x1, x2 = np.log(r1), np.log(r2)
    lo, hi = max(x1.min(), x2.min()), min(x1.max(), x2.max())
    p1, p2 = cubic(x1, d1), cubic(x2, d2)
    return (quad(lambda t: p2(t) - p1(t), lo, hi)[0]) / (hi - lo)


def bd_rate(r1, d1, r2, d2) -> float:
    d1, d2 = np.asarray(d1, float), np.asarray(d2, float)
    lo, hi = max(d1.min(), d2.min()), min(d1.max(), d2.max())
    p1, p2 = cubic(d1, np.log(r1)), cubic(d2, np.log(r2))
    avg = quad(lambda t: p2(t) - p1(t), lo, hi)[0] / (hi - lo)
    return (math.exp(avg) - 1) * 100
