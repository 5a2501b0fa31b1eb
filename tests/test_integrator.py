"""Newmark time integration with the bit-rock law (Appendix D; drillstring.dynamics.integrate).

References:
- linear oscillators built by hand (bit rows zero, so the bit load has no effect): the analytic
  step response of a damped single-DOF oscillator (second-order convergence of the average-
  acceleration scheme), and the exact conservation of the discrete energy 1/2 v^T M v +
  1/2 q^T K q by that scheme for undamped linear systems, for any time step;
- the axial-torsional case of Table 4.1: Newton and the fixed-point iterations of Appendix D
  solve the same discrete equations, so they must agree to the iteration tolerance;
- step halving and its error path; unilateral contact at the bit (lift-off).
"""

import re

import numpy as np
import pytest

from drillstring.config import BitRock, Simulation, axial_torsional_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.integrate import IntegrationError, integrate
from drillstring.dynamics.reduced import ReducedModel
from drillstring.fem.modes import Modes

BITROCK = BitRock()


def linear_model(M, C, K, g, v0) -> ReducedModel:
    """A reduced model whose bit rows are zero: the bit load drops out and the equation is
    M q'' + C q' + K q = g.  top_speed = 1 rad/s keeps the law finite and its force negative
    (a3 sqrt(1 + e^2) < a1: no lift-off event)."""
    M, C, K = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (M, C, K))
    n = M.shape[0]
    z = np.zeros(n)
    modes = Modes(eigenvalues=np.ones(n), shapes=np.eye(n), types=["axial"] * n,
                  energy_share=np.zeros((n, 3)), pair=-np.ones(n, dtype=int),
                  x=np.array([0.0, 1.0]))
    return ReducedModel(mass=M, damping=C, stiffness=K, basis=np.eye(n), lifting=z,
                        source=np.asarray(g, dtype=float), bit_axial=z, bit_rotation=z.copy(),
                        top_speed=1.0, static_bit_force=0.0,
                        initial_velocity=np.asarray(v0, dtype=float), modes=modes)


def settings(t_end, dt, **kw) -> Simulation:
    kw.setdefault("output_interval", dt)
    return Simulation(t_end=t_end, time_step=dt, window=[0.0, t_end], **kw)


# ------------------------------------------------------------------- linear oscillators

def test_step_response_converges_with_order_two():
    """q'' + 2 zeta w q' + w^2 q = g from rest, against
    q(t) = g/w^2 (1 - exp(-zeta w t) (cos wd t + zeta w / wd sin wd t)), error at t = 5 s.

    w = 4 rad/s: at t = 5 s the error is not near one of its zeros (with w = 2 pi the error
    at t = 5 s happens to be small and its observed order for 0.02 -> 0.01 s is 1.5)."""
    w, zeta, g = 4.0, 0.05, 3.0
    wd = w * np.sqrt(1 - zeta**2)

    def exact(t):
        return g / w**2 * (1 - np.exp(-zeta * w * t) * (np.cos(wd * t)
                                                        + zeta * w / wd * np.sin(wd * t)))

    model = linear_model(1.0, 2 * zeta * w, w * w, [g], [0.0])
    err_end, err_max = [], []
    for dt in (0.02, 0.01, 0.005):
        ds = integrate(model, settings(5.0, dt), BITROCK).dataset
        t, q = ds.time.values, ds.q.values[:, 0]
        assert t[-1] == pytest.approx(5.0)
        err_end.append(abs(q[-1] - exact(5.0)))
        err_max.append(np.abs(q - exact(t)).max())
    order_end = np.log2(np.array(err_end[:-1]) / np.array(err_end[1:]))
    order_max = np.log2(np.array(err_max[:-1]) / np.array(err_max[1:]))
    # measured: order_end = 1.998, 1.999; order_max = 1.9997, 1.9999
    assert np.all((order_end > 1.8) & (order_end < 2.2)), order_end
    assert np.all((order_max > 1.9) & (order_max < 2.1)), order_max
    # and it is the phase error w t (w dt)^2 / 12 of the trapezoidal rule: 4.6e-5 at 0.005 s
    assert err_max[-1] < 1e-3 * g / w**2


def _energy(ds, M, K):
    q, v = ds.q.values, ds.q_dot.values
    return 0.5 * np.einsum("ti,ij,tj->t", v, M, v) + 0.5 * np.einsum("ti,ij,tj->t", q, K, q)


@pytest.mark.parametrize("dt", [1e-3, 0.2])
def test_energy_conserved_single_dof(dt):
    """Undamped free vibration 1/2 v^2 + 1/2 w^2 q^2: conserved to round-off over ~80 periods,
    both at an accurate step and at w dt = 1.26 (average acceleration conserves the discrete
    energy for any step; it only elongates the period)."""
    w = 2 * np.pi
    model = linear_model(1.0, 0.0, w * w, [0.0], [1.0])
    ds = integrate(model, settings(80.0, dt, output_interval=0.2), BITROCK).dataset
    e = _energy(ds, np.eye(1), np.array([[w * w]]))
    assert e[0] == pytest.approx(0.5)
    assert np.abs(e / e[0] - 1).max() < 1e-10   # measured 1.2e-11 (dt = 1e-3), 2.5e-14 (0.2)
    assert np.ptp(ds.q.values) > 0.25           # it does oscillate (amplitude 1/w = 0.16)


def test_energy_conserved_multi_dof_coupled():
    """Five DOFs with full (non-diagonal) M and K, frequencies 0.59 - 1.83 Hz, 50 s at
    dt = 1e-3 (5e4 steps, ~90 periods of the highest mode), both iteration schemes."""
    rng = np.random.default_rng(1)
    a = rng.standard_normal((5, 5))
    b = rng.standard_normal((5, 5))
    M = a @ a.T + 5 * np.eye(5)
    K = 40 * (b @ b.T + 5 * np.eye(5))
    model = linear_model(M, np.zeros((5, 5)), K, np.zeros(5), rng.standard_normal(5))
    for scheme in ("newton", "fixed-point"):
        ds = integrate(model, settings(50.0, 1e-3, output_interval=0.01, scheme=scheme),
                       BITROCK).dataset
        e = _energy(ds, M, K)
        assert np.abs(e / e[0] - 1).max() < 1e-9   # measured 3.3e-11
    # with damping the same energy decays (the check above is not vacuous)
    damped = linear_model(M, 0.05 * M, K, np.zeros(5), model.initial_velocity)
    e = _energy(integrate(damped, settings(50.0, 1e-3, output_interval=0.01), BITROCK).dataset,
                M, K)
    assert e[-1] < 0.5 * e[0]                      # measured 0.08


# ------------------------------------------------------------- axial-torsional case

@pytest.fixture(scope="module")
def at_case():
    cfg = axial_torsional_config()
    return cfg, AxialTorsionalString(cfg).reduced()


def run(case, **update):
    cfg, red = case
    t_end = update.get("t_end", cfg.simulation.t_end)
    sim = cfg.simulation.model_copy(update={"window": [0.0, t_end], **update})
    return integrate(red, sim, cfg.bitrock)


@pytest.fixture(scope="module")
def newton_fine(at_case):
    """Newton, dt = 1e-4, 5 s (the reference of the comparisons below)."""
    return run(at_case, t_end=5.0, time_step=1e-4).dataset


def test_newton_and_fixed_point_agree(at_case, newton_fine):
    """Both schemes solve the same implicit Newmark equations at each step and stop when the
    last correction is below tol (|x| + s) with tol = 1e-9, i.e. ~1e-8 rad/s on the bit speed.
    Measured: max |diff| = 7e-9 rad/s over 5 s (bit speed 1.3 - 22.8 rad/s; 3e-8 before the
    extrapolated start of the iterations), ~1e6 times smaller than the time-discretisation
    error (Newton dt = 1e-3 vs 1e-4: 1.1e-2 rad/s).  Tolerance 1e-6 rad/s: 30x the largest
    measurement, 1e4 below the discretisation error."""
    fp = run(at_case, t_end=5.0, time_step=1e-4, scheme="fixed-point")
    assert fp.status == "ok" and fp.dataset.attrs["step_halvings"] == 0
    a, b = newton_fine, fp.dataset
    np.testing.assert_array_equal(a.time.values, b.time.values)
    assert np.ptp(a.bit_speed.values) > 10.0                     # a real stick-slip transient
    assert np.abs(a.bit_speed.values - b.bit_speed.values).max() < 1e-6
    assert np.abs(a.rop.values - b.rop.values).max() < 1e-9       # m/s, measured 2e-12
    assert np.abs(a.weight_on_bit.values - b.weight_on_bit.values).max() < 1e-2  # N, 1e-5


def test_step_halving_rescues_fixed_point_at_a_large_step(at_case, newton_fine):
    """Appendix D's fixed point at dt = 1e-3 diverges whenever the bit slows (the contraction
    factor grows like dt / (a2 Z^2), NOTES.md): the step is halved there and the run succeeds,
    within the discretisation error of dt = 1e-3 of the fine reference (measured: 1742
    halvings, 8.9e-3 rad/s; plain Newton at dt = 1e-3 is 1.1e-2 rad/s off)."""
    r = run(at_case, t_end=5.0, time_step=1e-3, scheme="fixed-point")
    assert r.status == "ok"
    assert r.dataset.attrs["step_halvings"] > 0
    ref = newton_fine.interp(time=r.dataset.time)
    assert np.abs(r.dataset.bit_speed.values - ref.bit_speed.values).max() < 2e-2


@pytest.mark.parametrize("scheme", ["fixed-point", "newton"])
def test_integration_error_names_the_time(at_case, scheme):
    """A setting that surely fails: one iteration per step and a tolerance of 1e-300 (the
    first correction would have to be exactly zero).  After 12 halvings the run raises an
    IntegrationError whose message names the time, the scheme and the remedy."""
    with pytest.raises(IntegrationError, match=r"t = ") as info:
        run(at_case, t_end=1.0, time_step=1e-3, scheme=scheme, max_iterations=1,
            tolerance=1e-300)
    msg = str(info.value)
    t_fail = float(re.search(r"t = ([-+0-9.eE]+) s", msg).group(1))
    assert 0.0 <= t_fail <= 1.0
    assert scheme in msg and "halvings" in msg and "time_step" in msg


# (dt, max_iterations) of the fixed point that need deep halving (up to 12 levels); each must
# either raise IntegrationError or give a physical response.
DEEP_HALVING = [(1e-2, 4), (1e-2, 5), (1e-2, 6), (5e-3, 4), (2e-3, 3), (1e-3, 2)]


def test_deep_halving_fails_cleanly_or_stays_physical(at_case, newton_fine):
    """Regression: the sub-steps of a halved step must add up to dt exactly.  Summing them in
    floating point left 'remaining' at ~1e-15..1e-13 dt after ~10 halvings, above the old
    1e-15 dt threshold, so one more sub-step of h ~ 1e-17 s was taken; b0 = 4/h^2 ~ 1e34 turned
    the round-off of q into a huge acceleration.  With fixed point dt = 1e-2,
    max_iterations = 5: a 4.0e-17 s sub-step at t = 0.01 s, then rop ~ -4e7 m/s, a spurious
    lift-off, and status 'ok' with rop ~ 5e28 m/s.  (Fixed by counting sub-steps in integer
    units of dt / 2^12.)  Now every case succeeds (500 - 3700 halvings in 1 s) within 1.2e-4
    rad/s of the fine reference: the halved sub-steps are short (plain Newton at dt = 1e-2 is
    0.2 rad/s off); the bound is 1e-2 rad/s."""
    bad = []
    for dt, max_iter in DEEP_HALVING:
        try:
            r = run(at_case, t_end=1.0, time_step=dt, scheme="fixed-point",
                    max_iterations=max_iter)
        except IntegrationError:
            continue
        ds = r.dataset
        ref = newton_fine.interp(time=ds.time)
        if not (np.abs(ds.rop.values).max() < 0.1 and r.lift_off_count == 0
                and np.abs(ds.bit_speed.values - ref.bit_speed.values).max() < 1e-2):
            bad.append((dt, max_iter, float(np.abs(ds.rop.values).max())))
    assert not bad, bad


# ----------------------------------------------------------------------- lift-off

@pytest.fixture(scope="module")
def light_case():
    """f_c = 1 kN: the bit leaves the rock after 0.60 s (measured) and bounces."""
    cfg = with_overrides(axial_torsional_config(), ["operation.static_bit_force=1000.0"])
    return cfg, AxialTorsionalString(cfg).reduced()


@pytest.fixture(scope="module")
def bounce_and_stop(light_case):
    """Both runs store every step (dt = 1e-3), so that no step escapes the checks."""
    return (run(light_case, t_end=5.0, lift_off="bounce", output_interval=1e-3),
            run(light_case, t_end=5.0, lift_off="stop", output_interval=1e-3))


def test_lift_off_stop_ends_the_run(bounce_and_stop):
    bounce, stop = bounce_and_stop
    assert stop.status == "lifted-off"
    assert stop.lift_off_time is not None and 0.0 < stop.lift_off_time < 5.0
    assert stop.lift_off_count == 1
    t = stop.dataset.time.values
    assert t[-1] == pytest.approx(stop.lift_off_time)            # the run ends there
    assert np.all(np.diff(t) > 0)
    assert stop.dataset.in_contact.values.min() == 1
    # up to lift-off both runs are the same trajectory, so they lift off at the same instant
    assert bounce.lift_off_time == pytest.approx(stop.lift_off_time, abs=1e-12)
    n = t.size - 1
    np.testing.assert_array_equal(stop.dataset.bit_speed.values[:n],
                                  bounce.dataset.bit_speed.values[:n])


def test_lift_off_bounce_unilateral_contact(bounce_and_stop):
    r, _ = bounce_and_stop
    ds = r.dataset
    assert r.status == "ok"
    assert ds.time.values[-1] == pytest.approx(5.0)              # runs to t_end
    c = ds.in_contact.values
    wob, tob = ds.weight_on_bit.values, ds.torque_on_bit.values
    assert r.lift_off_count >= 2                                 # measured 4 in 5 s
    assert 0.1 < c.mean() < 0.9                                  # measured 0.50
    assert np.any(np.diff(c.astype(int)) > 0)                    # back on the rock
    assert np.all(wob[c == 0] == 0.0) and np.all(tob[c == 0] == 0.0)
    assert np.all(wob >= 0.0)                                    # the rock cannot pull
    # off bottom the bit stays above the deepest point cut so far (measured: >= 1.08 mm above;
    # the kernel re-contacts where the bit left the rock, which lies above the deepest point
    # when the law let the bit retreat, rop < 0, while still pressing on the rock)
    d = ds.bit_displacement.values
    deepest_cut = np.maximum.accumulate(np.where(c == 1, d, -np.inf))
    assert np.all(d[c == 0] < deepest_cut[c == 0])
    assert np.all(np.isfinite(ds.bit_speed.values)) and np.abs(ds.rop.values).max() < 0.1


def test_lift_off_stop_last_row_does_not_pull(bounce_and_stop):
    """Regression: the last stored row of a 'stop' run (the lift-off instant) held the pulling
    force f_bit > 0 of the step that detected the lift-off (weight on bit -5.6 N with
    in_contact = 1); the contact force there has just fallen to zero."""
    _, stop = bounce_and_stop
    assert stop.dataset.weight_on_bit.values[-1] >= 0.0
