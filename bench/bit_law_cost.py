"""Cost of a time step under each bit-rock law, in both models, against the thesis' law.

    python bench/bit_law_cost.py [--rounds 3] [--at-t-end 20] [--full-t-end 5] [--out bench/results]

Each round runs every law once, back to back in this process (the axial-torsional model of
Table 4.1 over ``--at-t-end`` s, the full model of Appendix F, 166 modes, over
``--full-t-end`` s); a run's cost is its stepping time (``Response.wall_time_s``: compile and
model building excluded) per step, the best of the rounds.  The ratios to the thesis' law of
the same model are what means something on a shared machine; one core (BLAS and numba
threads limited to 1).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

from drillstring.config import BIT_LAWS, Config, axial_torsional_config, with_overrides  # noqa: E402
from drillstring.dynamics.axial_torsional import AxialTorsionalString  # noqa: E402
from drillstring.dynamics.full import FullString  # noqa: E402


def _models(law: str, reduced) -> dict:
    """The two models under ``law``; the full one on the reduced model ``reduced`` (the law
    does not enter it: built once, before any timing)."""
    over = [f'bitrock.law="{law}"']
    at = AxialTorsionalString(with_overrides(axial_torsional_config(), over))
    full = FullString(with_overrides(Config(), over))
    full.__dict__["reduced_model"] = reduced       # the cached_property, already computed
    return {"axial-torsional": at, "full": full}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--at-t-end", type=float, default=20.0)
    ap.add_argument("--full-t-end", type=float, default=5.0)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    args = ap.parse_args()
    t_end = {"axial-torsional": args.at_t_end, "full": args.full_t_end}
    reduced = FullString(Config()).reduced_model
    models = {law: _models(law, reduced) for law in BIT_LAWS}
    for law in BIT_LAWS:                  # compile (or load) every kernel outside the rounds
        for m in models[law].values():
            m.simulate(t_end=0.01)
    best: dict[str, dict[str, float]] = {k: {} for k in t_end}
    for r in range(args.rounds):
        for law in BIT_LAWS:
            for name, m in models[law].items():
                resp = m.simulate(t_end=t_end[name])
                cost = resp.wall_time_s / resp.n_steps
                best[name][law] = min(best[name].get(law, cost), cost)
        print(f"round {r + 1}/{args.rounds} done", flush=True)
    table = {name: {law: {"us_per_step": 1e6 * c, "ratio_to_thesis": c / costs["thesis"]}
                    for law, c in costs.items()} for name, costs in best.items()}
    print(f"{'law':16s}" + "".join(f"{n:>28s}" for n in table))
    for law in BIT_LAWS:
        print(f"{law:16s}" + "".join(
            f"{table[n][law]['us_per_step']:14.2f} us {table[n][law]['ratio_to_thesis']:8.3f}x"
            for n in table))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bit_law_cost.json").write_text(json.dumps(
        {"rounds": args.rounds, "t_end_s": t_end, "cost": table}, indent=2) + "\n")


if __name__ == "__main__":
    main()
