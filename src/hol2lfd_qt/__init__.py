"""hol2lfd_qt: digital holograms to light-field quilts for the Looking Glass Portrait.

The compute packages (``io``, ``optics``, ``sht``, ``quilt``, ``lgp`` except
``lgp.window``, ``synth``, ``batch``) never import Qt; ``gui`` never does numerics.
"""

from importlib.metadata import PackageNotFoundError, version

from hol2lfd_qt.hologram import Hologram

__all__ = ["Hologram", "__version__"]
try:
    __version__ = version("hol2lfd_qt")  # pyproject.toml's, through the package metadata
except PackageNotFoundError:  # a source tree that is not installed
    __version__ = "unknown"
