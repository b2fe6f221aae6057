"""``hol2lfd devices``, ``send`` and ``mock-device``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest
from PIL import Image

from hol2lfd_qt.cli import main
from hol2lfd_qt.lgp.mock import MockBridge, MockService, make_fake_calibration_drive


def a_quilt_file(tmp_path):
    pixels = np.random.default_rng(1).integers(0, 256, (96, 96, 3), dtype=np.uint8)
    path = tmp_path / "scene_qs4x3a0.75.png"
    Image.fromarray(pixels).save(path)
    return path


def test_send_via_service(tmp_path, capsys):
    path = a_quilt_file(tmp_path)
    with MockService() as mock:
        assert main(["send", str(path), "--transport", "service", "--address", mock.address]) == 0
        assert mock.received[-1].verb == "show" and mock.received[-1].bin == path.read_bytes()
        settings = mock.received[-1].args["quilt"]["settings"]
        assert (settings["vx"], settings["vy"], settings["vtotal"]) == (4, 3, 12)
    assert "via service" in capsys.readouterr().out


def test_send_warns_of_a_quilt_for_another_panel(tmp_path, capsys):
    path = a_quilt_file(tmp_path)  # aspect 0.75: the Portrait's
    for model, stretched in (("portrait", False), ("go", True)):
        with MockService(model=model) as mock:
            args = ["send", str(path), "--transport", "service", "--address", mock.address]
            assert main(args) == 0
        err = capsys.readouterr().err
        assert ("warning: this quilt was made for aspect 0.75" in err) is stretched
        assert ("0.5625" in err) is stretched


def test_send_via_bridge_and_file(tmp_path, capsys):
    path = a_quilt_file(tmp_path)
    with MockBridge() as bridge:
        assert main(["send", str(path), "--transport", "bridge", "--address", bridge.address]) == 0
        assert bridge.endpoints[-2:] == ["play_playlist", "exit_orchestration"]
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    assert main(["send", str(path), "--transport", "file", "--address", str(out_dir)]) == 0
    assert (out_dir / "quilt_qs4x3a0.75.png").read_bytes() == path.read_bytes()


def test_send_without_service_fails_with_one_line(tmp_path, capsys):
    path = a_quilt_file(tmp_path)
    code = main(
        [
            "send",
            str(path),
            "--transport",
            "service",
            "--address",
            "ipc:///tmp/h2l-nobody.ipc",
            "--timeout",
            "1",
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and "not running" in err and len(err.strip().splitlines()) == 1


def test_devices_json_lists_drive_and_service(tmp_path, capsys):
    make_fake_calibration_drive(tmp_path)
    with MockService() as mock:
        assert (
            main(
                [
                    "devices",
                    "--json",
                    "--drive-root",
                    str(tmp_path),
                    "--address",
                    mock.address,
                    "--bridge",
                    "http://127.0.0.1:9",
                    "--timeout",
                    "1",
                ]
            )
            == 0
        )
    report = json.loads(capsys.readouterr().out)
    assert [d["kind"] for d in report["devices"]] == ["drive"]
    assert report["devices"][0]["calibration"]["pitch"]["value"] == 52.5818
    service, bridge = report["services"]
    assert service["ok"] and service["hwid"] == "LKG-P00655"
    assert not bridge["ok"] and "not running" in bridge["message"]


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM])
def test_mock_device_command_serves_until_interrupted(tmp_path, stop_signal):
    env = dict(os.environ)
    proc = subprocess.Popen(
        [sys.executable, "-m", "hol2lfd_qt.cli", "mock-device"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        line = proc.stdout.readline()
        assert line.startswith("mock HoloPlay Service listening at ipc:///tmp/h2l-"), line
        address = line.rsplit(" ", 1)[1].strip()
        path = a_quilt_file(tmp_path)
        assert main(["send", str(path), "--transport", "service", "--address", address]) == 0
        watchdog = threading.Timer(60, proc.kill)  # never hang the suite
        watchdog.start()
        seen = []
        while not any("show" in ln for ln in seen) and proc.poll() is None:
            seen.append(proc.stdout.readline())
        watchdog.cancel()
    finally:
        proc.send_signal(stop_signal)
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert any("show → error 0" in ln for ln in seen), seen
    assert "stopped after 2 requests" in err
    assert not os.path.exists(address[len("ipc://") :])  # socket file cleaned up


def test_devices_models_prints_the_catalogue(capsys):
    assert main(["devices", "--models"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["KEY", "NAME", "SERIAL", "PANEL", "DPI", "QUILT", "CONE"]
    go = next(ln for ln in lines if ln.startswith("go "))
    assert "LKG-E" in go and "1440×2560" in go and "491" in go
    assert "11×6 in 4092×4092 a0.5625" in go
    assert main(["devices", "--models", "--json"]) == 0
    models = {m["key"]: m for m in json.loads(capsys.readouterr().out)["models"]}
    assert models["go"]["quilt"]["cols"] == 11 and models["go"]["screen"] == [1440, 2560]
    assert {"portrait", "gen3-16-portrait", "gen3-16-landscape"} <= set(models)


def test_an_unknown_device_is_one_line_listing_the_models(tmp_path, capsys):
    path = a_quilt_file(tmp_path)
    assert main(["send", str(path), "--transport", "file", "--device", "gameboy"]) == 2
    err = capsys.readouterr().err
    assert "unknown Looking Glass model 'gameboy'" in err and "go" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("model", ["go", "gen3-16-landscape"])
def test_mock_device_as_a_model_over_both_protocols(tmp_path, capsys, model):
    proc = subprocess.Popen(
        [sys.executable, "-m", "hol2lfd_qt.cli", "mock-device", "--model", model],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    watchdog = threading.Timer(60, proc.kill)  # never hang the suite
    watchdog.start()
    try:
        service = proc.stdout.readline().rsplit(" ", 1)[1].strip()
        bridge = proc.stdout.readline().rsplit(" ", 1)[1].strip()
        assert bridge.startswith("http://127.0.0.1:")
        assert f"mock model: {model}" in proc.stdout.readline()
        empty = tmp_path / "no-drives"
        empty.mkdir()
        argv = ["devices", "--json", "--address", service, "--bridge", bridge]
        assert main([*argv, "--drive-root", str(empty), "--timeout", "5"]) == 0
        report = json.loads(capsys.readouterr().out)
        assert [s["model"] for s in report["services"]] == [model, model]
        assert all(s["ok"] for s in report["services"])
    finally:
        watchdog.cancel()
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=30)
    assert proc.returncode == 0


@pytest.mark.parametrize("value", ["-1", "0", "nan", "inf", "soon"])
def test_a_timeout_that_is_not_a_duration_is_refused(tmp_path, capsys, value):
    path = a_quilt_file(tmp_path)
    with pytest.raises(SystemExit) as info:
        main(["send", str(path), "--timeout", value])
    assert info.value.code == 2
    assert "--timeout: expected seconds" in capsys.readouterr().err
