"""@lookingglass/bridge (bridge.js), Looking Glass's own Bridge client, against the mock.

bridge.js runs as in a browser, with a WebSocket (the ``ws`` package's, pinned in
tests/lgp/node): it opens Bridge's event stream after connecting and disconnects itself
when it cannot, so the mock must serve the stream for any cast to succeed.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from hol2lfd_qt.lgp.bridge import BridgeDisplay
from hol2lfd_qt.lgp.mock import MockBridge
from hol2lfd_qt.quilt import QuiltLayout, save_quilt

from .conftest import run_node

GO_SMALL = QuiltLayout(11, 6, 11 * 8, 6 * 12, quilt_aspect=0.5625)


@pytest.fixture
def go_files(tmp_path):
    rng = np.random.default_rng(5)
    paths = []
    for name in ("first", "second"):
        quilt = rng.integers(0, 256, (GO_SMALL.height, GO_SMALL.width, 3), dtype=np.uint8)
        paths.append(save_quilt(tmp_path / f"{name}_qs11x6a0.5625.png", quilt, GO_SMALL))
    return paths


def cast_with_bridge_js(mock, modules, paths, *, events_url=None):
    quilts = [
        {"uri": str(p), "rows": 6, "columns": 11, "aspect": 0.5625, "viewCount": 66} for p in paths
    ]
    env = {
        "H2L_BRIDGE_URL": mock.address,
        "H2L_BRIDGE_WS": events_url or mock.events_address,
        "H2L_QUILTS": json.dumps(quilts),
    }
    return run_node("bridge_client.js", modules, env)


def by_step(lines):
    steps = {}
    for line in lines:
        steps.setdefault(line["step"], []).append(line)
    return steps


def test_bridge_js_connects_lists_casts_twice_and_controls(vendor_modules, go_files):
    with MockBridge(model="go") as mock:
        steps = by_step(cast_with_bridge_js(mock, vendor_modules, go_files))
        assert mock.events.subscriptions == [mock.token]
    connect = steps["connect"][0]
    assert connect["success"] and connect["orchestration"] == mock.token
    assert connect["version"]["major"] == 2 and connect["version"]["minor"] == 4
    displays = steps["getDisplays"][0]
    assert displays["success"] and len(displays["displays"]) == 1
    go = displays["displays"][0]
    assert go["calibration"]["screenW"] == 1440 and go["calibration"]["viewCone"] == 54
    assert go["calibration"]["serial"].startswith("LKG-E")
    assert go["defaultQuilt"] == {
        "quiltAspect": 0.5625,
        "quiltWidth": 4092,
        "quiltHeight": 4092,
        "rows": 6,
        "columns": 11,
    }
    assert go["hardwareVersion"] == "go" and go["index"] == 0 and go["state"] == "ok"
    casts = steps["cast"]
    assert [c["success"] for c in casts] == [True, True]
    first, second = casts[0]["playlists"][0], casts[1]["playlists"][0]
    assert first != second and first.startswith("Cast_") and len(casts[1]["playlists"]) == 1
    assert mock.deleted == [first]  # the second cast deleted the first playlist
    assert mock.playing == second and list(mock.playlists) == [second]
    assert mock.playlists[second][0]["uri"] == str(go_files[1])
    assert steps["showWindow"][0]["success"] and mock.window_shown is True
    for name in ("play", "pause", "next"):
        assert steps[name][0]["success"] and steps[name][0]["status"] == "Completion"
    assert mock.transport == [
        "transport_control_play",
        "transport_control_pause",
        "transport_control_next",
    ]
    assert steps["disconnect"][0]["success"] and "exit_orchestration" in mock.endpoints
    heard = steps["events"][0]
    assert heard["connected"]  # the event stream stayed up: bridge.js never disconnected itself
    assert heard["heard"] == mock.events.names  # its "All Events" handler got every event
    per_cast = [
        "Playlist Instance",
        "Playlist Insert",
        "Sync/Play Playlist",
        "Progress Start",
        "Progress Update",
        "Progress Completion",
        "New Item Playing",
        "Sync/Play Playlist Complete",
    ]
    controls = ["Transport Control Play", "Transport Control Pause", "Transport Control Next"]
    assert heard["heard"] == [
        *per_cast,
        *per_cast,
        "Playlist Delete",
        *controls,
        "New Item Playing",
    ]
    # its "New Item Playing" handler saw each cast's playlist, then the entry after "next"
    assert [(p["playlist"], p["index"]) for p in heard["playing"]] == [
        (first, 0),
        (second, 0),
        (second, 0),
    ]
    assert {p["orchestration"] for p in heard["playing"]} == {mock.token}


def test_bridge_js_fails_against_a_bridge_without_the_event_stream(vendor_modules, go_files):
    """What the issue saw: connect and getDisplays succeed, then bridge.js cannot open
    the event stream, disconnects itself, and every cast fails."""
    with MockBridge(model="go", events=False) as mock:
        steps = by_step(
            cast_with_bridge_js(
                mock, vendor_modules, go_files, events_url="ws://127.0.0.1:9/event_source"
            )
        )
        assert not any(e == "instance_playlist" for e in mock.endpoints)
    assert steps["connect"][0]["success"]
    assert [c["success"] for c in steps["cast"]] == [False, False]
    assert not steps["showWindow"][0]["success"]
    assert steps["events"][0] == {"step": "events", "heard": [], "playing": [], "connected": False}
    assert mock.endpoints.count("exit_orchestration") == 1  # its own disconnect()


def test_our_cast_says_what_bridge_js_says(vendor_modules, go_files):
    """Same calls in the same order with the same fields; ours adds only the entry
    fields Bridge documents (zoom, crop, duration), and uses its own playlist names."""
    with MockBridge(model="go") as mock:
        cast_with_bridge_js(mock, vendor_modules, go_files)
        vendor = [c for c in mock.calls if c[0] in CAST_CALLS]
        mock.calls.clear()
        with BridgeDisplay(mock.address, events=mock.events_address) as lkg:
            for path in go_files:
                lkg.show(path)
                assert lkg.shown.fields["playlist_name"] == lkg.playlist  # confirmed
            ours = [c for c in mock.calls if c[0] in CAST_CALLS]
            assert mock.deleted[-1] == ours[0][1]["name"]  # our second cast deleted our first
    assert [e for e, _ in ours] == [e for e, _ in vendor]
    documented_extras = {"zoom", "crop_pos_x", "crop_pos_y", "durationMS"}
    for (endpoint, mine), (_, theirs) in zip(ours, vendor, strict=True):
        assert set(theirs) <= set(mine) and set(mine) - set(theirs) <= documented_extras, endpoint
        for key, value in theirs.items():
            if key not in ("name", "orchestration"):
                assert mine[key] == value, (endpoint, key)


CAST_CALLS = ("instance_playlist", "insert_playlist_entry", "play_playlist", "delete_playlist")
