"""What a spherical-field run will need, before it runs: a cost model with explicit terms
whose constants are timed on the running machine (docs/sht.md, "Resources").

Seconds = fixed per-run cost (+ the first import of ducc0 / pyshtools when not yet loaded)
+ grid work ∝ n_grid + transforms ∝ (lmax+1)³ + the spectrum: direct sums ∝ N · n_grid,
the point NUFFT ∝ (2.4 k a)³ + (N + n_grid), or the voxel NUFFT ∝ oversampled cells + n_grid.
Memory = a fixed part + grids ∝ n_grid + the spectrum's working arrays.

The time constants come from a short probe (about a second: each term timed on a small
case) run on first use and cached in ``cache_dir()/sht_estimate.json`` under a key naming
the machine, the Python and library versions and the backend; an unreadable cache is
ignored with a one-line warning and probed again. Until a probe can run (or when it fails)
the built-in constants measured on the development machine (2 shared cores) are used, and
the estimate says so.
"""

from __future__ import annotations

import json
import logging
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from functools import lru_cache
from importlib import metadata

import numpy as np

from hol2lfd_qt.errors import SHTError
from hol2lfd_qt.paths import cache_dir
from hol2lfd_qt.progress import drive
from hol2lfd_qt.sht import spectrum as sp
from hol2lfd_qt.sht import transform as tr
from hol2lfd_qt.sht.objects import PointCloud, VoxelObject
from hol2lfd_qt.sht.spectrum import nufft_pays
from hol2lfd_qt.sht.transform import _memory_limit, _nthreads

__all__ = [
    "Estimate",
    "estimate",
    "check_resources",
    "machine_constants",
    "cache_key",
    "cache_path",
    "BUILTIN",
    "note_run",
]

log = logging.getLogger(__name__)

_BACKENDS = ("ducc0", "pyshtools", "pyshtools-fortran")

#: Seconds per unit of each term, measured on the development machine (2 shared cores).
BUILTIN: dict[str, float] = {
    "fixed": 3e-3,  # per run: a warm lmax-16 run (kernels, progress, small arrays)
    "first_run": 0.03,  # the first run of a process: imports, first calls (ducc0 backend)
    "first_run_bytes": 130 * 2**20,  # bytes (not seconds): the libraries the first run loads
    "grid": 6e-8,  # per grid point: directions, layout conversions, multiplier, copies
    "sht": 1.2e-9,  # per (lmax+1)^3: analysis + synthesis of the complex field
    "direct": 4e-8,  # per point and grid direction (ring-pair sums)
    "nufft3_cells": 2e-8,  # per fine-grid cell (2.4 k a)^3 of the point NUFFT
    "nufft3_pts": 1e-6,  # per point + direction of the point NUFFT
    "nufft2_cells": 2e-8,  # per voxel-grid cell of the voxel NUFFT (oversampled FFT)
    "nufft2_pts": 2e-6,  # per direction of the voxel NUFFT (spreading kernel)
}

#: Bytes: a fixed part, grids of 16 B per point held at once, the NUFFT grids.
_MEM_FIXED = 8 * 2**20
_MEM_NUFFT = 16 * 2**20  # the NUFFT plans and buffers beyond the fine grid (measured)
_MEM_GRIDS = 3.5
_PROBE_VERSION = 2
#: Set (non-empty) to use the built-in figures without probing; set in the probe's child.
_NO_PROBE = "HOL2LFD_SHT_NO_PROBE"
_cache: dict[str, dict[str, float]] = {}
_runs_seen: set[str] = set()


def note_run(backend: str) -> None:
    """Record that a run with ``backend`` finished in this process (its first-run costs,
    imports and first calls, are paid).

    Parameters
    ----------
    backend : str
    """
    _runs_seen.add(backend)


@dataclass(frozen=True)
class Estimate:
    """What a spherical-field run will need, from its size alone (an estimate).

    Parameters
    ----------
    lmax : int
        Expansion degree.
    n_grid : int
        Grid points, ``(lmax+1)(2 lmax+1)``.
    memory_bytes : int
        Predicted peak memory in bytes (beyond the process before the run).
    seconds : float
        Predicted wall time in seconds (the sum of ``terms``).
    terms : tuple of (str, float)
        The seconds of each term of the model (fixed, imports, grid, sht, spectrum).
    spectrum : str
        How the spectrum will be sampled ("direct sums", "point NUFFT", "voxel NUFFT").
    n_sources : int
        Points or voxels of the object.
    basis : str
        Where the constants come from ("from a timing probe of this computer" or the built-in figures).
    """

    lmax: int
    n_grid: int
    memory_bytes: int
    seconds: float
    terms: tuple = ()
    spectrum: str = "direct sums"
    n_sources: int = 0
    basis: str = "from built-in figures of the development computer"

    def describe(self) -> str:
        """One line for the user: grid points, estimated MiB and seconds, and from what.

        Returns
        -------
        str
        """
        return (
            f"lmax {self.lmax}: {self.n_grid:,} grid points, estimated about "
            f"{self.memory_bytes / 2**20:,.0f} MiB and {_fmt_s(self.seconds)} "
            f"({self.spectrum} of {self.n_sources:,} sources; {self.basis})"
        )


def _fmt_s(s: float) -> str:
    return f"{s:,.1f} s" if s >= 0.95 else f"{s:.2g} s"


# -------------------------------------------------------------------- the model
def _spectrum_kind(n: int, n_grid: int, voxels: bool, ka: float | None, method: str) -> str:
    if voxels:
        return "direct sums" if method == "direct" else "voxel NUFFT"
    if method == "nufft":
        return "point NUFFT"
    if method == "auto" and ka is not None:
        if nufft_pays(ka, n, n_grid):
            return "point NUFFT"
    return "direct sums"


def estimate(
    lmax: int,
    *,
    n_sources: int = 0,
    voxels: bool = False,
    backend: str = "ducc0",
    ka: float | None = None,
    voxel_shape: tuple[int, ...] | None = None,
    spectrum_method: str = "auto",
    constants: dict[str, float] | None = None,
) -> Estimate:
    """Memory and time of a run (the model of the module docstring).

    Parameters
    ----------
    lmax : int
        Expansion degree.
    n_sources : int
        Points (or non-zero voxels) of the object.
    voxels : bool
        The object is a voxel grid (NUFFT spectrum) rather than a point cloud.
    backend : {"ducc0", "pyshtools", "pyshtools-fortran"}
        Transform library.
    ka : float, optional
        ``k a`` of the object: decides (as the run does) between direct sums and the
        point NUFFT; without it a point cloud is taken as direct sums.
    voxel_shape : tuple of int, optional
        Shape of the voxel grid (the voxel NUFFT's FFT size); default a cube of
        ``n_sources`` cells.
    spectrum_method : {"auto", "direct", "nufft"}
        As given to the run.
    constants : dict, optional
        Seconds per unit of each term (default :func:`machine_constants`).

    Returns
    -------
    Estimate

    Raises
    ------
    SHTError
        An unknown ``backend``.
    """
    if backend not in _BACKENDS:
        raise SHTError(f"backend: expected one of {', '.join(_BACKENDS)}, got {backend!r}")
    if constants is None:
        constants, basis = machine_constants(backend)
    else:
        basis = "given constants"
    c = {**BUILTIN, **constants}
    lm, n = int(lmax), int(n_sources)
    n_grid = (lm + 1) * (2 * lm + 1)
    nphi = 2 * lm + 1
    kind = _spectrum_kind(n, n_grid, voxels, ka, spectrum_method)
    terms = [("fixed", c["fixed"])]
    mem = _MEM_FIXED + int(_MEM_GRIDS * 16 * n_grid)
    if backend not in _runs_seen:
        terms.append(("first run", c["first_run"]))
        mem += int(c["first_run_bytes"])
    terms += [("grid", c["grid"] * n_grid), ("sht", c["sht"] * (lm + 1) ** 3)]
    if kind == "direct sums":
        terms.append(("spectrum", c["direct"] * n * n_grid))
        mem += 32 * min(n, max(1, 2_000_000 // nphi)) * nphi if n else 0
    elif kind == "point NUFFT":
        cells = (2.4 * (ka or 0.0)) ** 3
        terms.append(("spectrum", c["nufft3_cells"] * cells + c["nufft3_pts"] * (n + n_grid)))
        mem += _MEM_NUFFT + int(2 * cells) + 48 * (n + n_grid)
    else:
        cells = float(np.prod(voxel_shape)) if voxel_shape else float(max(n, 1))
        terms.append(("spectrum", c["nufft2_cells"] * cells + c["nufft2_pts"] * n_grid))
        mem += int(48 * cells) + 48 * n_grid
    seconds = float(sum(t for _, t in terms))
    return Estimate(lm, n_grid, int(mem), seconds, tuple(terms), kind, n, basis)


# ------------------------------------------------------------- probe and cache
@lru_cache(maxsize=8)
def cache_key(backend: str) -> str:
    """The cache key of ``backend``'s constants: machine, Python, libraries, threads.

    Parameters
    ----------
    backend : str

    Returns
    -------
    str
    """

    def ver(name: str) -> str:
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return "-"

    libs = ["numpy", "scipy", "ducc0"] + (["pyshtools"] if backend != "ducc0" else [])
    return "|".join(
        [
            f"v{_PROBE_VERSION}",
            platform.node(),
            platform.machine(),
            platform.processor() or "-",
            f"cpus {os.cpu_count()}",
            f"threads {_nthreads()}",
            f"python {platform.python_version()}",
            *(f"{name} {ver(name)}" for name in libs),
            backend,
        ]
    )


def cache_path():
    """``cache_dir()/sht_estimate.json``.

    Returns
    -------
    pathlib.Path
    """

    return cache_dir() / "sht_estimate.json"


def _read_cache(path) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except (OSError, ValueError) as err:
        log.warning("%s: unreadable SHT timing cache (%s); probing this machine again", path, err)
        return {}
    if not isinstance(data, dict):
        log.warning("%s: SHT timing cache is not a JSON object; probing again", path)
        return {}
    return data


def _valid(entry) -> bool:
    return isinstance(entry, dict) and all(
        isinstance(entry.get(k), int | float) and math.isfinite(entry[k]) and entry[k] >= 0
        for k in BUILTIN
    )


def machine_constants(backend: str = "ducc0") -> tuple[dict[str, float], str]:
    """The time constants of ``backend`` on this machine, probed once and cached.

    Parameters
    ----------
    backend : str

    Returns
    -------
    (dict, str)
        The constants (keys of :data:`BUILTIN`) and where they come from.
    """
    if os.environ.get(_NO_PROBE):  # the probe's own child process, or probing turned off
        return dict(BUILTIN), "from built-in figures of the development computer"
    key = cache_key(backend)
    if key in _cache:
        return _cache[key], "from a timing probe of this computer"
    path = cache_path()
    data = _read_cache(path)
    entry = data.get(key)
    if _valid(entry):
        _cache[key] = {k: float(entry[k]) for k in BUILTIN}
        return _cache[key], "from a timing probe of this computer"
    try:
        consts = probe(backend)
    except Exception as err:  # a probe that cannot run leaves the built-in figures
        why = (str(err).strip().splitlines() or [type(err).__name__])[0][:160]
        log.warning("SHT estimate: timing probe failed (%s); using built-in figures", why)
        return dict(BUILTIN), "from built-in figures of the development computer"
    _cache[key] = consts
    data[key] = consts
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(data, indent=1, sort_keys=True), encoding="utf-8")
        os.replace(tmp, path)
    except OSError as err:
        log.warning("%s: cannot save the SHT timing cache (%s)", path, err)
    return consts, "from a timing probe of this computer"


def _best(fn, repeat: int = 3) -> float:
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _fit2(t1: float, x1: float, t2: float, x2: float) -> float:
    """Slope of t against x through two timings (at least a tenth of t2/x2)."""
    slope = (t2 - t1) / (x2 - x1)
    return max(slope, 0.1 * t2 / x2)


def probe(backend: str = "ducc0") -> dict[str, float]:
    """Time each term of the model on small cases (about a second) and return the constants.

    Parameters
    ----------
    backend : str

    Returns
    -------
    dict
        Seconds per unit, the keys of :data:`BUILTIN`.
    """
    c = dict(BUILTIN)
    c["first_run"], c["fixed"], c["first_run_bytes"] = _probe_first_run(backend)

    rng = np.random.default_rng(0)

    def sht(lm):
        g = rng.standard_normal((lm + 1, 2 * lm + 1)) + 0j
        return lambda: tr.synthesis(tr.analysis(g, backend=backend), backend=backend)

    lo, hi = (16, 512) if backend != "pyshtools-fortran" else (16, 160)
    t_lo, t_hi = _best(sht(lo)), _best(sht(hi))
    c["sht"] = _fit2(t_lo, (lo + 1) ** 3, t_hi, (hi + 1) ** 3)
    # grid work: directions and a multiplier on a larger grid than the transforms probe
    lm = 200
    th, ph = tr.glq_grid(lm)
    ng = th.size * ph.size
    cilm = np.zeros((2, lm + 1, lm + 1), complex)
    c["grid"] = (
        _best(
            lambda: (
                sp.directions(th, ph),
                tr.cilm_to_pair(tr.apply_multiplier(cilm, np.ones(lm + 1))),
            )
        )
        / ng
    )
    # direct sums: points x directions (ring pairs)
    th, ph = tr.glq_grid(40)
    n = 2000
    pc = PointCloud(rng.uniform(-30, 30, (n, 3)), np.ones(n))
    c["direct"] = _best(lambda: drive(sp._direct_sum_rings(pc, th, ph, 1.0, None))) / (
        n * th.size * ph.size
    )
    _probe_nufft(c, rng)
    return c


_FIRST_RUN = """
import sys, time
import psutil
from hol2lfd_qt.sht.field import compute_spherical_field, plan
from hol2lfd_qt.sht.objects import PointCloud
pc = PointCloud([[0.0, 0.0, 1e-6]], [1.0])
kw = dict(wavelength_m=0.5e-6, radius_m=3e-6, lmax=16, backend=sys.argv[1])
plan(pc, **kw)  # as the routes do: the plan (and its estimate) first, then the run
rss0 = rss = psutil.Process().memory_info().rss
ts = []
for _ in range(2):
    t = time.perf_counter()
    compute_spherical_field(pc, **kw)
    ts.append(time.perf_counter() - t)
    rss = rss if ts[1:] else psutil.Process().memory_info().rss
print(ts[0] - ts[1], ts[1], max(rss - rss0, 0))
"""


def _probe_first_run(backend: str) -> tuple[float, float, float]:
    """Seconds the first run of a fresh process costs beyond the second (imports of the
    transform libraries, first calls), the seconds of the second (the fixed per-run cost of
    a tiny run) and the bytes the first run's libraries add, timed in a child process."""
    import subprocess

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    env[_NO_PROBE] = "1"  # the child must not probe in its turn
    out = subprocess.run(
        [sys.executable, "-c", _FIRST_RUN, backend],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    if out.returncode:
        tail = (out.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"first-run probe exited {out.returncode}: {tail}")
    first, warm, mem = (float(v) for v in out.stdout.strip().splitlines()[-1].split())
    return max(first, 0.0), max(warm, 1e-4), max(mem, 0.0)


def _probe_nufft(c: dict, rng) -> None:
    """The NUFFT constants: two sizes each, cells against points."""

    b = sp.directions(np.linspace(0.1, 3.0, 40), np.linspace(0, 6, 81)).reshape(-1, 3)
    m = b.shape[0]
    times = []
    for ka in (20.0, 70.0):
        pc = PointCloud(rng.uniform(-ka, ka, (2000, 3)) / math.sqrt(3), np.ones(2000))
        times.append(_best(lambda pc=pc: sp._nufft_points(pc, b, 1.0)))
    cells = [(2.4 * 20.0) ** 3, (2.4 * 70.0) ** 3]
    c["nufft3_cells"] = _fit2(times[0], cells[0], times[1], cells[1])
    c["nufft3_pts"] = max(times[0] - c["nufft3_cells"] * cells[0], 0.1 * times[0]) / (2000 + m)
    times = []
    for side in (12, 64):
        vo = VoxelObject(rng.standard_normal((side,) * 3) + 0j, pitch_m=0.5)
        times.append(_best(lambda vo=vo: sp._nufft_voxels(vo, b, 2.0)))
    c["nufft2_cells"] = _fit2(times[0], 12**3, times[1], 64**3)
    c["nufft2_pts"] = max(times[0] - c["nufft2_cells"] * 12**3, 0.1 * times[0]) / m


def check_resources(est: Estimate, *, memory_limit_bytes: int | None = None) -> None:
    """Refuse a run that needs more memory than allowed.

    Parameters
    ----------
    est : Estimate
        From :func:`estimate`.
    memory_limit_bytes : int, optional
        The limit in bytes; default half the memory available now.

    Raises
    ------
    SHTError
        ``est.memory_bytes`` exceeds the limit (the message starts with ``lmax:``).
    """

    limit = _memory_limit(memory_limit_bytes)
    if est.memory_bytes > limit:
        raise SHTError(
            f"lmax: {est.describe()}, more than the "
            f"{limit / 2**30:.1f} GiB allowed; lower lmax (or the wavelength/"
            "object size ratio)"
        )
