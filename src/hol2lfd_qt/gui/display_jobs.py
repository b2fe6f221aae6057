"""The Display page's work in worker threads: open a transport, discover devices, call a
display's method, interleave a quilt into the panel's native image. Qt-free functions
(the page runs them with :func:`~hol2lfd_qt.gui.workers.make_job`)."""

from __future__ import annotations

import numpy as np

from hol2lfd_qt.app.quilts import native_image, prepare_lens, view_angle_deg
from hol2lfd_qt.lgp import discovery
from hol2lfd_qt.lgp.bridge import BridgeDisplay
from hol2lfd_qt.lgp.factory import open_display
from hol2lfd_qt.progress import Progress


def open_transport(transport, address, calibration=None, events=None):
    """``(display, info)`` of ``transport`` at ``address`` (closed again if its info fails);
    ``events``: a Bridge's event-stream address (the mock's own port)."""
    if transport == "bridge" and events:
        disp = BridgeDisplay(address, events=events)
    else:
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


def show(display, quilt, layout, progress=None):
    """``display.show(quilt, layout)``; a Bridge also reports its loading ``progress``
    and waits for "New Item Playing" naming the cast."""
    if progress is not None and getattr(display, "events", None) is not None:
        return display.show(quilt, layout, progress=progress)
    return display.show(quilt, layout)


def native(quilt, layout, calibration):
    """The panel's native (interleaved) image of ``quilt``."""
    return native_image(quilt, layout, calibration)


#: the longer side of a look-around picture kept per view (the page shows it fitted)
LENS_SIDE = 1024


def shrink(image: np.ndarray, side: int) -> np.ndarray:
    """``image`` shrunk by striding: its longer side at most ``side`` pixels."""
    step = max(1, -(-max(image.shape[:2]) // side))
    return np.ascontiguousarray(image[::step, ::step])


def lens_view(native_img, calibration, n_views: int, alpha_deg: float) -> np.ndarray:
    """What an eye at ``alpha_deg`` sees on the panel, shrunk for display."""
    return prepare_lens(calibration, n_views, side=LENS_SIDE).view(native_img, alpha_deg)


def lens_views(native_img, calibration, n_views: int, first: int = 0):
    """The look-around picture of every view of a quilt, view ``first`` and its
    neighbours first (a generator: each event's payload is ``(k, picture)``). Run once per
    quilt, so that looking around afterwards only picks a picture."""

    order = sorted(range(n_views), key=lambda k: (abs(k - first), k))
    cone = calibration.view_cone_deg
    for i, k in enumerate(order):
        alpha = view_angle_deg(k, view_cone_deg=cone, n_views=n_views)
        img = lens_view(native_img, calibration, n_views, alpha)
        yield Progress("lens", i + 1, n_views, f"look-around view {k}", payload=(k, img))
    return n_views
