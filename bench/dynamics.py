"""Benchmark: time integration of the axial-torsional case (Table 4.1, 100 RPM, f_c = 100 kN,
100 s), default solver against the thesis' scheme and scipy's stiff integrators.

Run:  python bench/dynamics.py  [--cap SECONDS]

Every number is measured in this run.  Wall times are the integration alone
(``Response.wall_time_s``; for solve_ivp the call itself), best of three repetitions (one for
runs above 10 s), after a warm-up run that excludes the JIT compilation.  Errors are those of
the mean rate of penetration (4-50) and of the stick-slip factor (field definition) in the
window (60, 100) s, against a fine reference (Newton, dt = 1e-4 s); every run is sampled on the
same 0.01 s grid.

solve_ivp integrates the same reduced equations written here as a first-order system
y = (q, q'), with the bit law of drillstring.kernels.bitrock and its exact Jacobian.  Each
method is run over a ladder of tolerances (rtol, atol = 1e-3 rtol); the speed-ups are given at
the loosest tolerance that meets the 0.5 % mean-ROP criterion and at the loosest one whose
stick-slip error is no larger than the default solver's.  A run whose cost, extrapolated from
a 10 s probe, exceeds ``--cap`` (default 300 s) is skipped and the extrapolation printed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from drillstring.axial_torsional import AxialTorsionalString
from drillstring.config import axial_torsional_config
from drillstring.integrate import integrate
from drillstring.kernels.bitrock import bit_force_torque
from drillstring.post.integrity import mean_rate_of_penetration, stick_slip_factor

WINDOW = (60.0, 100.0)
RTOLS = (1e-2, 1e-3, 1e-4, 1e-6)


def measures(t, rop, bit_speed):
    return (mean_rate_of_penetration(t, rop, *WINDOW),
            stick_slip_factor(t, bit_speed, *WINDOW))


def best_of(fn, repeats=3):
    """Run fn() (returning (wall, result)) up to ``repeats`` times; keep the fastest."""
    wall, result = fn()
    if wall < 10.0:
        for _ in range(repeats - 1):
            w, r = fn()
            if w < wall:
                wall, result = w, r
    return wall, result


class FirstOrder:
    """M q'' + C q' + K q = g + b_u (f_bit + f_c) + b_t t_bit as y' = F(y), y = (q, q')."""

    def __init__(self, red, bitrock):
        self.n = red.size
        minv = np.linalg.inv(red.mass)
        self.bu, self.bt, self.omega = red.bit_axial, red.bit_rotation, red.top_speed
        self.u = np.column_stack([self.bu, self.bt])
        self.mu = minv @ self.u
        self.mk, self.mc = minv @ red.stiffness, minv @ red.damping
        self.g = minv @ (red.source + self.bu * red.static_bit_force)
        self.p = (bitrock.a1, bitrock.a2, bitrock.a3, bitrock.a4, bitrock.a5,
                  bitrock.regularization)
        self.y0 = np.concatenate([np.zeros(self.n), red.initial_velocity])

    def _law(self, v):
        return bit_force_torque(float(self.bu @ v), float(self.omega + self.bt @ v), *self.p)

    def rhs(self, _t, y):
        q, v = y[:self.n], y[self.n:]
        f, t, *_ = self._law(v)
        return np.concatenate([v, self.g + self.mu @ np.array([f, t]) - self.mc @ v
                               - self.mk @ q])

    def jac(self, _t, y):
        n = self.n
        _, _, dfu, dfw, dtu, dtw = self._law(y[n:])
        j = np.zeros((2 * n, 2 * n))
        j[:n, n:] = np.eye(n)
        j[n:, :n] = -self.mk
        j[n:, n:] = -self.mc + self.mu @ np.array([[dfu, dfw], [dtu, dtw]]) @ self.u.T
        return j

    def solve(self, method, rtol, t_end, t_eval):
        start = time.perf_counter()
        sol = solve_ivp(self.rhs, (0.0, t_end), self.y0, method=method, t_eval=t_eval,
                        rtol=rtol, atol=1e-3 * rtol, jac=self.jac)
        wall = time.perf_counter() - start
        if sol.status != 0:
            raise RuntimeError(f"solve_ivp {method} failed: {sol.message}")
        return wall, sol


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cap", type=float, default=300.0,
                    help="skip a solve_ivp run whose extrapolated cost exceeds this, s")
    args = ap.parse_args()

    cfg = axial_torsional_config()
    red = AxialTorsionalString(cfg).reduced()
    sim = cfg.simulation                      # t_end 100 s, output every 0.01 s

    def newmark(scheme, dt):
        s = sim.model_copy(update={"scheme": scheme, "time_step": dt})
        r = integrate(red, s, cfg.bitrock)
        if r.status != "ok" or r.lift_off_count:
            raise RuntimeError(f"{scheme} dt={dt}: {r.status}, {r.lift_off_count} lift-offs")
        return r.wall_time_s, r

    for scheme in ("newton", "fixed-point"):  # warm-up: JIT compilation / cache load
        integrate(red, sim.model_copy(update={"scheme": scheme, "t_end": 1.0,
                                               "window": [0.0, 1.0]}), cfg.bitrock)

    ref_wall, ref = newmark("newton", 1e-4)
    t = ref.dataset.time.values
    rop0, ss0 = measures(t, ref.dataset.rop.values, ref.dataset.bit_speed.values)
    print("Axial-torsional case (Table 4.1), 100 RPM, f_c = 100 kN, 100 s, "
          f"{red.size} reduced coordinates")
    print(f"reference: Newton dt = 1e-4 s ({ref_wall:.2f} s): mean ROP {rop0 * 1e3:.6f} mm/s "
          f"({rop0 * 3600:.3f} m/h), stick-slip factor {ss0:.6f}, "
          f"min weight on bit {ref.dataset.weight_on_bit.values.min() / 1e3:.1f} kN")

    rows = []

    def add(name, wall, rop, ss, note=""):
        rows.append((name, wall, rop / rop0 - 1, ss / ss0 - 1, note))

    for label, scheme, dt in (("default: Newton, dt = 1e-3", "newton", 1e-3),
                              ("thesis: fixed point, dt = 5e-5", "fixed-point", 5e-5)):
        wall, r = best_of(lambda scheme=scheme, dt=dt: newmark(scheme, dt))
        ds = r.dataset
        add(label, wall, *measures(ds.time.values, ds.rop.values, ds.bit_speed.values),
            f"{ds.attrs['iterations'] / r.n_steps:.1f} it/step, "
            f"{ds.attrs['step_halvings']} halvings")

    system = FirstOrder(red, cfg.bitrock)
    for method in ("Radau", "LSODA"):
        for rtol in RTOLS:
            name = f"solve_ivp {method}, rtol = {rtol:g}"
            probe, _ = system.solve(method, rtol, 10.0, t[t <= 10.0 + 1e-9])
            if 10.0 * probe > args.cap:
                rows.append((name, 10.0 * probe, np.nan, np.nan,
                             f"skipped: extrapolated from a 10 s probe ({probe:.1f} s)"))
                continue
            wall, sol = best_of(lambda method=method, rtol=rtol:
                                system.solve(method, rtol, sim.t_end, t))
            v = sol.y[system.n:].T
            add(name, wall, *measures(sol.t, v @ system.bu, system.omega + v @ system.bt),
                f"{sol.nfev} f-evals, {sol.njev} jacobians")

    _, default_wall, _, default_ss_err, _ = rows[0]
    print(f"\n{'solver':36} {'wall (s)':>9} {'ROP err':>10} {'ss err':>10} {'x slower':>9}")
    for name, wall, e_rop, e_ss, note in rows:
        print(f"{name:36} {wall:9.3f} {e_rop:10.2e} {e_ss:10.2e} {wall / default_wall:8.1f}x"
              f"  {note}")

    print("\nx slower = wall time of the solver / wall time of the default solver "
          "(the speed-up of the default)")
    print(f"thesis scheme: {rows[1][1] / default_wall:.1f}x slower than the default")
    for method in ("Radau", "LSODA"):
        ok = [r for r in rows if method in r[0] and np.isfinite(r[2])]
        meets = [r for r in ok if abs(r[2]) < 5e-3]
        matched = [r for r in ok if abs(r[3]) <= abs(default_ss_err)]
        for what, sel in (("mean-ROP error < 0.5 %", meets),
                          (f"stick-slip error <= default's ({abs(default_ss_err):.1e})",
                           matched)):
            if sel:
                loosest = sel[0]  # RTOLS run from loose to tight
                print(f"{method}, loosest rtol with {what}: {loosest[0].split('= ')[-1]}, "
                      f"{loosest[1]:.3f} s = {loosest[1] / default_wall:.1f}x the default")
            else:
                print(f"{method}: no tolerance of the ladder with {what}")


if __name__ == "__main__":
    main()
