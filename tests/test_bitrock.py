"""The bit-rock law of Section 3.1.5, Eqs. (3-30) to (3-32).

References: (3-30) written out by hand (u_dot = -a1 - a2 f + a3 omega), its algebraic inverse,
central finite differences of the kernel itself (for the partial derivatives that the Newton
scheme uses), and the closed properties of Z(omega) = omega / sqrt(omega^2 + e^2).
"""

import math

import numpy as np
import pytest

from drillstring.config import BitRock
from drillstring.interactions.bit.thesis import (
    bit_force,
    bit_force_torque,
    bit_torque,
    rate_of_penetration,
    regularization,
)
from drillstring.interactions.bit.thesis import regularization as z_kernel

P = BitRock()  # Appendix F constants
A1, A2, A3, A4, A5, E = P.a1, P.a2, P.a3, P.a4, P.a5, P.regularization

# Operating ranges: rop 0.1 - 20 mm/s, omega 0.5 - 30 rad/s (5 - 290 RPM); weight 0 - 300 kN.
ROP = np.array([1e-4, 1e-3, 3.5e-3, 8e-3, 2e-2])
OMEGA = np.array([0.5, 2.0, 5.0, 10.472, 30.0])


def law(rop, omega, e=E):
    return bit_force_torque(rop, omega, A1, A2, A3, A4, A5, e)


# ----------------------------------------------------------------------------- (3-30)

def test_unregularized_rop_is_exactly_linear_3_30():
    """With Z = 1, u_dot = -a1 - a2 f_bit + a3 omega_bit: the printed (3-30), affine in the
    weight on bit (-f_bit) and in the bit speed."""
    f = -np.linspace(0.0, 3e5, 13)[:, None]          # f_bit = -weight on bit, N
    w = np.linspace(-5.0, 30.0, 8)[None, :]
    u = rate_of_penetration(f, w, P, regularized=False)
    np.testing.assert_allclose(u, -A1 - A2 * f + A3 * w, rtol=0, atol=1e-17)
    # affine: every second difference vanishes in both directions (to round-off of 1e-2 m/s)
    assert np.abs(np.diff(u, 2, axis=0)).max() < 1e-17
    assert np.abs(np.diff(u, 2, axis=1)).max() < 1e-17
    # the slopes are the constants of Appendix F: d u/d(WOB) = a2, d u/d omega = a3
    np.testing.assert_allclose(np.diff(u, axis=0) / np.diff(-f, axis=0), A2, rtol=1e-9)
    np.testing.assert_allclose(np.diff(u, axis=1) / np.diff(w, axis=1), A3, rtol=1e-9)


def test_force_law_with_vanishing_regularization_inverts_3_30():
    """e -> 0 (Z = 1 for omega > 0): (3-31) is (3-30) solved for f_bit, and t_bit = -a4 DOC - a5
    with DOC = u_dot / omega."""
    tiny = BitRock(regularization=1e-9)
    r, w = np.meshgrid(ROP, OMEGA, indexing="ij")
    f = bit_force(r, w, tiny)
    np.testing.assert_allclose(f, (-r - A1 + A3 * w) / A2, rtol=1e-12)
    np.testing.assert_allclose(rate_of_penetration(f, w, tiny, regularized=False), r,
                               rtol=1e-10, atol=1e-16)
    np.testing.assert_allclose(bit_torque(r, w, tiny), -A4 * r / w - A5, rtol=1e-12)


def test_force_law_inverts_the_regularized_rop_law():
    """rate_of_penetration(bit_force(rop, omega), omega) == rop over a grid of rop, omega > 0."""
    r, w = np.meshgrid(ROP, OMEGA, indexing="ij")
    back = rate_of_penetration(bit_force(r, w, P), w, P)
    # the sum Z^2 (-a1 - a2 f) + a3 omega Z cancels terms of ~1e-2 m/s: round-off ~1e-18 m/s
    np.testing.assert_allclose(back, r, rtol=1e-11, atol=1e-17)


def test_operating_point_of_the_thesis():
    """At 100 RPM and rop such that the weight on bit is 100 kN the force law gives -100 kN;
    the torque is the a4 DOC + a5 of (3-30)."""
    w = 100 * 2 * np.pi / 60
    z = w / math.hypot(w, E)
    rop = z**2 * (-A1 + A2 * 100e3) + A3 * w * z
    f, t, *_ = law(rop, w)
    assert f == pytest.approx(-100e3, rel=1e-12)
    assert t == pytest.approx(-(A4 * rop * z**2 / w + A5 * z), rel=1e-12)


# --------------------------------------------------------------- partial derivatives

def _central(fun, x, h):
    """Fourth-order (Richardson-extrapolated) central difference."""
    d1 = (fun(x + h) - fun(x - h)) / (2 * h)
    d2 = (fun(x + h / 2) - fun(x - h / 2)) / h
    return (4 * d2 - d1) / 3


def _term_scales(rop, w):
    """Sum of the magnitudes of the terms of each derivative, so that a derivative that
    crosses zero (dt/domega changes sign at |omega| ~ e) is compared on the scale of its
    parts rather than on its own vanishing value."""
    w2e2 = w * w + E * E
    return (
        w2e2 / (w * w) / A2,
        (abs(2 * rop * E * E / w**3) + A3 * abs(w) / math.sqrt(w2e2)) / A2,
        A4 * abs(w) / w2e2,
        abs(rop * A4 * (E * E - w * w)) / w2e2**2 + A5 * E * E / w2e2**1.5,
    )


GRID = [(r, w) for r in (-2e-3, 1e-5, 3.5e-3, 1.5e-2)
        for w in (-25.0, -3.0, -0.4, -1e-3, 1e-4, 1e-2, 0.7, 2.0, 10.5, 40.0)]


@pytest.mark.parametrize(("rop", "omega"), GRID)
def test_partial_derivatives_match_finite_differences(rop, omega):
    """df/drop, df/domega, dt/drop, dt/domega of the kernel against central differences,
    relative 1e-6, for both signs of omega and |omega| down to 1e-4 rad/s (where the axial
    dashpot 1/(a2 Z^2) is ~4e8 times its value at speed)."""
    _, _, dfu, dfw, dtu, dtw = law(rop, omega)
    hu = 1e-4 * max(abs(rop), 1e-4)
    hw = 1e-4 * abs(omega)
    fd = (_central(lambda x: law(x, omega)[0], rop, hu),
          _central(lambda x: law(rop, x)[0], omega, hw),
          _central(lambda x: law(x, omega)[1], rop, hu),
          _central(lambda x: law(rop, x)[1], omega, hw))
    for name, an, num, scale in zip(("df/drop", "df/domega", "dt/drop", "dt/domega"),
                                    (dfu, dfw, dtu, dtw), fd, _term_scales(rop, omega),
                                    strict=True):
        assert abs(an - num) <= 1e-6 * max(abs(an), scale), (name, an, num)


# ------------------------------------------------------------------------- Z (3-32)

def test_regularization_is_odd_bounded_and_half_power_at_e():
    w = np.concatenate([np.geomspace(1e-8, 1e6, 141), [E]])
    z = regularization(w, E)
    np.testing.assert_array_equal(regularization(-w, E), -z)            # odd, exactly
    assert z_kernel(0.0, E) == 0.0
    assert np.all(np.abs(z) < 1.0)                                      # |Z| < 1
    assert np.all(np.diff(z[:-1]) > 0.0)                                # increasing
    assert z_kernel(E, E) == pytest.approx(1 / math.sqrt(2), rel=1e-15)
    for e in (0.1, 2.0, 7.0):
        assert z_kernel(e, e) == pytest.approx(2**-0.5, rel=1e-15)
    # Z -> 1 - e^2 / (2 omega^2) at speed; Z ~ omega / e near rest
    assert 1 - z_kernel(1e3, E) == pytest.approx(E**2 / 2e6, rel=1e-5)
    assert z_kernel(1e-6, E) == pytest.approx(1e-6 / E, rel=1e-12)
