"""Integrity limits (Section 4.7.3, Appendices I and J): hand-computed cases."""

import itertools
import math

import numpy as np
import pytest

from drillstring.post.integrity import (
    count_oscillations,
    count_revolutions,
    damage_for_penetration,
    fatigue_damage,
    goodman_equivalent_stress,
    mean_rate_of_penetration,
    miner_damage,
    rainflow_cycles,
    stick_slip_factor,
    turning_points,
    von_mises_stress,
    von_mises_stress_from_displacements,
    wohler_cycles_to_failure,
)

# Drill pipe of Table 4.1 and the critical point of Section 4.8, y = z = r0 cos(pi/4).
DO, DI = 0.12, 0.095
R0 = DO / 2
YC = ZC = R0 * math.cos(math.pi / 4)
AREA = math.pi / 4 * (DO**2 - DI**2)          # 4.2215e-3 m^2
INERTIA = math.pi / 64 * (DO**4 - DI**4)      # 6.1806e-6 m^4
POLAR = 2 * INERTIA
E, G = 210e9, 210e9 / (2 * 1.29)
C, B, SU = 4.16e11, 3.0, 650e6                # Appendix J constants, Section 4.8 ultimate stress

# Closed-form cases below are exact up to round-off: rel 1e-12 leaves room for a few ulps.
EXACT = 1e-12


def test_section_constants_by_hand():
    # Guards the section formulas against a typo: pi (0.0144 - 0.009025) / 4 and
    # 2 pi (2.0736e-4 - 8.14506e-5) / 64, by calculator.
    assert AREA == pytest.approx(4.22152e-3, rel=1e-5)
    assert POLAR == pytest.approx(1.23611e-5, rel=1e-5)


def test_von_mises_pure_tension():
    n = 63e3
    got = von_mises_stress(n, 0.0, YC, ZC, DO, DI)
    assert got == pytest.approx(5.0 * n / AREA, rel=EXACT)
    assert von_mises_stress(n, 0.0, YC, ZC, DO, DI, stress_concentration=1.0) == pytest.approx(
        n / AREA, rel=EXACT)


def test_von_mises_pure_torsion_is_sqrt3_tau_at_outer_radius():
    torque = 4.1e3
    tau = torque * R0 / POLAR                 # 19.9 MPa
    assert von_mises_stress(0.0, torque, YC, ZC, DO, DI) == pytest.approx(
        5.0 * math.sqrt(3) * tau, rel=EXACT)
    # Shear grows linearly with the radius: half at r0/2 is outside the bore, not allowed.
    with pytest.raises(ValueError, match="outside the section"):
        von_mises_stress(0.0, torque, R0 / 2, 0.0, DO, DI)
    with pytest.raises(ValueError, match="outside the section"):
        von_mises_stress(0.0, torque, R0, R0, DO, DI)


def test_von_mises_combined_and_bending_signs():
    n, torque, m = 63e3, 4.1e3, 2e3
    tau = torque * R0 / POLAR
    # u_x = u - y theta_z + z theta_y: M_z lowers sigma_xx at y > 0, M_y raises it at z > 0.
    sxx_y = n / AREA - R0 * m / INERTIA
    sxx_z = n / AREA + R0 * m / INERTIA
    got_y = von_mises_stress(n, torque, R0, 0.0, DO, DI, bending_moment_z=m)
    got_z = von_mises_stress(n, torque, 0.0, R0, DO, DI, bending_moment_y=m)
    assert got_y == pytest.approx(5 * math.sqrt(sxx_y**2 + 3 * tau**2), rel=EXACT)
    assert got_z == pytest.approx(5 * math.sqrt(sxx_z**2 + 3 * tau**2), rel=EXACT)
    # Vectorised over a time history.
    hist = von_mises_stress(np.array([0.0, n]), np.array([torque, 0.0]), YC, ZC, DO, DI)
    assert hist == pytest.approx([5 * math.sqrt(3) * tau, 5 * n / AREA], rel=EXACT)


def test_von_mises_from_displacements_closed_forms():
    eps, kappa = 1e-3, 2e-3                   # u' (-) and theta_x' (rad/m)
    # Pure stretch: sigma_xx = E (eps + eps^2 / 2) (Green-Lagrange, I-2).
    assert von_mises_stress_from_displacements(YC, ZC, eps, 0.0, E, G) == pytest.approx(
        5 * E * (eps + eps**2 / 2), rel=EXACT)
    # Twist at a finite angle theta_x: tau = G r kappa exactly, sigma_xx = E r^2 kappa^2 / 2.
    sxx, tau = E * R0**2 * kappa**2 / 2, G * R0 * kappa
    got = von_mises_stress_from_displacements(YC, ZC, 0.0, kappa, E, G, theta_x=0.7)
    assert got == pytest.approx(5 * math.sqrt(sxx**2 + 3 * tau**2), rel=1e-10)
    # A rigid rotation about x stores no strain.
    assert von_mises_stress_from_displacements(YC, ZC, 0.0, 0.0, E, G, theta_x=1.3) == 0.0
    # Bending curvature theta_z' at y = r0: sigma_xx = E (-r0 k + (r0 k)^2 / 2).
    k = 1e-4
    got = von_mises_stress_from_displacements(R0, 0.0, 0.0, 0.0, E, G, dthetaz_dx=k)
    assert got == pytest.approx(5 * E * abs(-R0 * k + (R0 * k) ** 2 / 2), rel=EXACT)


def test_displacement_route_matches_force_route_for_small_strains():
    eps, kappa = 3e-4, 5e-4
    by_forces = von_mises_stress(E * AREA * eps, G * POLAR * kappa, YC, ZC, DO, DI)
    by_strains = von_mises_stress_from_displacements(YC, ZC, eps, kappa, E, G)
    # They differ by the quadratic Green-Lagrange terms, relative O(eps) = 3e-4.
    assert by_strains == pytest.approx(by_forces, rel=1e-3)
    assert by_strains != pytest.approx(by_forces, rel=1e-6)


def test_goodman_and_wohler_by_hand():
    # sigma_a = 100 MPa at sigma_m = 325 MPa = su/2: sigma_eq = 200 MPa; N = c / 200^3 = 52000.
    assert goodman_equivalent_stress(100e6, 325e6) == pytest.approx(200e6, rel=EXACT)
    assert wohler_cycles_to_failure(200e6) == pytest.approx(52000.0, rel=EXACT)
    assert goodman_equivalent_stress(100e6, 325e6, ultimate_stress=1300e6) == pytest.approx(
        100e6 / 0.75, rel=EXACT)
    # Mean at or above the ultimate stress: static failure, infinite equivalent stress.
    assert np.isinf(goodman_equivalent_stress(1e6, 650e6))
    assert goodman_equivalent_stress(0.0, 700e6) == 0.0
    with pytest.raises(ValueError, match="ultimate_stress"):
        goodman_equivalent_stress(1e6, 0.0, ultimate_stress=-1.0)
    with pytest.raises(ValueError, match="amplitudes"):
        goodman_equivalent_stress(-1e6, 0.0)


# Constant-amplitude history: sigma = 200 MPa - 50 MPa cos(2 pi 0.5 t) over (60, 100) s,
# exactly 20 cycles from valley to valley.
SA, SM, F = 50e6, 200e6, 0.5
T = np.linspace(0.0, 100.0, 100_001)
SIGMA = SM - SA * np.cos(2 * np.pi * F * T)
D_CYCLE = (SA / 1e6 / (1 - SM / SU)) ** B / C     # one cycle: (72.22 MPa)^3 / c = 9.06e-7


def test_rainflow_damage_of_sinusoid_is_twenty_goodman_cycles():
    # Valley-to-valley: 40 half cycles of range 2 sigma_a at mean sigma_m, no residue.
    d = fatigue_damage(T, SIGMA, 60.0, 100.0)
    assert d == pytest.approx(20 * D_CYCLE, rel=1e-9)   # sampled extrema exact to ~1e-12
    assert d == pytest.approx(1.8113e-5, rel=1e-4)      # the same number, by calculator


def test_oscillation_count_damage_of_sinusoid():
    # Up-crossings interpolated linearly: the same phase error in every period cancels.
    d = fatigue_damage(T, SIGMA, 60.0, 100.0, cycles="oscillations")
    assert d == pytest.approx(20 * D_CYCLE, rel=1e-6)


def test_revolution_count_damage_of_sinusoid():
    omega = 100 * 2 * np.pi / 60                        # 100 RPM: 66.67 revolutions in 40 s
    d = fatigue_damage(T, SIGMA, 60.0, 100.0, cycles="revolutions", rotation_speed=omega)
    assert d == pytest.approx(40 * 100 / 60 * D_CYCLE, rel=1e-9)
    with pytest.raises(ValueError, match="rotation_speed"):
        fatigue_damage(T, SIGMA, 60.0, 100.0, cycles="revolutions")
    with pytest.raises(ValueError, match="unknown cycles"):
        fatigue_damage(T, SIGMA, 60.0, 100.0, cycles="reversals")  # type: ignore[arg-type]


def test_rainflow_astm_e1049_example():
    # ASTM E1049-85, Fig. 6 / 5.4.4: ranges 3 (0.5), 4 (1.5), 6 (0.5), 8 (1.0), 9 (0.5).
    ranges, means, counts = rainflow_cycles([-2, 1, -3, 5, -1, 3, -4, 4, -2])
    got = sorted(zip(ranges, counts, means, strict=True))
    assert got == [(3, 0.5, -0.5), (4, 0.5, -1.0), (4, 1.0, 1.0), (6, 0.5, 1.0),
                   (8, 0.5, 0.0), (8, 0.5, 1.0), (9, 0.5, 0.5)]
    # Intermediate points and plateaus do not change the count.
    seq = [-2, 1, -3, 5, -1, 3, -4, 4, -2]
    dense = np.concatenate([np.linspace(a, b, 7)[:-1] for a, b in itertools.pairwise(seq)]
                           + [[seq[-1], seq[-1]]])
    assert sorted(zip(*rainflow_cycles(dense)[::2], strict=True)) == sorted(
        zip(ranges, counts, strict=True))
    assert turning_points([0, 1, 1, 2, 0, 0, -1, 3]).tolist() == [0, 2, -1, 3]


def test_miner_damage_of_astm_history_by_hand():
    # sigma = 100 MPa + 10 MPa x (ASTM sequence); each (range, mean, count) from the table.
    table = [(3, -0.5, 0.5), (4, -1.0, 0.5), (4, 1.0, 1.0), (6, 1.0, 0.5), (8, 0.0, 0.5),
             (8, 1.0, 0.5), (9, 0.5, 0.5)]
    hand = sum(n * (5 * r / (1 - (100 + 10 * m) / 650)) ** 3 / C for r, m, n in table)
    sigma = 100e6 + 10e6 * np.array([-2, 1, -3, 5, -1, 3, -4, 4, -2], dtype=float)
    assert fatigue_damage(np.arange(9.0), sigma, 0.0, 8.0) == pytest.approx(hand, rel=EXACT)
    # Counting as one block at (J-2)'s global amplitude and mean overestimates it here.
    r, m, n = rainflow_cycles(sigma)
    assert miner_damage(n, r / 2, m) == pytest.approx(hand, rel=EXACT)
    assert miner_damage(n.sum(), 45e6, 105e6) > hand


def test_count_oscillations_with_harmonics_and_ripple():
    t = np.linspace(0.0, 40.0, 40_001)
    phi = 2 * np.pi * 0.2 * t
    x = np.sin(phi) + 0.3 * np.sin(2 * phi + 0.4) + 0.05 * np.sin(2 * np.pi * 10 * t)
    # 8 periods of 0.2 Hz; the 10 Hz ripple (slope 3.1 /s > the sine's 1.3 /s near zero) would
    # add crossings without hysteresis.
    assert count_oscillations(t, x, 0.0, 40.0) == pytest.approx(8.0, rel=2e-3)
    assert count_oscillations(t, x, 0.0, 40.0, hysteresis=0.0) > 9.0
    # A fraction of a period: 8.5 cycles in 42.5 s from the mean period, not 8 or 9 crossings.
    t2 = np.linspace(0.0, 42.5, 42_501)
    x2 = np.sin(2 * np.pi * 0.2 * t2) + 0.3 * np.sin(4 * np.pi * 0.2 * t2 + 0.4)
    assert count_oscillations(t2, x2, 0.0, 42.5) == pytest.approx(8.5, rel=2e-3)
    assert count_oscillations(t, np.full_like(t, 3.0), 0.0, 40.0) == 0.0
    with pytest.raises(ValueError, match="hysteresis"):
        count_oscillations(t, x, 0.0, 40.0, hysteresis=1.5)


def test_count_revolutions_scalar_and_history():
    t = np.linspace(0.0, 40.0, 4001)
    omega = 10.0 + 3.0 * np.sin(2 * np.pi * 0.25 * t)   # whole periods: mean 10 rad/s
    assert count_revolutions(t, 10.0, 0.0, 40.0) == pytest.approx(400 / (2 * np.pi), rel=EXACT)
    assert count_revolutions(t, omega, 0.0, 40.0) == pytest.approx(400 / (2 * np.pi), rel=1e-6)


def test_damage_for_penetration_eq_4_54():
    rop = 10.0 / 3600                                   # 10 m/h: p_d = 0.1111 m in 40 s
    assert damage_for_penetration(1e-4, 2000.0, rop, 40.0) == pytest.approx(1.8, rel=EXACT)
    with pytest.raises(ValueError, match="advance"):
        damage_for_penetration(1e-4, 2000.0, 0.0, 40.0)
    with pytest.raises(ValueError, match="penetration"):
        damage_for_penetration(1e-4, -1.0, rop, 40.0)


def test_stick_slip_of_sinusoid_both_definitions():
    t = np.linspace(0.0, 100.0, 100_001)
    w = 10.0 + 4.0 * np.sin(2 * np.pi * 0.2 * t)        # (14 - 6)/(14 + 6) = 8/(2*10) = 0.4
    for definition in ("thesis", "field"):
        assert stick_slip_factor(t, w, 60.0, 100.0, definition=definition) == pytest.approx(
            0.4, rel=1e-9)


def test_stick_slip_definitions_differ_for_a_stick_phase():
    # Per 5 s period: stuck (0) for 2.5 s, then a linear rise to 20 rad/s and back.
    # Mean 5 rad/s; thesis (20 - 0)/(20 + 0) = 1; field 20 / (2 * 5) = 2 (above 1.20).
    t = np.linspace(0.0, 40.0, 40_001)
    w = np.interp(t % 5.0, [0.0, 2.5, 3.75, 5.0], [0.0, 0.0, 20.0, 0.0])
    assert stick_slip_factor(t, w, 0.0, 40.0, definition="thesis") == pytest.approx(1.0)
    # Breakpoints on the grid: the trapezoidal mean is exact up to round-off.
    assert stick_slip_factor(t, w, 0.0, 40.0) == pytest.approx(2.0, rel=1e-9)
    with pytest.raises(ValueError, match="unknown definition"):
        stick_slip_factor(t, w, 0.0, 40.0, definition="api")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="denominator"):
        stick_slip_factor(t, -w, 0.0, 40.0)


def test_mean_rop_with_interpolated_window_ends():
    t = np.linspace(0.0, 100.0, 100_001)
    # Linear in t: the trapezoidal rule with linearly interpolated ends is exact.
    assert mean_rate_of_penetration(t, 1e-5 * t, 60.0004, 99.9) == pytest.approx(
        1e-5 * (60.0004 + 99.9) / 2, rel=1e-10)
    rop = 2.8e-3 + 1e-3 * np.sin(2 * np.pi * 0.2 * t)   # whole periods: the mean is 2.8e-3
    assert mean_rate_of_penetration(t, rop, 60.0, 100.0) == pytest.approx(2.8e-3, rel=1e-9)


@pytest.mark.parametrize("window", [(60.0, 120.0), (-1.0, 10.0), (70.0, 60.0), (5.0, 5.0)])
def test_window_outside_signal_is_refused(window):
    t = np.linspace(0.0, 100.0, 1001)
    with pytest.raises(ValueError, match="window"):
        mean_rate_of_penetration(t, np.ones_like(t), *window)


def test_bad_signals_are_refused():
    t = np.linspace(0.0, 10.0, 11)
    with pytest.raises(ValueError, match="same length"):
        fatigue_damage(t, np.ones(5), 0.0, 10.0)
    with pytest.raises(ValueError, match="increasing"):
        stick_slip_factor(t[::-1], np.ones_like(t), 0.0, 10.0)
    with pytest.raises(ValueError, match=">= 0"):
        fatigue_damage(t, -np.ones_like(t), 0.0, 10.0)


def _reference_rainflow(signal):
    """ASTM E1049-85 5.4.4 written out independently of the `rainflow` package (the counting
    this module used before it): a stack of turning points and the three-point rule."""
    ranges, means, counts, stack = [], [], [], []
    for point in turning_points(signal):
        stack.append(float(point))
        while len(stack) >= 3:
            x_range, y_range = abs(stack[-1] - stack[-2]), abs(stack[-2] - stack[-3])
            if x_range < y_range:
                break
            ranges.append(y_range)
            means.append(0.5 * (stack[-2] + stack[-3]))
            if len(stack) == 3:  # Y contains the starting point: a half cycle
                counts.append(0.5)
                del stack[0]
            else:
                counts.append(1.0)
                del stack[-3:-1]
    s = np.asarray(stack)
    ranges.extend(np.abs(np.diff(s)))
    means.extend(0.5 * (s[1:] + s[:-1]))
    counts.extend([0.5] * (s.size - 1))
    return np.asarray(ranges, float), np.asarray(means, float), np.asarray(counts, float)


@pytest.mark.parametrize("kind", ["normal", "random_walk", "integers", "stress_like"])
def test_rainflow_package_counts_as_an_independent_implementation(kind):
    # Random sequences of every shape the counting meets: white noise, random walks (long
    # residues), small integers (plateaus and equal ranges, where X >= Y ties decide) and a
    # densely sampled stress-like record (monotone runs between turning points).
    import rainflow

    rng = np.random.default_rng(sum(map(ord, kind)))
    for _ in range(40):
        n = int(rng.integers(1, 400))
        if kind == "normal":
            x = rng.standard_normal(n)
        elif kind == "random_walk":
            x = np.cumsum(rng.standard_normal(n))
        elif kind == "integers":
            x = rng.integers(-3, 4, n).astype(float)
        else:
            t = np.linspace(0.0, 10.0, 20 * n)
            x = 2e8 + 5e7 * np.sin(2 * np.pi * rng.uniform(0.2, 2) * t) \
                + 1e7 * np.sin(2 * np.pi * rng.uniform(3, 9) * t + rng.uniform(0, 6))
        got, ref = rainflow_cycles(x), _reference_rainflow(x)
        for a, b in zip(got, ref, strict=True):   # same cycles, same order, bit for bit
            np.testing.assert_array_equal(a, b)
        # The package on the raw samples (its own reversal detection) finds the same cycles;
        # a constant signal is the one case where it adds a zero-range half cycle.
        raw = np.array([c[:3] for c in rainflow.extract_cycles(x.tolist())]).reshape(-1, 3)
        raw = raw[raw[:, 0] > 0] if np.ptp(x) == 0 else raw
        np.testing.assert_array_equal(raw, np.column_stack(got).reshape(-1, 3))
