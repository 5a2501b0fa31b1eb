"""Modal analysis of the thesis case (Section 3.7.1): Tables 3.1 to 3.8 recomputed.

Run:  python examples/thesis_modal_analysis.py [--elements PIPE COLLAR] [--out DIR]

Prints, for each table, the first five lateral pairs (1-2, 3-4, ...) of the two variants side
by side (rank by rank, as the thesis tables are laid out), the relative difference, and the
MAC association of the first lateral modes; writes the figures into DIR (default
out/thesis_modal).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from drillstring import DrillString, FluidTerms
from drillstring.config import Config, with_overrides
from drillstring.output import plots

NO_FLUID = FluidTerms.none()
TABLES = [
    # (name, variant A (fluid, prestress, overrides), variant B)
    ("Table 3.1: prestress vs no prestress (no fluid)",
     ("prestressed", NO_FLUID, True, []), ("no prestress", NO_FLUID, False, [])),
    ("Table 3.4: fluid vs no fluid (prestressed)",
     ("with fluid", FluidTerms(), True, []), ("no fluid", NO_FLUID, True, [])),
    ("Table 3.5a: added mass only",
     ("no fluid", NO_FLUID, True, []), ("added mass only", FluidTerms(stiffness=False), True, [])),
    ("Table 3.5b: added stiffness only",
     ("no fluid", NO_FLUID, True, []),
     ("added stiffness only", FluidTerms(mass=False), True, [])),
    ("Table 3.6a: inside flow only",
     ("no fluid", NO_FLUID, True, []), ("inside flow", FluidTerms(outer=False), True, [])),
    ("Table 3.6b: outside flow only",
     ("no fluid", NO_FLUID, True, []), ("outside flow", FluidTerms(inner=False), True, [])),
    ("Table 3.7: flow speed",
     ("Ui=1.5 m/s", FluidTerms(), True, ["fluid.inlet_flow_velocity=1.5"]),
     ("Ui=10 m/s", FluidTerms(), True, ["fluid.inlet_flow_velocity=10.0"])),
]


def _lateral_pairs(modes, n=5) -> list[str]:
    idx = [i for i in modes.of_type("lateral")
           if modes.pair[i] < 0 or i == 0 or modes.pair[i - 1] != modes.pair[i]][:n]
    return [f"{modes.frequency_hz[i]:.4f}" + ("" if modes.stable[i] else "i") for i in idx]


def run(base: Config, out: Path) -> None:
    for title, a, b in TABLES:
        res = []
        for label, terms, prestress, overrides in (a, b):
            ds = DrillString(with_overrides(base, overrides))
            res.append((label, ds.modes(None, terms, prestress)))
        (la, ma), (lb, mb) = res
        fa, fb = _lateral_pairs(ma), _lateral_pairs(mb)
        print(f"\n{title}")
        print(f"  {'rank':<14}" + "".join(f"{r:>10}" for r in ("1-2", "3-4", "5-6", "7-8",
                                                                 "9-10")))
        print(f"  {la:<14}" + "".join(f"{v:>10}" for v in fa))
        print(f"  {lb:<14}" + "".join(f"{v:>10}" for v in fb))
        diff = [("-" if "i" in x + y else f"{100 * (float(y) / float(x) - 1):+.1f}")
                for x, y in zip(fa, fb, strict=True)]
        print(f"  {'diff (%)':<14}" + "".join(f"{v:>10}" for v in diff))
        m = ma.mac(mb)
        lat_a = [i for i in ma.of_type("lateral") if ma.pair[i] >= 0][:10:2]
        assoc = [f"{int(np.argmax(m[i])) + 1}({m[i].max():.2f})" for i in lat_a]
        print(f"  MAC: first mode of each {la} pair -> rank in {lb} (MAC): " + ", ".join(assoc))
        tag = title.split(":")[0].replace(" ", "_").replace(".", "")
        plots.plot_mac(m[:40, :40], la, lb, out / f"mac_{tag}.png")

    ds = DrillString(base)
    modes = ds.modes(None)
    print("\nTable 3.8: eigenfrequencies of the linearised system (prestress, fluid)")
    print(modes.table().split("\n", 2)[2][:2500])
    for kind, rank_in_thesis in (("torsional", (13, 76)), ("axial", (81, 165))):
        ranks = [int(i) + 1 for i in modes.of_type(kind)][:2]
        print(f"  first {kind} modes at ranks {ranks} (rigid mode counted as rank 1); "
              f"thesis: {rank_in_thesis} (ranks of non-zero frequencies)")
    plots.plot_mode_shapes(modes, out)
    plots.plot_prestress(ds.prestress(), out / "prestress.png")
    print(f"\nfigures in {out}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--elements", nargs=2, type=int, metavar=("PIPE", "COLLAR"),
                   default=(32, 24), help="elements in the drill pipe and the collar")
    p.add_argument("--out", type=Path, default=Path("out/thesis_modal"))
    args = p.parse_args()
    base = with_overrides(Config(), [f"sections.0.elements={args.elements[0]}",
                                     f"sections.1.elements={args.elements[1]}"])
    print(f"mesh: {args.elements[0]} drill-pipe + {args.elements[1]} drill-collar elements")
    run(base, args.out)


if __name__ == "__main__":
    main()
