"""Monte Carlo layer: reproducibility, resumption after SIGKILL, a real Dask cluster losing a
worker, and refusal of bad input.  Short runs (20 s simulated, window 10-20 s)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from drillstring.config import ConfigError, axial_torsional_config, with_overrides
from drillstring.stochastic.runner import StoreJob, run_montecarlo, run_stores
from drillstring.stochastic.store import DONE, PENDING, QUANTITIES, open_store
from drillstring.stochastic.uncertainty import Uncertainty
from helpers import assert_same_store

SHORT = ["simulation.t_end=20.0", "simulation.window=[10.0, 20.0]"]
CLI_SHORT = [a for s in SHORT for a in ("--set", s)]
UNC = Uncertainty(bitrock=0.05, mass=0.01, damping=0.01, stiffness=0.01)


@pytest.fixture(scope="module")
def cfg():
    return with_overrides(axial_torsional_config(), SHORT)


def cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "drillstring", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def test_zero_dispersion_reproduces_the_deterministic_response(cfg, tmp_path):
    store = tmp_path / "d0.zarr"
    counts = run_montecarlo(cfg, Uncertainty(), 2, 7, store, workers=1)
    assert counts == {"requested": 2, "done": 2, "failed": 0, "computed_now": 2}
    ds = open_store(store)
    for q in QUANTITIES:
        np.testing.assert_array_equal(ds[q].values[0], ds[f"deterministic_{q}"].values)
        np.testing.assert_array_equal(ds[q].values[1], ds[f"deterministic_{q}"].values)


@pytest.fixture(scope="module")
def reference(cfg, tmp_path_factory):
    store = tmp_path_factory.mktemp("ref") / "ref.zarr"
    run_montecarlo(cfg, UNC, 12, 3, store, workers=1)
    return store


def test_same_seed_same_store_with_one_and_two_workers(cfg, reference, tmp_path):
    store = tmp_path / "two.zarr"
    run_montecarlo(cfg, UNC, 12, 3, store, workers=2)
    assert_same_store(reference, store)
    # and realisations differ from each other (the seeds are really spawned per index)
    rop = open_store(store)["mean_rop_m_s"].values
    assert np.unique(rop).size == rop.size


def test_stores_run_jointly_on_one_pool_equal_the_stores_run_one_after_another(
        cfg, reference, tmp_path):
    """A study's stores on one pool (the next store's tasks submitted while the previous
    one's still run, each row routed to its store's writer) are, bit for bit, the stores
    computed one after another; a complete store of the study is skipped, a partial one
    resumed, and every lock is released."""
    import shutil

    import zarr

    other = with_overrides(cfg, ["operation.static_bit_force=95e3"])
    alone = tmp_path / "b_alone.zarr"
    run_montecarlo(other, Uncertainty(bitrock=0.1), 7, 5, alone, workers=1)
    complete, partial, partial_ref = (tmp_path / f"{n}.zarr" for n in ("c", "p", "p_ref"))
    run_montecarlo(cfg, Uncertainty(), 2, 7, complete, workers=1)
    run_montecarlo(cfg, UNC, 5, 9, partial_ref, workers=1)
    shutil.copytree(partial_ref, partial)
    zarr.open_group(str(partial), mode="r+")["status"][2:] = PENDING   # rows 2-4 lost
    jobs = [StoreJob(cfg, UNC, 12, 3, tmp_path / "a.zarr"),
            StoreJob(other, Uncertainty(bitrock=0.1), 7, 5, tmp_path / "b.zarr"),
            StoreJob(cfg, Uncertainty(), 2, 7, complete),
            StoreJob(cfg, UNC, 5, 9, partial)]
    order = []
    counts = run_stores(jobs, workers=2, finished=lambda k, c: order.append(k))
    assert [c["computed_now"] for c in counts] == [12, 7, 0, 3]
    assert [c["done"] + c["failed"] for c in counts] == [12, 7, 2, 5]
    assert sorted(order) == [0, 1, 2, 3]
    assert_same_store(reference, jobs[0].path)
    assert_same_store(alone, jobs[1].path)
    assert_same_store(partial_ref, partial)
    assert not list(tmp_path.glob("*.lock"))
    with pytest.raises(ConfigError, match="appears twice"):
        run_stores([jobs[0], jobs[0]], workers=1)


def test_rerun_computes_nothing_and_mixing_settings_is_refused(cfg, reference):
    assert run_montecarlo(cfg, UNC, 12, 3, reference, workers=1)["computed_now"] == 0
    for kw in ({"seed": 4}, {"samples": 13}, {"unc": Uncertainty(bitrock=0.06)},
               {"cfg": with_overrides(cfg, ["operation.static_bit_force=95e3"])}):
        args = {"cfg": cfg, "unc": UNC, "samples": 12, "seed": 3, **kw}
        with pytest.raises(ConfigError, match="refusing to mix") as info:
            run_montecarlo(args["cfg"], args["unc"], args["samples"], args["seed"], reference,
                           workers=1)
        assert "--" not in str(info.value)   # a library error names no command-line flag


def _wait_done(store: Path, at_least: int, timeout: float = 120.0) -> int:
    end = time.time() + timeout
    while time.time() < end:
        if (store / "status").exists():
            try:
                n = int((xr.open_zarr(store, consolidated=False)["status"].values > 0).sum())
            except Exception:  # metadata being written
                n = 0
            if n >= at_least:
                return n
        time.sleep(0.05)
    raise TimeoutError("the Monte Carlo run made no progress")


def test_sigkill_then_rerun_gives_exactly_the_uninterrupted_store(tmp_path):
    # 200 s realisations (about 0.1 s each): with the 20 s ones of the other tests the last
    # nine could finish between two polls of the store, before the kill
    long = ["simulation.t_end=200.0", "simulation.window=[100.0, 200.0]"]
    base = ["montecarlo", "--samples", "12", "--seed", "3", "--workers", "1", "--quiet",
            "--delta-bitrock", "0.05", "--delta-mass", "0.01", "--delta-damping", "0.01",
            "--delta-stiffness", "0.01", "--flush-interval", "0",
            *[a for s in long for a in ("--set", s)]]
    # the uninterrupted reference from the same command line (same process environment)
    reference = tmp_path / "ref.zarr"
    r = cli(*base, "--out", str(reference))
    assert r.wait(timeout=300) == 0, r.communicate()[1]
    store = tmp_path / "killed.zarr"
    args = [*base, "--out", str(store)]
    p = cli(*args)
    n = _wait_done(store, 3)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    done_at_kill = int((open_store(store)["status"].values > 0).sum())
    assert n <= done_at_kill < 12, "the run finished before it could be killed"
    # a kill during a write leaves Zarr's temporary file behind: the rerun removes it
    leftover = store / "rop" / "zarr.0123456789abcdef0123456789abcdef.partial"
    leftover.write_bytes(b"torn")
    q = cli(*args)
    out, err = q.communicate(timeout=300)
    assert q.returncode == 0, err
    assert not leftover.exists() and "not recognized" not in err
    counts = json.loads(out)
    assert counts["done"] + counts["failed"] == 12
    assert counts["computed_now"] == 12 - done_at_kill
    assert_same_store(reference, store)


def test_real_dask_cluster_survives_a_killed_worker(cfg, reference, tmp_path):
    sched_file = tmp_path / "scheduler.json"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                               "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)]
    try:
        end = time.time() + 60
        while not sched_file.exists() and time.time() < end:
            time.sleep(0.1)
        time.sleep(0.3)
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads",
                 "1", "--no-dashboard", "--nworkers", "1"], stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL, env=env, start_new_session=True))
        store = tmp_path / "cluster.zarr"
        args = ["montecarlo", "--samples", "12", "--seed", "3", "--quiet", "--scheduler",
                address, "--delta-bitrock", "0.05", "--delta-mass", "0.01", "--delta-damping",
                "0.01", "--delta-stiffness", "0.01", "--out", str(store), *CLI_SHORT]
        run = cli(*args)
        _wait_done(store, 2, timeout=180)
        os.killpg(procs[1].pid, signal.SIGKILL)       # one worker dies mid-run
        out, err = run.communicate(timeout=300)
        assert run.returncode == 0, err
        counts = json.loads(out)
        assert counts["done"] + counts["failed"] == 12
        assert_same_store(reference, store)
    finally:
        for p in procs[::-1]:
            try:
                os.killpg(p.pid, signal.SIGKILL) if p is not procs[0] else p.kill()
            except (ProcessLookupError, PermissionError):
                pass


@pytest.mark.parametrize("args, needle", [
    (["--delta-bitrock", "0.9"], "--delta-bitrock: 0.9 is outside [0, 0.6547)"),
    (["--delta-mass", "-0.1"], "--delta-mass: -0.1 is outside"),
    (["--samples", "0"], "--samples"),
    (["--scheduler", "tcp://127.0.0.1:9"], "--scheduler: 'tcp://127.0.0.1:9' cannot be reached"),
    (["--flush-interval", "-1"], "--flush-interval: -1.0 is not a finite number"),
])
def test_bad_input_one_line(args, needle, tmp_path):
    base = {"--samples": "2"}
    flat = [*(x for k, v in base.items() if k not in args for x in (k, v)), *args]
    start = time.time()
    p = cli("montecarlo", *flat, "--out", str(tmp_path / "s.zarr"), "--quiet", *CLI_SHORT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2, err
    assert needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert time.time() - start < 30


def test_bad_input_is_one_line_with_the_progress_bar_on(tmp_path):
    """Without --quiet too: the bar opens only when computing starts."""
    p = cli("montecarlo", "--samples", "2", "--delta-bitrock", "0.9", "--out",
            str(tmp_path / "s.zarr"), *CLI_SHORT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2 and err.strip().splitlines() == [err.strip()]
    assert err.startswith("drillstring: error: --delta-bitrock")


def test_stats_json_counts_and_convergence(reference):
    p = cli("stats", str(reference), "--json")
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    s = json.loads(out)
    # one realisation of this seed has a negative mean ROP in the window (recorded failure)
    assert s["n_done"] + s["n_failed"] == 12 and len(s["conv"]) == s["n_done"]
    assert sum(s["excluded"].values()) == s["n_failed"]
    assert len(s["failure_reasons"]) == s["n_failed"]
    # conv(n_s) is a running mean of positive energies
    conv = np.array(s["conv"])
    assert np.all(conv > 0)
    assert set(s["measures"]) >= {"mean_rop_m_s", "stick_slip_factor", "fatigue_damage"}
    assert s["measures"]["mean_rop_m_s"]["cov"] > 0


def test_store_creation_does_not_allocate_the_ensemble(cfg, tmp_path):
    """_create_store declares the samples x time arrays lazily: creating a store for 20000
    realisations of 10001 instants (4 x 1.6 GB dense) allocates a few MiB and writes no row;
    unwritten rows read as NaN and pending.  20 MiB bounds the metadata, the coordinates and
    the per-sample flags (tracemalloc sees numpy's allocations)."""
    import tracemalloc

    from drillstring.stochastic.store import SUMMARY, _create_store

    t = np.arange(10001) * 0.01
    det = xr.Dataset({q: ("time", np.zeros(t.size)) for q in QUANTITIES}, coords={"time": t})
    tracemalloc.start()
    try:
        _create_store(tmp_path / "big.zarr", cfg, UNC, 1, 20000, det)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20 * 2**20, f"{peak / 2**20:.1f} MiB"
    rows = sum(1 for _ in (tmp_path / "big.zarr" / "rop").rglob("c/*"))
    assert rows == 0
    ds = open_store(tmp_path / "big.zarr")
    assert ds["status"].dtype == np.int8 and not ds["status"][:100].values.any()
    assert np.isnan(ds["rop"][19999].values).all()
    assert np.isnan(ds[next(iter(SUMMARY))][:10].values).all()
    np.testing.assert_array_equal(ds["deterministic_rop"].values, det["rop"].values)


def deterministic_of(ds):
    """The deterministic response a store was created with, as _create_store takes it."""
    return xr.Dataset({q: ("time", ds[f"deterministic_{q}"].values) for q in QUANTITIES},
                      coords={"time": ds["time"].values})


def test_rows_written_in_any_batches_give_the_same_store(cfg, reference, tmp_path,
                                                          monkeypatch):
    """The writer's batches (flush_interval) and the chunks (each written whole from the
    writer's copy, kept or read back when a later batch touches it again) change nothing: the
    reference's realisations written one row at a time in order, and in shuffled batches of
    uneven sizes, with 5-sample chunks of every array (so that batches leave holes in a chunk
    and straddle chunks), give exactly the reference store (run_montecarlo, one 12-sample
    chunk)."""
    import zarr

    from drillstring.stochastic import store as mc
    from drillstring.stochastic.adapters import make_adapter
    from drillstring.stochastic.uncertainty import realisation
    from drillstring.stochastic.writer import _RowWriter

    adapter = make_adapter("axial-torsional", cfg)
    results = [realisation(adapter, UNC, 3, i) for i in range(12)]
    ref = open_store(reference)
    monkeypatch.setattr(mc, "SAMPLE_CHUNK", 5)
    monkeypatch.setattr(mc, "ROW_CHUNK_BYTES", 5 * 8 * ref.sizes["time"])  # 5 rows a chunk
    det = deterministic_of(ref)
    order = np.random.default_rng(0).permutation(12)
    for name, batches in (("rows", [[i] for i in range(12)]),
                          ("batches", np.split(order, [1, 4, 5, 9]))):
        store = tmp_path / f"{name}.zarr"
        mc._create_store(store, cfg, UNC, 3, 12, det)
        group = zarr.open_group(str(store))
        assert group["status"].chunks == (5,) and group["rop"].chunks[0] == 5
        writer = _RowWriter(store, ref.sizes["time"], adapter.spec)
        for batch in batches:
            writer([results[i] for i in batch])
        assert_same_store(reference, store)
        assert (json.loads(open_store(store).attrs["failures"])
                == json.loads(ref.attrs["failures"]))


def test_writer_rows_cut_short_and_rewritten(cfg, reference, tmp_path):
    """A row cut short (a lift-off with simulation.lift_off = 'stop') is NaN after its end,
    and a row written again (a rerun after a kill that beat its status flag) replaces
    everything the earlier one held, in every array; a failed row without series or measures
    is NaN there."""
    from drillstring.stochastic import store as mc
    from drillstring.stochastic.writer import _RowWriter

    ref = open_store(reference)
    nt = ref.sizes["time"]
    det = deterministic_of(ref)
    store = tmp_path / "cut.zarr"
    mc._create_store(store, cfg, UNC, 3, 12, det)
    germ = np.eye(2)

    def row(index, series, summary, status):
        return {"index": index, "status": status,
                "failure": mc.NO_FAILURE if status == mc.DONE else mc.LIFTED_OFF,
                "reason": "" if status == mc.DONE else "test", "germ": germ + index,
                **({"series": series} if series is not None else {}),
                **({"summary": summary} if summary is not None else {})}

    full = {q: np.full(nt, 7.0) for q in QUANTITIES}
    writer = _RowWriter(store, nt)
    writer([row(4, full, dict.fromkeys(mc.SUMMARY, 1.0), mc.DONE),
            row(5, full, dict.fromkeys(mc.SUMMARY, 2.0), mc.DONE)])
    short = {q: np.arange(5.0) for q in QUANTITIES}
    writer([row(4, short, None, mc.FAILED), row(5, None, None, mc.FAILED)])
    ds = open_store(store).load()
    for q in QUANTITIES:
        np.testing.assert_array_equal(ds[q].values[4, :5], np.arange(5.0))
        assert np.isnan(ds[q].values[4, 5:]).all() and np.isnan(ds[q].values[5]).all()
        assert np.isnan(ds[q].values[[0, 1, 2, 3, 6]]).all()
    for name in mc.SUMMARY:
        assert np.isnan(ds[name].values[[4, 5]]).all()
    p_, f_ = mc.PENDING, mc.FAILED
    np.testing.assert_array_equal(ds["status"].values, [p_, p_, p_, p_, f_, f_, *[p_] * 6])
    np.testing.assert_array_equal(ds["failure"].values[4:6], [mc.LIFTED_OFF] * 2)
    np.testing.assert_array_equal(ds["bitrock_germ"].values[5], germ + 5)


def test_store_layout_and_resuming_a_store_of_the_older_layout(cfg, reference, tmp_path):
    """The scalar measures are stored together, (sample, measure) with their names and units,
    and open_store gives one variable each.  A store of the older layout (one array per
    measure) half done is still resumed into exactly the reference."""
    import zarr

    from drillstring.stochastic.store import SUMMARY

    group = zarr.open_group(str(reference))
    assert group["measures"].shape == (12, len(SUMMARY))
    assert [str(m) for m in group["measure"][:]] == list(SUMMARY)
    ref = open_store(reference).load()
    assert "measures" not in ref and "measure" not in ref.coords
    for j, (name, unit) in enumerate(SUMMARY.items()):
        assert ref[name].dims == ("sample",) and ref[name].attrs["units"] == unit
        np.testing.assert_array_equal(ref[name].values, group["measures"][:, j])
    old = ref.copy(deep=True)
    pending = np.arange(12) >= 5
    for name, var in old.data_vars.items():
        if var.dims and var.dims[0] == "sample":
            var.values[pending] = 0 if name in ("status", "failure") else np.nan
    failures = json.loads(ref.attrs["failures"])
    old.attrs["failures"] = json.dumps({k: v for k, v in failures.items() if int(k) < 5})
    for var in old.variables.values():
        var.encoding = {}
    store = tmp_path / "old.zarr"
    old.to_zarr(store, consolidated=False)
    assert "measures" not in zarr.open_group(str(store))
    counts = run_montecarlo(cfg, UNC, 12, 3, store, workers=1)
    assert counts["computed_now"] == 7
    assert_same_store(reference, store)


def test_statistics_state_what_they_exclude(reference):
    """Envelopes and summaries say how many realisations they cover, exclude and keep."""
    from drillstring.stochastic.statistics import envelopes, spectrum_envelopes, summary_statistics

    ds = open_store(reference)
    s = summary_statistics(ds)
    env = envelopes(ds, "rop")
    spec = spectrum_envelopes(ds)
    for attrs in (env.attrs, spec.attrs):
        assert attrs["n_realisations"] == s["n_done"]
        assert attrs["n_excluded_failed"] == s["n_failed"]
        assert attrs["n_pending"] == 0
    kept = int((ds["lift_off_count"].values[ds["status"].values == DONE] > 0).sum())
    assert s["n_lifted_off_kept"] == kept


def test_a_model_scattered_to_every_local_worker_stays_there():
    # dispatch scatters each store's model to all workers when the store is opened, a few
    # seconds before most of its tasks run; Dask's active memory manager (on by default,
    # every 2 s) would drop all copies but one, and a worker would then fetch the model from
    # a busy worker at its first task of the store (0.4-0.8 s idle per store and worker in a
    # robust study): our local cluster runs without it
    from drillstring.stochastic.runner import dask_client

    with dask_client(workers=2) as client:
        future = client.scatter(np.arange(1000.0), broadcast=True)
        time.sleep(3.0)   # longer than the manager's 2 s interval
        assert len(client.who_has([future])[future.key]) == 2
