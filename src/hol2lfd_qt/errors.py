"""One error type per domain, each carrying the file or field it is about.

Every error derives from :class:`Hol2LFDError`, so the CLI can print ``str(err)`` as one
line and exit with status 2, and the GUI can show the message in the window. Anything else
reaching the CLI is a bug: it prints one line saying where the traceback was saved.

An error keeps what is wrong (``reason``) apart from where (``path``, ``field``, ``line``,
as each type has them), the way :class:`json.JSONDecodeError` keeps ``msg`` and ``pos``;
its text is built by ``__str__``. A layer that knows the place better re-labels the error
with :meth:`Hol2LFDError.relabel` instead of taking its text apart.
"""

from __future__ import annotations

from pathlib import Path


def _shown(field) -> str:
    """A field name as the message shows it: a user's key with a newline or another
    control character is escaped (the message stays one line)."""
    text = str(field)
    return text if text.isprintable() else text.encode("unicode_escape").decode("ascii")


class Hol2LFDError(Exception):
    """Base class of every error this package raises on purpose (bad input, device...).

    Parameters
    ----------
    message : str
        What is wrong (kept in ``reason``).
    """

    exit_code = 2
    #: The attributes that say where the error is (keywords of the constructor).
    _where: tuple[str, ...] = ()

    def __init__(self, message: str = ""):
        super().__init__(message)
        self.reason = message

    def __str__(self) -> str:
        return str(self.reason)

    def relabel(self, as_type: type[Hol2LFDError] | None = None, **where) -> Hol2LFDError:
        """A copy of this error about another place, or as another type.

        Parameters
        ----------
        as_type : Hol2LFDError subclass, optional
            The copy's type (default: this error's); it keeps the reason and the place
            attributes both types have.
        **where
            The place attributes to replace (``path``, ``field``, ``line`` for a
            :class:`ConfigError`, ``field`` for a :class:`ParameterError`...).

        Returns
        -------
        Hol2LFDError
            A new error; this one is unchanged (raise the copy ``from`` it).

        Examples
        --------
        >>> err = PresetError("expected a number", field="distance_m")
        >>> str(err.relabel(ParameterError, field="--distance"))
        '--distance: expected a number'
        """
        cls = as_type or type(self)
        unknown = set(where) - set(cls._where)
        if unknown:
            raise TypeError(f"{cls.__name__} has no place attribute {sorted(unknown)}")
        kw = {k: getattr(self, k) for k in cls._where if hasattr(self, k)}
        new = cls(self.reason, **{**kw, **where})
        if cls is type(self):  # the same type: keep what else it carries
            new.__dict__.update({k: v for k, v in self.__dict__.items() if k not in new._where})
            new.reason = self.reason
        return new


class HologramFileError(Hol2LFDError):
    """An EXR file (or a pair) is missing, unreadable, or inconsistent.

    Parameters
    ----------
    message : str
        What is wrong, naming the file(s).
    *paths : path
        The file(s) concerned (kept in ``paths``).
    """

    def __init__(self, message: str, *paths: str | Path):
        super().__init__(message)
        self.paths = tuple(Path(p) for p in paths)


class ConfigError(Hol2LFDError):
    """An NRSH config is malformed.

    Parameters
    ----------
    message : str
        What was expected.
    path : path, optional
        The file.
    field : str, optional
        The key (or dotted field).
    line : int, optional
        The line number.

    The message reads ``<path>:<line>, field '<field>': <message>``.
    """

    _where = ("path", "field", "line")

    def __init__(
        self,
        message: str,
        *,
        path: str | Path | None = None,
        field: str | None = None,
        line: int | None = None,
    ):
        super().__init__(message)
        self.path = Path(path) if path is not None else None
        self.field = field
        self.line = line

    def __str__(self) -> str:
        where = []
        if self.path is not None:
            where.append(str(self.path) + (f":{self.line}" if self.line is not None else ""))
        if self.field is not None:
            where.append(f"field '{_shown(self.field)}'")
        return f"{', '.join(where)}: {self.reason}" if where else str(self.reason)


class PresetError(ConfigError):
    """A TOML preset is malformed or fails validation (names the file and field)."""


class ParameterError(Hol2LFDError):
    """A run parameter is out of range.

    Parameters
    ----------
    message : str
        What was expected.
    field : str, optional
        The parameter (or CLI flag); the message reads ``<field>: <message>``.
    """

    _where = ("field",)

    def __init__(self, message: str, *, field: str | None = None):
        super().__init__(message)
        self.field = field

    def __str__(self) -> str:
        return f"{_shown(self.field)}: {self.reason}" if self.field else str(self.reason)


class InvalidValue(ParameterError, ValueError):
    """A value the user gave (or their file holds) fails a check made where it is used:
    a hologram's pitch or wavelengths, a layer's depth, an unknown name.

    It is also a :class:`ValueError`, so code that caught one still does.
    """


class InvalidType(ParameterError, TypeError):
    """A value the user gave (or their file holds) has the wrong type where it is used;
    also a :class:`TypeError`."""


class InputFileError(Hol2LFDError, ValueError):
    """A file the user named is not what it should be (not a PNG, a damaged ``.npy``...).

    Parameters
    ----------
    message : str
        What is wrong with it.
    path : path, optional
        The file; the message reads ``<path>: <message>``.

    It is also a :class:`ValueError`, so code that caught one still does.
    """

    _where = ("path",)

    def __init__(self, message: str, *, path: str | Path | None = None):
        super().__init__(message)
        self.path = Path(path) if path is not None else None

    def __str__(self) -> str:
        return f"{self.path}: {self.reason}" if self.path is not None else str(self.reason)


class FileRefusedError(InputFileError, OSError):
    """A file is refused before it is read: not a regular file (a FIFO, a device, a
    directory, a socket) or larger than the limit for what it is.

    Also an :class:`OSError`, so readers that turned a failed read into their own
    error (``cannot read ...``) still do; ``strerror`` is the reason.
    """

    def __new__(cls, *args, **kwargs):
        # OSError's own __new__ (ValueError's comes first in the MRO and refuses an OSError
        # subclass): unpickling by tblib, which distributed installs, calls cls.__new__(cls)
        return OSError.__new__(cls, *args)

    def __init__(self, message: str, *, path: str | Path | None = None):
        super().__init__(message, path=path)
        self.strerror = message


class ApertureOutOfBounds(Hol2LFDError):
    """One or more synthetic-aperture views do not fit in the hologram.

    Parameters
    ----------
    message : str
        Which views and why (docs/nrsh_port.md, "The sweep").
    views : sequence
        The offending view indices with their reasons.
    max_angle_deg : float or None
        The largest angle (absolute value of the sweep limits) that would fit.
    """

    def __init__(self, message: str, *, views=(), max_angle_deg: float | None = None):
        super().__init__(message)
        self.views = tuple(views)
        self.max_angle_deg = max_angle_deg


class DeviceError(Hol2LFDError):
    """A display/transport problem: no service, timeout, error code in a reply, no device.

    Parameters
    ----------
    message : str
        The cause.
    code : int, optional
        The error code of a reply.
    transport : str, optional
        Which transport (service, bridge, window, file).
    """

    def __init__(self, message: str, *, code: int | None = None, transport: str | None = None):
        super().__init__(message)
        self.code = code
        self.transport = transport


class SHTError(Hol2LFDError):
    """Bad input or an impossible request for the spherical-hologram module."""


class Cancelled(Hol2LFDError):
    """Raised inside a long computation when its :class:`CancelToken` was set."""

    exit_code = 130
