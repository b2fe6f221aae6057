"""Hologram families of the JPEG Pleno database: NRSH's dataset tags and the loader rules
that give them (docs/user_guide.md, "Hologram files and families").

========================  ===================================  ============================
family tag                file                                 variable
========================  ===================================  ============================
``bcom8``                 ``*ampli*.bmp`` + ``*phase*.bmp``    (X = a/255 exp(i 2 pi p/255))
``bcom32``                ``*real*.exr`` + ``*imag*.exr``;     ``data`` (Dice8K4K...)
                          .mat
``bcom32_bin``            .mat                                 ``Hbin`` (logical)
``interfere``             .mat                                 ``Hol``, ``CGH.Hol``, ``H``
``interfere4``            .mat                                 ``cghF`` (CGH), ``dh`` (optical)
``emergimg``              .mat                                 ``u1``
``wut_disp``              one mono .bmp or ``_R/_G/_B`` .bmp   (raw 0..255, real)
``wut_disp_on_axis``      .mat                                 ``dh`` (real-valued)
``*_bin``                 .mat                                 ``Hbin`` beside a family's hint
========================  ===================================  ============================

A ``dh`` array is an Interfere IV optical hologram when complex, a WUT on-axis (camera
intensity) one when real, and WUT too when the file name says Warsaw or WUT.
"""

from __future__ import annotations

from hol2lfd_qt.errors import ParameterError

#: Every NRSH dataset tag this package knows, '' = not given.
FAMILIES = (
    "bcom8",
    "bcom32",
    "bcom32_bin",
    "interfere",
    "interfere_bin",
    "interfere4",
    "interfere4_bin",
    "emergimg",
    "emergimg_bin",
    "wut_disp",
    "wut_disp_on_axis",
    "wut_disp_on_axis_bin",
)

#: Families ``hol2lfd synth --family`` writes (synth.families).
SYNTH_FAMILIES = ("bcom", "interfere", "emergimg", "wut", "binary")

#: Variable names looked for, in this order, when none is given (``Hbin`` first: a file
#: "with Hbin" is the binary hologram of its family; docs/user_guide.md).
VARIABLES = ("Hbin", "data", "Hol", "CGH.Hol", "H", "cghF", "dh", "u1")

#: Pitch and wavelength variables a file may carry (first found wins).
PITCH_VARIABLES = ("CGH.setup.pp", "setup.pp", "pp", "pitch", "pixel_pitch")
WAVELENGTH_VARIABLES = ("CGH.setup.wlen", "setup.wlen", "wlen", "lambda", "wavelength")


def check_family(tag: str, *, field: str = "--family") -> str:
    """``tag`` if it is a known family ('' allowed).

    Parameters
    ----------
    tag : str
    field : str
        The option or field named in the error.

    Returns
    -------
    str

    Raises
    ------
    ParameterError
        An unknown tag, with the known ones.
    """
    if tag in ("", *FAMILIES):
        return tag
    raise ParameterError(
        f"unknown family {tag!r}; expected one of {', '.join(FAMILIES)}", field=field
    )


def _is_wut_name(name: str) -> bool:
    low = name.lower()
    return "warsaw" in low or "wut" in low


def mat_family(variable: str, kind: str, names: set[str], file_name: str) -> str:
    """The family tag of a .mat hologram from the variable read, its kind, the file's other
    variables and the file name (the loader rules above).

    Parameters
    ----------
    variable : str
        The array read (dotted for struct fields).
    kind : str
        ``complex``, ``real``, ``binary`` or ``numeric``.
    names : set of str
        All array names of the file.
    file_name : str
        The file's name.

    Returns
    -------
    str
        The tag, '' when no rule applies.
    """
    base = variable.split(".")[-1]
    if base == "Hbin":
        others = names - {variable}
        if {"u1"} & others or "pitch" in others:
            return "emergimg_bin"
        if {"cghF", "dh"} & others:
            return "wut_disp_on_axis_bin" if _is_wut_name(file_name) else "interfere4_bin"
        if any(n.startswith("CGH.") for n in others) or {"Hol", "H"} & others:
            return "interfere_bin"
        if _is_wut_name(file_name):
            return "wut_disp_on_axis_bin"
        return "bcom32_bin"
    if base == "dh":
        if _is_wut_name(file_name) or kind == "real":
            return "wut_disp_on_axis"
        return "interfere4"
    if base == "data":
        return "wut_disp_on_axis" if _is_wut_name(file_name) else "bcom32"
    return {"Hol": "interfere", "H": "interfere", "cghF": "interfere4", "u1": "emergimg"}.get(
        base, ""
    )


def default_variable(names: list[str]) -> str | None:
    """The first of :data:`VARIABLES` among ``names``, or None.

    Parameters
    ----------
    names : list of str
        The arrays of a file.

    Returns
    -------
    str or None
    """
    have = set(names)
    return next((v for v in VARIABLES if v in have), None)
