"""The one cache policy of the optics package: least recently used, bounded in bytes.

Every kept array — the module's transfer functions and chirp kernels
(:data:`TRANSFER`), and each engine's kept spectra, column passes, residual transfer
functions and reusable work arrays (one :class:`ByteCache` per engine, see
docs/fast_engine.md) — lives in a :class:`ByteCache`. An entry that does not fit the
budget is still returned to its caller, just not kept; the least recently used entries
are dropped first. Budgets: ``$HOL2LFD_TF_CACHE_BYTES`` (default 2 GiB) for
:data:`TRANSFER`; an engine's cache defaults to :func:`engine_budget`.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any

import numpy as np


def nbytes_of(value: Any) -> int:
    """Bytes held by ``value``: an ndarray's ``nbytes``, the sum over a tuple/list/dict's
    items, an object's ``nbytes`` attribute, else 0.

    Parameters
    ----------
    value : object
        The value (its bytes count against the budget).

    Returns
    -------
    int
        Bytes.
    """
    if isinstance(value, np.ndarray):
        return int(value.nbytes)
    if isinstance(value, (tuple, list)):
        return sum(nbytes_of(v) for v in value)
    if isinstance(value, dict):
        return sum(nbytes_of(v) for v in value.values())
    return int(getattr(value, "nbytes", 0) or 0)


class ByteCache:
    """A thread-safe LRU mapping whose values together hold at most ``budget`` bytes.

    Parameters
    ----------
    name : str
        For :meth:`info` (e.g. ``"transfer"`` or ``"fast engine"``).
    budget : int
        Bytes the kept values may hold together (``0`` keeps nothing).
    """

    def __init__(self, name: str, budget: int):
        self.name = name
        self.budget = int(budget)
        self._d: OrderedDict[Hashable, tuple[Any, int]] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    def get(self, key: Hashable, default=None):
        """The value kept for ``key`` (marked as recently used), else ``default``.

        Parameters
        ----------
        key : hashable
            The entry's key.
        default : object
            Returned when the key is missing.

        Returns
        -------
        object
            The value or default.
        """
        with self._lock:
            hit = self._d.get(key)
            if hit is None:
                return default
            self._d.move_to_end(key)
            return hit[0]

    def put(self, key: Hashable, value: Any) -> Any:
        """Keep ``value`` under ``key`` (dropping the least recently used entries to stay
        within the budget; a value larger than the budget is not kept). Returns ``value``.

        Parameters
        ----------
        key : hashable
            The entry's key.
        value : object
            The value (its bytes count against the budget).

        Returns
        -------
        object
            Value.
        """
        size = nbytes_of(value)
        with self._lock:
            old = self._d.pop(key, None)
            if old is not None:
                self._bytes -= old[1]
            if size > self.budget:
                return value
            self._d[key] = (value, size)
            self._bytes += size
            while self._bytes > self.budget and self._d:
                _, (_, s) = self._d.popitem(last=False)
                self._bytes -= s
        return value

    def get_or_build(self, key: Hashable, build: Callable[[], Any], *, readonly: bool = True):
        """The value for ``key``, built with ``build()`` and kept when missing.

        Parameters
        ----------
        key : hashable
        build : callable () -> value
            Run outside the lock (two threads may build the same value; one is kept).
        readonly : bool
            Mark a built ndarray read-only (shared values must not be written).

        Returns
        -------
        object
            The value (read-only arrays with ``readonly``).
        """
        hit = self.get(key)
        if hit is not None:
            return hit
        value = build()
        if readonly and isinstance(value, np.ndarray):
            value.setflags(write=False)
        return self.put(key, value)

    def pop(self, key: Hashable, default=None):
        """Remove ``key``; returns its value or ``default``.

        Parameters
        ----------
        key : hashable
            The entry's key.
        default : object
            Returned when the key is missing.

        Returns
        -------
        object
            The value or default.
        """
        with self._lock:
            hit = self._d.pop(key, None)
            if hit is None:
                return default
            self._bytes -= hit[1]
            return hit[0]

    def keys(self) -> list:
        """The keys, least recently used first.

        Returns
        -------
        list
            The keys.
        """
        with self._lock:
            return list(self._d)

    def clear(self) -> None:
        """Forget every entry."""
        with self._lock:
            self._d.clear()
            self._bytes = 0

    def __len__(self) -> int:
        return len(self._d)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._d

    @property
    def nbytes(self) -> int:
        """Bytes held by the kept values."""
        return self._bytes

    def info(self) -> dict:
        """``{"name", "entries", "bytes", "budget"}``.

        Returns
        -------
        dict
            The figures.
        """
        with self._lock:
            return {
                "name": self.name,
                "entries": len(self._d),
                "bytes": self._bytes,
                "budget": self.budget,
            }


def available_bytes() -> int:
    """Memory the machine can still give this process (psutil's ``available``), bytes.

    Returns
    -------
    int
        Bytes.
    """
    import psutil

    return int(psutil.virtual_memory().available)


class Recent:
    """The ``n`` most recently used items of a kind (an engine's grids, apertures …):
    :meth:`use` marks one as the newest and returns those that fell out, whose kept
    arrays the caller drops. Thread-safe.

    Parameters
    ----------
    n : int
        Items kept.

    Examples
    --------
    >>> r = Recent(2)
    >>> r.use("a"), r.use("b"), r.use("a"), r.use("c")
    ([], [], [], ['b'])
    """

    def __init__(self, n: int):
        self.n = int(n)
        self._items: list = []
        self._lock = threading.Lock()

    def use(self, item) -> list:
        """Mark ``item`` as the newest; returns the items dropped (oldest first).

        Parameters
        ----------
        item : hashable

        Returns
        -------
        list
        """
        with self._lock:
            if self._items and self._items[-1] == item:
                return []
            if item in self._items:
                self._items.remove(item)
            self._items.append(item)
            dropped = self._items[: -self.n]
            del self._items[: -self.n]
            return dropped


def engine_budget() -> int:
    """Default byte budget of one engine's cache: ``$HOL2LFD_ENGINE_CACHE_BYTES`` when
    set, else 60 % of the memory available when the engine is built (at least 256 MiB):
    a 16K orthographic sweep keeps its three column passes (4.4 GiB) and its work arrays
    beside the hologram; below that every view would redo the column passes.
    Kept arrays beyond it are recomputed when needed again (docs/fast_engine.md).

    Returns
    -------
    int
        Bytes.
    """
    env = os.environ.get("HOL2LFD_ENGINE_CACHE_BYTES", "")
    if env.strip().isdigit():
        return int(env)
    return max(256 * 2**20, int(0.6 * available_bytes()))


#: Transfer functions and chirp kernels shared by every engine (key: shape, pitch,
#: wavelength, distance, precision).
TRANSFER = ByteCache("transfer", int(os.environ.get("HOL2LFD_TF_CACHE_BYTES", 2 * 1024**3)))
