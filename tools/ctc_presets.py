"""Generate presets/<name>.toml and configs/ctc/<family>/<cfg>.txt for the JPEG Pleno CTC holograms
that read their own .mat file (from data/ctc; the b<>com EXR-pair presets are kept).

    PYTHONPATH=src .venv/bin/python tools/ctc_presets.py
"""

import math
import re
import sys
import tomllib
from pathlib import Path

import tomli_w

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
from hol2lfd_qt.ctc.holograms import data_dir, list_holograms, load_hologram
from hol2lfd_qt.io.nrsh_config import save_config
from hol2lfd_qt.optics.kernels import aperture as ap

ROOT = Path(__file__).resolve().parents[1]
VARIABLE = {
    "lowiczanka_doll": "dh",
    "warsaw_mermaid": "dh",
    "astronaut": "u1",
    "horse": "u1",
    "dice8k4k": "data",
    "piano8k4k": "data",
    "biplane16k_etro": "CGH.Hol",
}
#: The b<>com EXR-pair presets (and the demo): kept as they are.
EXISTING = {
    p.stem
    for p in (ROOT / "presets").glob("*.toml")
    if "real" in tomllib.loads(p.read_text())["dataset"] or p.stem == "demo"
}


def fits(shape, pitch, z, hr, psi):
    for a in (-hr, 0.0, hr):
        w = ap.aperture_window(
            shape, pitch, distance_m=z, h_angle_deg=a, v_angle_deg=0.0, aperture_deg=psi
        )
        if w is None or not w.valid:
            return False
    return True


def sweep_for(h, width, height):
    cfg = h.config
    p = max(cfg.pixel_pitch)
    lam = min(cfg.wlen)
    tmax = math.degrees(math.asin(min(lam / (2 * p), 1.0)))
    dists = sorted(h.objective.rec_dists_m)
    z = dists[len(dists) // 2]
    if z == 0:
        z = max(dists)
    shape = (height, width) if isinstance(width, int) else (4096, 4096)
    H, W = shape
    psi = min(tmax / 6, 0.3 * math.degrees(math.atan(H * p / 2 / abs(z))))
    psi = max(0.01, math.floor(psi * 100) / 100)
    hr = min(0.6 * tmax, 0.85 * math.degrees(math.atan(W * p / 2 / abs(z))) - psi, 20.0)
    hr = math.floor(hr * 100) / 100
    while hr > 0 and not fits(shape, cfg.pixel_pitch, z, hr, psi):
        hr = round(hr - 0.01, 2)
    assert hr > 0 and fits(shape, cfg.pixel_pitch, z, hr, psi), h.name
    assert hr + psi <= tmax
    view = "perspective"
    return {
        "distance_m": z,
        "h_range_deg": [-hr, hr],
        "v_range_deg": [0.0, 0.0],
        "cols": 8,
        "rows": 6,
        "aperture_deg": psi,
        "view": view,
        "engine": "auto",
    }, tmax


def cfg_path(h):
    return ROOT / "configs" / h.config_file if hasattr(h, "config_file") else None


for name in list_holograms():
    h = load_hologram(name)
    raw = tomllib.loads((data_dir() / f"{name}.toml").read_text())
    res = raw.get("resolution")
    height, width = res if res else ("unknown", "unknown")
    if name in EXISTING:
        continue
    cfile = raw["config"]["file"]
    cp = ROOT / "configs" / "ctc" / cfile
    cp.parent.mkdir(parents=True, exist_ok=True)
    save_config(
        h.config,
        cp,
        header=f"{h.title}: NRSH cfg values of {cfile} (JPEG Pleno CTC, docs/ctc.md; data/ctc/{name}.toml)",
    )
    txt = cp.read_text()
    txt = re.sub(
        r"(?m)^offaxisfilter\s*:\s*(\w+)\s*$",
        r"# offaxisfilter : \1   (NRSH 13 uses it for binary holograms only; kept as a comment)",
        txt,
    )
    cp.write_text(txt)
    sw, tmax = sweep_for(h, width, height)
    unknown = ["dataset.sha256_file", "dataset.bytes_file"]
    if name not in VARIABLE:
        unknown.insert(0, "dataset.variable")
    if not res:
        unknown += ["dataset.width", "dataset.height"]
    ds = {"name": name, "url": raw["data"]["url"], "file": h.mat_file}
    if name in VARIABLE:
        ds["variable"] = VARIABLE[name]
    ds.update(
        {
            "family": h.family,
            "width": width,
            "height": height,
            "channels": 3 if name == "piano16kr" else len(h.config.wlen),
            "sha256_file": "unknown",
            "licence": "the licence terms published with the JPEG Pleno database",
            "unknown": unknown,
            **(
                {"test_distances_m": list(h.objective.rec_dists_m)}
                if min(h.objective.rec_dists_m) >= 0
                else {}
            ),
            "parameters_source": f"JPEG Pleno CTC (holoread_PL.m and the NRSH cfg {cfile}; docs/ctc.md, data/ctc/{name}.toml); sweep: diffraction half-angle asin(lambda_min/2p) = {tmax:.2f} deg, views over up to 0.6 of it and an aperture of up to 1/6 of it, both within the hologram at the middle objective distance (NRSH window rule)",
            "notes": h.notes or "",
        }
    )
    if not ds["notes"]:
        del ds["notes"]
    mwl = ", ".join(f"{w * 1e9:g}" for w in h.config.wlen)
    size = f"{height}x{width}" if res else "size not stated"
    doc = {
        "format": 1,
        "name": name,
        "version": 1,
        "description": f"{h.title} ({h.family}), {size}, {h.config.pixel_pitch[0] * 1e6:g} um, {mwl} nm, {h.config.method}: {sw['view']} views {sw['h_range_deg'][1]:g} deg either side, {sw['aperture_deg']:g} deg aperture, z = {sw['distance_m']:g} m",
        "colour": "rgb",
        "dataset": ds,
        "config": {"file": f"../configs/ctc/{cfile}"},
        "sweep": sw,
        "quilt": {"width": 3360, "height": 3360, "fit": "letterbox", "format": "png"},
        "output": {"name": name, "views": True, "npy": False},
    }
    head = f"# JPEG Pleno holography CTC: {h.title}, read from its own file {h.mat_file} ({h.family}).\n# Generated from data/ctc/{name}.toml (values of the CTC scripts and NRSH cfg files, docs/ctc.md).\n"
    (ROOT / "presets" / f"{name}.toml").write_text(head + tomli_w.dumps(doc))
    print(name, h.family, sw["view"], sw["h_range_deg"], sw["aperture_deg"], sw["distance_m"])
