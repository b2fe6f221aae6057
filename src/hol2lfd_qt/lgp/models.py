"""The catalogue of Looking Glass models (quilts and calibrations: docs/looking_glass.md).

One data file, ``hol2lfd_qt/data/looking_glass_models.json``, lists every model with its
serial prefix, panel size, DPI, template calibration (pitch, slope, centre, view cone and,
for Gen3 panels, the subpixel cells), and default quilt. A connected device is recognised
by its serial (``serial`` in visual.json, ``hwid`` in service replies), which starts with
the model's prefix; with none connected the user names a model (``--device MODEL``).

The template is the fallback calibration when a unit's own cannot be read, and the source
of the default quilt; a real unit's calibration differs from it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.lgp.calibration import Calibration
from hol2lfd_qt.quilt.layout import QuiltLayout

DATA_FILE = "looking_glass_models.json"


@dataclass(frozen=True)
class DeviceModel:
    """One Looking Glass model of the catalogue.

    Parameters
    ----------
    key : str
        Short name used on the command line (``go``, ``portrait``, ``gen3-16-portrait``).
    name : str
        The name Looking Glass sells it under (``Go``, ``16" Gen3 portrait``).
    serial_prefixes : tuple of str
        Serial prefixes that identify the model, longest first.
    hardware_version : str
        The ``hardwareVersion`` the mock reports for it.
    calibration : Calibration
        Template calibration (panel pixels, DPI, pitch in lenticules per inch, slope,
        centre, view cone in degrees, cell pattern mode and subpixel cells).
    quilt : QuiltLayout
        Default quilt; its ``aspect`` is the panel's width / height.
    notes : str
        Where the vendor's tools disagree, what was chosen.
    device_quilt : QuiltLayout, optional
        The ``defaultQuilt`` a connected unit reports where it differs from the published
        ``quilt`` (the 16" Gen3 landscape: 8 × 6 in 7680 × 4320 against 7 × 7 in 5999²).
    """

    key: str
    name: str
    serial_prefixes: tuple[str, ...]
    hardware_version: str
    calibration: Calibration
    quilt: QuiltLayout
    notes: str = ""
    device_quilt: QuiltLayout | None = None

    @property
    def reported_quilt(self) -> QuiltLayout:
        """The quilt a connected unit of this model reports (what the mocks report)."""
        return self.device_quilt or self.quilt

    @property
    def n_views(self) -> int:
        """Views of the default quilt."""
        return self.quilt.n_views

    @property
    def view_cone_deg(self) -> float:
        """View cone of the template calibration (degrees)."""
        return self.calibration.view_cone_deg

    def to_dict(self) -> dict:
        """The model as plain data (JSON-ready).

        Returns
        -------
        dict
            Key, name, serial prefixes, screen ``[w, h]`` (pixels), DPI, pitch, slope, centre,
            view cone (degrees), cell pattern, subpixel cells, quilt layout and notes.
        """
        cal = self.calibration
        return {
            "key": self.key,
            "name": self.name,
            "serial_prefixes": list(self.serial_prefixes),
            "screen": [cal.screen_w, cal.screen_h],
            "dpi": cal.dpi,
            "pitch": cal.pitch,
            "slope": cal.slope,
            "center": cal.center,
            "view_cone_deg": cal.view_cone_deg,
            "cell_pattern_mode": cal.cell_pattern_mode,
            "subpixel_cells": [list(c) for c in cal.subpixel_cells],
            "quilt": self.quilt.to_dict(),
            "device_quilt": self.device_quilt.to_dict() if self.device_quilt else None,
            "notes": self.notes,
        }


def _model_from_entry(entry: dict) -> DeviceModel:
    prefixes = tuple(sorted(entry["serial_prefixes"], key=len, reverse=True))
    serial = prefixes[0] + "TEMPLATE"
    calibration = Calibration(
        pitch=float(entry["pitch"]),
        slope=float(entry["slope"]),
        center=float(entry["center"]),
        dpi=float(entry["dpi"]),
        screen_w=int(entry["screen_w"]),
        screen_h=int(entry["screen_h"]),
        inv_view=True,
        view_cone_deg=float(entry["view_cone_deg"]),
        cell_pattern_mode=int(entry.get("cell_pattern_mode", 0)),
        subpixel_cells=tuple(tuple(float(x) for x in c) for c in entry.get("subpixel_cells", [])),
        serial=serial,
        hwid=serial,
    )
    layout = _layout_entry(entry["quilt"], calibration.aspect)
    device = entry.get("device_quilt")
    return DeviceModel(
        key=str(entry["key"]),
        name=str(entry["name"]),
        serial_prefixes=prefixes,
        hardware_version=str(entry["hardware_version"]),
        calibration=calibration,
        quilt=layout,
        notes=str(entry.get("notes", "")),
        device_quilt=_layout_entry(device, calibration.aspect) if device else None,
    )


def _layout_entry(q: dict, aspect: float) -> QuiltLayout:
    return QuiltLayout(
        int(q["cols"]),
        int(q["rows"]),
        int(q["width"]),
        int(q["height"]),
        quilt_aspect=aspect,
        partial=True,
    )


@lru_cache(maxsize=1)
def models() -> tuple[DeviceModel, ...]:
    """Every model of the catalogue, in the data file's order.

    Returns
    -------
    tuple of DeviceModel
    """
    text = resources.files("hol2lfd_qt").joinpath("data", DATA_FILE).read_text(encoding="utf-8")
    return tuple(_model_from_entry(e) for e in json.loads(text)["models"])


def model_keys() -> list[str]:
    """The ``key`` of every model (the values ``--device`` accepts).

    Returns
    -------
    list of str
    """
    return [m.key for m in models()]


def get_model(key: str) -> DeviceModel:
    """The model named ``key`` (case-insensitive; the display name works too).

    Parameters
    ----------
    key : str
        A model key (``portrait``) or display name (``Go``).

    Returns
    -------
    DeviceModel

    Raises
    ------
    ParameterError
        If no model has that key or name; the message lists the keys.
    """
    wanted = str(key).strip().lower()
    for m in models():
        if wanted in (m.key, m.name.lower()):
            return m
    raise ParameterError(
        f"unknown Looking Glass model {key!r}; expected one of {', '.join(model_keys())}",
        field="device",
    )


def model_for_serial(serial: str) -> DeviceModel | None:
    """The model whose serial prefix ``serial`` starts with (longest prefix wins), or
    ``None`` for an unknown serial.

    Parameters
    ----------
    serial : str
        A device serial or hwid (case and surrounding blanks ignored).

    Returns
    -------
    DeviceModel or None
    """
    serial = str(serial or "").strip().upper()
    if not serial:
        return None
    best: tuple[int, DeviceModel] | None = None
    for m in models():
        for prefix in m.serial_prefixes:
            if serial.startswith(prefix.upper()) and (best is None or len(prefix) > best[0]):
                best = (len(prefix), m)
    return best[1] if best else None


def recognise(calibration: Calibration | None, *hwids: str) -> DeviceModel | None:
    """The model of a connected device from its hwid(s) or calibration serial.

    Parameters
    ----------
    calibration : Calibration or None
        Its ``serial`` and ``hwid`` are tried after ``hwids``.
    *hwids : str
        Identifiers reported by a service (``hwid``).

    Returns
    -------
    DeviceModel or None
    """
    candidates = list(hwids)
    if calibration is not None:
        candidates += [calibration.hwid, calibration.serial]
    for ident in candidates:
        model = model_for_serial(ident)
        if model is not None:
            return model
    return None


#: What each visual.json field means (docs/looking_glass.md, "Calibration").
CALIBRATION_FIELDS = {
    "configVersion": "calibration format version",
    "serial": "unit serial (its prefix names the model)",
    "pitch": "lenticules per inch along the panel",
    "slope": "lenticule tilt (pixels of x per pixel of y)",
    "center": "phase of the lenticules at the panel origin",
    "fringe": "unused by the shader",
    "viewCone": "horizontal angle the views span, degrees",
    "invView": "1: view 0 on the right of the lens pattern",
    "verticalAngle": "vertical view angle, degrees",
    "DPI": "panel pixels per inch",
    "screenW": "panel width, pixels",
    "screenH": "panel height, pixels",
    "flipImageX": "1: the image (tilt and subpixel order) mirrored in x",
    "flipImageY": "1: the image mirrored in y",
    "flipSubp": "1: subpixel order reversed",
    "CellPatternMode": "subpixel cell pattern (0: plain RGB stripes, 1-4: cells)",
}


def calibration_rows(calibration: Calibration) -> list[tuple[str, str, str]]:
    """The calibration as readable table rows: visual.json field, value, meaning.

    Parameters
    ----------
    calibration : Calibration
        Any model's.

    Returns
    -------
    list of (str, str, str)
        One row per visual.json field; subpixel cells as one row each
        (``subpixelCells[i]``, ``R(x, y) G(x, y) B(x, y)`` offsets in pixels).
    """
    rows = []
    for key, value in calibration.to_visual_json().items():
        if key == "subpixelCells":
            for i, cell in enumerate(value):
                text = "  ".join(
                    f"{c}({cell[c + 'OffsetX']:+.3g}, {cell[c + 'OffsetY']:+.3g})" for c in "RGB"
                )
                rows.append((f"subpixelCells[{i}]", text, "subpixel offsets in the cell, px"))
            continue
        if isinstance(value, dict) and "value" in value:
            value = value["value"]
        shown = f"{value:g}" if isinstance(value, float) else str(value)
        rows.append((key, shown, CALIBRATION_FIELDS.get(key, "")))
    return rows


def calibration_lines(calibration: Calibration) -> list[str]:
    """The calibration as ``key: value`` lines (visual.json names, keys right-aligned).

    Parameters
    ----------
    calibration : Calibration

    Returns
    -------
    list of str
    """
    lines = []
    for key, value in calibration.to_visual_json().items():
        if isinstance(value, dict) and "value" in value:
            value = value["value"]
        lines.append(f"{key:>14}: {json.dumps(value) if isinstance(value, str) else value}")
    return lines


def stretch_warning(layout: QuiltLayout, calibration: Calibration | None) -> str | None:
    """A warning when a quilt was made for another panel shape than ``calibration``'s
    (the previous model's quilt): the display stretches its picture.

    Parameters
    ----------
    layout : QuiltLayout
        The quilt's layout (its ``aspect``: the width / height its views are shown at).
    calibration : Calibration or None
        The display's (None: nothing to compare with).

    Returns
    -------
    str or None
        The warning, or None when the aspects agree to 1 %.
    """
    if calibration is None or abs(layout.aspect - calibration.aspect) <= 0.01 * calibration.aspect:
        return None
    return (
        f"this quilt was made for aspect {layout.aspect:.4g} ({layout.cols} × "
        f"{layout.rows} views), the display's panel is {calibration.aspect:.4g}: its picture "
        "is stretched; make the quilt again for this display's model"
    )


@dataclass(frozen=True)
class QuiltChoice:
    """The quilt to render for, and where it came from.

    Attributes
    ----------
    layout : QuiltLayout
    source : {"device", "catalogue", "portrait"}
        The connected display's reported ``defaultQuilt``; the named model's catalogue
        quilt; the Portrait's (nothing connected, no model named).
    detail : str
        In words, for a page or a log line (``"reported by go over bridge"``).
    """

    layout: QuiltLayout
    source: str
    detail: str


def quilt_to_render(info=None, model: str | None = None) -> QuiltChoice:
    """The quilt a sweep (or the live mode) renders for.

    When a display is connected its reported ``defaultQuilt`` wins (a 16" Gen3 landscape
    reports 8 × 6 in 7680 × 4320, not the published 7 × 7 in 5999²); else the named
    model's catalogue quilt; else the Portrait's.

    Parameters
    ----------
    info : DisplayInfo, optional
        ``display.info()`` of a connected service or Bridge display (other transports, or
        a display reporting no quilt, count as none connected).
    model : str, optional
        Catalogue key (``--device``), for when none is connected.

    Returns
    -------
    QuiltChoice

    Raises
    ------
    ParameterError
        Unknown model key.
    """
    connected = info is not None and getattr(info, "transport", "") in ("service", "bridge")
    if connected and info.default_layout is not None and info.state == "ok":
        who = info.model or info.name or info.hwid or "the display"
        return QuiltChoice(
            info.default_layout, "device", f"reported by {who} over {info.transport}"
        )
    if model:
        m = get_model(model)
        return QuiltChoice(m.quilt, "catalogue", f"the catalogue's quilt for {m.name}")
    return QuiltChoice(QuiltLayout.portrait(), "portrait", "the Portrait's default quilt")
