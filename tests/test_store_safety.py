"""One writer per store and checksummed chunks (issue 18): two real processes on one store, a
stale lock after SIGKILL taken over, damaged chunks named by ``verify`` and by every reader,
and recomputed by a resume into exactly the undamaged store.  Short runs (20 s simulated,
24 realisations of ~0.1 s each)."""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import zarr

from drillstring.cli import main
from drillstring.config import axial_torsional_config, with_overrides
from drillstring.stochastic import lock as lk
from drillstring.stochastic import store as mc
from drillstring.stochastic.integrity import scan_store
from drillstring.stochastic.runner import run_montecarlo
from drillstring.stochastic.store import DamagedStoreError, StoreFormatError, open_store
from drillstring.stochastic.uncertainty import Uncertainty
from helpers import assert_same_store

SHORT = ["simulation.t_end=20.0", "simulation.window=[10.0, 20.0]"]
UNC = Uncertainty(bitrock=0.05, mass=0.01, damping=0.01, stiffness=0.01)
N, SEED = 24, 5
ARGS = ["montecarlo", "--samples", str(N), "--seed", str(SEED), "--workers", "1",
        "--delta-bitrock", "0.05", "--delta-mass", "0.01", "--delta-damping", "0.01",
        "--delta-stiffness", "0.01", "--flush-interval", "0", "--quiet",
        *(a for s in SHORT for a in ("--set", s))]
SRC = str(Path(__file__).resolve().parents[1] / "src")


@pytest.fixture(scope="module")
def cfg():
    return with_overrides(axial_torsional_config(), SHORT)


@pytest.fixture(scope="module")
def reference(cfg, tmp_path_factory):
    store = tmp_path_factory.mktemp("ref") / "ref.zarr"
    run_montecarlo(cfg, UNC, N, SEED, store, workers=1)
    return store


def cli(*args):
    return subprocess.Popen([sys.executable, "-m", "drillstring", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def n_done(store: Path) -> int:
    try:
        return int((zarr.open_group(str(store), mode="r")["status"][:] > 0).sum())
    except Exception:   # not created yet
        return 0


def test_second_process_refused_then_stale_lock_taken_over_after_sigkill(reference, tmp_path,
                                                                        capsys):
    """A second run (this test's process) on a store a first process is filling is refused
    with one line naming the first (even while the first is still creating the store);
    after the first is SIGKILLed, the next run takes over its stale lock, says so, and
    completes exactly the uninterrupted store."""
    store = tmp_path / "s.zarr"
    lock_file = lk.store_lock_path(store)
    first = cli(*ARGS, "--out", str(store))
    try:
        end = time.time() + 120
        while not lock_file.exists() and first.poll() is None and time.time() < end:
            time.sleep(0.005)
        capsys.readouterr()
        assert main([*ARGS, "--out", str(store)]) == 2   # likely while the store is created
        err = capsys.readouterr().err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in err and "FileExistsError" not in err
        assert f"store {store} is in use by another run: pid {first.pid} on host " \
               f"{socket.gethostname()}" in lines[0] and "`drillstring montecarlo" in lines[0]
        while n_done(store) < 2 and first.poll() is None and time.time() < end:
            time.sleep(0.005)
        os.kill(first.pid, signal.SIGKILL)
        first.wait()
    finally:
        if first.poll() is None:
            os.kill(first.pid, signal.SIGKILL)
            first.wait()
    held = n_done(store)
    assert 2 <= held < N, "the first run finished before it could be killed"
    assert lock_file.exists()   # a SIGKILL leaves the lock behind
    assert main([*ARGS, "--out", str(store)]) == 0
    out, err = capsys.readouterr()
    assert f"took over the stale lock of pid {first.pid}" in err
    assert "no longer running" in err and len(err.strip().splitlines()) == 1
    assert json.loads(out)["computed_now"] == N - held
    assert not lock_file.exists()
    assert_same_store(reference, store)


def test_sigterm_and_ctrl_c_end_a_run_cleanly_and_the_store_resumes(reference, tmp_path,
                                                                    capsys):
    """Ctrl-C (SIGINT) and SIGTERM (a batch system ending a job) in the middle of a run
    release the store's lock, exit status 130 / 143, at most one line and no traceback (nor a
    crash: an exception raised inside a compiled kernel's call could); the rerun needs no
    takeover and completes exactly the reference."""
    store = tmp_path / "t.zarr"
    for k, (sig, rc) in enumerate(((signal.SIGINT, 130), (signal.SIGTERM, 143))):
        p = cli(*ARGS, "--out", str(store))
        end = time.time() + 120
        while n_done(store) < 2 * (k + 1) and p.poll() is None and time.time() < end:
            time.sleep(0.005)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
        assert p.returncode == rc and "Traceback" not in err, err
        assert len(err.strip().splitlines()) <= 1
        assert not lk.store_lock_path(store).exists()
    capsys.readouterr()
    assert main([*ARGS, "--out", str(store)]) == 0
    assert "warning" not in capsys.readouterr().err
    assert_same_store(reference, store)


def _corrupt(path: Path) -> None:
    path.write_bytes(np.random.default_rng(1).bytes(64))


def test_damaged_chunks_named_by_verify_and_readers_then_recomputed(cfg, reference, tmp_path,
                                                                     monkeypatch, capsys):
    """Chunks of 8 realisations: one chunk of the measures and one of a series overwritten
    with random bytes, a row flagged done with no values (what two writers interleaving
    their chunks left), a chunk of the deterministic response damaged.  ``verify`` names the
    realisations (exit 1), ``stats`` names them in one line, a resume says so and recomputes
    them, and the store then equals the reference; ``verify`` is then clean (exit 0)."""
    store = tmp_path / "d.zarr"
    monkeypatch.setattr(mc, "SAMPLE_CHUNK", 8)
    nt = open_store(reference).sizes["time"]
    monkeypatch.setattr(mc, "ROW_CHUNK_BYTES", 8 * 8 * nt)
    run_montecarlo(cfg, UNC, N, SEED, store, workers=1)
    _corrupt(store / "measures" / "c" / "1" / "0")       # realisations 8-15
    _corrupt(store / "bit_speed" / "c" / "2" / "0")      # realisations 16-23
    _corrupt(store / "deterministic_rop" / "c" / "0")
    group = zarr.open_group(str(store), mode="r+")
    assert group["status"][3] == mc.DONE
    rop = group["rop"][0:8]
    rop[3] = np.nan
    group["rop"][0:8] = rop                              # row 3: done, no values

    capsys.readouterr()
    assert main(["verify", str(store), "--json"]) == 1
    found = json.loads(capsys.readouterr().out)
    assert found["damaged_samples"] == [3, *range(8, 24)]
    assert found["damaged_arrays"] == ["deterministic_rop"] and found["checksums"]
    reasons = {d["array"]: d["reason"] for d in found["damage"]}
    assert "checksum" in reasons["measures"] and "no values" in reasons["rop"]
    assert main(["verify", str(store)]) == 1
    assert "damaged realisations (17): 3, 8-23" in capsys.readouterr().out

    assert main(["stats", str(store)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert "cannot be read: its checksum does not match" in err and "realisations" in err
    assert "reshape" not in err and "drillstring verify" in err
    with pytest.raises(DamagedStoreError, match="realisations 8-15 of measures"):
        open_store(store)["mean_rop_m_s"].load()

    assert main([*ARGS, "--out", str(store)]) == 0
    out, err = capsys.readouterr()
    assert "17 damaged realisations (3, 8-23)" in err and "recomputed" in err
    assert "deterministic_rop rewritten" in err
    assert json.loads(out)["computed_now"] == 17
    assert_same_store(reference, store)
    assert main(["verify", str(store)]) == 0
    assert capsys.readouterr().out.strip().endswith("clean")


def test_damaged_coordinate_and_format_versions(reference, tmp_path, capsys):
    """A damaged coordinate is named when the store is opened (and rewritten by a resume,
    exactly); a store of a newer format is refused in one line; a format 1 store (no
    checksums) is still read, and a resume says it has no checksums."""
    store = tmp_path / "c.zarr"
    shutil.copytree(reference, store)
    _corrupt(store / "time" / "c" / "0")
    with pytest.raises(DamagedStoreError, match="damaged time"):
        open_store(store)
    cfg = with_overrides(axial_torsional_config(), SHORT)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert run_montecarlo(cfg, UNC, N, SEED, store, workers=1)["computed_now"] == 0
    assert any("time rewritten from the deterministic response" in str(w.message)
               for w in caught)
    assert_same_store(reference, store)

    newer = tmp_path / "newer.zarr"
    shutil.copytree(reference, newer)
    zarr.open_group(str(newer), mode="r+").attrs["format_version"] = 99
    with pytest.raises(StoreFormatError, match="format version 99, newer"):
        open_store(newer)
    capsys.readouterr()
    assert main(["stats", str(newer)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "upgrade drillstring" in err

    old = tmp_path / "old.zarr"
    ds = open_store(reference).load()
    del ds.attrs["format_version"]
    for var in ds.variables.values():
        var.encoding = {}
    ds.to_zarr(old, consolidated=False)   # an old layout (one array per measure) too
    assert scan_store(old).clean and not scan_store(old).checksums
    with pytest.warns(lk.StoreWarning, match="without chunk checksums"):
        run_montecarlo(cfg, UNC, N, SEED, old, workers=1)
    assert_same_store(reference, old)


# -- the lock itself -------------------------------------------------------------------------


def _write_lock(path: Path, **fields) -> None:
    holder = {"host": socket.gethostname(), "pid": os.getpid(), "started": time.time(),
              "command": "drillstring montecarlo ...", "heartbeat": time.time(),
              "token": "0" * 16} | fields
    path.write_text(json.dumps(holder))


def test_stale_and_live_locks(tmp_path):
    path = tmp_path / "s.zarr.lock"
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    _write_lock(path, pid=int(done.stdout))                      # this host, process gone
    with pytest.warns(lk.StoreWarning, match=f"stale lock of pid {int(done.stdout)} .*no "
                                             "longer running"):
        with lk.Lock(path, "store s.zarr") as held:
            assert json.loads(path.read_text())["token"] == held.token
    assert not path.exists()
    _write_lock(path, host="elsewhere", pid=1, heartbeat=time.time() - 1000)
    with pytest.warns(lk.StoreWarning, match="on host elsewhere.*no heartbeat for 1000 s"):
        with lk.Lock(path, "store s.zarr"):
            pass
    _write_lock(path, host="elsewhere", pid=1)                   # another host, heartbeat now
    with pytest.raises(lk.LockedError, match=r"store s\.zarr is in use by another run: pid 1 "
                                             r"on host elsewhere, started .* running `drill"):
        lk.Lock(path, "store s.zarr").acquire()
    _write_lock(path)                                            # this process, another lock
    with pytest.raises(lk.LockedError):
        lk.Lock(path, "store s.zarr").acquire()
    path.unlink()


def test_lock_released_on_error_reentrant_heartbeat_and_lost(tmp_path, monkeypatch):
    path = tmp_path / "x.lock"
    with pytest.raises(RuntimeError), lk.Lock(path, "x"):
        assert path.exists()
        raise RuntimeError("boom")
    assert not path.exists()
    monkeypatch.setattr(lk, "HEARTBEAT_S", 0.05)
    with lk.Lock(path, "x") as outer:
        with lk.Lock(path, "x") as inner:   # the same process: the same lock
            assert inner is outer
        assert path.exists()
        beat = json.loads(path.read_text())["heartbeat"]
        time.sleep(0.3)
        assert json.loads(path.read_text())["heartbeat"] > beat
        _write_lock(path, token="f" * 16)   # taken over by another run
        with pytest.raises(lk.LockLostError):
            outer.check()
    assert path.exists()   # not ours any more: left alone
    path.unlink()


def test_sigterm_and_ctrl_c_release_the_lock(tmp_path):
    path = tmp_path / "t.lock"
    # Ctrl-C as in a terminal: a test run started as a background job of a shell inherits an
    # ignored SIGINT (POSIX), and so would this child, which then sleeps through it
    code = textwrap.dedent(f"""
        import signal, sys, time
        signal.signal(signal.SIGINT, signal.default_int_handler)
        sys.path.insert(0, {SRC!r})
        from drillstring.stochastic.lock import Lock
        with Lock({str(path)!r}, "t"):
            print("held", flush=True)
            time.sleep(60)
    """)
    for sig, rcs in ((signal.SIGTERM, {143}), (signal.SIGINT, {1, -signal.SIGINT})):
        p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        assert p.stdout.readline().strip() == "held" and path.exists()
        p.send_signal(sig)
        try:
            p.communicate(timeout=30)
        except subprocess.TimeoutExpired:   # say what the child was doing, for the record
            state = _process_state(p.pid)
            p.kill()
            p.communicate()
            pytest.fail(f"{sig.name}: the lock holder did not end within 30 s; {state}")
        assert p.returncode in rcs and not path.exists()


def _process_state(pid: int) -> str:
    """The signal masks, state and threads of process ``pid`` (Linux /proc; empty elsewhere)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            lines = [x.strip() for x in f if x.startswith(("State", "Threads", "Sig"))]
    except OSError:
        return ""
    return "; ".join(lines)


def test_run_folder_written_by_one_command_at_a_time(tmp_path, monkeypatch):
    """A run folder another process is writing: a save waits, then is refused in one line
    naming it; the folder is left as the other wrote it."""
    from drillstring.api.result import Provenance, write_run_folder
    from drillstring.output import runfolder

    out = tmp_path / "run"
    out.mkdir()
    code = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {SRC!r})
        from drillstring.output.runfolder import run_folder_lock
        with run_folder_lock({str(out)!r}):
            print("held", flush=True)
            time.sleep(60)
    """)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "held"
        monkeypatch.setattr(runfolder, "RUN_FOLDER_WAIT_S", 0.3)
        prov = Provenance(command="test", argv=["test"], started=time.time())
        with pytest.raises(lk.LockedError, match=f"run folder {out} is in use by another "
                                                 f"run: pid {p.pid}"):
            write_run_folder(out, prov, model=None, defaults="thesis", config=None,
                             results=[])
        assert not (out / "run.json").exists()
    finally:
        p.kill()
        p.wait()
    with pytest.warns(lk.StoreWarning, match=f"took over the stale lock of pid {p.pid}"):
        written = write_run_folder(out, prov, model=None, defaults="thesis", config=None,
                                   results=[])   # the holder was killed: taken over
    assert (out / "run.json") in written and not (out / runfolder.LOCK_FILE).exists()


def test_the_stores_of_identify_and_robust_optimisation_are_locked(cfg, tmp_path):
    """``identify``'s candidate stores and ``optimize --robust``'s point stores go through the
    same lock: one held by another live process is refused before anything is computed."""
    from drillstring.identification.ensembles import compute_stores, ensemble_store
    from drillstring.studies.optimize import point_store, run_robust_grid

    candidate = ensemble_store(tmp_path, 0.01, 2, 0)
    point = point_store(tmp_path, 100.0, 100e3)
    for store in (candidate, point):
        _write_lock(lk.store_lock_path(store), pid=os.getppid())   # alive, not this process
    with pytest.raises(lk.LockedError, match=f"store {candidate} is in use"):
        compute_stores(cfg, [(0.01, 2, 0, candidate)], workers=1)
    with pytest.raises(lk.LockedError, match=f"store {point} is in use"):
        run_robust_grid(cfg, Uncertainty(bitrock=0.01), [100.0], [100e3], 2, 0, tmp_path, 0.1,
                        workers=1)
    assert not candidate.exists() and not point.exists()
