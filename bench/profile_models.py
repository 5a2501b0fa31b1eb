"""Profiles of both models for the docs (issue 19, item 5): where a realisation's and a step's
time goes, and the cost of a realisation against the number of modes and of elements.

    python bench/profile_models.py [--samples 20] [--full-t-end 5] [--skip-full]
                                   [--skip-scaling] [--json bench/results/profile_models.json]

Everything runs on one core (BLAS and numba threads limited to 1) and is CPU time of this
thread (``time.thread_time``), so that other load on a shared machine inflates it less than
wall time; ratios within one run are what means something.

1. Axial-torsional realisation (Table 4.1 case, 100 s, dt = 1e-3 s, the robust study's
   dispersions), as ``drillstring montecarlo`` computes it (``realisation``), split by timers
   wrapped around the functions it calls: sampling of [G_b], M_r, C_r, K_r; the integration's
   set-up; loading the kernel (``load_compiled``: numba types the arguments); the compiled
   time stepping; the response Dataset; the summary measures (stress, fatigue damage for the
   three cycle counts, stick-slip, fundamental frequency); and, from a 1-worker
   ``run_montecarlo``, the row writes of the writer thread, per row.
2. Axial-torsional step: the compiled loop's time per step against one call of the step
   (:func:`drillstring.dynamics.kernels.newmark._step`, from a state of the run) and of the
   bit-rock law in compiled loops; what is left is the driver (halving logic, accept,
   output sampling).
3. Full model: the parts of a step (``bench/full_model.py``'s profile) and a realisation of
   ``--full-t-end`` s split as in 1.
4. Cost per realisation against the basis and the mesh: axial-torsional (100 s realisations)
   for several numbers of axial/torsional modes and of elements; full model, CPU s per
   simulated second of the integration for several numbers of modes and elements (a 250 s
   realisation costs 250 times that, plus sampling and measures).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections import defaultdict  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from drillstring.config import Config, axial_torsional_config, with_overrides  # noqa: E402
from drillstring.dynamics import full as full_dynamics  # noqa: E402
from drillstring.dynamics import integrate  # noqa: E402
from drillstring.dynamics.kernels import driver, newmark  # noqa: E402
from drillstring.interactions.bit.laws import law_parameters, with_history  # noqa: E402
from drillstring.post import integrity, measures  # noqa: E402
from drillstring.stochastic import adapters, uncertainty, writer  # noqa: E402
from drillstring.stochastic.runner import run_montecarlo  # noqa: E402
from drillstring.stochastic.uncertainty import Uncertainty, realisation  # noqa: E402

#: the robust study's dispersions (optimize --robust defaults, Section 4.8)
ROBUST = Uncertainty(bitrock=0.005, mass=0.001, damping=0.001, stiffness=0.001)


class Clock:
    """CPU seconds of this thread spent in wrapped functions, by label."""

    def __init__(self):
        self.t: dict[str, float] = defaultdict(float)
        self._undo: list = []

    def wrap(self, owner, name: str, label: str) -> None:
        f = getattr(owner, name)

        def timed(*args, **kwargs):
            c = time.thread_time()
            try:
                return f(*args, **kwargs)
            finally:
                self.t[label] += time.thread_time() - c

        if hasattr(f, "compile"):          # a numba dispatcher: keep .compile reachable
            timed.compile = f.compile
        setattr(owner, name, timed)
        self._undo.append((owner, name, f))

    def restore(self) -> None:
        for owner, name, f in reversed(self._undo):
            setattr(owner, name, f)
        self._undo.clear()


def at_realisation(samples: int) -> dict:
    """Part 1: CPU ms per axial-torsional realisation, by stage."""
    ad = adapters.make_adapter("axial-torsional", axial_torsional_config())
    realisation(ad, ROBUST, 0, 0)                       # kernels loaded, model built
    clock = Clock()
    for owner, name, label in (
            (uncertainty, "se_plus", "sampling"),
            (uncertainty, "random_reduced_matrices", "sampling"),
            (adapters.AxialTorsionalAdapter, "simulate", "simulate"),
            (integrate, "run_chunks", "run_chunks"),
            (integrate, "load_compiled", "load_compiled"),
            (integrate, "response_dataset", "response_dataset"),
            (adapters.AxialTorsionalAdapter, "summarize", "summarize"),
            (measures, "critical_stress", "stress"),
            (integrity, "fatigue_damage", "fatigue"),
            (integrity, "stick_slip_factor", "stick_slip"),
            (measures, "fundamental_frequency", "frequency")):
        clock.wrap(owner, name, label)
    c = time.thread_time()
    for i in range(samples):
        realisation(ad, ROBUST, 0, i)
    total = time.thread_time() - c
    clock.restore()
    t = {k: 1e3 * v / samples for k, v in clock.t.items()}
    s = t["summarize"]
    parts = {
        "sampling [G_b], M_r, C_r, K_r": t["sampling"],
        "integration set-up (bundles, initial state)":
            t["simulate"] - t["run_chunks"] - t["response_dataset"],
        "loading the kernel (numba typing of the arguments)": t["load_compiled"],
        "time stepping (compiled)": t["run_chunks"] - t["load_compiled"],
        "response Dataset": t["response_dataset"],
        "measures: stress at the critical point": t["stress"],
        "measures: fatigue damage (3 cycle counts)": t["fatigue"],
        "measures: stick-slip (2 definitions)": t["stick_slip"],
        "measures: fundamental frequency": t["frequency"],
        "measures: the rest": s - t["stress"] - t["fatigue"] - t["stick_slip"]
        - t["frequency"],
    }
    parts["realisation(): the rest"] = 1e3 * total / samples - sum(parts.values())
    parts["row write (writer thread), per row"] = _write_ms(ad, samples)
    return {"samples": samples, "ms": parts, "total_ms": sum(parts.values())}


def _write_ms(ad, samples: int) -> float:
    """CPU ms per row of the writer thread in a 1-worker run_montecarlo of ``samples``."""
    clock = Clock()
    clock.wrap(writer, "_write", "write")
    rows = 0
    orig = writer._write

    def counted(w, batch):
        nonlocal rows
        rows += len(batch)
        orig(w, batch)

    writer._write = counted
    try:
        with tempfile.TemporaryDirectory() as tmp:
            run_montecarlo(ad.config, ROBUST, samples, 0, Path(tmp) / "s.zarr", workers=1)
    finally:
        writer._write = orig
        clock.restore()
    return 1e3 * clock.t["write"] / max(rows, 1)


@njit
def _step_loop(n, plan, model, state, trial, h, tol, max_iter):
    for _ in range(n):
        newmark._step(plan.km_t, plan.kc_t, plan.c0, plan.ku, plan.S, plan.b, plan.law, model.U,
                      model.omega_top, model.p, state.q, state.v, state.a, h, tol, max_iter, True,
                      True, trial.q, trial.v, trial.a)


@njit
def _law_loop(n, u_dot, omega, p):
    s = 0.0
    for k in range(n):   # the speed moves by round-off, so the call is not hoisted
        s += newmark._law(u_dot, omega + 1e-15 * k, True, p)[0]
    return s


def at_step(n: int = 200_000) -> dict:
    """Part 2: microseconds per step of the axial-torsional loop and of its parts."""
    cfg = axial_torsional_config()
    model = adapters.make_adapter("axial-torsional", cfg).model.reduced()
    sim = cfg.simulation
    _, n_steps, stepping = integrate.stepping_of(sim, 20.0)
    p = with_history(law_parameters(cfg.bitrock, None), cfg.bitrock, 0.0,
                     float(model.bit_axial @ model.initial_velocity),
                     float(model.top_speed + model.bit_rotation @ model.initial_velocity))
    k = newmark.bundle(model.mass, model.damping, model.stiffness, model.source,
                       model.bit_axial, model.bit_rotation, model.top_speed,
                       model.static_bit_force, p)
    size = model.size
    q, v = np.zeros(size), model.initial_velocity.copy()
    rows = n_steps // stepping.out_every + 1
    out = newmark.Output(np.zeros((rows, size)), np.zeros((rows, size)), np.zeros(rows),
                         np.zeros(rows), np.zeros(rows, np.int8))
    init = newmark.initial_state(k, q, v)
    state = newmark.State(q, v, init.a)
    trial = newmark.State(np.empty(size), np.empty(size), np.empty(size))
    st = init.st
    best = np.inf
    for _ in range(3):       # the whole loop, from rest; the last run leaves a state at 20 s
        state = newmark.State(np.zeros(size), model.initial_velocity.copy(), init.a.copy())
        st = init.st.copy()
        c = time.thread_time()
        newmark.advance(k, state, trial, out, st, 1, n_steps, stepping)
        best = min(best, (time.thread_time() - c) / n_steps)
    iterations = st[driver.ITERATIONS] / n_steps
    plan = newmark.prepare(k, stepping.dt)
    u_dot = float(k.bu @ state.v)
    omega = float(k.omega_top + k.bt @ state.v)
    _step_loop(1, plan, k, state, trial, stepping.dt, stepping.tolerance,
               stepping.max_iterations)
    _law_loop(1, u_dot, omega, k.p)
    step = law = np.inf
    for _ in range(3):
        c = time.thread_time()
        _step_loop(n, plan, k, state, trial, stepping.dt, stepping.tolerance,
                   stepping.max_iterations)
        step = min(step, (time.thread_time() - c) / n)
        c = time.thread_time()
        _law_loop(n, u_dot, omega, k.p)
        law = min(law, (time.thread_time() - c) / n)
    law_calls = iterations + 1       # each Newton iteration, and once at convergence
    return {"modes": size, "iterations_per_step": iterations,
            "us": {"step, whole loop": 1e6 * best,
                   "  the step (_step), one call": 1e6 * step,
                   f"    of which the bit-rock law ({law_calls:.2f} calls)": 1e6 * law * law_calls,
                   "    of which the linear part (2 n x n products, updates)":
                       1e6 * (step - law * law_calls),
                   "  the driver (halving logic, accept, output rows)": 1e6 * (best - step)}}


def full_parts(t_end: float) -> dict:
    """Part 3: the full model's step parts and a realisation of t_end s by stage."""
    sys.path.insert(0, str(Path(__file__).parent))
    import full_model  # bench/full_model.py

    cfg = with_overrides(Config(), [f"simulation.t_end={t_end!r}",
                                    f"simulation.window=[{t_end / 2!r}, {t_end!r}]"])
    ad = adapters.make_adapter("full", cfg)
    step = full_model.profile(ad.model, n=500)
    realisation(ad, ROBUST, 0, 0)
    clock = Clock()
    for owner, name, label in (
            (uncertainty, "se_plus", "sampling"),
            (uncertainty, "random_reduced_matrices", "sampling"),
            (adapters.FullAdapter, "simulate", "simulate"),
            (full_dynamics, "run_chunks", "run_chunks"),
            (integrate, "load_compiled", "load_compiled"),
            (adapters.FullAdapter, "summarize", "summarize")):
        clock.wrap(owner, name, label)
    samples = 2
    c = time.thread_time()
    for i in range(samples):
        r = realisation(ad, ROBUST, 0, i)
    total = time.thread_time() - c
    clock.restore()
    t = {k: 1e3 * v / samples for k, v in clock.t.items()}
    parts = {"sampling [G_b], M_r, C_r, K_r (166 x 166)": t["sampling"],
             "integration set-up and response Dataset": t["simulate"] - t["run_chunks"],
             "loading the kernel": t["load_compiled"],
             "time stepping (compiled)": t["run_chunks"] - t["load_compiled"],
             "summary measures": t["summarize"]}
    parts["realisation(): the rest"] = 1e3 * total / samples - sum(parts.values())
    n_steps = round(t_end / cfg.simulation.time_step)
    return {"t_end_s": t_end, "status": r["status"], "step_us": step, "realisation_ms": parts,
            "us_per_step": 1e3 * parts["time stepping (compiled)"] / n_steps}


def at_scaling(samples: int) -> list[dict]:
    """Part 4, axial-torsional: CPU s per 100 s realisation against modes and elements."""
    rows = []
    base = axial_torsional_config()
    elements = [s.elements for s in base.sections]
    cases = [("modes", [f"simulation.modes.axial={a}", f"simulation.modes.torsional={t}"])
             for a, t in ((1, 2), (3, 4), (6, 8), (12, 16))]
    cases += [("elements", [f"sections.{i}.elements={max(1, round(e * k))}"
                            for i, e in enumerate(elements)]) for k in (0.5, 2.0, 4.0)]
    for kind, ov in cases:
        ad = adapters.make_adapter("axial-torsional", with_overrides(base, ov))
        realisation(ad, ROBUST, 0, 0)
        c = time.thread_time()
        for i in range(samples):
            realisation(ad, ROBUST, 0, i)
        rows.append({"varied": kind, "modes": ad.n_modes,
                     "elements": sum(s.elements for s in ad.config.sections),
                     "cpu_s_per_realisation": (time.thread_time() - c) / samples})
    return rows


def full_scaling(seconds: float) -> list[dict]:
    """Part 4, full model: CPU s of the integration per simulated second."""
    rows = []
    cases = [(n_el, ["simulation.modes.max_frequency_hz=0", "simulation.modes.lateral=92",
                     f"sections.0.elements={round(n_el * 4 / 7)}",
                     f"sections.1.elements={n_el - round(n_el * 4 / 7)}"])
             for n_el in (28, 56, 112)]
    cases += [(56, [f"simulation.modes.lateral={n}"]) for n in (42, 158)]
    for n_el, ov in cases:
        fs = full_dynamics.FullString(with_overrides(Config(), ov))
        _ = fs.reduced_model
        fs.simulate(t_end=0.01)
        c = time.thread_time()
        r = fs.simulate(t_end=seconds)
        rows.append({"elements": n_el, "modes": r.dataset.sizes["mode"],
                     "cpu_s_per_simulated_s": (time.thread_time() - c) / seconds})
    return rows


def _print_parts(title: str, parts: dict, unit: str) -> None:
    total = sum(v for k, v in parts.items() if not k.startswith(" "))
    print(title)
    for name, v in parts.items():
        print(f"  {name:62s} {v:9.3f} {unit} {100 * v / total:6.1f} %")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--full-t-end", type=float, default=5.0)
    ap.add_argument("--scaling-seconds", type=float, default=2.0)
    ap.add_argument("--skip-full", action="store_true")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    out: dict = {"load_start": os.getloadavg()}
    print(f"load average at start {out['load_start']}")
    out["at_realisation"] = r = at_realisation(args.samples)
    _print_parts(f"1. axial-torsional realisation (100 s), CPU ms, mean of {args.samples}",
                 r["ms"], "ms")
    out["at_step"] = s = at_step()
    _print_parts(f"2. axial-torsional step ({s['modes']} modes, "
                 f"{s['iterations_per_step']:.2f} Newton iterations per step), CPU us",
                 s["us"], "us")
    if not args.skip_full:
        out["full"] = f = full_parts(args.full_t_end)
        print("3. full model, step parts (us per call):")
        for k, v in f["step_us"].items():
            print(f"  {k:62s} {v}")
        _print_parts(f"   full realisation of {args.full_t_end:g} s ({f['us_per_step']:.1f} us "
                     "per step), CPU ms", f["realisation_ms"], "ms")
    if not args.skip_scaling:
        out["at_scaling"] = rows = at_scaling(max(3, args.samples // 4))
        print("4. axial-torsional, CPU s per 100 s realisation")
        for row in rows:
            print(f"  {row['varied']:9s} modes {row['modes']:3d} elements {row['elements']:4d}"
                  f"  {row['cpu_s_per_realisation']:.4f} s")
        if not args.skip_full:
            out["full_scaling"] = rows = full_scaling(args.scaling_seconds)
            print("   full model, CPU s per simulated second")
            for row in rows:
                print(f"  elements {row['elements']:4d} modes {row['modes']:4d}  "
                      f"{row['cpu_s_per_simulated_s']:.4f} s/s")
    out["load_end"] = os.getloadavg()
    print(f"load average at end {out['load_end']}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
