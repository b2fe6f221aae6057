"""GUI test fixtures: settings in a temporary INI, small synthetic EXR pairs, presets."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

pytest.importorskip("pytestqt")


@pytest.fixture(autouse=True)
def isolated_settings(tmp_path, monkeypatch):
    """Every test gets its own settings file and presets folder (never the user's)."""
    ini = tmp_path / "settings" / "hol2lfd.ini"
    monkeypatch.setenv("HOL2LFD_SETTINGS_FILE", str(ini))
    presets = tmp_path / "presets"
    presets.mkdir()
    monkeypatch.setenv("HOL2LFD_PRESETS_DIR", str(presets))
    return ini


def make_pair(folder: Path, size: int, name: str | None = None, seed: int = 0):
    """The synthetic dice scene at ``size``² written as an EXR pair + NRSH config."""
    from hol2lfd_qt.io.exr import write_pair
    from hol2lfd_qt.io.nrsh_config import save_config
    from hol2lfd_qt.synth.demo import demo_config, make_demo_hologram

    name = name or f"scene{size}"
    holo = make_demo_hologram(size, seed)
    real, imag = write_pair(holo, folder, name=name)
    cfg = folder / f"{name}.txt"
    save_config(demo_config(name), cfg)
    return real, imag, cfg


@pytest.fixture(scope="session")
def pair128(tmp_path_factory):
    return make_pair(tmp_path_factory.mktemp("holo128"), 128)


@pytest.fixture(scope="session")
def pair256(tmp_path_factory):
    return make_pair(tmp_path_factory.mktemp("holo256"), 256)


def write_preset(
    folder: Path,
    name: str,
    pair,
    *,
    size: int,
    cols: int = 2,
    rows: int = 1,
    engine: str = "reference",
    theta: float = 10.0,
    data_dir: bool = True,
) -> Path:
    """A preset TOML for ``pair`` with the geometry scaled to ``size``.

    The dataset names the files (plain names); with ``data_dir`` the preset also names the
    pair's folder, else the files are found only through the data folder setting."""
    from hol2lfd_qt.synth import scaled_distance

    real, imag, cfg = pair
    z = scaled_distance(size)
    folder_key = f'data_dir = "{real.parent}"' if data_dir else ""
    text = textwrap.dedent(f"""\
        format = 1
        name = "{name}"
        description = "test preset {name}"
        {folder_key}
        [dataset]
        name = "{name}"
        real = "{real.name}"
        imag = "{imag.name}"
        width = {size}
        height = {size}
        [config]
        file = "{cfg}"
        [sweep]
        distance_m = {z!r}
        h_range_deg = [{-theta}, {theta}]
        v_range_deg = [0.0, 0.0]
        cols = {cols}
        rows = {rows}
        aperture_deg = 6.0
        view = "perspective"
        engine = "{engine}"
        [quilt]
        width = {cols * 64}
        height = {rows * 64}
        fit = "letterbox"
        format = "png"
        [output]
        name = "{name}"
        views = false
        """)
    path = folder / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def pair_factory():
    """``make_pair(folder, size, name)``: write a scene pair + config."""
    return make_pair


@pytest.fixture
def preset_factory():
    """``write_preset(folder, name, pair, size=, cols=, rows=, theta=)``."""
    return write_preset


@pytest.fixture
def presets_dir(tmp_path):
    return tmp_path / "presets"


@pytest.fixture
def window(qtbot):
    from hol2lfd_qt.gui.main_window import MainWindow

    win = MainWindow()
    qtbot.addWidget(win)
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.close()


class AfterCancel:
    """Wraps a compute generator function (``wrap``) to count what it yields once its
    ``cancel=`` token is set: ``payloads`` (events carrying a finished item, e.g. a view)
    and ``stages`` (each such event's stage). How far a cancelled job ran on."""

    def __init__(self):
        self.payloads = 0
        self.stages: list[str] = []

    def wrap(self, func):
        import functools

        @functools.wraps(func)
        def wrapped(*args, cancel=None, **kwargs):
            gen = func(*args, cancel=cancel, **kwargs)
            value = None
            while True:
                try:
                    ev = gen.send(value)
                except StopIteration as stop:
                    return stop.value
                if cancel is not None and cancel.cancelled:
                    self.stages.append(getattr(ev, "stage", "?"))
                    self.payloads += getattr(ev, "payload", None) is not None
                value = yield ev

        return wrapped


@pytest.fixture
def after_cancel():
    """An :class:`AfterCancel` counter (monkeypatch its ``wrap`` over a page's function)."""
    return AfterCancel()


def drop_paths(widget, paths) -> None:
    """Drop ``paths`` (local files) on ``widget``: the handler Qt calls at the drop
    (``QApplication.sendEvent`` needs a drag in flight)."""
    from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
    from PySide6.QtGui import QDropEvent

    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(p)) for p in paths])
    ev = QDropEvent(
        QPointF(5, 5),
        Qt.DropAction.CopyAction,
        mime,
        Qt.MouseButton.LeftButton,
        Qt.KeyboardModifier.NoModifier,
    )
    widget.dropEvent(ev)


@pytest.fixture
def drop():
    """``drop(widget, paths)``: files dropped on a widget, as a person drags them there."""
    return drop_paths
