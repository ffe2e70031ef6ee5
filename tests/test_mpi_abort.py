"""One rank ending the MPI job: its last message must be read by the process manager before MPI_Abort
(granlammps.mpi_abort).  The pipe stands for the one Hydra's proxy reads; MPI is a stand-in that records
what the reader had when Abort was called."""
import io
import os
import sys
import threading
import time

import pytest

from granlammps import mpi_abort


@pytest.fixture
def pipe():
    r, w = os.pipe()
    yield r, w
    for fd in (r, w):
        try:
            os.close(fd)
        except OSError:
            pass


def _read_later(fd: int, delay: float, into: list) -> threading.Thread:
    """A reader that starts reading ``fd`` after ``delay`` seconds (a proxy busy elsewhere)."""
    def read():
        time.sleep(delay)
        try:
            while chunk := os.read(fd, 65536):
                into.append(chunk)
        except OSError:  # the test closed the pipe
            pass
    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    return thread


def test_pending_bytes_counts_what_the_reader_has_not_read(pipe, tmp_path):
    r, w = pipe
    os.write(w, b"x" * 1000)
    assert mpi_abort.pending_bytes(w) == 1000
    os.read(r, 400)
    assert mpi_abort.pending_bytes(w) == 600
    with open(tmp_path / "f", "wb") as f:  # a file keeps what was written: nothing to wait for
        f.write(b"y" * 100)
        f.flush()
        assert mpi_abort.pending_bytes(f.fileno()) == 0
    master, slave = os.openpty()  # a terminal's FIONREAD counts typed input, not output: never waited for
    try:
        os.write(master, b"typed\n")
        time.sleep(0.05)
        assert mpi_abort.pending_bytes(slave) == 0
    finally:
        os.close(master)
        os.close(slave)


def test_wait_drained_waits_for_a_slow_reader(pipe):
    r, w = pipe
    other_r, other_w = os.pipe()  # stdout, say, already read empty: the wait is for every pipe
    os.write(w, b"z" * 5000)
    got = []
    t0 = time.monotonic()
    _read_later(r, 0.2, got)
    try:
        assert mpi_abort.wait_drained([other_w, w], timeout=5.0)
    finally:
        os.close(other_r)
        os.close(other_w)
    assert time.monotonic() - t0 >= 0.2
    assert mpi_abort.pending_bytes(w) == 0


def test_wait_drained_gives_up_after_its_timeout_when_nobody_reads(pipe):
    _, w = pipe
    os.write(w, b"z" * 10)
    t0 = time.monotonic()
    assert not mpi_abort.wait_drained([w], timeout=0.1)
    assert 0.1 <= time.monotonic() - t0 < 2.0


class _Exit(Exception):
    pass


def test_abort_world_aborts_only_after_the_reader_has_the_whole_message(pipe, monkeypatch):
    r, w = pipe
    got, at_abort = [], {}

    class World:
        def Abort(self, code):
            at_abort.update(code=code, pending=mpi_abort.pending_bytes(w), read=b"".join(got))

    class MPI:
        COMM_WORLD = World()

    def exit_(code):
        raise _Exit(code)

    stream = io.TextIOWrapper(io.FileIO(w, "w", closefd=False), line_buffering=True)
    monkeypatch.setattr(sys, "stderr", stream)
    monkeypatch.setattr(sys, "stdout", stream)
    monkeypatch.setattr(os, "_exit", exit_)
    message = "".join(f"line {i}: injected traceback text\n" for i in range(200))
    _read_later(r, 0.2, got)
    with pytest.raises(_Exit):
        mpi_abort.abort_world(MPI, 3, message)
    assert at_abort["code"] == 3
    assert at_abort["pending"] == 0
    assert at_abort["read"].decode() == message
