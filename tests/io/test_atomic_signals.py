"""An interrupt that arrives just as ``atomic_path`` creates its temporary file still
removes it: SIGINT/SIGTERM wait until the clean-up is armed."""

from __future__ import annotations

import os
import signal

import pytest

from hol2lfd_qt.io import atomic


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_the_temporary_file_is_made_leaves_nothing(tmp_path, monkeypatch, sig):
    real_create = atomic._create_exclusive

    def create_then_signal(path):  # the signal lands right after the file exists
        fd = real_create(path)
        os.kill(os.getpid(), sig)
        return fd

    def interrupt(signum, frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)

    monkeypatch.setattr(atomic, "_create_exclusive", create_then_signal)
    old = signal.signal(sig, interrupt)
    try:
        with pytest.raises(KeyboardInterrupt), atomic.atomic_path(tmp_path / "out.png") as tmp:
            tmp.write_bytes(b"never")
    finally:
        signal.signal(sig, old)
    assert list(tmp_path.iterdir()) == []
