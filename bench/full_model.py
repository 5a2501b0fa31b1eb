"""Benchmark of the full 3D model (issue 4): cost, accuracy, profile and scaling.

    python bench/full_model.py [--t-end 250] [--short 30] [--skip-scaling] [--out bench/results]

1. The reference case of Section 3.7.2 (56 elements, 166 modes, dt = 1e-3 s, Newton) over
   ``--t-end`` seconds: wall time per simulated second.
2. Accuracy on a shorter run (``--short`` s): our default step and half of it, and the
   thesis' fixed-point scheme at dt = 5e-5 s, against a fine Newton reference at 2e-5 s:
   errors in mean ROP and in the fundamental frequency of the bit speed over the second half,
   with the cost ratio measured in the same run.
3. Profile: time per call of each part of a step (linear update, interface solve, contact
   scan, f_se, f_ke, the projections), each repeated in a compiled loop (no Python call in
   the timing).
4. Scaling: cost per simulated second against the number of elements (28, 56, 112, 224; 100
   modes) and of modes (50, 100, 166, 300; 56 elements), as a table and a log-log plot.

Everything runs on one core (BLAS and numba threads limited to 1).  Ratios are measured in
the same run; absolute times depend on the machine.

    python bench/full_model.py --ab OTHER/src [--ab-t-end 5] [--rounds 3]

times the step (CPU seconds of the solver's thread per step, best of 3 runs of
``--ab-t-end`` s, compile excluded) of this checkout and of the package under OTHER/src
(e.g. a ``git worktree`` of an earlier commit) in alternation, each in its own process:
on a shared machine the ratio of neighbouring runs is what means something.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

from drillstring.config import Config, with_overrides  # noqa: E402
from drillstring.dynamics.full import FullString  # noqa: E402
from drillstring.dynamics.kernels import full as kernel  # noqa: E402
from drillstring.dynamics.kernels import interface, nonlinear  # noqa: E402

try:
    from drillstring.dynamics.kernels import blocks, full_plan, remainder, structural
except ImportError:      # an earlier checkout, the other side of --ab (step_cost only)
    blocks = full_plan = remainder = structural = None
from drillstring.interactions.bit.laws import law_parameters  # noqa: E402
from drillstring.post.spectra import dominant_frequency  # noqa: E402


def run(overrides: list[str], t_end: float):
    fs = FullString(with_overrides(Config(), overrides))
    _ = fs.reduced_model                               # build outside the timing
    fs.simulate(t_end=0.01)                            # compile (or load the cache)
    resp = fs.simulate(t_end=t_end)
    return fs, resp


def measures(resp, t_end: float) -> tuple[float, float]:
    ds = resp.dataset
    t = ds.time.values
    half = t >= t_end / 2
    rop = float(ds.rop.values[half].mean())
    f = dominant_frequency(t, ds.bit_speed.values, t_end / 2, t_end, f_max=3.0)
    return rop, f


def accuracy(short: float) -> list[dict]:
    cases = [("Newton, dt = 1e-3 (default)", ["simulation.time_step=1e-3"]),
             ("Newton, dt = 5e-4", ["simulation.time_step=5e-4"]),
             ("fixed point, dt = 5e-5 (thesis)", ["simulation.time_step=5e-5",
                                                  'simulation.scheme="fixed-point"'])]
    _, ref = run(["simulation.time_step=2e-5"], short)
    rop_ref, f_ref = measures(ref, short)
    rows = []
    for label, ov in cases:
        _, r = run(ov, short)
        rop, f = measures(r, short)
        rows.append({"solver": label, "wall_s": r.wall_time_s,
                     "rop_error": abs(rop / rop_ref - 1), "freq_error": abs(f / f_ref - 1)})
    base = rows[0]["wall_s"]
    for row in rows:
        row["cost_ratio"] = row["wall_s"] / base
    rows.append({"solver": "reference Newton, dt = 2e-5", "wall_s": ref.wall_time_s,
                 "rop_error": 0.0, "freq_error": 0.0, "cost_ratio": ref.wall_time_s / base,
                 "rop_m_s": rop_ref, "frequency_hz": f_ref})
    return rows


@njit
def _repeat(part, n, plan, model, q, v, a, u, ud, ua, red_out, f, nl_data, p):
    """``part`` of a step, n times (compiled: the timing holds no Python call)."""
    kinv, km, kc, _, kwt, G = plan
    active = np.zeros(0, dtype=np.int64)
    for _ in range(n):
        if part == 0:
            blocks.apply(km, q, red_out)
            blocks.apply(kc, v, red_out)
        elif part == 1:
            blocks.apply(kinv, q, red_out)
        elif part == 2:
            interface.solve(kwt, G, model.Wt, q, v, v, active, True, 5.2, p, model.clearance,
                            model.r_out, 1e8, 5e-4, 2000.0, 1e-9, 30, True)
        elif part == 3:
            interface.radial(model.lateral, q, model.clearance.size)
        elif part == 4:
            blocks.apply3(model.basis, q, v, a, u, ud, ua)
        elif part == 5:
            remainder.remainder_force_kernel(u, nl_data[0], f)
        elif part == 6:
            nonlinear.kinetic_force_kernel(u, ud, ua, nl_data[1], nl_data[2], nl_data[3], f)
        elif part == 7:
            blocks.apply_transpose(model.basis, f, red_out, -1.0)
        else:
            structural.nonlinear_force(model.basis, model.lift_rows, 5.2, q, v, a, nl_data)


PARTS = ("linear update (K_eff^-1 M, K_eff^-1 C products)", "K_eff^-1 f (twice a step)",
         "interface solve (bit, no wall contact)", "contact scan (twice a step)",
         "u, u', u'' = Phi (q, q', q'')", "f_se over the elements", "f_ke over the elements",
         "Phi^T f", "f_NL with its projections")


def profile(fs: FullString, n: int = 2000) -> dict:
    """Microseconds per call of each part of a step, on the model's own arrays: the best of
    three compiled loops of n calls, CPU time of this thread."""
    fr = fs.reduced_model
    red = fr.reduced
    rng = np.random.default_rng(0)
    q, v, a = (rng.normal(scale=1e-3, size=red.size) for _ in range(3))
    groups, ptr = blocks.coupled_groups((red.mass, red.damping, red.stiffness))
    W = np.ascontiguousarray(fr.interface.T)
    plan = full_plan.effective_inverse(red.mass, red.damping, red.stiffness, W, red.source,
                                       0.0, 1e-3, groups, ptr)
    model = kernel.Model(
        M=red.mass, C=red.damping, K=red.stiffness, W=W, Wt=fr.interface,
        basis=fr.basis_blocks, lateral=fr.lateral_blocks, groups=groups, group_ptr=ptr,
        lift_rows=fr.lift_rows, g=red.source, omega_top=5.2, f_c=0.0,
        p=law_parameters(fs.config.bitrock),   # the law's constants and code (laws.py)
        clearance=fr.clearance, r_out=fr.outer_radius, k_ip=1e8, mu_ip=5e-4, bit_on=True,
        wall_on=True, nonlinear_on=True, nl_data=fr.nl_data)
    n_dof = red.basis.shape[0]
    u, ud, ua, f = (red.basis @ x for x in (q, v, a, q))
    buffers = (u, ud, ua, np.empty(red.size), f, fr.nl_data, model.p)
    out = {}
    for part, name in enumerate(PARTS):
        _repeat(part, 1, plan, model, q, v, a, *buffers)
        best = np.inf
        for _ in range(3):
            t0 = time.thread_time()
            _repeat(part, n, plan, model, q, v, a, *buffers)
            best = min(best, (time.thread_time() - t0) / n)
        out[name] = best * 1e6
    out["n_dof"], out["modes"] = n_dof, red.size
    out["basis entries (dense, blocks)"] = [n_dof * red.size, fr.basis_blocks.vals.size]
    return out


def step_cost(t_end: float, reps: int = 3) -> dict:
    """CPU seconds of this thread per step of the reference case, best of ``reps`` runs of
    t_end s (the kernels compiled or loaded before)."""
    with threadpool_limits(limits=1):
        fs = FullString(Config())
        _ = fs.reduced_model
        fs.simulate(t_end=0.01)
        best = np.inf
        for _ in range(reps):
            t0 = time.thread_time()
            resp = fs.simulate(t_end=t_end)
            best = min(best, (time.thread_time() - t0) / resp.n_steps)
    ds = resp.dataset
    return {"us_per_step": best * 1e6, "final_rop": float(ds.rop.values[-1]),
            "outer_iterations": int(ds.attrs["outer_iterations"])}


def ab(other_src: Path, t_end: float, rounds: int) -> dict:
    """Step cost of this checkout against the package under ``other_src``, in alternation."""
    here = Path(__file__).resolve()
    src = {"this": here.parents[1] / "src", "other": other_src.resolve()}
    runs: dict[str, list] = {"this": [], "other": []}
    for _ in range(rounds):
        for key in ("other", "this"):
            env = {**os.environ, "PYTHONPATH": str(src[key])}
            res = subprocess.run([sys.executable, str(here), "--step-cost", str(t_end)],
                                 env=env, capture_output=True, text=True, check=True)
            runs[key].append(json.loads(res.stdout.strip().splitlines()[-1]))
            print(f"  {key:5s} {runs[key][-1]['us_per_step']:8.1f} us per step", flush=True)
    ratios = [t["us_per_step"] / o["us_per_step"]
              for t, o in zip(runs["this"], runs["other"], strict=True)]
    return {"t_end_s": t_end, "this_us": [r["us_per_step"] for r in runs["this"]],
            "other_us": [r["us_per_step"] for r in runs["other"]], "ratios": ratios,
            "median_ratio": float(np.median(ratios)),
            "rop_relative_difference": abs(runs["this"][0]["final_rop"]
                                           / runs["other"][0]["final_rop"] - 1)}


def scaling(seconds: float) -> list[dict]:
    rows = []
    for n_el in (28, 56, 112, 224):
        pipe, collar = round(n_el * 4 / 7), n_el - round(n_el * 4 / 7)
        ov = [f"sections.0.elements={pipe}", f"sections.1.elements={collar}",
              "simulation.modes.max_frequency_hz=0", "simulation.modes.lateral=92"]
        _, r = run(ov, seconds)
        rows.append({"elements": n_el, "modes": r.dataset.sizes["mode"],
                     "s_per_simulated_s": r.wall_time_s / seconds})
    # (axial, torsional, lateral) + the rigid mode = 50, 100, 166, 300 modes; 56 elements
    # have 222 lateral modes, so the 300-mode basis adds axial and torsional ones
    for axial, torsional, lateral in ((3, 4, 42), (3, 4, 92), (3, 4, 158), (39, 38, 222)):
        ov = [f"simulation.modes.axial={axial}", f"simulation.modes.torsional={torsional}",
              f"simulation.modes.lateral={lateral}"]
        _, r = run(ov, seconds)
        rows.append({"elements": 56, "modes": r.dataset.sizes["mode"],
                     "s_per_simulated_s": r.wall_time_s / seconds})
    return rows


def plot_scaling(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    el, md = rows[:4], rows[4:]
    a.loglog([r["elements"] for r in el], [r["s_per_simulated_s"] for r in el], "o-")
    a.set(xlabel="elements", ylabel="wall s per simulated s", title="modes fixed")
    b.loglog([r["modes"] for r in md], [r["s_per_simulated_s"] for r in md], "o-")
    b.set(xlabel="modes", ylabel="wall s per simulated s", title="56 elements")
    for ax, rs, key in ((a, el, "elements"), (b, md, "modes")):
        ax.set_xticks([r[key] for r in rs], [str(r[key]) for r in rs])
        ax.minorticks_off()
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=250.0)
    ap.add_argument("--short", type=float, default=30.0)
    ap.add_argument("--scaling-seconds", type=float, default=5.0)
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("bench/results"))
    ap.add_argument("--ab", type=Path, default=None, metavar="OTHER_SRC",
                    help="only: step cost against the package under OTHER_SRC")
    ap.add_argument("--ab-t-end", type=float, default=5.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--profile-only", action="store_true")
    ap.add_argument("--step-cost", type=float, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.step_cost is not None:      # one side of --ab, in its own process
        print(json.dumps(step_cost(args.step_cost)))
        return
    if args.ab is not None or args.profile_only:
        path = args.out / "full_model_step.json"
        result = json.loads(path.read_text()) if path.exists() else {}
        if args.ab is not None:
            print(f"step cost, this checkout against {args.ab} ({args.ab_t_end:g} s runs):")
            result["ab"] = ab(args.ab, args.ab_t_end, args.rounds)
            print(f"  median ratio {result['ab']['median_ratio']:.3f}")
        else:
            with threadpool_limits(limits=1):
                result["profile_us"] = profile(FullString(Config()))
            for k, v in result["profile_us"].items():
                print(f"  {k:50s} {v}")
        args.out.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2) + "\n")
        print(f"written {path}")
        return
    result: dict = {}
    with threadpool_limits(limits=1):
        fs, ref = run([], args.t_end)
        rop, f = measures(ref, args.t_end)
        result["reference"] = {"t_end_s": args.t_end, "wall_s": ref.wall_time_s,
                               "s_per_simulated_s": ref.wall_time_s / args.t_end,
                               "n_steps": ref.n_steps, "mean_rop_m_s": rop,
                               "fundamental_hz": f, "target_wall_s": 120.0}
        print(f"reference case: {args.t_end:g} s in {ref.wall_time_s:.1f} s "
              f"({ref.wall_time_s / args.t_end:.3f} s per simulated s; target: 250 s < 120 s)")
        result["profile_us"] = profile(fs)
        print("\nprofile (microseconds per call):")
        for k, v in result["profile_us"].items():
            print(f"  {k:50s} {v}")
        result["accuracy"] = accuracy(args.short)
        print(f"\naccuracy over {args.short:g} s (errors against Newton at dt = 2e-5 s, "
              "second half):")
        print(f"  {'solver':36s} {'wall s':>8s} {'cost':>7s} {'ROP err':>9s} {'f err':>9s}")
        for r in result["accuracy"]:
            print(f"  {r['solver']:36s} {r['wall_s']:8.2f} {r['cost_ratio']:7.2f} "
                  f"{r['rop_error']:9.2e} {r['freq_error']:9.2e}")
        if not args.skip_scaling:
            result["scaling"] = scaling(args.scaling_seconds)
            print("\nscaling (wall s per simulated s):")
            for r in result["scaling"]:
                print(f"  elements {r['elements']:4d}  modes {r['modes']:4d}  "
                      f"{r['s_per_simulated_s']:.4f}")
            plot_scaling(result["scaling"], args.out / "full_model_scaling.png")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "full_model.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"\nwritten {args.out / 'full_model.json'}")


if __name__ == "__main__":
    main()
