"""Identification on the full 3D model (issue 6) at tiny scale: 20 lateral + 2 torsional +
2 axial modes, 6 s simulated, window [2, 6] s, 2 candidates x 13 realisations + 2 synthetic
experiments (~15 s).  Checks the pipeline (full-model Monte Carlo stores, reuse of a store
made by ``drillstring montecarlo --model full``, resumption), not identifiability: a real run is
150 realisations x 10 candidates x 250 s (docs/identification.md)."""

import json

import numpy as np
import pytest

from drillstring.identification.ensembles import RUN_DEFAULTS
from drillstring.stochastic.store import open_store
from helpers import run_drillstring

SETS = ["--set", "simulation.modes.lateral=20", "--set", "simulation.modes.torsional=2",
        "--set", "simulation.modes.axial=2"]
RUN = ["--t-end", "6", "--window", "2:6"]


def _mtimes(store):
    return {p: p.stat().st_mtime_ns for p in store.rglob("*") if p.is_file()}


def test_full_model_defaults_are_the_thesis_ones():
    assert RUN_DEFAULTS["full"] == (250.0, (150.0, 250.0))


def test_identify_full_model_end_to_end_reusing_monte_carlo_stores(tmp_path):
    ens = tmp_path / "ens"
    # a store computed beforehand by the Monte Carlo command, under the identification's name
    pre = ens / "full_delta0.1_n13_seed0.zarr"
    r = run_drillstring("montecarlo", "--model", "full", "--samples", "13", "--delta-bitrock",
                        "0.1", "--seed", "0", "--workers", "1", "--quiet", "--out", str(pre),
                        *SETS, "--set", "simulation.t_end=6.0",
                        "--set", "simulation.window=[2.0, 6.0]")
    assert r.returncode == 0, r.stderr
    before = _mtimes(pre)
    common = ["identify", "--model", "full", "--deltas", "0.02,0.1", "--samples", "13",
              *RUN, "--n-omega", "50", "--bootstrap", "5", "--ensembles", str(ens),
              "--workers", "1", *SETS]
    r = run_drillstring(*common, "--synthetic-delta", "0.06", "--experiments", "2", "--json",
                        "--out", str(tmp_path / "syn"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["model"] == "full" and out["delta_grid"] == [0.02, 0.1]
    assert out["observation"]["quantity"] == "bit_speed"
    assert out["observation"]["window_s"] == [2.0, 6.0]
    assert out["observation"]["band_hz"] == [0.0, 1.5] and out["observation"]["n_omega"] == 50
    assert out["delta_opt"] in out["delta_grid"] and len(out["experiments"]) == 2
    assert sum(out["posterior"]) == pytest.approx(1.0)
    assert all(e["n_used"] == 13 for e in out["ensembles"])
    assert _mtimes(pre) == before, "the Monte Carlo store was recomputed, not reused"
    stores = sorted(p.name for p in ens.iterdir())
    assert stores == ["full_delta0.02_n13_seed0.zarr", "full_delta0.1_n13_seed0.zarr",
                      "full_experiment_delta0.06_n2_seed4294967296.zarr"]
    # the stores made by identify share one deterministic response (computed once), equal
    # to the one the Monte Carlo command computed for its own store
    det = [{v: ds[v].values for v in ds.data_vars if v.startswith("deterministic_")}
           for ds in (open_store(ens / s) for s in stores)]
    for other in det[1:]:
        assert other.keys() == det[0].keys()
        for v in det[0]:
            np.testing.assert_array_equal(other[v], det[0][v], err_msg=v)
    files = {p.name for p in (tmp_path / "syn").iterdir()}
    assert {"identification.json", "log_likelihood.png", "spectrum_envelope.png"} <= files
    assert json.loads((tmp_path / "syn" / "run.json").read_text())["model"] == "full"
    # rerun: every store is complete, nothing is recomputed, the same result
    stamps = {s: _mtimes(ens / s) for s in stores}
    r = run_drillstring(*common, "--synthetic-delta", "0.06", "--experiments", "2", "--json",
                        "--out", str(tmp_path / "again"))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["log_likelihood"] == out["log_likelihood"]
    assert {s: _mtimes(ens / s) for s in stores} == stamps


def test_identify_full_model_bad_input(tmp_path):
    r = run_drillstring("identify", "--model", "full", "--synthetic-delta", "0.06", "--deltas",
                        "0.02,0.1", "--samples", "8", *RUN, "--workers", "1", "--out",
                        str(tmp_path / "x"), *SETS)
    assert r.returncode == 2 and "at least 13 per δ" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    r = run_drillstring("identify", "--model", "full", "--synthetic-delta", "0.06",
                        "--window", "2:300", "--t-end", "6", "--out", str(tmp_path / "x"),
                        *SETS)
    assert r.returncode == 2 and "window" in r.stderr
