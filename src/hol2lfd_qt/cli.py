"""The ``hol2lfd`` command line.

Each command group lives in ``hol2lfd_qt.commands.<group>`` and exposes
``register(subparsers)``; the heavy third-party packages (scipy, pyshtools, Dask, pynng,
Qt) are imported inside the functions that use them so that ``hol2lfd --help`` starts
fast. Every command function takes the parsed ``args`` and
returns an exit status.

Errors (docs/user_guide.md and docs/batch.md describe what each command refuses):

* bad input (an error derived from :class:`~hol2lfd_qt.errors.Hol2LFDError`, or a file the
  system refuses to read or write) prints one line on stderr and exits with status 2;
* anything else is a bug: one line says what happened and where its traceback was saved
  (in the cache folder), exit status 1.

Signals: SIGINT and SIGTERM cancel the running command (``gui`` keeps the default
handling). The handlers are installed first thing in :func:`main`, before the command
modules (and numpy) are imported, so a signal at any moment, even while the parser is
built, ends with one line and status 130. Commands that check ``args.cancel`` (sweep,
demo, batch) stop between FFT steps and clean up; the others are interrupted at once
(their temporary files are removed). A second signal interrupts at once. A cancelled
command exits with status 130.
"""

from __future__ import annotations

import contextlib
import signal
import sys
from contextlib import contextmanager

# argparse, importlib, traceback and time are imported where they are used: what this
# module imports runs before main() can install the signal handlers (see main).

#: Command groups, in the order they appear in ``--help``.
COMMAND_MODULES = [
    "hol2lfd_qt.commands.io",
    "hol2lfd_qt.commands.gui",
    "hol2lfd_qt.commands.optics",
    "hol2lfd_qt.commands.focus",
    "hol2lfd_qt.commands.nrsh13",
    "hol2lfd_qt.commands.presets",
    "hol2lfd_qt.commands.batch",
    "hol2lfd_qt.commands.sht",
    "hol2lfd_qt.commands.quilt",
    "hol2lfd_qt.commands.lgp",
    "hol2lfd_qt.commands.live",
    "hol2lfd_qt.commands.ctc",
]


def _version_action() -> type:
    """``--version``: the package metadata's version, read only when asked for (reading
    the metadata costs tens of milliseconds every command would pay)."""
    import argparse

    import hol2lfd_qt

    class Version(argparse.Action):
        def __init__(self, option_strings, dest=argparse.SUPPRESS, **kw):
            super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kw)

        def __call__(self, parser, namespace, values, option_string=None):
            print(f"{parser.prog} {hol2lfd_qt.__version__}")
            parser.exit()

    return Version


def build_parser():
    """The argument parser (:class:`argparse.ArgumentParser`) with every command group
    registered."""
    import argparse
    import importlib

    parser = argparse.ArgumentParser(
        prog="hol2lfd",
        description="Render digital holograms (JPEG Pleno / BCOM) into light-field quilts "
        "for Looking Glass displays.",
    )
    parser.add_argument("--version", action=_version_action(), help="show the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


#: Commands that keep the default signal handling: Qt's event loop runs Python code only
#: on events, so a Python handler would hold SIGTERM back until the next one.
_DEFAULT_SIGNALS = frozenset({"gui"})


class Interrupted(KeyboardInterrupt):
    """The :class:`KeyboardInterrupt` the CLI's signal handler raises.

    A subclass on purpose: CPython marks an exact ``KeyboardInterrupt`` raised inside code
    run by ``exec``/``eval`` of a string (dataclasses and named tuples build their methods
    so, during imports) as unhandled, and ends the process by SIGINT at exit (status -2)
    even after the CLI caught it and printed its line.
    """


class SignalCancel:
    """A cancel token set by SIGINT/SIGTERM (see the module docstring).

    ``cooperative`` is set by commands that check the token; for the others the first
    signal raises :class:`Interrupted` (a :class:`KeyboardInterrupt`) at once.
    """

    def __init__(self) -> None:
        self._token = None  # made on first use: main() installs the handlers before imports
        self.cooperative = False
        self.signals = 0

    @property
    def token(self):
        """The :class:`~hol2lfd_qt.progress.CancelToken` the commands check."""
        if self._token is None:
            from hol2lfd_qt.progress import CancelToken

            self._token = CancelToken()
            if self.signals:  # a signal came before the token was made
                self._token.cancel()
        return self._token

    @property
    def cancelled(self) -> bool:
        return self.token.cancelled

    def cancel(self) -> None:
        self.token.cancel()

    def check(self) -> None:
        self.token.check()

    def handle(self, signum, frame) -> None:
        self.signals += 1
        if self._token is not None:  # else no command holds it yet: signals counts
            self._token.cancel()
        if not self.cooperative or self.signals > 1:
            raise Interrupted(signal.Signals(signum).name)


@contextmanager
def _signals_cancel(cancel: SignalCancel, *, keep: bool = False):
    """Route SIGINT and SIGTERM to ``cancel`` while a command runs (main thread only).

    ``keep``: on the way out, hand both signals to :func:`_late_signal` instead of
    restoring the old handlers (the program is ending: a late signal must not turn a
    finished run into a traceback or a silent status 143, nor be ignored by an exit that
    waits on something).
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in old:
        signal.signal(s, cancel.handle)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, _late_signal if keep else h)


def _late_signal(signum, frame) -> None:
    """A signal after the command's end, as the interpreter exits: one line, status 130,
    at once (the command's files are complete or cleaned up already)."""
    import os

    with contextlib.suppress(Exception):
        sys.stdout.flush()
        sys.stderr.write("hol2lfd: interrupted\n")
        sys.stderr.flush()
    os._exit(130)


@contextmanager
def _default_signals():
    """The default handling of SIGINT and SIGTERM while the block runs (the ``gui``)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _save_traceback(command: str, err: BaseException) -> str:
    """Write the traceback of an unexpected error to the cache folder; its path."""
    import os
    import time
    import traceback

    from hol2lfd_qt.paths import cache_dir

    text = "".join(traceback.format_exception(type(err), err, err.__traceback__))
    try:
        folder = cache_dir() / "crashes"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{command}-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.txt"
        path.write_text(f"hol2lfd {command}\n{text}", encoding="utf-8")
        return str(path)
    except OSError as save_err:  # cannot save it: print it instead
        sys.stderr.write(text)
        return f"nowhere ({save_err}); printed above"


def _run(args) -> int:
    from hol2lfd_qt.errors import Cancelled, Hol2LFDError

    try:
        return int(args.func(args) or 0)
    except Cancelled:
        print(f"hol2lfd {args.command}: cancelled", file=sys.stderr)
        return Cancelled.exit_code
    except Hol2LFDError as err:
        print(f"hol2lfd {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print(f"hol2lfd {args.command}: interrupted", file=sys.stderr)
        return 130
    except (OSError, MemoryError) as err:  # the system refused: say what, no traceback
        print(f"hol2lfd {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return 2
    except Exception as err:  # a bug: one line, the traceback kept for a report
        where = _save_traceback(args.command, err)
        print(
            f"hol2lfd {args.command}: internal error: {type(err).__name__}: "
            f"{_one_line(err)} (traceback saved to {where})",
            file=sys.stderr,
        )
        return 1


def _one_line(err: BaseException, limit: int = 2000) -> str:
    import re

    text = re.sub(r"\s+", " ", str(err)).strip() or type(err).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


def main(argv: list[str] | None = None) -> int:
    """Run ``hol2lfd`` with ``argv`` (default: the process's arguments).

    SIGINT and SIGTERM are routed to the command's cancel token first thing, before the
    command modules are imported, so a signal at any moment ends with one line and status
    130 (see the module docstring). Run as the program (``argv`` None), a signal after the
    command's end still ends the process at once with one line and 130; called with
    ``argv``, the caller's handlers are restored.

    Returns
    -------
    int
        0 on success, 1 for a failure the command reports (or a bug), 2 for bad input,
        130 when cancelled.
    """
    cancel = SignalCancel()
    with _signals_cancel(cancel, keep=argv is None):
        try:
            parser = build_parser()
            args = parser.parse_args(argv)
            if not getattr(args, "func", None):
                parser.print_help()
                return 0
            args.cancel = cancel
            if args.command in _DEFAULT_SIGNALS:
                with _default_signals():
                    return _run(args)
            return _run(args)
        except KeyboardInterrupt:  # before the command ran, or as it returned
            print("hol2lfd: interrupted", file=sys.stderr)
            return 130


def gui_main() -> int:
    """Entry point of ``hol2lfd-gui``."""
    return main(["gui", *sys.argv[1:]])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
