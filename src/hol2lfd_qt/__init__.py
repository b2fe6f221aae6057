"""hol2lfd_qt: digital holograms to light-field quilts for the Looking Glass Portrait.

The compute packages (``io``, ``optics``, ``sht``, ``quilt``, ``lgp`` except
``lgp.window``, ``synth``, ``batch``) never import Qt; ``gui`` never does numerics.
"""

from hol2lfd_qt.hologram import Hologram

__all__ = ["Hologram", "__version__"]


def __getattr__(name: str):
    """``__version__``: pyproject.toml's, from the package metadata (read on first use:
    importlib.metadata costs tens of milliseconds, every worker process would pay it)."""
    if name != "__version__":
        raise AttributeError(f"module 'hol2lfd_qt' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hol2lfd_qt")
    except PackageNotFoundError:  # a source tree that is not installed
        return "unknown"
