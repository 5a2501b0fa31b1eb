"""Benchmark: the cost of one Monte Carlo realisation of the full 3D model (issues 5 and 6).

Run:  python bench/montecarlo_full.py  [--t-end 250] [--samples 2] [--set KEY=VALUE ...]

On the thesis case (56 elements, 166 modes, output every 0.02 s; ``--set`` to change it)
it times, in this process (one worker, one BLAS thread):

- building the reduced model (modes, basis, f_NL data), done once by the driver;
- the deterministic run written into the store when it is created;
- each realisation split into its parts: sampling [G_b] and the random M_r, C_r, K_r (4-2,
  166 x 166), the integration (:meth:`FullString.simulate`), the summary measures, and the
  row written to the Zarr store (series, radial displacement at 3 positions, measures);
- the store's size on disk per realisation.

and prints one JSON object.  From these: a full identification (10 candidates x 150
realisations + experiments, 250 s each) costs ~1510 realisations x the realisation time,
divided by the number of workers (docs/identification.md).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from drillstring.config import Config, with_overrides
from drillstring.stochastic.adapters import make_adapter
from drillstring.stochastic.random_matrices import random_reduced_matrices, se_plus
from drillstring.stochastic.store import _create_store
from drillstring.stochastic.uncertainty import Uncertainty, realisation
from drillstring.stochastic.writer import _RowWriter


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=250.0)
    ap.add_argument("--samples", type=int, default=2)
    ap.add_argument("--delta-bitrock", type=float, default=0.05)
    ap.add_argument("--delta-matrices", type=float, default=0.01)
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    args = ap.parse_args()
    t_end = args.t_end
    window = [min(150.0, 0.6 * t_end), t_end]
    cfg = with_overrides(Config(), [f"simulation.t_end={t_end!r}",
                                    f"simulation.window=[{window[0]!r}, {window[1]!r}]",
                                    *args.overrides])
    dm = args.delta_matrices
    unc = Uncertainty(bitrock=args.delta_bitrock, mass=dm, damping=dm, stiffness=dm)
    t0 = time.perf_counter()
    adapter = make_adapter("full", cfg)
    build = time.perf_counter() - t0
    parts: dict[str, list[float]] = {"sampling_s": [], "simulate_s": [], "summary_s": [],
                                     "write_s": []}
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "full.zarr"
        t0 = time.perf_counter()
        det_response = adapter.simulate()
        det = det_response.dataset
        deterministic = time.perf_counter() - t0
        t0 = time.perf_counter()
        adapter.summarize(det_response)     # the measures cost the same on any realisation
        summary = time.perf_counter() - t0
        _create_store(store, cfg, unc, 0, args.samples, det, adapter.spec)
        writer = _RowWriter(store, det.sizes["time"], adapter.spec)
        mass, damping, stiffness = adapter.matrices()
        for i in range(args.samples):
            t0 = time.perf_counter()
            rng = np.random.default_rng(np.random.SeedSequence(0, spawn_key=(i,)))
            se_plus(2, unc.bitrock, 1, rng)
            random_reduced_matrices(mass, damping, stiffness, (dm, dm, dm), rng)
            parts["sampling_s"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            res = realisation(adapter, unc, 0, i)   # sampling + simulate + summary
            whole = time.perf_counter() - t0
            parts["summary_s"].append(summary)
            parts["simulate_s"].append(whole - parts["sampling_s"][-1] - summary)
            t0 = time.perf_counter()
            writer(res)
            parts["write_s"].append(time.perf_counter() - t0)
        disk = sum(p.stat().st_size for p in store.rglob("*") if p.is_file())
    per = {k: float(np.mean(v)) for k, v in parts.items()}
    out = {"case": {"t_end_s": t_end, "window_s": window, "modes": adapter.n_modes,
                    "time_step_s": cfg.simulation.time_step, "samples": args.samples},
           "machine": {"cpus": os.cpu_count(), "load_average": os.getloadavg(),
                       "python": platform.python_version()},
           "build_reduced_model_s": build, "deterministic_run_s": deterministic,
           "per_realisation": per,
           "realisation_s": per["sampling_s"] + per["simulate_s"] + per["summary_s"]
           + per["write_s"],
           "store_bytes_per_realisation": disk / max(args.samples, 1)}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
