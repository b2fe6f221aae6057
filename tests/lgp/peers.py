"""Loopback TCP peers that misbehave at the byte level, for the client tests.

:class:`Peer` accepts on 127.0.0.1 (a free port) and plays its ``script`` to every
connection: ``("silent",)`` reads and never answers; ``("garbage", bytes, close)``
answers those bytes, then closes or stays silent; ``("trickle", bytes, interval_s)``
sends the bytes one at a time, ``interval_s`` apart, then repeats the last one forever.
The script may be changed between connections (Hypothesis examples share one peer).
"""

from __future__ import annotations

import socket
import threading
import time


class Peer:
    def __init__(self, script=("silent",)):
        self.script = script
        self._sock = socket.socket()
        self._sock.bind(("127.0.0.1", 0))
        self._sock.listen(64)
        self._sock.settimeout(0.1)
        self.port = self._sock.getsockname()[1]
        self.connections = 0
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._accept, daemon=True)]
        self._threads[0].start()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(timeout=5)
        self._sock.close()

    def _accept(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self._sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            self.connections += 1
            t = threading.Thread(target=self._play, args=(conn, self.script), daemon=True)
            self._threads.append(t)
            t.start()

    def _play(self, conn: socket.socket, script) -> None:
        conn.settimeout(0.05)
        try:
            kind = script[0]
            if kind == "garbage":
                time.sleep(0.01)  # let the request arrive first
                conn.sendall(script[1])
                if script[2]:
                    return
            elif kind == "trickle":
                data, interval = script[1], script[2]
                i = 0
                while not self._stop.is_set():
                    conn.sendall(data[min(i, len(data) - 1) : min(i, len(data) - 1) + 1])
                    i += 1
                    self._stop.wait(interval)
            while not self._stop.is_set():  # stay connected, read and ignore
                try:
                    if conn.recv(65536) == b"":
                        return
                except TimeoutError:
                    pass
        except OSError:
            pass
        finally:
            conn.close()
