"""Benchmark: time integration of the axial-torsional case (Table 4.1, 100 RPM, f_c = 100 kN,
100 s), our Newmark kernel against the thesis' scheme and scipy's adaptive stiff integrators,
at equal accuracy.

Run:  python bench/dynamics.py  [--quick]

Every number is measured in this run, on this machine.  Wall times are the integration alone
(``Response.wall_time_s``; for scipy the call itself), best of five repetitions (three above 0.5 s,
one above 3 s), after a warm-up that excludes the JIT compilation.  Errors are relative errors of
the mean rate of penetration (4-50), of the stick-slip factor (field definition) and of the
fatigue damage (rainflow, 2000 m) in the window (60, 100) s, against a fine reference
(Newton, dt = 1e-4 s).  Every run is sampled on the same 0.01 s grid (ours: on its own steps
when dt > 0.01 s).

scipy integrates the same reduced equations, written here as the first-order system
y = (q, q'), with the bit law of drillstring.interactions.bit.thesis and its exact Jacobian, over a
ladder of tolerances (rtol, atol = 1e-3 rtol): ``solve_ivp`` (Radau, LSODA) with the
right-hand side and Jacobian in Python (numpy) and compiled (numba), and ``odeint`` (the same
LSODA, stepping in Fortran) with the compiled functions -- the cheapest way scipy offers.

Four accuracy levels are compared, each solver family at its cheapest setting that meets it:
  A  mean-ROP error < 0.5 %                        (the criterion of the issue)
  B  mean-ROP and stick-slip errors < 0.5 %
  C  mean-ROP, stick-slip and damage errors < 1 %  (what the optimisation constraints need)
  D  mean-ROP, stick-slip and damage errors < 0.1 %
The mean ROP alone is a loose test: it is fixed, to first order, by the mean weight on bit
(f_c) and the mean bit speed (the top speed), whatever the accuracy of the limit cycle.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import xarray as xr
from numba import njit
from scipy.integrate import odeint, solve_ivp

from drillstring.config import axial_torsional_config
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.integrate import Response, integrate
from drillstring.interactions.bit.thesis import bit_force_torque
from drillstring.post.integrity import mean_rate_of_penetration, stick_slip_factor
from drillstring.post.measures import summarize

WINDOW = (60.0, 100.0)
DTS = (1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2)
RTOLS = (1e-1, 3e-2, 1e-2, 1e-3, 1e-4)
# accuracy levels: largest relative error allowed in (mean ROP, stick-slip factor, damage)
LEVELS = {"A": (5e-3, np.inf, np.inf), "B": (5e-3, 5e-3, np.inf), "C": (1e-2, 1e-2, 1e-2),
          "D": (1e-3, 1e-3, 1e-3)}


def best_of(fn):
    """Run fn() (returning (wall, result)) 5 times (3 above 0.5 s, once above 3 s); keep the
    fastest, the least disturbed by other jobs on the machine."""
    wall, result = fn()
    if wall < 3.0:
        for _ in range(4 if wall < 0.5 else 2):
            w, r = fn()
            if w < wall:
                wall, result = w, r
    return wall, result


@njit(cache=True)
def _rhs_nb(y, P, n, bu, bt, omega, law):
    """y' of the first-order system, compiled: P = [M^-1 K | M^-1 C | M^-1 U | M^-1 g]."""
    q, v = y[:n], y[n:]
    f, t, _, _, _, _ = bit_force_torque(bu @ v, omega + bt @ v, law[0], law[1], law[2], law[3],
                                        law[4], law[5])
    out = np.empty(2 * n)
    out[:n] = v
    for i in range(n):
        s = P[i, 2 * n + 2] + P[i, 2 * n] * f + P[i, 2 * n + 1] * t
        for j in range(n):
            s -= P[i, j] * q[j] + P[i, n + j] * v[j]
        out[n + i] = s
    return out


@njit(cache=True)
def _jac_nb(y, P, n, bu, bt, omega, law):
    v = y[n:]
    _, _, dfu, dfw, dtu, dtw = bit_force_torque(bu @ v, omega + bt @ v, law[0], law[1], law[2],
                                                law[3], law[4], law[5])
    j = np.zeros((2 * n, 2 * n))
    for i in range(n):
        j[i, n + i] = 1.0
        ru = P[i, 2 * n] * dfu + P[i, 2 * n + 1] * dtu     # d(M^-1 U F)/d(u_dot)
        rw = P[i, 2 * n] * dfw + P[i, 2 * n + 1] * dtw     # d(M^-1 U F)/d(omega)
        for k in range(n):
            j[n + i, k] = -P[i, k]
            j[n + i, n + k] = -P[i, n + k] + ru * bu[k] + rw * bt[k]
    return j


class FirstOrder:
    """M q'' + C q' + K q = g + b_u (f_bit + f_c) + b_t t_bit as y' = F(y), y = (q, q')."""

    def __init__(self, red, bitrock):
        self.n = n = red.size
        minv = np.linalg.inv(red.mass)
        self.bu, self.bt, self.omega = red.bit_axial, red.bit_rotation, red.top_speed
        self.u = np.column_stack([self.bu, self.bt])
        self.mu = minv @ self.u
        self.mk, self.mc = minv @ red.stiffness, minv @ red.damping
        self.g = minv @ (red.source + self.bu * red.static_bit_force)
        self.law = np.array([bitrock.a1, bitrock.a2, bitrock.a3, bitrock.a4, bitrock.a5,
                             bitrock.regularization])
        self.P = np.hstack([self.mk, self.mc, self.mu, self.g[:, None]])
        self.args = (self.P, n, self.bu, self.bt, self.omega, self.law)
        self.y0 = np.concatenate([np.zeros(n), red.initial_velocity])

    # numpy versions (what a user writes first)
    def _law(self, v):
        return bit_force_torque(float(self.bu @ v), float(self.omega + self.bt @ v), *self.law)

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

    # compiled versions
    def rhs_nb(self, _t, y):
        return _rhs_nb(y, *self.args)

    def jac_nb(self, _t, y):
        return _jac_nb(y, *self.args)

    def solve(self, driver, rtol, t_end, t_eval):
        """(wall, t, q, q_dot, note) with driver = (library, method, compiled)."""
        library, method, compiled = driver
        fun, jac = (self.rhs_nb, self.jac_nb) if compiled else (self.rhs, self.jac)
        start = time.perf_counter()
        if library == "odeint":
            y, info = odeint(fun, self.y0, t_eval, Dfun=jac, rtol=rtol, atol=1e-3 * rtol,
                             tfirst=True, full_output=True, mxstep=100000)
            wall = time.perf_counter() - start
            if info["message"] != "Integration successful.":
                raise RuntimeError(info["message"])
            t, note = t_eval, f"{info['nfe'][-1]} f-evals, {info['nje'][-1]} jacobians"
        else:
            sol = solve_ivp(fun, (0.0, t_end), self.y0, method=method, t_eval=t_eval,
                            rtol=rtol, atol=1e-3 * rtol, jac=jac)
            wall = time.perf_counter() - start
            if sol.status != 0:
                raise RuntimeError(sol.message)
            t, y, note = sol.t, sol.y.T, f"{sol.nfev} f-evals, {sol.njev} jacobians"
        return wall, t, y[:, :self.n], y[:, self.n:], note


def as_response(red, bitrock, t, q, v, wall):
    """A Response built from scipy's solution, so that every run is measured by one code."""
    law = (bitrock.a1, bitrock.a2, bitrock.a3, bitrock.a4, bitrock.a5, bitrock.regularization)
    rop, omega = v @ red.bit_axial, red.top_speed + v @ red.bit_rotation
    f = np.array([bit_force_torque(a, b, *law)[0] for a, b in zip(rop, omega, strict=True)])
    ds = xr.Dataset({"q": (("time", "mode"), q), "q_dot": (("time", "mode"), v),
                     "rop": ("time", rop), "bit_speed": ("time", omega),
                     "weight_on_bit": ("time", -f)}, coords={"time": t})
    return Response(dataset=ds, status="ok", lift_off_time=None, lift_off_count=0,
                    n_steps=t.size, wall_time_s=wall)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="skip the numpy right-hand sides and the tightest tolerances")
    args = ap.parse_args()

    cfg = axial_torsional_config()
    string = AxialTorsionalString(cfg)
    red = string.reduced()
    sim = cfg.simulation                      # t_end 100 s, output every 0.01 s

    def measures(response):
        try:
            s = summarize(string, response, cfg.integrity, WINDOW)
        except ValueError:   # e.g. a loose tolerance that makes the bit go up on average
            ds = response.dataset
            return (mean_rate_of_penetration(ds.time.values, ds.rop.values, *WINDOW),
                    stick_slip_factor(ds.time.values, ds.bit_speed.values, *WINDOW), np.nan)
        return (s["mean_rop_m_s"], s["stick_slip_by_definition"]["field"],
                s["fatigue_damage_by_cycles"]["rainflow"])

    def newmark(scheme, dt):
        s = sim.model_copy(update={"scheme": scheme, "time_step": dt,
                                   "output_interval": max(dt, sim.output_interval)})
        r = integrate(red, s, cfg.bitrock)
        if r.status != "ok" or r.lift_off_count:
            raise RuntimeError(f"{scheme} dt={dt}: {r.status}, {r.lift_off_count} lift-offs")
        return r.wall_time_s, r

    for scheme in ("newton", "fixed-point"):  # warm-up: JIT compilation / cache load
        integrate(red, sim.model_copy(update={"scheme": scheme, "t_end": 1.0,
                                               "window": [0.0, 1.0]}), cfg.bitrock)
    ref_wall, ref = newmark("newton", 1e-4)
    t_grid = ref.dataset.time.values
    ref_m = measures(ref)
    print("Axial-torsional case (Table 4.1), 100 RPM, f_c = 100 kN, 100 s, "
          f"{red.size} reduced coordinates")
    print(f"reference: Newton dt = 1e-4 s ({ref_wall:.2f} s): mean ROP {ref_m[0] * 1e3:.6f} mm/s"
          f" ({ref_m[0] * 3600:.3f} m/h), stick-slip factor {ref_m[1]:.6f}, damage (rainflow, "
          f"2000 m) {ref_m[2]:.4f}")

    rows = []   # (family, setting, wall, errors (rop, ss, damage), note)

    def add(family, setting, wall, response, note):
        errs = tuple(m / m0 - 1.0 for m, m0 in zip(measures(response), ref_m, strict=True))
        rows.append((family, setting, wall, errs, note))

    for dt in DTS:
        wall, r = best_of(lambda dt=dt: newmark("newton", dt))
        add("ours: Newmark + Newton", f"dt = {dt:g}", wall, r,
            f"{r.dataset.attrs['iterations'] / r.n_steps:.2f} it/step, "
            f"{wall / r.n_steps * 1e9:.0f} ns/step")
    wall, r = best_of(lambda: newmark("fixed-point", 5e-5))
    add("thesis: fixed point", "dt = 5e-05", wall, r,
        f"{r.dataset.attrs['iterations'] / r.n_steps:.2f} it/step")

    system = FirstOrder(red, cfg.bitrock)
    system.rhs_nb(0.0, system.y0), system.jac_nb(0.0, system.y0)   # compile
    drivers = [("odeint", "LSODA", True), ("solve_ivp", "LSODA", True),
               ("solve_ivp", "Radau", True)]
    if not args.quick:
        drivers += [("solve_ivp", "LSODA", False), ("solve_ivp", "Radau", False)]
    for driver in drivers:
        family = f"{driver[0]} {driver[1]}" + (", compiled f" if driver[2] else ", numpy f")
        for rtol in RTOLS[:-1] if args.quick else RTOLS:
            try:
                wall, (t, q, v, note) = best_of(
                    lambda driver=driver, rtol=rtol:
                    (lambda w, *rest: (w, rest))(*system.solve(driver, rtol, sim.t_end, t_grid)))
            except RuntimeError as exc:
                rows.append((family, f"rtol = {rtol:g}", np.nan, (np.nan,) * 3,
                             f"failed: {exc}"))
                continue
            add(family, f"rtol = {rtol:g}", wall, as_response(red, cfg.bitrock, t, q, v, wall),
                note)

    default = next(r for r in rows if r[1] == f"dt = {sim.time_step:g}" and "ours" in r[0])
    print(f"\n{'solver':32} {'setting':13} {'wall (s)':>9} {'ROP err':>9} {'ss err':>9} "
          f"{'dmg err':>9} {'vs default':>10}")
    for family, setting, wall, (e_rop, e_ss, e_d), note in rows:
        print(f"{family:32} {setting:13} {wall:9.4f} {e_rop:9.1e} {e_ss:9.1e} {e_d:9.1e} "
              f"{wall / default[2]:9.1f}x  {note}")

    print(f"\nours at the default dt = {sim.time_step:g} s: {default[2]:.4f} s for 100 s; "
          f"thesis scheme {rows[len(DTS)][2] / default[2]:.1f}x slower")
    print("\nAt equal accuracy: each solver at its cheapest setting meeting the level; "
          "ratio = its wall time / ours at ours' cheapest setting meeting the same level")
    families = list(dict.fromkeys(r[0] for r in rows))
    print(f"{'level':6} {'solver':32} {'setting':13} {'wall (s)':>9} {'ratio':>8}")
    for level, limits in LEVELS.items():
        best = {}
        for fam in families:
            ok = [r for r in rows if r[0] == fam and np.isfinite(r[2])
                  and all(abs(e) < m for e, m in zip(r[3], limits, strict=True))]
            if ok:
                best[fam] = min(ok, key=lambda r: r[2])
        ours = best.get(families[0])
        for fam in families:
            if fam not in best:
                print(f"{level:6} {fam:32} {'none':13}")
                continue
            r = best[fam]
            ratio = r[2] / ours[2] if ours else np.nan
            print(f"{level:6} {fam:32} {r[1]:13} {r[2]:9.4f} {ratio:7.1f}x")


if __name__ == "__main__":
    main()
