"""io/readfile: the limit applies to the bytes read, not to the size the system reports."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hol2lfd_qt.errors import FileRefusedError
from hol2lfd_qt.io.readfile import read_limited, require_regular


@settings(
    max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.binary(max_size=3000), limit=st.integers(0, 3000))
def test_a_file_is_read_whole_up_to_its_limit_and_refused_beyond(tmp_path, data, limit):
    p = tmp_path / "f.bin"
    p.write_bytes(data)
    if len(data) <= limit:
        assert read_limited(p, limit=limit) == data
    else:
        with pytest.raises(FileRefusedError) as info:
            read_limited(p, limit=limit, what="config")
        assert str(info.value) == (f"{p}: config is {len(data)} bytes; the limit is {limit} bytes")


def test_the_limit_counts_the_bytes_read_not_the_reported_size():
    """/proc files report 0 bytes; what they hold still counts."""
    p = Path("/proc/self/status")
    assert os.stat(p).st_size == 0 and len(p.read_bytes()) > 100
    with pytest.raises(FileRefusedError, match="is over 100 bytes; the limit is 100 bytes"):
        read_limited(p, limit=100, what="status")
    assert read_limited(p, limit=1 << 20).startswith(b"Name:")


def test_no_limit_reads_a_regular_file_whole(tmp_path):
    p = tmp_path / "big.bin"
    p.write_bytes(os.urandom(3 * (1 << 20) + 5))
    assert read_limited(p, limit=None) == p.read_bytes()


def test_missing_files_are_the_systems_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_limited(tmp_path / "nope", limit=10)
    with pytest.raises(FileNotFoundError):
        require_regular(tmp_path / "nope")
    (tmp_path / "dangling").symlink_to(tmp_path / "nope")
    with pytest.raises(FileNotFoundError):
        read_limited(tmp_path / "dangling", limit=10)


def test_a_fifo_with_a_writer_is_refused_too(tmp_path):
    p = tmp_path / "pipe"
    os.mkfifo(p)
    w = os.open(p, os.O_RDWR | os.O_NONBLOCK)  # a writer holding it open
    try:
        os.write(w, b"format = 1\n")
        with pytest.raises(FileRefusedError, match="FIFO"):
            read_limited(p, limit=1000)
    finally:
        os.close(w)
