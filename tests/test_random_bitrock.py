"""Random bit-rock law (4-12 to 4-15): identities, derivatives, behaviour at stick and lift-off."""

import numpy as np
import pytest

from drillstring.config import BitRock
from drillstring.interactions.bit.thesis import bit_force_torque, random_bit_force_torque

P = BitRock()
C = (P.a1, P.a2, P.a3, P.a4, P.a5, P.regularization)
SPEEDS = [(3e-3, 10.0), (1e-4, 0.5), (5e-3, 25.0), (2e-3, 1e-2), (1e-7, 3.0), (-1e-3, 5.0),
          (2e-3, -2.0)]


@pytest.mark.parametrize("x", SPEEDS)
def test_identity_germ_is_the_deterministic_law_exactly(x):
    assert random_bit_force_torque(*x, *C, 1.0, 0.0, 1.0) == bit_force_torque(*x, *C)


def test_random_law_is_minus_LT_G_L_xdot_in_the_admissible_region():
    # independent computation from (4-12), (4-14), (4-15) with explicit matrices
    rop, omega = 3e-3, 10.0
    f, t = bit_force_torque(rop, omega, *C)[:2]
    A = np.diag([-f / rop, -t / omega])
    L = np.sqrt(A)
    G = np.array([[1.05, -0.03], [-0.03, 0.97]])
    F = -(L.T @ G @ L) @ np.array([rop, omega])
    got = random_bit_force_torque(rop, omega, *C, G[0, 0], G[0, 1], G[1, 1])[:2]
    assert np.allclose(got, F, rtol=1e-12)
    # E{[A_b]} = [A_b] with E{G} = I: the mean law is the deterministic law (linear in G)


@pytest.mark.parametrize("x", [s for s in SPEEDS if s[1] > 0.05])
def test_random_law_derivatives_match_finite_differences(x):
    g = (1.1, 0.07, 0.9)
    rop, omega = x
    out = random_bit_force_torque(rop, omega, *C, *g)
    hu, hw = 1e-7 * max(abs(rop), 1e-6), 1e-7 * abs(omega)
    du = [(a - b) / (2 * hu) for a, b in zip(random_bit_force_torque(rop + hu, omega, *C, *g)[:2],
                                             random_bit_force_torque(rop - hu, omega, *C, *g)[:2],
                                             strict=True)]
    dw = [(a - b) / (2 * hw) for a, b in zip(random_bit_force_torque(rop, omega + hw, *C, *g)[:2],
                                             random_bit_force_torque(rop, omega - hw, *C, *g)[:2],
                                             strict=True)]
    # central differences, step 1e-7 relative: agreement to ~1e-5 of the derivative's scale
    for got, fd in ((out[2], du[0]), (out[3], dw[0]), (out[4], du[1]), (out[5], dw[1])):
        assert got == pytest.approx(fd, rel=1e-4, abs=1e-6 * (abs(fd) + abs(got)) + 1e-9)


def test_cross_term_is_bounded_at_stick_and_vanishes_when_the_law_stops_pushing():
    g = (1.0, 0.1, 1.0)
    # towards u_dot -> 0+ the thesis' cross term grows like u_dot^-1/2; ours fades to zero
    f_small = [random_bit_force_torque(u, 5.0, *C, *g)[0] - bit_force_torque(u, 5.0, *C)[0]
               for u in (1e-6, 1e-8, 1e-10)]
    assert np.all(np.isfinite(f_small))
    assert abs(f_small[2]) < abs(f_small[1]) < abs(f_small[0])
    assert abs(f_small[2]) < 1e-2 * abs(f_small[0])
    # at omega -> 0 (stick) the torque cross term stays finite
    t_stick = random_bit_force_torque(1e-6, 1e-9, *C, *g)[1]
    assert np.isfinite(t_stick)
    # where the deterministic force pulls (f > 0: the bit would lift off) only G11 f remains
    rop, omega = -5e-3, 10.0
    f, t = bit_force_torque(rop, omega, *C)[:2]
    assert f > 0
    F, T = random_bit_force_torque(rop, omega, *C, *g)[:2]
    assert F == pytest.approx(g[0] * f) and T == pytest.approx(g[2] * t)


@pytest.mark.parametrize("g12", [0.3, -0.3])
@pytest.mark.parametrize("x", SPEEDS)
def test_random_law_is_dissipative_wherever_the_deterministic_law_is(x, g12):
    # F . x_dot = -x^T L^T G L x <= 0 with G positive definite (4-15); the fading of A_11, A_22
    # below the floors keeps this: the cross term's power never exceeds the diagonal ones'
    g = (1.0, g12, 1.0)
    f, t = bit_force_torque(*x, *C)[:2]
    F, T = random_bit_force_torque(*x, *C, *g)[:2]
    det_power = f * x[0] + t * x[1]
    if f * x[0] <= 0 and t * x[1] <= 0:            # the deterministic law dissipates
        assert F * x[0] + T * x[1] <= 1e-9 * abs(det_power)
