"""Faults handled like a mature tool, with real signals on a real small run: Ctrl-C and
SIGTERM stop the DEM-reference workers and leave the earlier results; a full disk or a
file-size limit is one line naming the file; YAML alias bombs, a scheduler that is not
Dask and files that are not geoslope's are refused naming what is wrong."""

from __future__ import annotations

import errno
import os
import resource
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import geoslope
from geoslope.cli import main
from geoslope.io.folder import sha256

from ..small_study import small_study

QUICK = small_study("references: [{plugin: bishop}]\nsearch: {enabled: false}\n"
                    "outputs: {figures: false}\n")
# two DEM references on the packing: run side by side in two worker processes, long enough
# (200,000 steps each) to be interrupted while they run
WORKERS = small_study("""search: {enabled: false}
outputs: {figures: false}
references:
  - {plugin: dem-strength-reduction, steps: 200000, precision: 0.05}
  - {plugin: dem-gravity-increase, steps: 200000, precision: 0.05}
""")


def _cli(*args: str, err: Path, env: dict | None = None, **kw) -> subprocess.Popen:
    """``geoslope ARGS`` in a subprocess, its stderr to the file `err`."""
    return subprocess.Popen([sys.executable, "-m", "geoslope.cli", *args],
                            stdout=subprocess.DEVNULL, stderr=err.open("w"), text=True,
                            env={**os.environ, **(env or {})}, **kw)


def _earlier(tmp_path: Path) -> tuple[Path, Path, dict[str, str]]:
    """A study file and its folder holding the results of a quick earlier run of it."""
    study, out = tmp_path / "study.yaml", tmp_path / "out"
    study.write_text(QUICK)
    assert main(["-q", "run", str(study), "-o", str(out)]) == 0
    return study, out, {n: sha256(out / n) for n in ("results.h5", "state.h5")}


def _descendants(pid: int) -> list[int]:
    """Pids of the processes descending from `pid` (/proc)."""
    kids = []
    for entry in Path("/proc").iterdir():
        try:
            stat = (entry / "stat").read_text() if entry.name.isdigit() else ""
        except OSError:
            continue
        if stat and stat.rsplit(")", 1)[1].split()[1] == str(pid):
            kids.append(int(entry.name))
    return kids + [k for c in kids for k in _descendants(c)]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_workers_and_keeps_the_earlier_results(tmp_path, sig, code):
    study, out, before = _earlier(tmp_path)
    study.write_text(WORKERS)  # the same study file: its outputs would be replaced
    err = tmp_path / "err.txt"
    run = _cli("run", str(study), "-o", str(out), err=err, env={"NUMBA_NUM_THREADS": "2"})
    deadline = time.monotonic() + 300
    while "DEM " not in err.read_text() and run.poll() is None and time.monotonic() < deadline:
        time.sleep(0.5)  # until a worker reports its DEM loop
    assert run.poll() is None, err.read_text()
    children = _descendants(run.pid)
    assert len(children) >= 2, children  # the two workers (and multiprocessing's tracker)
    run.send_signal(sig)
    run.wait(timeout=120)
    stderr = err.read_text()
    assert run.returncode == code, stderr
    assert "Traceback" not in stderr, stderr
    assert f"interrupted by {signal.Signals(sig).name}" in stderr.splitlines()[-1]
    time.sleep(1)
    assert not [k for k in children if _alive(k)], "a worker process was left running"
    assert {n: sha256(out / n) for n in before} == before
    assert geoslope.load_results(out / "results.h5").fs_min > 0
    assert not list(out.glob(".geoslope-staging-*"))


def test_a_file_size_limit_is_one_line_naming_the_file(tmp_path):
    # ulimit -f: the kernel refuses the write past the limit (SIGXFSZ, ignored: EFBIG); the
    # 200 KB packing is the first file written
    study, out, before = _earlier(tmp_path)
    err = tmp_path / "err.txt"

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, resource.RLIM_INFINITY))

    run = _cli("run", str(study), "-o", str(out), err=err, preexec_fn=limit)
    run.wait(timeout=300)
    stderr = err.read_text()
    assert run.returncode == 1, (run.returncode, stderr)  # not killed, no segfault
    assert "Traceback" not in stderr, stderr
    last = stderr.splitlines()[-1]
    assert last.startswith(f"error: {out / 'state.h5'}: could not be written: the disk is full "
                           "or the file-size limit"), last
    assert {n: sha256(out / n) for n in before} == before
    assert not list(out.glob(".geoslope-staging-*")) and not list(out.glob("*.partial"))


def test_a_full_disk_is_one_line_naming_the_file(tmp_path, monkeypatch, capsys):
    study, out, before = _earlier(tmp_path)
    real = os.fsync

    def disk_full(fd):  # the disk fills up as results.h5 is written
        if "results.h5" in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd)

    monkeypatch.setattr(os, "fsync", disk_full)
    assert main(["-q", "run", str(study), "-o", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err == (f"error: {out / 'results.h5'}: could not be written: the disk is full or the "
                   "file-size limit (ulimit -f) is reached; the earlier outputs are untouched")
    assert {n: sha256(out / n) for n in before} == before
    assert sorted(p.name for p in out.iterdir()) == [".geoslope.lock", "outputs.json",
                                                    "results.h5", "state.h5"]


class _Listener(threading.Thread):
    """A TCP server on localhost that sends `reply` (None: nothing) to whoever connects."""

    def __init__(self, reply: bytes | None) -> None:
        super().__init__(daemon=True)
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.reply = reply
        self.start()

    def run(self) -> None:
        conn, _ = self.sock.accept()
        if self.reply is not None:
            conn.sendall(self.reply)
        time.sleep(30)
        conn.close()


@pytest.mark.parametrize("reply, expect", [
    (b"\xff" * 64, "its first bytes"),                   # garbage: a huge frame length
    (b"HTTP/1.1 400 Bad Request\r\n\r\n", "its first bytes"),
    (None, "no handshake within 2 s"),                   # silent, as an HTTP server is
])
def test_a_scheduler_that_is_not_dask_is_refused_within_seconds(reply, expect):
    from geoslope.study.sweep import check_scheduler

    server = _Listener(reply)
    t0 = time.monotonic()
    with pytest.raises(ValueError, match=f"--scheduler {server.address}: not a Dask "
                                         f"scheduler .*{expect}"):
        check_scheduler(server.address, timeout=2.0)
    assert time.monotonic() - t0 < 10


def test_a_real_dask_scheduler_passes_the_check():
    from distributed import LocalCluster

    from geoslope.study.sweep import check_scheduler

    with LocalCluster(n_workers=0, processes=False, dashboard_address=":0") as cluster:
        check_scheduler(cluster.scheduler_address, timeout=5.0)


BAD = Path(__file__).resolve().parents[1] / "data" / "bad" / "files"


@pytest.mark.parametrize("name, expect", [
    ("state_without_mass.h5", "no dataset 'state/mass' (a geoslope state file has state/xy, "
                              "radius, mass;"),
    ("state_damaged_gzip.h5", "damaged or not an HDF5 file, HDF5 cannot read it"),
])
def test_show_names_the_file_and_what_is_missing_or_damaged(name, expect, capsys):
    assert main(["show", str(BAD / name)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"error: {BAD / name}: {expect}"), err
    assert "Traceback" not in err


def test_a_results_file_without_its_surfaces_or_bit_rotted_names_the_file(tmp_path, capsys):
    _, out, _ = _earlier(tmp_path)
    broken = tmp_path / "no_surfaces.h5"
    broken.write_bytes((out / "results.h5").read_bytes())
    with h5py.File(broken, "r+") as h5:
        del h5["surfaces/kind"]
    assert main(["show", str(broken)]) == 1
    assert capsys.readouterr().err.startswith(f"error: {broken}: no dataset 'surfaces/kind' (a "
                                              "geoslope results file has")
    rotten = tmp_path / "rotten.h5"
    with h5py.File(out / "results.h5", "r") as h5:
        chunk = h5["contacts/point"].id.get_chunk_info(0)
    raw = bytearray((out / "results.h5").read_bytes())
    raw[chunk.byte_offset + 10:chunk.byte_offset + 200] = np.full(190, 0xA5, np.uint8).tobytes()
    rotten.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match=f"{rotten}: damaged or not an HDF5 file"):
        geoslope.load_results(rotten)
