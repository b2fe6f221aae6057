"""The display a recipe is made for: its Looking Glass model (from a preset's or a flag's
key), the quilt layout for (cols, rows, device), and the sweep defaults a model brings.

:func:`layout_for` is THE layout rule: :meth:`Recipe.layout
<hol2lfd_qt.app.recipe.Recipe.layout>`, the window, the SHT quilt and ``hol2lfd quilt`` all
call it.
"""

from __future__ import annotations

from pathlib import Path

from hol2lfd_qt.app.checks import expect_str
from hol2lfd_qt.app.fields import check
from hol2lfd_qt.app.specs import PORTRAIT_TILE
from hol2lfd_qt.errors import PresetError
from hol2lfd_qt.lgp.models import model_keys, models
from hol2lfd_qt.quilt.layout import QuiltLayout


def layout_for(
    cols: int,
    rows: int,
    device: str | None = None,
    *,
    width: int | None = None,
    height: int | None = None,
) -> QuiltLayout:
    """The quilt layout of ``cols`` x ``rows`` views -- the one layout rule (a sweep's,
    the SHT views', a folder of views').

    The size from ``width``/``height`` when both are given and are multiples of
    cols/rows; else, with a ``device``, that model's default quilt (its size when the
    views are the model's cols x rows, else tiles of the model's tile size), shown at the
    model's panel aspect; else tiles of the Portrait's 420 x 560 pixels (so 8 x 6 views
    make the Portrait's 3360 x 3360 quilt).

    Parameters
    ----------
    cols, rows : int
        The views' grid (checked as the table's ``cols``/``rows``).
    device : str or None
        A Looking Glass model key or display name.
    width, height : int or None
        An explicit quilt size.

    Returns
    -------
    QuiltLayout

    Raises
    ------
    PresetError
        Unknown device.
    ParameterError
        cols or rows outside the table's bounds.

    Examples
    --------
    >>> layout_for(8, 6).width, layout_for(8, 6).height
    (3360, 3360)
    >>> layout_for(2, 1, width=100, height=50).tile_width
    50
    """
    cols, rows = check("cols", cols), check("rows", rows)
    aspect = None
    if device is not None:
        model = device_model(device).quilt
        aspect = model.aspect
        if (cols, rows) == (model.cols, model.rows) and (width is None or height is None):
            return model
        tile = (model.tile_width, model.tile_height)
    else:
        tile = PORTRAIT_TILE
    if width is not None and height is not None and width % cols == 0 and height % rows == 0:
        return QuiltLayout(cols=cols, rows=rows, width=width, height=height, quilt_aspect=aspect)
    return QuiltLayout(cols, rows, cols * tile[0], rows * tile[1], quilt_aspect=aspect)


def device_model(
    key: str, *, path: Path | None = None, field: str = "device", error: type = PresetError
):
    """The Looking Glass model named ``key`` (``hol2lfd_qt.lgp.models``).

    Parameters
    ----------
    key : str
        A model key (``go``, ``portrait``, ...) or display name, case-insensitive.
    path : Path, optional
        The file named in the error.
    field : str
        The field named in the error.
    error : type
        ``PresetError`` (documents) or ``ParameterError`` (a flag, no path).

    Returns
    -------
    DeviceModel

    Raises
    ------
    PresetError or error
        Not a string or not a known model (the message lists the keys).
    """

    key = expect_str(key, path=path, field=field, max_chars=100)
    wanted = key.strip().lower()
    for m in models():
        if wanted in (m.key, m.name.lower()):
            return m
    msg = f"unknown Looking Glass model {key!r}; expected one of {', '.join(model_keys())}"
    if issubclass(error, PresetError):
        raise error(msg, path=path, field=field)
    raise error(msg, field=field)


def device_sweep_defaults(device: str | None) -> dict:
    """The sweep keys a Looking Glass model implies: its view count and view cone.

    Parameters
    ----------
    device : str or None
        A model key (see :func:`device_model`); None gives ``{}``.

    Returns
    -------
    dict
        ``cols`` and ``rows`` of the model's default quilt and ``h_range_deg`` spanning its
        view cone (degrees, symmetric about 0), as a sweep table; given keys win over them.

    Raises
    ------
    PresetError
        Unknown model.
    """
    if device is None:
        return {}
    model = device_model(device)
    half = model.view_cone_deg / 2
    return {"cols": model.quilt.cols, "rows": model.quilt.rows, "h_range_deg": [-half, half]}
