"""The input flags every hologram command takes, and the recipe they describe.

``--real/--imag --config`` (an EXR pair with its NRSH config), ``--hologram FILE
[--variable NAME] [--family TAG] --config`` (one hologram file: .mat v5-v7.3, .npy/.npz,
the BMP families; app.sources) or ``--preset NAME|FILE`` (with ``--data-dir``); ``focus``
and ``info`` also take the pair as two positional paths, the old spelling (one positional
path is a ``--hologram``). :func:`recipe_from_args` builds the one
:class:`~hol2lfd_qt.app.recipe.Recipe` through the one recipe parser; every flag is checked
by its field of the parameter table (:mod:`hol2lfd_qt.app.fields`) before, so an error
names the flag and no error text is parsed back.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from hol2lfd_qt.app.devices import device_model
from hol2lfd_qt.app.fields import FIELDS, add_flag, flag_values
from hol2lfd_qt.app.parse import recipe_from_dict
from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.app.views import AngleAperture, PixelAperture
from hol2lfd_qt.errors import ParameterError, PresetError


def parse_aperture(text: str, *, pixel: bool = True):
    """``--aperture``: ``6`` (ψ in degrees: :class:`AngleAperture`) or NRSH's pixel mode
    ``2048x2048`` (rows x cols: :class:`PixelAperture`), checked by the table's fields.

    >>> parse_aperture("6"), parse_aperture("[8x16]")
    (AngleAperture(deg=6.0), PixelAperture(rows=8, cols=16))

    Raises
    ------
    ParameterError
        ``--aperture: …`` (one line), also for a pixel aperture where ``pixel`` is False.
    """
    t = str(text).strip().lower().strip("[]")
    try:
        if "x" in t:
            a, b = (int(s) for s in t.split("x"))
            aperture = PixelAperture(a, b)
        else:
            aperture = AngleAperture(float(t))
    except ValueError:
        raise ParameterError(
            f"expected DEG or RxC samples, got {text!r:.60}", field="--aperture"
        ) from None
    except ParameterError as err:
        raise ParameterError(
            f"expected {FIELDS['aperture_deg'].expected()} or RxC samples, got {text!r:.60}",
            field="--aperture",
        ) from err
    if isinstance(aperture, PixelAperture) and not pixel:
        raise ParameterError(
            "pixel-mode apertures are for single views (render); the sweep "
            "takes an angle in degrees",
            field="--aperture",
        )
    return aperture


def add_input_flags(p: argparse.ArgumentParser, *, positional: bool = False) -> None:
    """``--real --imag --config --preset --data-dir`` (and, with ``positional``, the old
    ``REAL IMAG`` positional spelling)."""
    g = p.add_argument_group("input (an EXR pair with its NRSH config, or a preset)")
    if positional:
        g.add_argument(
            "pair",
            nargs="*",
            type=Path,
            metavar="REAL IMAG",
            help="the EXR pair as two paths (old spelling of --real REAL --imag IMAG)",
        )
    g.add_argument("--real", type=Path, help="real-part EXR")
    g.add_argument("--imag", type=Path, help="imaginary-part EXR")
    add_source_flags(g)
    g.add_argument("--config", type=Path, help="NRSH config (.txt)")
    g.add_argument("--preset", help="preset name or .toml file (flags override its values)")
    g.add_argument("--data-dir", type=Path, help="folder holding the preset's EXR pair")


def add_source_flags(p, *, hologram: bool = True) -> None:
    """The hologram-file options (app.sources): ``--hologram FILE`` (when ``hologram``),
    ``--variable NAME``, ``--family TAG``.

    Parameters
    ----------
    p : argparse.ArgumentParser or argument group
    hologram : bool
        Also ``--hologram``.
    """
    if hologram:
        p.add_argument(
            "--hologram",
            type=Path,
            metavar="FILE",
            help="one hologram file: .mat (v5-v7.3), .npy/.npz, BMP (b<>com ampli/phase, WUT "
            "_R/_G/_B), or either EXR of a pair (instead of --real/--imag)",
        )
    p.add_argument(
        "--variable",
        metavar="NAME",
        help="the array of a .mat/.npz file (e.g. CGH.Hol; default: the families' names "
        "Hbin, data, Hol, CGH.Hol, H, cghF, dh, u1)",
    )
    p.add_argument(
        "--family",
        metavar="TAG",
        help="NRSH dataset tag (bcom8, bcom32, bcom32_bin, interfere, interfere4, emergimg, "
        "wut_disp, wut_disp_on_axis, ... with _bin); default from the file",
    )


def add_aperture_flag(p, *, pixel: bool, default_text: str) -> None:
    """``--aperture DEG`` (and, with ``pixel``, ``RxC`` for NRSH's pixel mode)."""
    extra = "or RxC samples (NRSH's pixel mode, placed by --h-pos/--v-pos); " if pixel else ""
    add_flag(
        p,
        "aperture_deg",
        type=str,  # read by parse_aperture: one-line errors naming the flag
        metavar="DEG|RxC" if pixel else "DEG",
        dest="aperture",
        help_extra=extra + f"default: {default_text}",
    )


def pair_of(args) -> None:
    """Fold the positional ``REAL IMAG`` into ``args.real``/``args.imag``."""
    pair = getattr(args, "pair", None) or []
    if not pair:
        return
    if len(pair) == 1 and hasattr(args, "hologram"):  # one file: a --hologram
        if args.real or args.imag or args.hologram:
            raise ParameterError(
                "give the hologram either as FILE or as --hologram/--real/--imag", field="pair"
            )
        args.hologram = pair[0]
        return
    if len(pair) != 2:
        raise ParameterError(f"expected two paths REAL IMAG, got {len(pair)}", field="pair")
    if args.real or args.imag:
        raise ParameterError("give the pair either as REAL IMAG or as --real/--imag", field="pair")
    args.real, args.imag = pair


def input_table(args) -> dict:
    """The recipe table of the input flags (a preset, or an EXR pair with its config)."""
    pair_of(args)
    table: dict = {}
    hologram = getattr(args, "hologram", None)
    if hologram is not None and (args.real or args.imag):
        raise ParameterError(
            "give either --hologram or --real/--imag, not both", field="--hologram"
        )
    for key in ("variable", "family"):
        if getattr(args, key, None) is not None:
            table[key] = getattr(args, key)
    if hologram is not None:
        table["hologram"] = str(hologram)
    if getattr(args, "preset", None):
        if args.real or args.imag:
            raise ParameterError(
                "give either --preset or --real/--imag, not both", field="--preset"
            )
        try:
            load_preset(args.preset)  # its own error, named after the flag
        except PresetError as err:
            raise ParameterError(str(err), field="--preset") from err
        table["preset"] = str(args.preset)
    elif hologram is not None:
        if args.config is None:
            raise ParameterError("missing --config (or give --preset)", field="--config")
    else:
        missing = [f"--{n}" for n in ("real", "imag", "config") if getattr(args, n) is None]
        if missing:
            raise ParameterError(
                f"missing {', '.join(missing)} (or give --preset)", field=missing[0]
            )
        table["real"], table["imag"] = str(args.real), str(args.imag)
    if args.config:
        table["config"] = {"file": str(args.config)}
    return table


def recipe_from_args(args, sweep: dict, *, device: str | None = None):
    """The :class:`~hol2lfd_qt.app.recipe.Recipe` of the input flags and the ``sweep``
    table (already checked by the fields, :func:`sweep_flags`).

    Raises
    ------
    ParameterError
        Naming the flag: no input, a bad preset, a missing ``--distance``, an unknown
        ``--device``.
    """
    table = input_table(args)
    if "preset" not in table and "distance_m" not in sweep:
        raise ParameterError("missing (or give --preset)", field="--distance")
    table["sweep"] = sweep
    if device:
        device_model(device, field="--device", error=ParameterError)
        table["device"] = device
    recipe = recipe_from_dict(table, base_dir=Path.cwd(), data_dir=args.data_dir)
    if "real" in table or ("hologram" in table and "preset" not in table):
        # explicit files: the hologram is named after its config
        recipe = recipe.replace(hologram_name=recipe.config.name)
    out = recipe.output
    if getattr(args, "npy", False):
        out = replace(out, npy=True)
    if getattr(args, "png_compression", None):
        out = replace(out, png_compression=args.png_compression)
    return recipe.replace(output=out) if out != recipe.output else recipe


def sweep_flags(args, names) -> dict:
    """The sweep table of the flags of fields ``names`` that were given (each checked)."""
    return flag_values(args, [FIELDS[n] for n in names])


def aperture_flag(args, *, pixel: bool):
    """``--aperture`` as a tagged aperture (None when not given); ``args.aperture`` is
    replaced by it."""
    if getattr(args, "aperture", None) is not None and isinstance(args.aperture, str):
        args.aperture = parse_aperture(args.aperture, pixel=pixel)
    return args.aperture


def angle_aperture_value(args, *, pixel: bool = False) -> dict:
    """``{"aperture_deg": ψ}`` when ``--aperture`` was an angle, else ``{}``."""
    a = aperture_flag(args, pixel=pixel)
    return {"aperture_deg": a.deg} if isinstance(a, AngleAperture) else {}
