"""Shared inputs of the command tests: the 128² two-point EXR pair and its config."""

from __future__ import annotations

import pytest
from tests.points_preset import PITCH, N, Z, write_point_pair


@pytest.fixture
def pair(tmp_path):
    """``(real, imag, config)`` paths of the points pair (tests/points_preset.py)."""
    write_point_pair(tmp_path, tmp_path, (0.8, 1.25))
    return tmp_path / "pts_real.exr", tmp_path / "pts_imag.exr", tmp_path / "pts_000.txt"


@pytest.fixture
def pair_args(pair):
    """The pair as ``--real --imag --config`` flags."""
    real, imag, cfg = pair
    return ["--real", str(real), "--imag", str(imag), "--config", str(cfg)]


__all__ = ["N", "PITCH", "Z"]
