"""hol2lfd_qt: digital holograms to light-field quilts for the Looking Glass Portrait.

The compute packages (``io``, ``optics``, ``sht``, ``quilt``, ``lgp`` except
``lgp.window``, ``synth``, ``batch``) never import Qt; ``gui`` never does numerics.
"""

__all__ = ["Hologram", "__version__"]
__version__ = "0.1.0"


def __getattr__(name: str):
    # ``Hologram`` (and numpy with it) is imported on first use, not with the package: the
    # CLI installs its signal handlers before any heavy import (cli.main).
    if name == "Hologram":
        from hol2lfd_qt.hologram import Hologram

        return Hologram
    raise AttributeError(f"module 'hol2lfd_qt' has no attribute {name!r}")
