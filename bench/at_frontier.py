"""Cost against accuracy of axial-torsional realisations (issue 19, item 2): the frontier.

    python bench/at_frontier.py [--samples 6] [--dts 5e-4,1e-3,2e-3,2.5e-3,5e-3]
                                [--reference-dt 1e-4] [--seed 0]

Realisations of the robust study (Table 4.1 case at 100 RPM, f_c = 100 kN, 100 s, window
[60, 100] s, delta_G = 0.005, delta_M = delta_C = delta_K = 0.001), as ``drillstring
montecarlo`` computes them (``realisation``), with a fixed time step dt each; the fatigue
damage (the configured cycle count) of each realisation against the same realisation at
``--reference-dt``.  Cost: CPU seconds of this thread per realisation (sampling, integration,
measures; no store), and realisations per core-second.  Printed per dt: the largest and the
mean relative damage error over the realisations, and the error of the ensemble mean.

The random germ and matrices do not depend on dt (the same index draws the same numbers), so
each row compares the same realisations.  Run it with ``PYTHONPATH`` on two checkouts, back
to back, to compare their cost at equal accuracy.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from drillstring.config import axial_torsional_config, with_overrides
from drillstring.stochastic.adapters import make_adapter
from drillstring.stochastic.uncertainty import Uncertainty, realisation

ROBUST = Uncertainty(bitrock=0.005, mass=0.001, damping=0.001, stiffness=0.001)


def ensemble(dt: float, samples: int, seed: int) -> tuple[float, np.ndarray]:
    """(CPU s per realisation, damage of each realisation) at time step dt."""
    cfg = with_overrides(axial_torsional_config(), [f"simulation.time_step={dt!r}"])
    ad = make_adapter("axial-torsional", cfg)
    realisation(ad, ROBUST, seed, 0)                # kernels loaded, model built
    c = time.thread_time()
    damage = [realisation(ad, ROBUST, seed, i)["summary"]["fatigue_damage"]
              for i in range(samples)]
    return (time.thread_time() - c) / samples, np.array(damage)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=6)
    ap.add_argument("--dts", default="5e-4,1e-3,2e-3,2.5e-3,5e-3")
    ap.add_argument("--reference-dt", type=float, default=1e-4)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"load average at start {os.getloadavg()}")
    _, ref = ensemble(args.reference_dt, args.samples, args.seed)
    print(f"reference dt = {args.reference_dt:g} s, damage: {np.round(ref, 5).tolist()}")
    print(f"{'dt (s)':>8} {'CPU s/real.':>11} {'real./core-s':>12} {'max err':>8} "
          f"{'mean err':>9} {'ens. mean err':>13}")
    for dt in (float(x) for x in args.dts.split(",")):
        cpu, d = ensemble(dt, args.samples, args.seed)
        err = np.abs(d / ref - 1.0)
        print(f"{dt:8.1e} {cpu:11.4f} {1 / cpu:12.1f} {100 * err.max():7.3f}% "
              f"{100 * err.mean():8.3f}% {100 * abs(d.mean() / ref.mean() - 1):12.3f}%",
              flush=True)
    print(f"load average at end {os.getloadavg()}")


if __name__ == "__main__":
    main()
