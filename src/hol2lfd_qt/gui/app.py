"""Start the application: ``run_gui(demo=..., screenshot=...)`` (used by ``hol2lfd gui``)."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.app.synth import demo_geometry, demo_name
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.main_window import MainWindow

_T_START = time.perf_counter()


def seconds_since_process_start() -> float:
    """Wall time since this process was created.

    Linux: the process start time in /proc/self/stat (clock ticks since boot) against
    CLOCK_BOOTTIME, good to 10 ms (psutil's create_time rounds the boot time to whole
    seconds). Elsewhere psutil, else the time since this module was imported.
    """
    try:
        with open("/proc/self/stat", encoding="ascii") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        start_ticks = int(fields[19])  # field 22 of stat(5); fields[0] is field 3
        return time.clock_gettime(time.CLOCK_BOOTTIME) - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        pass
    try:
        import psutil

        return time.time() - psutil.Process().create_time()
    except (ImportError, OSError):  # pragma: no cover - non-Linux without psutil
        return time.perf_counter() - _T_START


def has_display() -> bool:
    """Whether Qt can open windows here (an X/Wayland display, or a platform was chosen)."""
    if sys.platform in ("win32", "darwin"):
        return True
    return bool(
        os.environ.get("DISPLAY")
        or os.environ.get("WAYLAND_DISPLAY")
        or os.environ.get("QT_QPA_PLATFORM")
    )


def demo_preset(size: int = 2048):
    """The demo preset (presets/demo.toml), rescaled to a ``size``² demo hologram.

    At another size than the preset's 2048 the distance is scaled with the width
    (``--demo-size`` in docs/user_guide.md) so that the same angles fit.
    """
    from dataclasses import replace

    preset = load_preset("demo")
    if size == preset.dataset.size:
        return preset
    geo = demo_geometry(size)
    name = demo_name(size)
    z = geo["distance_m"]
    return replace(
        preset,
        description=f"Synthetic dice scene, {size}x{size} RGB, dices4k parameters, "
        f"geometry scaled to {size} (z = {z * 1e3:.4g} mm)",
        dataset=replace(preset.dataset, size=size, width=size, height=size, name=name),
        sweep=preset.sweep.replace(distance_m=geo["distance_m"]),
        output=replace(preset.output, name=name),
        hologram_name=name,
        config=preset.config.with_overrides(name=name),
    )


#: soname -> the Debian/Ubuntu package that ships it (tools/sysdeps.sh has the full rule)
def debian_package(soname: str) -> str:
    """The Debian package of a library ``soname`` (``libxcb-icccm.so.4`` → ``libxcb-icccm4``)."""
    if soname.startswith(("libglib-2.0", "libgthread-2.0", "libgobject-2.0")):
        return "libglib2.0-0"
    base, _, ver = soname.partition(".so.")
    base = base.lower()
    return f"{base}-{ver}" if base[-1:].isdigit() else f"{base}{ver}"


def missing_xcb_libraries(ldd_output: str | None = None) -> list[str]:
    """The libraries Qt's xcb platform plugin needs but cannot find (``ldd`` of the plugin;
    Linux only, else ``[]``). Qt itself then names only one, often the wrong one."""
    import shutil
    import subprocess

    if ldd_output is None:
        import PySide6

        qt = Path(PySide6.__file__).parent / "Qt"
        plugin = qt / "plugins" / "platforms" / "libqxcb.so"
        if not sys.platform.startswith("linux") or not plugin.exists() or not shutil.which("ldd"):
            return []
        env = {**os.environ, "LD_LIBRARY_PATH": str(qt / "lib")}
        out = []
        for f in (plugin, qt / "lib" / "libQt6XcbQpa.so.6"):
            if f.exists():
                run = subprocess.run(["ldd", str(f)], capture_output=True, text=True, env=env)
                out.append(run.stdout)
        ldd_output = "\n".join(out)
    missing = []
    for line in ldd_output.splitlines():
        if "=> not found" in line:
            name = line.split()[0]
            if name not in missing:
                missing.append(name)
    return missing


def check_xcb() -> None:
    """Refuse to start on X11 when Qt's xcb plugin would fail, naming every missing library
    and the packages that provide them (raises Hol2LFDError)."""
    platform = os.environ.get("QT_QPA_PLATFORM", "")
    if platform not in ("", "xcb") or not os.environ.get("DISPLAY"):
        return
    if os.environ.get("WAYLAND_DISPLAY") and not platform:
        return
    missing = missing_xcb_libraries()
    if missing:
        pkgs = " ".join(dict.fromkeys(debian_package(m) for m in missing))
        raise Hol2LFDError(
            f"Qt's X11 (xcb) plugin cannot load {', '.join(missing)}: install them with "
            f"'sudo apt-get install {pkgs}' (or run 'make run', which does it as root)"
        )


def ensure_app(argv=None):
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance()
    if app is None:
        app = QApplication(list(argv or sys.argv[:1]))
        app.setOrganizationName("hol2lfd_qt")
        app.setApplicationName("hol2lfd")
        # no display name: Qt would append it to every title ("hol2lfd — demo — hol2lfd")
    return app


def run_gui(
    *,
    demo: bool = False,
    demo_size: int = 2048,
    screenshot: str | None = None,
    page: str | None = None,
    timeout_s: float = 600.0,
    data_dir: str | None = None,
) -> int:
    """Open the main window; with ``screenshot`` render it to that file once loaded and exit."""
    if not has_display():
        if screenshot:
            os.environ["QT_QPA_PLATFORM"] = "offscreen"
        else:
            raise Hol2LFDError(
                "no display available (DISPLAY/WAYLAND_DISPLAY unset): run "
                "'make demo' (or 'hol2lfd demo -o out') to render the demo "
                "quilt without one"
            )
    if not screenshot:
        check_xcb()
    app = ensure_app()
    import logging

    from PySide6.QtCore import QTimer

    logging.captureWarnings(True)  # warnings go to the Log page too

    win = MainWindow(data_dir=data_dir or os.environ.get("HOL2LFD_DATA_DIR") or None)
    win.show()
    app.processEvents()
    shown_s = seconds_since_process_start()
    win.log(f"window shown {shown_s:.2f} s after the process started")
    print(f"hol2lfd gui: window shown {shown_s:.2f} s after the process started", file=sys.stderr)
    if page:
        win.show_page(page)
    if demo:
        win.pages["input"].load_preset_object(demo_preset(demo_size))
    if screenshot:
        t0 = time.perf_counter()
        state = {"code": 0}

        def ready() -> bool:
            if demo and win.model.hologram is None:
                return False
            return not win.pool.running

        def poll():
            if ready() or time.perf_counter() - t0 > timeout_s:
                if not ready():
                    print("hol2lfd gui: timed out waiting for the demo to load", file=sys.stderr)
                    state["code"] = 1
                app.processEvents()
                Path(screenshot).parent.mkdir(parents=True, exist_ok=True)
                win.grab().save(str(screenshot))
                print(f"hol2lfd gui: screenshot written to {screenshot}")
                win.close()
                app.quit()
            else:
                QTimer.singleShot(100, poll)

        QTimer.singleShot(300, poll)
        app.exec()
        return state["code"]
    return int(app.exec())
