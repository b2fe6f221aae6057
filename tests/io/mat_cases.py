"""The MATLAB layouts of the JPEG Pleno database the source tests share: one case per
layout (writer, file name, variables, expected variable, family), the values they hold,
and the v7.3 writer (hdf5storage, MATLAB-compatible: an independent writer)."""

from __future__ import annotations

import hdf5storage
import numpy as np


def cfield(shape, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=shape) + 1j * rng.normal(size=shape)


def save73(path, data):
    hdf5storage.savemat(str(path), data, format="7.3", matlab_compatible=True)


# one case per database layout: (writer, file name, variables, expected variable, family)
MAT_CASES = [
    ("73", "Dice8K4K.mat", {"data": "c3"}, "data", "bcom32"),
    ("73", "DeepDices2K_bin.mat", {"Hbin": "b"}, "Hbin", "bcom32_bin"),
    ("73", "CGH_Biplane16k_rgb.mat", {"CGH": "cgh"}, "CGH.Hol", "interfere"),
    ("5", "HolD8K_earth32.mat", {"Hol": "c1"}, "Hol", "interfere"),
    ("5", "BallColor.mat", {"H": "c3"}, "H", "interfere"),
    ("73", "interfere_bin.mat", {"Hbin": "b", "CGH": "cgh"}, "Hbin", "interfere_bin"),
    ("73", "DeepChess.mat", {"cghF": "c1", "pp": 3.45e-6, "wlen": 532e-9}, "cghF", "interfere4"),
    ("5", "opt_Sphere.mat", {"dh": "c1"}, "dh", "interfere4"),
    ("73", "cgh_ball_bin.mat", {"Hbin": "b", "cghF": "c1"}, "Hbin", "interfere4_bin"),
    (
        "73",
        "Astronaut_Hol_v2.mat",
        {"u1": "c1", "pitch": 2.2e-6, "lambda": 632.8e-9},
        "u1",
        "emergimg",
    ),
    ("5", "horse_bin.mat", {"Hbin": "b", "u1": "c1"}, "Hbin", "emergimg_bin"),
    ("73", "opt_Warsaw_Lowiczanka_Doll.mat", {"dh": "r3"}, "dh", "wut_disp_on_axis"),
    ("5", "opt_Warsaw_Mermaid.mat", {"dh": "r1"}, "dh", "wut_disp_on_axis"),
    ("73", "opt_Warsaw_Mermaid_bin.mat", {"Hbin": "b"}, "Hbin", "wut_disp_on_axis_bin"),
]


def mat_value(spec, shape=(6, 8)):
    if not isinstance(spec, str):
        return np.array(spec)
    if spec == "cgh":
        return {"Hol": cfield((*shape, 3)), "setup": {"pp": np.array([1e-6, 1e-6]),
                "wlen": np.array([633e-9, 532e-9, 460e-9])}}  # fmt: skip
    if spec == "b":
        return cfield(shape, 5).real > 0
    nch = int(spec[1])
    arr = cfield((*shape, nch) if nch > 1 else shape, seed=nch)
    return arr.real * 100 if spec[0] == "r" else arr
