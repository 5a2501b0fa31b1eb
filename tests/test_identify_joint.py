"""Identification from several records (:mod:`drillstring.identification.joint`): one record
gives the single-record result exactly; K records the sum of their log-likelihoods and a
tempering calibrated on groups of K held-out realisations; the command with several
``--observed`` records and with ``--experiments K --joint``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from drillstring.cli import main
from drillstring.identification import joint as jt
from drillstring.identification import likelihood as lk
from drillstring.identification.ensembles import Ensemble, Experiment
from drillstring.identification.estimator import identify

DELTAS = [0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10]
KEYS = ("log_likelihood", "delta_opt", "posterior", "credible_interval")


def gaussian_family(n, deltas, seed):
    """Ensembles W = M + δ Z A of a linear Gaussian model of rank 20 (as tests/test_identify.py):
    one experiment holds 20 Gaussian samples of δ."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((20, 40)) * np.linspace(1.0, 0.3, 20)[:, None]
    m = 50.0 + rng.standard_normal(40)
    return [Ensemble(d, Path("-"), m + d * rng.standard_normal((n, 20)) @ A, m, np.zeros(2),
                     np.zeros(n), n, 0) for d in deltas], (m, A, rng)


@pytest.fixture(scope="module")
def family():
    ens, (m, A, rng) = gaussian_family(60, DELTAS, 11)
    exps = [Experiment(f"g{k}", m + 0.06 * rng.standard_normal(20) @ A, 0.06)
            for k in range(6)]
    return ens, exps


def test_one_record_reproduces_the_single_record_result_exactly(family):
    ens, exps = family
    single = identify(ens, exps[:1], bootstrap=4).summary
    joint = identify(ens, exps[:1], bootstrap=4, joint=True).summary
    for key in KEYS:
        assert joint[key] == single[key], key
    j = joint["joint"]
    assert j["records"] == 1 and j["temperature"] == single["temperature"]
    assert j["posterior"] == single["experiments"][0]["posterior"]
    assert j["log_likelihood_std"] == single["experiments"][0]["log_likelihood_std"]
    assert j["calibration"]["coverage"] == single["calibration"]["coverage"]
    assert joint["experiments"] == single["experiments"]
    assert "joint" not in single


def test_several_records_multiply_their_likelihoods_and_narrow_the_interval(family):
    ens, exps = family
    res = identify(ens, exps, bootstrap=0, joint=True).summary
    j = res["joint"]
    per = np.array([e["log_likelihood"] for e in res["experiments"]])
    np.testing.assert_allclose(j["log_likelihood"], per.sum(axis=0), rtol=0, atol=1e-12)
    assert res["log_likelihood"] == j["log_likelihood"] and j["records"] == 6
    assert j["delta_true"] == 0.06 and j["labels"] == [x.label for x in exps]
    # tau_K calibrated on groups of 6 held-out realisations of one delta: 60 // 6 per delta
    assert j["calibration"]["groups"] == len(DELTAS) * (60 // 6)
    assert j["calibration"]["coverage"] >= 0.9
    lo, hi = j["credible_interval"]
    assert lo <= 0.06 <= hi
    widths = [e["credible_interval"][1] - e["credible_interval"][0] for e in res["experiments"]]
    assert hi - lo < np.mean(widths)
    expected = lk.posterior(np.asarray(j["log_likelihood"]) / j["temperature"])
    np.testing.assert_allclose(j["posterior"], expected, rtol=1e-12)


def test_grouped_pseudo_experiments_sum_rows_of_one_delta():
    rng = np.random.default_rng(0)
    L = rng.standard_normal((12, 3))
    truth = np.repeat([0, 1, 2], 4)
    same = jt.grouped_pseudo_experiments(L, truth, 1, rng)
    assert same[0] is L and same[1] is truth
    G, t = jt.grouped_pseudo_experiments(L, truth, 3, np.random.default_rng(1))
    assert G.shape == (3, 3) and t.tolist() == [0, 1, 2]   # one group of 3 of 4, per delta
    for row, j in zip(G, t, strict=True):   # each row: a sum of 3 of the 4 rows of its delta
        own = L[truth == j]
        assert any(np.allclose(row, own.sum(axis=0) - own[k]) for k in range(4))
    assert [g.tolist() for g in jt.disjoint_groups(7, 3)] == [[0, 1, 2], [3, 4, 5]]
    with pytest.raises(Exception, match="fewer held-out realisations per δ than 5"):
        jt.grouped_pseudo_experiments(L, truth, 5, rng)


def _identify(capsys, *args: str) -> tuple[int, str, str]:
    """``drillstring identify ARGS`` in this process (the kernels loaded once)."""
    rc = main(["identify", *args])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_the_command_takes_several_records_and_joint_experiments(tmp_path, capsys):
    # tiny runs: 2 candidates x 13 realisations of 12 s (window [4, 12] s), 2 experiments
    common = ["--deltas", "0.02,0.1", "--samples", "13", "--t-end", "12", "--window", "4:12",
              "--ensembles", str(tmp_path / "ens"), "--workers", "1", "--bootstrap", "0",
              "--n-omega", "40"]
    rc, out, err = _identify(capsys, "--synthetic-delta", "0.06", "--experiments", "2",
                             "--joint", "--json", "--out", str(tmp_path / "syn"), *common)
    assert rc == 0, err
    syn = json.loads(out)
    per = np.array([e["log_likelihood"] for e in syn["experiments"]])
    np.testing.assert_allclose(syn["joint"]["log_likelihood"], per.sum(axis=0), atol=1e-12)
    assert syn["log_likelihood"] == syn["joint"]["log_likelihood"]
    # the two realisations as measured records (suffix units): the same joint likelihood
    from drillstring.stochastic.store import open_store

    ds = open_store(next((tmp_path / "ens").glob("experiment_*.zarr")))
    files = []
    for i in range(2):
        csv = tmp_path / f"run{i}.csv"
        w = ds["bit_speed"].values[i] * 60 / (2 * np.pi)
        csv.write_text("time_s,bit_speed_rpm\n" + "".join(
            f"{a:.3f},{b:.10f}\n" for a, b in zip(ds["time"].values, w, strict=True)))
        files += ["--observed", str(csv)]
    rc, out, err = _identify(capsys, *files, "--out", str(tmp_path / "obs"), *common)
    assert rc == 0, err
    assert "joint (2 records" in out
    obs = json.loads((tmp_path / "obs" / "identification.json").read_text())
    np.testing.assert_allclose(obs["joint"]["log_likelihood"], syn["joint"]["log_likelihood"],
                               atol=1e-6)
    assert obs["joint"]["temperature"] == syn["joint"]["temperature"]
    assert [e["label"] for e in obs["experiments"]] == ["observed run0.csv", "observed run1.csv"]
