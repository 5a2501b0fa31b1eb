"""Benchmark: the cost per step of friction along a deviated string (issue 17).

Run:  python bench/along_string.py  [--repeats N]

examples/s_shaped_well.toml drilling (60 RPM, f_c = 100 kN, 20 s, dt = 1e-3 s) with its
survey, so the step with friction at every node (Newton on all the reduced coordinates,
dynamics/kernels/along_string.py), and with a vertical survey, so the condensed two-speed
step of the thesis (dynamics/kernels/newmark.py): the same mesh (89 nodes) and modes (the
deviated basis has one more column, the static correction).  The runs alternate in one
process, after one warm-up each; wall times are the time stepping alone
(``Response.wall_time_s``).
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from drillstring.config import load_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "s_shaped_well.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    base = with_overrides(load_config(EXAMPLE), ["simulation.t_end=20.0",
                                                 "simulation.window=[10.0, 20.0]"])
    models = {"vertical": AxialTorsionalString(with_overrides(
                  base, ["trajectory.survey=[]", 'operation.initial_rotation="turning"'])),
              "deviated": AxialTorsionalString(with_overrides(
                  base, ['operation.initial_rotation="steady"']))}
    for m in models.values():
        m.simulate(t_end=0.1)
    per_step: dict[str, list[float]] = {k: [] for k in models}
    for _ in range(args.repeats):
        for name, m in models.items():
            r = m.simulate()
            per_step[name].append(r.wall_time_s / r.n_steps)
    for name, times in per_step.items():
        print(f"{name:>9}: {models[name].reduced_model.size} coordinates, "
              f"{' '.join(f'{1e6 * t:.2f}' for t in times)} us/step")
    ratios = [d / v for d, v in zip(per_step["deviated"], per_step["vertical"], strict=True)]
    print(f"deviated / vertical per step: median {statistics.median(ratios):.1f}, "
          f"of the minima {min(per_step['deviated']) / min(per_step['vertical']):.1f}")


if __name__ == "__main__":
    main()
