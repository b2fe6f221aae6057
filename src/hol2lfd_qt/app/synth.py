"""Synthetic holograms as the routes ask for them: the demo hologram (its files, config
and scaled geometry), point clouds and layered scenes (:mod:`hol2lfd_qt.synth`).

``hol2lfd synth``/``demo``, the GUI's demo button and the CTC example come here.
"""

from __future__ import annotations

from hol2lfd_qt.synth import (
    Layer,
    PointSource,
    demo_layers,
    layered_hologram,
    point_cloud_hologram,
    scaled_distance,
)
from hol2lfd_qt.synth.demo import (
    demo_config,
    demo_files,
    demo_geometry,
    demo_hologram,
    demo_name,
    make_demo_hologram,
)

__all__ = [
    "Layer",
    "PointSource",
    "demo_config",
    "demo_files",
    "demo_geometry",
    "demo_hologram",
    "demo_layers",
    "demo_name",
    "layered_hologram",
    "make_demo_hologram",
    "point_cloud_hologram",
    "scaled_distance",
]
