"""hol2lfd_qt: digital holograms to light-field quilts for the Looking Glass Portrait.

The compute packages (``io``, ``optics``, ``sht``, ``quilt``, ``lgp`` except
``lgp.window``, ``synth``, ``batch``) never import Qt; ``gui`` never does numerics.
"""

from hol2lfd_qt.hologram import Hologram

__all__ = ["Hologram", "__version__"]
__version__ = "0.1.0"
