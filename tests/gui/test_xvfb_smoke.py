"""``hol2lfd gui --demo`` as a real process on a real X server (Xvfb, Qt's xcb plugin, not
the offscreen platform the other tests use): the window opens, loads the demo, is
screenshotted (ffmpeg's x11grab, shipped by imageio-ffmpeg), closes on Ctrl+Q sent through
the X server (xdotool) and the process exits 0 with no traceback (issue 14, findings 1
and 2). Skipped, with the reason, where Xvfb or xdotool cannot be had.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.gui

ROOT = Path(__file__).resolve().parents[2]
SIZE = (1024, 768)


def _tools() -> str | None:
    """None when Xvfb and xdotool are there (installed via tools/sysdeps.sh as root), else
    why not."""
    if shutil.which("Xvfb") and shutil.which("xdotool"):
        return None
    if sys.platform.startswith("linux") and os.geteuid() == 0 and shutil.which("apt-get"):
        subprocess.run(["bash", str(ROOT / "tools" / "sysdeps.sh"), "xvfb"], timeout=600)
    if shutil.which("Xvfb") and shutil.which("xdotool"):
        return None
    return "Xvfb and xdotool are not installed and cannot be (run tools/sysdeps.sh xvfb as root)"


@pytest.fixture
def xserver():
    reason = _tools()
    if reason:
        pytest.skip(reason)
    r, w = os.pipe()
    proc = subprocess.Popen(
        [
            "Xvfb",
            "-displayfd",
            str(w),
            "-screen",
            "0",
            f"{SIZE[0]}x{SIZE[1]}x24",
            "-nolisten",
            "tcp",
        ],
        pass_fds=(w,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()
    if not number:
        proc.kill()
        pytest.skip("Xvfb did not start")
    yield f":{number}"
    proc.terminate()
    proc.wait(10)


def xdotool(display, *args, timeout=30) -> str:
    out = subprocess.run(
        ["xdotool", *args],
        env={**os.environ, "DISPLAY": display},
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return out.stdout.strip()


def wait_for_window(display, title, proc, limit_s=240.0) -> str:
    """The id of the window whose title contains ``title`` (polling; fails if the app exits)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit_s:
        assert proc.poll() is None, proc.communicate()[1][-3000:]
        ids = xdotool(display, "search", "--onlyvisible", "--name", title).split()
        if ids:
            return ids[-1]
        time.sleep(0.5)
    raise AssertionError(f"no window titled {title!r} after {limit_s:.0f} s")


def screenshot(display, path: Path) -> np.ndarray:
    import imageio_ffmpeg
    from PIL import Image

    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-loglevel", "error", "-y", "-f", "x11grab"]
    cmd += ["-video_size", f"{SIZE[0]}x{SIZE[1]}", "-i", display, "-frames:v", "1", str(path)]
    subprocess.run(cmd, check=True, timeout=60)
    return np.asarray(Image.open(path).convert("RGB"))


def test_gui_demo_opens_on_x11_screenshots_and_quits_with_ctrl_q(xserver, tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("QT_", "HOL2LFD_"))}
    env.update(
        DISPLAY=xserver,
        HOL2LFD_SETTINGS_FILE=str(tmp_path / "settings.ini"),
        XDG_CACHE_HOME=str(tmp_path / "cache"),
    )
    hol2lfd = Path(sys.executable).with_name("hol2lfd")
    proc = subprocess.Popen(
        [str(hol2lfd), "gui", "--demo", "--demo-size", "256"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wid = wait_for_window(xserver, "hol2lfd — demo", proc)  # the demo is loaded
        time.sleep(1.0)  # let it paint
        img = screenshot(xserver, tmp_path / "window.png")
        geo = xdotool(xserver, "getwindowgeometry", wid)
        assert "Geometry:" in geo
        # the window is on the screen: many colours, not a blank frame
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50
        xdotool(xserver, "windowfocus", "--sync", wid)
        xdotool(xserver, "key", "--clearmodifiers", "ctrl+q")
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err[-3000:]
    assert "Traceback" not in err and "KeyError" not in err, err[-3000:]
    assert "window shown" in err


def test_tab_walk_on_x11_does_not_crash(xserver, tmp_path):
    """The crash guard of issue 26, finding 1, on Qt's xcb plugin: the walk through every
    page and every tab widget (tests/gui/test_tab_walk.py) run as its own process on the
    X server. Before the fix the process died of SIGSEGV (return code −11)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("QT_", "HOL2LFD_"))}
    env.update(
        DISPLAY=xserver,
        QT_QPA_PLATFORM="xcb",
        HOL2LFD_SETTINGS_FILE=str(tmp_path / "settings.ini"),
        XDG_CACHE_HOME=str(tmp_path / "cache"),
    )
    walk = ROOT / "tests" / "gui" / "test_tab_walk.py"
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(walk)]
    cmd += ["-k", "every_page_and_every_tab"]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert out.returncode == 0, (out.returncode, out.stdout[-3000:], out.stderr[-3000:])
    assert "2 passed" in out.stdout, out.stdout[-3000:]
