"""Interrupted runs and result folders: Ctrl-C keeps what was computed and exits 130; a write that fails half-way
leaves no truncated file and no summary.json (so the folder never looks complete); an existing result folder is
neither mixed nor destroyed without --overwrite."""

import errno
import os
import signal
import subprocess
import sys
import threading
import time
import types

import pytest
from reliability_helpers import messages, read_summary, run_cli

import glenosim.io.atomic as atomic
import glenosim.simulation.chunks as chunks_module
import glenosim.simulation.simulate as simulate_module
from glenosim.cli import EXIT_INTERRUPTED, EXIT_IO_ERROR
from glenosim.io.atomic import MANIFEST_FILE
from glenosim.io.sto import read_sto
from glenosim.results.result import DATA_FILES, FIGURE_FILES, SUMMARY_FILE

SHORT = ["--duration", "0.3", "--no-figures"]
STARTUP_TIMEOUT_S = 300  # a cold numba cache compiles for a few minutes
LONG_RUN_S = 5000.0  # simulated s of the run that is interrupted


def _sigint_default():
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # so Python installs its KeyboardInterrupt handler in the child


def test_ctrl_c_during_a_long_run_writes_the_partial_result_and_exits_130(tmp_path):
    out = tmp_path / "out"
    # long enough to outlast the progress bar's 1 s delay many times over (200 s of motion now take 0.8 s)
    child = subprocess.Popen([sys.executable, "-m", "glenosim.cli", "run", "--duration", str(LONG_RUN_S), "--out",
                              str(out), "--no-figures"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             preexec_fn=_sigint_default)
    stdout, stderr = bytearray(), bytearray()

    def drain(pipe, buffer):
        for chunk in iter(lambda: os.read(pipe.fileno(), 4096), b""):
            buffer.extend(chunk)

    readers = [threading.Thread(target=drain, args=pair, daemon=True)
               for pair in ((child.stdout, stdout), (child.stderr, stderr))]
    for reader in readers:
        reader.start()
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while b"simulating:" not in stderr and child.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert b"simulating:" in stderr and child.poll() is None, bytes(stderr)
        child.send_signal(signal.SIGINT)
        child.wait(timeout=STARTUP_TIMEOUT_S)
    finally:
        if child.poll() is None:  # only on a failed test: the child this test started
            child.kill()
            child.wait()
        for reader in readers:
            reader.join(timeout=10)
        child.stdout.close()
        child.stderr.close()
    report = (child.returncode, bytes(stdout)[:300], bytes(stderr)[-1000:])
    assert child.returncode == EXIT_INTERRUPTED, report
    assert b"Traceback" not in stderr
    summary = read_summary(out)
    assert summary["status"] == "interrupted", report
    assert stdout.startswith(b"*** STATUS INTERRUPTED ***")
    assert 0 < summary["time_end_s"] < LONG_RUN_S
    assert f"results kept up to t = {summary['time_end_s']:.9g} s" in summary["message"]
    kinematics = read_sto(out / "kinematics.sto")
    assert kinematics.time.shape[0] == summary["n_samples"] and kinematics.time[-1] == summary["time_end_s"]


def _interrupt_on_call(monkeypatch, name, call):
    real = getattr(chunks_module, name)
    calls = []

    def interrupted(*args, **kwargs):
        calls.append(args[4])
        if len(calls) == call:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(chunks_module, name, interrupted)
    return calls


def test_interrupt_between_chunks_keeps_the_chunks_before_it(tmp_path, monkeypatch):
    calls = _interrupt_on_call(monkeypatch, "integrate_adaptive", 3)
    out = tmp_path / "out"
    code, stdout, _ = run_cli(["run", "--rtol", "1e-4", "--out", str(out), *SHORT])
    summary = read_summary(out)
    assert code == EXIT_INTERRUPTED and summary["status"] == "interrupted"
    assert summary["time_end_s"] == pytest.approx(calls[2][0]) and summary["n_samples"] > 1
    assert stdout.startswith("*** STATUS INTERRUPTED ***")


def test_ctrl_c_during_a_chunk_keeps_that_chunk_and_stops_before_the_next(tmp_path, monkeypatch):
    """SIGINT arriving while a compiled chunk runs (here: just before it starts) is deferred to the chunk's end.  The
    first call integrates the scratch chunk that loads the kernels before the run's clock starts
    (``chunks._load_kernels``)."""
    real = chunks_module.integrate_adaptive
    calls = []

    def ctrl_c_inside(*args, **kwargs):
        calls.append(args[4])
        if len(calls) == 3:
            signal.raise_signal(signal.SIGINT)
        return real(*args, **kwargs)

    monkeypatch.setattr(chunks_module, "integrate_adaptive", ctrl_c_inside)
    out = tmp_path / "out"
    code, _, _ = run_cli(["run", "--rtol", "1e-4", "--out", str(out), *SHORT])
    summary = read_summary(out)
    assert code == EXIT_INTERRUPTED and summary["status"] == "interrupted"
    assert len(calls) == 3 and summary["time_end_s"] == pytest.approx(calls[2][1])  # the second chunk is kept
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # and Python's handler is back


def test_interrupt_while_writing_leaves_no_truncated_file_and_no_summary(tmp_path, monkeypatch):
    def interrupted(path, text, **kwargs):  # summary.json, the last data file
        raise KeyboardInterrupt

    monkeypatch.setattr("glenosim.results.result.atomic_write_text", interrupted)
    out = tmp_path / "out"
    code, _, stderr = run_cli(["run", "--out", str(out), *SHORT])
    assert code == EXIT_INTERRUPTED and stderr.count("\n") == 1 and "interrupted" in stderr
    assert not (out / SUMMARY_FILE).exists()
    assert not list(out.glob(".*.partial"))


class _FullDisk:
    """A text file whose writes fail with ENOSPC once ``budget`` characters have been written (after writing the
    part that fits, as a full disk does)."""

    def __init__(self, handle, state):
        self._handle, self._state = handle, state

    def write(self, text):
        room = self._state["budget"] - self._state["written"]
        if len(text) > room:
            self._handle.write(text[:max(room, 0)])
            self._state["written"] += max(room, 0)
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self._state["written"] += len(text)
        return self._handle.write(text)

    def __getattr__(self, name):
        return getattr(self._handle, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self._handle.__exit__(*exc)


def _full_disk_after(monkeypatch, budget):
    state = {"budget": budget, "written": 0}
    proxy = types.SimpleNamespace(**{name: getattr(os, name) for name in dir(os) if not name.startswith("__")})
    proxy.fdopen = lambda *args, **kwargs: _FullDisk(os.fdopen(*args, **kwargs), state)
    monkeypatch.setattr(atomic, "os", proxy)


@pytest.fixture(scope="module")
def clean_files(tmp_path_factory):
    out = tmp_path_factory.mktemp("clean") / "out"
    assert run_cli(["run", "--out", str(out), *SHORT])[0] == 0
    return {name: (out / name).read_bytes() for name in DATA_FILES}


@pytest.mark.parametrize("failing", DATA_FILES)
def test_disk_full_in_the_middle_of_a_file_names_it_and_leaves_the_folder_as_it_was(tmp_path, monkeypatch,
                                                                                   clean_files, failing):
    index = DATA_FILES.index(failing)
    budget = sum(len(clean_files[name].decode()) for name in DATA_FILES[:index])
    budget += len(clean_files[failing].decode()) // 2
    _full_disk_after(monkeypatch, budget)
    out = tmp_path / "out"
    code, _, stderr = run_cli(["run", "--out", str(out), *SHORT])
    stderr = messages(stderr)
    assert code == EXIT_IO_ERROR and stderr.count("\n") == 1, stderr
    assert stderr.startswith(f"glenosim: error: {out / failing}: {os.strerror(errno.ENOSPC)}; nothing was written"), \
        stderr
    assert not out.exists()  # the run was staged beside it and never made visible
    assert sorted(path.name for path in tmp_path.iterdir()) == []  # no staging folder, lock or .partial left


def test_an_existing_result_folder_is_neither_mixed_nor_destroyed(tmp_path, monkeypatch):
    out = tmp_path / "out"
    assert run_cli(["run", "--out", str(out), "--duration", "0.3"])[0] == 0
    (out / "notes.txt").write_text("mine")
    before = {path.name: (path.read_bytes(), path.stat().st_mtime_ns) for path in out.iterdir()}
    assert set(FIGURE_FILES) <= set(before)

    def refuse(*args, **kwargs):
        raise AssertionError("simulating started although the output folder is refused")

    with monkeypatch.context() as patch:
        patch.setattr(simulate_module, "build_system", refuse)
        code, _, stderr = run_cli(["run", "--out", str(out), *SHORT])
    assert code == 2 and stderr.count("\n") == 1 and "--overwrite" in stderr and SUMMARY_FILE in stderr
    assert {path.name: (path.read_bytes(), path.stat().st_mtime_ns) for path in out.iterdir()} == before

    code, _, _ = run_cli(["run", "--out", str(out), "--overwrite", "--hand-load", "1", *SHORT])
    assert code == 0
    names = {path.name for path in out.iterdir()}
    assert names == set(DATA_FILES) | {MANIFEST_FILE, "notes.txt"}  # the old figures are gone with the old run
    assert (out / "notes.txt").read_text() == "mine"
    assert read_summary(out)["settings"]["hand_load"] == 1.0


def test_a_folder_left_by_a_crashed_run_is_not_silently_reused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "kinematics.sto").write_text("truncated")
    for extra in ([], ["--overwrite"]):  # no manifest lists it: not even --overwrite removes it
        code, _, stderr = run_cli(["run", "--out", str(out), *SHORT, *extra])
        assert code == 2 and "kinematics.sto" in stderr
        assert (out / "kinematics.sto").read_text() == "truncated"
