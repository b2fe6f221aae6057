"""The session's recipe, part by part, as one evented dataclass (psygnal).

:class:`RecipeState` holds what the window's fields say a run is — the preset chosen, the
hologram file(s) (an EXR pair, or one .mat/.npy/BMP file with its variable and family) and config file, the config, the sweep, the colour and the display model — with
one typed signal per field (``state.events.sweep.connect(cb)``: ``cb(new, old)``), emitted
only when the value changes. :meth:`RecipeState.recipe` makes of it the
:class:`~hol2lfd_qt.app.recipe.Recipe` the CLI and batch run (the same rules: a preset's
recipe with the fields' files, config, sweep, colour and model; else a recipe of the loaded
hologram). Qt-free.
"""

from __future__ import annotations

import operator
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from psygnal import evented

from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.errors import ParameterError

if TYPE_CHECKING:
    from hol2lfd_qt.app.presets import Preset
    from hol2lfd_qt.app.views import SweepParams
    from hol2lfd_qt.io.nrsh_config import NRSHConfig


def plain_name(name: str) -> str:
    """``name`` usable as a file-name stem (anything but letters, digits, ``._-`` → ``_``)."""
    out = re.sub(r"[^\w.-]+", "_", name).strip("._") or "hologram"
    return out[:120]


@evented(equality_operators={"preset": operator.is_, "config": operator.is_})
@dataclass(eq=False)
class RecipeState:
    """The parts of the session's recipe (see the module docstring)."""

    preset: Preset | None = None
    real: Path | None = None
    imag: Path | None = None
    config_path: Path | None = None
    variable: str = ""
    family: str = ""
    config: NRSHConfig | None = None
    sweep: SweepParams | None = None
    colour: str = "rgb"
    device: str | None = None

    def _files(self) -> dict:
        """The Recipe fields of the inputs: ``real``/``imag`` of an EXR pair, or
        ``hologram`` (+ ``variable``/``family`` when chosen) of one hologram file."""
        if self.real is None or self.imag is not None:
            return {"real": self.real, "imag": self.imag}
        out = {"hologram": self.real, "real": None, "imag": None}
        out.update({k: v for k in ("variable", "family") if (v := getattr(self, k))})
        return out

    def recipe(self, hologram_name: str | None = None) -> Recipe:
        """The Recipe of these parts. With a display model its ``device`` is that model
        (the quilt is the model's layout). Raises ParameterError before a hologram is
        loaded (no config or sweep yet)."""
        if self.sweep is None or self.config is None:
            raise ParameterError("load a hologram first (Input page)", field="hologram")
        files = self._files()
        if self.preset is not None:
            device = self.device or self.preset.device
            quilt = self.preset.quilt
            if self.device is not None:  # the model's quilt, not the preset's size
                quilt = replace(quilt, width=None, height=None)
            return replace(
                self.preset,
                sweep=self.sweep,
                config=self.config,
                colour=self.colour,
                device=device,
                quilt=quilt,
                **files,
            )
        name = plain_name(hologram_name or "hologram")
        return Recipe(
            name=name,
            config=self.config,
            sweep=self.sweep,
            colour=self.colour,
            hologram_name=name,
            source="gui",
            device=self.device,
            **files,
        )
