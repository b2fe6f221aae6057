"""Files the user names on the command line: an existing ``render -o FILE`` is refused
before rendering unless ``--overwrite``, and a damaged ``.npy`` is described as what it is
(numpy's own text called any damaged start "pickled (object) data")."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.cli import main


def _render(holo, out, *extra) -> int:
    return main(
        [
            "render",
            "--real",
            str(holo["real"]),
            "--imag",
            str(holo["imag"]),
            "--config",
            str(holo["dir"] / "pts_000.txt"),
            "--distance",
            str(holo["z"]),
            "--aperture",
            "4",
            "-o",
            str(out),
            *extra,
        ]
    )


def test_render_refuses_an_existing_file_unless_overwrite(holo, tmp_path, capsys):
    out = tmp_path / "mine.png"
    out.write_bytes(b"the user's picture")
    assert _render(holo, out) == 2
    err = capsys.readouterr().err
    assert err == f"hol2lfd render: error: --out: {out}: exists; use --overwrite to replace it\n"
    assert out.read_bytes() == b"the user's picture"
    assert _render(holo, out, "--overwrite") == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_render_checks_the_npy_beside_it_and_the_named_file_in_a_folder(holo, tmp_path, capsys):
    assert _render(holo, tmp_path) == 0  # -o DIR: the NRSH-named PNG
    (made,) = tmp_path.glob("*.png")
    before = made.read_bytes()
    assert _render(holo, tmp_path) == 2
    assert f"{made}: exists" in capsys.readouterr().err
    assert made.read_bytes() == before
    npy_only = tmp_path / "n.png"
    (tmp_path / "n.npy").write_bytes(b"mine")
    assert _render(holo, npy_only, "--npy") == 2
    assert "n.npy: exists" in capsys.readouterr().err
    assert not npy_only.exists()


def test_render_never_replaces_a_folder(holo, tmp_path, capsys):
    (tmp_path / "x.png").mkdir()
    assert _render(holo, tmp_path / "x.png", "--overwrite") == 2
    assert "not a regular file" in capsys.readouterr().err


# -- damaged .npy --------------------------------------------------------------------------


def _npy_bytes() -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, np.zeros((8, 8, 3), np.complex64))
    return buf.getvalue()


def _object_npy(path) -> None:
    np.save(path, np.array([{"a": 1}], dtype=object), allow_pickle=True)


CASES = {
    "first-byte": (lambda b: b"X" + b[1:], "not a .npy file: it starts with b'XNUMPY'"),
    "empty": (lambda b: b"", "not a .npy file: it is empty"),
    "truncated": (lambda b: b[:-40], "truncated: the header announces (8, 8, 3) complex64"),
    "header": (lambda b: b[:10] + b"{'descr': <f8" + b[23:], "damaged .npy header"),
    "version": (lambda b: b[:6] + b"\x09\x00" + b[8:], "unknown .npy format version (9, 0)"),
    "objects": (None, "holds Python objects (dtype object), not numbers"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_damaged_npy_says_what_is_wrong(tmp_path, capsys, case):
    edit, expected = CASES[case]
    p = tmp_path / "h.npy"
    if edit is None:
        _object_npy(p)
    else:
        p.write_bytes(edit(_npy_bytes()))
    rc = main(["ctc", "quantise", str(p), "--preset", "biplane16k", "-o", str(tmp_path / "q.npz")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1, err
    assert str(p) in err and expected in err, err
    assert "pickled" not in err
    assert not (tmp_path / "q.npz").exists()


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_damaged_npy_view_through_quilt(tmp_path, capsys, case):
    edit, expected = CASES[case]
    views = tmp_path / "views"
    views.mkdir()
    for i in range(2):
        np.save(views / f"v{i}.npy", np.zeros((4, 4), np.uint16))
    p = views / "v1.npy"
    if edit is None:
        _object_npy(p)
    else:
        p.write_bytes(edit(p.read_bytes()))
    rc = main(["quilt", str(views), "--cols", "2", "--rows", "1", "-o", str(tmp_path / "q.png")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1, err
    assert "v1.npy" in err and "pickled" not in err, err
