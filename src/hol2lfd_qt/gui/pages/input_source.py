"""The Input page's hologram sources: every file the application layer opens (an EXR
pair, one .mat v5–v7.3, .npy/.npz or BMP family file, a WUT R/G/B set), the dataset card
rows of a source's header (:meth:`HologramSource.describe`), and the variable and family
choosers, the recent list. Qt widgets only; the opening is ``app.sources``'."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt

from hol2lfd_qt.app.sources import FAMILIES
from hol2lfd_qt.gui.models import dataset_card
from hol2lfd_qt.gui.widgets import ComboBox

HOLOGRAM_FILTER = (
    "Hologram files (*.exr *.mat *.npy *.npz *.bmp);;OpenEXR pair (*.exr);;"
    "MATLAB (*.mat);;NumPy (*.npy *.npz);;BMP (*.bmp);;All files (*)"
)
#: the family / variable choosers' first entry: what the file and its loader rules say
FROM_FILE = "(from the file)"


def partner(path: str) -> str | None:
    """The other part of an EXR pair named like ``path`` (``…_real.exr`` ↔ ``…_imag.exr``,
    ``_re``/``_im``) when that file exists, else None."""
    p = Path(path)
    for a, b in (("_real", "_imag"), ("_imag", "_real"), ("_re", "_im"), ("_im", "_re")):
        if p.stem.lower().endswith(a):
            other = p.with_name(p.stem[: -len(a)] + (b.upper() if p.stem.endswith(a.upper())
                                                         else b) + p.suffix)  # fmt: skip
            return str(other) if other.is_file() else None
    return None


def config_beside(real: str) -> str | None:
    """The NRSH config written beside an EXR pair (``<name>.txt`` for ``<name>_real.exr``,
    as ``hol2lfd synth`` writes it), when it exists."""
    p = Path(real)
    stem = p.stem
    for tail in ("_real", "_re"):
        if stem.lower().endswith(tail):
            stem = stem[: -len(tail)]
            break
    cfg = p.with_name(stem + ".txt")
    return str(cfg) if cfg.is_file() else None


def split_pair(paths: list[str]) -> tuple[str | None, str | None]:
    """Tell the real and the imaginary file apart by name (``_real``/``_imag``, ``re``/``im``)."""
    real = imag = None
    for p in paths:
        stem = Path(p).stem.lower()
        if stem.endswith(("_imag", "_im", "imag")) or "imag" in stem:
            imag = p
        elif stem.endswith(("_real", "_re", "real")) or "real" in stem:
            real = p
    if real is None and imag is None and len(paths) == 2:
        real, imag = sorted(paths)
    return real, imag


def single_file(real: str, imag: str) -> bool:
    """One hologram file named (not the first half of an EXR pair)."""
    return bool(real) and not imag and Path(real).suffix.lower() != ".exr"


def source_rows(card: dict, zero_pad: bool = True) -> list[tuple[str, str]]:
    """The dataset card rows of a source's header (family, format, variable, samples,
    size and the file's own sampling)."""
    pitch = card["pitch_m"]
    if pitch:
        pitch = (pitch[0], pitch[-1]) if len(pitch) <= 2 else tuple(pitch[:2])
    rows = dataset_card(
        name=card["name"],
        width=card["width"],
        height=card["height"],
        channels=card["channels"],
        pitch_m=pitch or None,
        wavelengths_m=card["wavelengths_m"] or None,
        zero_pad=zero_pad,
        source="\n".join(card["files"]) + "\n(header only, not loaded yet: Load hologram)",
    )
    fmt = f"{card['format']}, {card['kind']} samples"
    if not pitch or not card["wavelengths_m"]:
        fmt += "; sampling from the config (the file has none)"
    rows[1:1] = [
        ("Family", card["family"] or "not known (choose one below)"),
        ("Format", fmt),
        ("Variable", card["variable"] or "—"),
    ]
    return rows


def chooser(name: str, tip: str) -> ComboBox:
    box = ComboBox()
    box.setObjectName(name)
    box.setToolTip(tip)
    box.addItem(FROM_FILE, "")
    return box


def fill_variables(box: ComboBox, card: dict | None) -> None:
    """The file's arrays in the variable chooser (enabled when there are several)."""
    current = box.currentData() or ""
    names = list(card["variables"]) if card else []
    box.blockSignals(True)
    box.clear()
    box.addItem(FROM_FILE if not card else f"{card['variable'] or '—'} (the family's)", "")
    for v in names:
        box.addItem(v, v)
    i = box.findData(current)
    box.setCurrentIndex(max(i, 0))
    box.blockSignals(False)
    box.setEnabled(len(names) > 1)


def fill_families(box: ComboBox) -> None:
    for tag in FAMILIES:
        box.addItem(tag, tag)


def fill_recent(box: ComboBox, items: list[dict]) -> None:
    """The recent inputs in the Recent chooser (newest first; each entry's data is its
    settings dict), a single file's chosen variable and family shown on its entry."""
    box.clear()
    box.addItem("(recent files)" if items else "(none yet)", None)
    for d in items:
        real = Path(d["real"])
        both = f"{real.name}  +  {Path(d['imag']).name}" if d["imag"] else real.name
        # what was chosen beyond the file's own
        chosen = ", ".join(f"{k} {d[k]}" for k in ("variable", "family") if d.get(k))
        box.addItem(f"{both}{f' [{chosen}]' if chosen else ''}  ({real.parent})", d)
        tip = f"{d['real']}\n{d['imag']}" + (f"\n{chosen}" if chosen else "")
        box.setItemData(box.count() - 1, tip, Qt.ItemDataRole.ToolTipRole)
