"""The Display page's work in worker threads: open a transport, discover devices, call a
display's method, interleave a quilt into the panel's native image. Qt-free functions
(the page runs them with :func:`~hol2lfd_qt.gui.workers.make_job`)."""

from __future__ import annotations

from hol2lfd_qt.app.quilts import native_image
from hol2lfd_qt.lgp import discovery
from hol2lfd_qt.lgp.factory import open_display


def open_transport(transport, address, calibration=None):
    """``(display, info)`` of ``transport`` at ``address`` (closed again if its info fails)."""
    disp = open_display(transport, address or None, calibration=calibration)
    try:
        info = disp.info()
    except BaseException:
        disp.close()
        raise
    return disp, info


def discover():
    """The Looking Glass devices on USB and calibration drives."""
    return discovery.discover_devices()


def call(func, *args):
    """``func(*args)`` (a display's show/hide, run off the GUI thread)."""
    return func(*args)


def native(quilt, layout, calibration):
    """The panel's native (interleaved) image of ``quilt``."""
    return native_image(quilt, layout, calibration)
