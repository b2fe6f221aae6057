"""Loading: a recipe's hologram, read with its config's sampling -- the one place an NRSH
config's pitch and wavelengths go into a :class:`~hol2lfd_qt.hologram.Hologram`, which
carries them from then on -- and the (hologram, config) a single colour sees.
"""

from __future__ import annotations

from pathlib import Path

from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.app.sources import load_recipe_source
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.exr import read_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig

#: The channel each single colour picks of an RGB hologram.
CHANNELS = {"R": 0, "G": 1, "B": 2}


def select_colour(hologram: Hologram, config: NRSHConfig, colour: str):
    """The (hologram, config) a sweep sees for ``colour``.

    Parameters
    ----------
    hologram : Hologram
        (H, W, C) field.
    config : NRSHConfig
    colour : str
        ``rgb`` keeps every channel; ``R``/``G``/``B`` keep that one channel of an RGB
        hologram (with its wavelength and reference normalisation), shown grey.

    Returns
    -------
    (Hologram, NRSHConfig)
    """
    c = CHANNELS.get(colour)
    if c is None or hologram.channels != 3:
        return hologram, config
    holo = hologram.with_field(
        hologram.field[:, :, c : c + 1], wavelengths=(hologram.wavelengths[c],)
    )
    changes = {"wlen": (config.wlen[c],)}
    if config.reffronorm is not None and len(config.reffronorm) == 3:
        changes["reffronorm"] = (config.reffronorm[c],)
    return holo, config.with_overrides(**changes)


def load_hologram(recipe: Recipe, data_dir: str | Path | None = None) -> Hologram:
    """Read the recipe's EXR pair, or its one hologram file (app.sources: .mat, .npy/.npz,
    BMP families; kind and family as the file has them), with its config's pitch and
    wavelengths.

    Parameters
    ----------
    recipe : Recipe
    data_dir : path, optional
        Folder of the dataset's files (see :meth:`Recipe.hologram_files`).

    Returns
    -------
    Hologram
        Named ``recipe.hologram_name``.

    Raises
    ------
    HologramFileError
        A file is missing, unreadable or the pair is inconsistent.
    """
    files = recipe.hologram_files(data_dir)
    if len(files) == 1:  # one hologram file: .mat, .npy/.npz, BMP families
        return load_recipe_source(recipe, data_dir)
    real, imag = files
    holo = read_hologram(real, imag, recipe.config, name=recipe.hologram_name)
    return holo if not recipe.family else holo.with_field(holo.field, family=recipe.family)


def read_hologram(
    real: str | Path, imag: str | Path, config: NRSHConfig | None = None, *, name=None
) -> Hologram:
    """An EXR pair read with ``config``'s pitch and wavelengths (BCOM's without one): the
    one place a config's sampling goes into a Hologram, which carries it from then on.

    Parameters
    ----------
    real, imag : path
    config : NRSHConfig, optional
    name : str, optional
        The hologram's name (default: from the file names).

    Returns
    -------
    Hologram

    Raises
    ------
    HologramFileError
    """
    kw = {} if config is None else {"pitch": config.pixel_pitch, "wavelengths": config.wlen}
    return read_pair(real, imag, name=name, **kw)


def load_pair(
    real: str | Path, imag: str | Path, config: NRSHConfig | None = None, *, name=None
) -> tuple[Hologram, NRSHConfig]:
    """``(hologram, config)`` of an EXR pair: :func:`read_hologram`; without ``config``,
    NRSH's defaults around the hologram's own sampling (the one place a config is made
    from a hologram's, so nothing keeps the two in step by hand).

    Parameters
    ----------
    real, imag : path
    config : NRSHConfig, optional
    name : str, optional
        The hologram's name.

    Returns
    -------
    (Hologram, NRSHConfig)
    """
    holo = read_hologram(real, imag, config, name=name)
    if config is None:
        config = NRSHConfig(wlen=holo.wavelengths, pixel_pitch=holo.pitch, name=holo.name)
    return holo, config
