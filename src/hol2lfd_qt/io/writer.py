"""A bounded writer pool: files encoded and written in threads while the next views compute.

One :class:`ViewWriter` serves the CLI sweep, the GUI Run page and batch (through
:func:`hol2lfd_qt.optics.sweep.run_sweep` and ``write_sweep``). Each job encodes an image
(PNG deflate releases the GIL, so it runs beside the FFTs) and writes it atomically (a
temporary file beside the target, then a rename): whatever the completion order, a
final name only ever holds a complete file, and the bytes do not depend on the order.

Memory is bounded by the queue: :meth:`ViewWriter.submit` blocks while the arrays held
by queued and running jobs would exceed ``max_bytes`` (a single job larger than that
still runs, alone). On an error, a cancel or any exception inside ``with ViewWriter()``,
:meth:`ViewWriter.abort` drops the jobs not started, waits for the running ones and
removes every file this writer created (files that existed before it are never
removed); no temporary file is left.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np

from hol2lfd_qt.io import exr, png
from hol2lfd_qt.io.atomic import atomic_path

#: Fixed bound of the bytes held by queued and running jobs (``$HOL2LFD_WRITER_BYTES``);
#: ``None``: :func:`default_max_bytes`.
MAX_BYTES = (
    int(os.environ["HOL2LFD_WRITER_BYTES"])
    if os.environ.get("HOL2LFD_WRITER_BYTES", "").isdigit()
    else None
)


def default_max_bytes() -> int:
    """The default queue bound: a tenth of the memory available, between 256 MiB and
    2 GiB (two 16K views in flight, one 4K sweep's worth of views queued).

    Returns
    -------
    int
        Bytes.
    """

    return int(min(2 * 2**30, max(256 * 2**20, exr.available_memory_bytes() // 10)))


def default_threads() -> int:
    """Encoding threads: ``$HOL2LFD_WRITER_THREADS`` when set, else 2 (at most the cores).

    Returns
    -------
    int
        Threads, at least 1.
    """
    env = os.environ.get("HOL2LFD_WRITER_THREADS", "")
    if env.strip().isdigit() and int(env) > 0:
        return int(env)
    return max(1, min(2, len(os.sched_getaffinity(0))))


class ViewWriter:
    """Encode and write files in a bounded thread pool.

    Parameters
    ----------
    threads : int or None
        Worker threads (default :func:`default_threads`).
    max_bytes : int or None
        Bound of the bytes held by queued and running jobs (default :data:`MAX_BYTES`,
        else :func:`default_max_bytes`).
    compress : str or None
        PNG compressor: a key of :data:`hol2lfd_qt.io.png.COMPRESSORS`, or ``"auto"``
        (the default: deflate where it pays, :func:`hol2lfd_qt.io.png.auto_compressor`).

    Examples
    --------
    >>> with ViewWriter() as w:                                  # doctest: +SKIP
    ...     for i, img in enumerate(images):
    ...         w.png(out / f"v{i}.png", img)
    """

    def __init__(
        self,
        *,
        threads: int | None = None,
        max_bytes: int | None = None,
        compress: str | None = None,
    ):
        if max_bytes is None:
            max_bytes = MAX_BYTES if MAX_BYTES is not None else default_max_bytes()
        self.max_bytes = int(max_bytes)
        self.compress = "auto" if compress is None else compress
        self._pool = ThreadPoolExecutor(
            max_workers=threads or default_threads(), thread_name_prefix="hol2lfd-writer"
        )
        self._cond = threading.Condition()
        self._pending = 0
        #: the largest number of bytes held by jobs at any time
        self.peak_pending_bytes = 0
        #: hex sha256 of each file written, by its final path
        self.sha256: dict[Path, str] = {}
        self._futures: list[Future] = []
        self._created: list[Path] = []
        self._error: BaseException | None = None
        self._closed = False

    # -- jobs ---------------------------------------------------------------------------
    def submit(self, path: str | Path, encode: Callable[[], bytes], nbytes: int) -> Future:
        """Queue a job writing ``encode()`` to ``path`` atomically.

        Parameters
        ----------
        path : str or Path
            Final name (its folder is created).
        encode : callable () -> bytes-like or list of bytes-like
            Run in a worker thread; a list is written part after part.
        nbytes : int
            Bytes the job holds until it is done (counted against ``max_bytes``).

        Returns
        -------
        Future
            Resolves to the written Path.

        Raises
        ------
        Exception
            The first error of an earlier job (the writer stops accepting work).
        RuntimeError
            After :meth:`close` or :meth:`abort`.
        """
        path = Path(path)
        with self._cond:
            self._raise_if_failed()
            while self._pending > 0 and self._pending + nbytes > self.max_bytes:
                self._cond.wait()
                self._raise_if_failed()
            self._pending += nbytes
            self.peak_pending_bytes = max(self.peak_pending_bytes, self._pending)
        fut = self._pool.submit(self._run, path, encode, nbytes)
        self._futures.append(fut)
        return fut

    def _raise_if_failed(self) -> None:
        if self._error is not None:
            raise self._error
        if self._closed:
            raise RuntimeError("the writer is closed")

    def _run(self, path: Path, encode, nbytes: int) -> Path:
        try:
            existed = path.exists()
            data = encode()
            digest = hashlib.sha256()  # hashed here, from memory: views.json needs it
            with atomic_path(path) as tmp, open(tmp, "wb") as fh:
                for part in data if isinstance(data, list) else [data]:
                    digest.update(part)
                    fh.write(part)
            del data
            with self._cond:
                self.sha256[path] = digest.hexdigest()
                if not existed:
                    self._created.append(path)
            return path
        except BaseException as err:
            with self._cond:
                if self._error is None:
                    self._error = err
            raise
        finally:
            with self._cond:
                self._pending -= nbytes
                self._cond.notify_all()

    def png(
        self, path: str | Path, array: np.ndarray, *, text: dict | None = None, prepare=None
    ) -> Future:
        """Queue ``array`` as a PNG at ``path``; see :func:`hol2lfd_qt.io.png.encode_png`.

        Parameters
        ----------
        path : str or Path
            Final name.
        array : ndarray
            uint8/uint16 (H, W[, 3|4]), or anything ``prepare`` turns into one; held until
            written and not modified by the caller afterwards.
        text : dict or None
            ``tEXt`` chunks.
        prepare : callable or None
            ``array -> uint8/uint16 array`` or :class:`hol2lfd_qt.io.png.Scanlines`, run
            in the worker thread before encoding (the sweep's quantisation, so it
            overlaps the next view's FFTs).

        Returns
        -------
        Future
            Resolves to the written Path.
        """

        a = np.asarray(array) if not isinstance(array, np.ndarray) else array

        def encode():
            b = a if prepare is None else prepare(a)
            return png.encode_png_parts(b, text=text, compress=self.compress)

        return self.submit(path, encode, 2 * a.nbytes)

    def npy(self, path: str | Path, array: np.ndarray) -> Future:
        """Queue ``array`` as a ``.npy`` file at ``path``.

        Parameters
        ----------
        path : str or Path
            Final name.
        array : ndarray
            Any array (held until written).

        Returns
        -------
        Future
            Resolves to the written Path.
        """
        import io

        a = np.asarray(array)

        def encode():
            buf = io.BytesIO()
            np.save(buf, a)
            return buf.getbuffer()

        return self.submit(path, encode, 2 * a.nbytes)

    # -- ends -----------------------------------------------------------------------------
    def wait(self) -> list[Path]:
        """Wait for every job; returns the written paths in submission order.

        Returns
        -------
        list of Path
            One per job, in submission order.

        Raises
        ------
        Exception
            The first job error (after :meth:`abort` has removed this writer's files).
        """
        try:
            paths = [f.result() for f in self._futures]
        except BaseException:
            self.abort()
            raise
        return paths

    def close(self) -> list[Path]:
        """:meth:`wait`, then stop the threads; returns the written paths.

        Returns
        -------
        list of Path
            One per job, in submission order.
        """
        try:
            return self.wait()
        finally:
            self._closed = True
            self._pool.shutdown(wait=True)

    def abort(self) -> None:
        """Drop the jobs not started, wait for the running ones, and remove every file
        this writer created (never a file that existed before it)."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        for f in self._futures:
            f.cancel()
        self._pool.shutdown(wait=True, cancel_futures=True)
        with self._cond:
            created, self._created = list(self._created), []
        for p in created:
            with contextlib.suppress(FileNotFoundError):
                p.unlink()

    @property
    def created(self) -> list[Path]:
        """Files this writer created so far (not counting overwritten ones)."""
        with self._cond:
            return list(self._created)

    def __enter__(self) -> ViewWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()
        else:
            self.close()
