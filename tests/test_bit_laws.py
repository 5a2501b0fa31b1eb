"""The bit-rock law library (drillstring.interactions.bit): Jacobians, limits, steady states,
lift-off, Fig. 3.9."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring.config import (
    BIT_LAWS,
    BitRock,
    ConfigError,
    axial_torsional_config,
    with_overrides,
)
from drillstring.interactions.bit import detournay
from drillstring.interactions.bit.laws import (
    bit_law,
    figure_3_9_torques,
    force_torque,
    law_parameters,
)

OMEGA_100_RPM = 2 * math.pi * 100 / 60
STATELESS = tuple(n for n in BIT_LAWS if n != "rgd")   # rgd: tests/test_rgd.py


def _law(name: str, **over) -> BitRock:
    data = BitRock().model_dump() | {"law": name}
    for key, value in over.items():
        section, _, field = key.partition("__")
        if field:
            data[section] = data[section] | {field: value}
        else:
            data[section] = value
    return BitRock.model_validate(data)


# speeds where every law is smooth: drilling, slow, backwards, at rest, lifting
POINTS = [(3.6e-3, 10.5), (1e-3, 0.7), (2e-3, -1.5), (4e-3, 0.0), (-2e-3, 5.0), (5e-5, 3.0)]
GERM = np.array([[1.1, 0.05], [0.05, 0.9]])


@pytest.mark.parametrize("name", STATELESS)
@pytest.mark.parametrize("germ", [None, GERM])
def test_jacobian_matches_finite_differences(name, germ):
    extra = {"detournay__weakening": 2.0} if name == "detournay" else {}
    p = law_parameters(_law(name, **extra), germ)
    for u, w in POINTS:
        if w == 0.0 and name in ("thesis", "friction-3-33", "stribeck"):
            continue   # the axial law (3-31) is singular at omega = 0 (1/Z^2)
        if name == "thesis" and germ is not None and (u <= 0 or w <= 0):
            continue   # the random cross term fades below its floor: checked in its tests
        _, _, fu, fw, tu, tw = bit_law(u, w, p)
        hu, hw = 1e-7 * max(abs(u), 1e-4), 1e-6 * max(abs(w), 1.0)
        fp, tp = bit_law(u + hu, w, p)[:2]
        fm, tm = bit_law(u - hu, w, p)[:2]
        fwp, twp = bit_law(u, w + hw, p)[:2]
        fwm, twm = bit_law(u, w - hw, p)[:2]
        # central differences: truncation ~h^2, round-off ~1e-16 |f| / h, both < 1e-6 relative
        for exact, fd, scale in ((fu, (fp - fm) / (2 * hu), abs(fu) + 1e3),
                                 (fw, (fwp - fwm) / (2 * hw), abs(fw) + 1.0),
                                 (tu, (tp - tm) / (2 * hu), abs(tu) + 1e2),
                                 (tw, (twp - twm) / (2 * hw), abs(tw) + 1.0)):
            assert exact == pytest.approx(fd, rel=1e-5, abs=1e-5 * scale), (name, u, w)


def test_thesis_law_is_the_printed_3_31_bit_for_bit():
    from drillstring.interactions.bit.thesis import random_bit_force_torque
    br = BitRock()
    p = law_parameters(br, GERM)
    for u, w in POINTS[:3]:
        assert bit_law(u, w, p) == random_bit_force_torque(u, w, *p[:9])


def test_regularisation_tends_to_sign_as_e_goes_to_zero():
    # Z -> sign(omega): with e -> 0 each law tends to its unregularised, printed form
    for w in (2.0, -2.0):
        sgn = math.copysign(1.0, w)
        u = 3e-3
        br = _law("thesis", regularization=1e-6)
        t = force_torque(u, w, br)[1]
        assert t == pytest.approx(-br.a4 * u / w - br.a5 * sgn, rel=1e-9)
        st = _law("stribeck", regularization=1e-6, stribeck__viscous=10.0)
        s = st.stribeck
        expected = -(-force_torque(u, w, br)[0] * s.radius
                     * (s.kinetic_friction + (s.static_friction - s.kinetic_friction)
                        * math.exp(-abs(w) / s.stribeck_speed)) * sgn + 10.0 * w)
        assert force_torque(u, w, st)[1] == pytest.approx(expected, rel=1e-9)
        dt = _law("detournay", regularization=1e-6, detournay__contact_regularization=1e-9)
        d = dt.detournay
        doc = 2 * math.pi * u / w
        w_f = d.contact_strength * d.radius * d.wear_flat_length
        f, t = force_torque(u, w, dt)
        assert f == pytest.approx(-(d.force_ratio * d.specific_energy * d.radius * doc + w_f),
                                  rel=1e-9)
        assert t == pytest.approx(-(0.5 * d.specific_energy * d.radius**2 * doc
                                    + 0.5 * d.friction * d.gamma * d.radius * w_f * sgn),
                                  rel=1e-9)


def test_detournay_pure_cutting_steady_state():
    # a sharp bit (l = 0): W = zeta eps a d, T = 1/2 eps a^2 d, d = 2 pi v / omega per rev
    br = _law("detournay", regularization=1e-8, detournay__wear_flat_length=0.0)
    d = br.detournay
    v, w = 4e-3, OMEGA_100_RPM
    doc = 2 * math.pi * v / w
    assert detournay.depth_of_cut(v, w, 1e-8)[0] == pytest.approx(doc, rel=1e-14)
    f, t = force_torque(v, w, br)
    assert -f == pytest.approx(d.force_ratio * d.specific_energy * d.radius * doc, rel=1e-12)
    assert -t == pytest.approx(0.5 * d.specific_energy * d.radius**2 * doc, rel=1e-12)
    assert t / f == pytest.approx(d.radius / (2 * d.force_ratio), rel=1e-12)  # E = S/zeta


@pytest.mark.parametrize("name", STATELESS)
def test_default_laws_give_the_thesis_steady_point(name):
    # docs/bit-rock-laws.md: the defaults of detournay and stribeck are chosen so that at the
    # thesis' rate of penetration for 100 kN at 100 RPM the force is -100 kN and the torque
    # that of (3-31), -4592 N m; (3-33) keeps the thesis' mu_bit = 0.04 (Fig. 3.9): -4.4 kN m
    from drillstring.interactions.bit.thesis import rate_of_penetration
    rop = float(rate_of_penetration(-100e3, OMEGA_100_RPM, BitRock()))
    f, t = force_torque(rop, OMEGA_100_RPM, _law(name))
    assert f == pytest.approx(-100e3, rel=1e-3)
    assert t == pytest.approx(-4592.1, rel=0.05 if name == "friction-3-33" else 2e-3)


@pytest.mark.parametrize("name", STATELESS)
def test_law_pulls_when_the_bit_goes_up(name):
    # the driver lifts the bit off the rock when f_bit > 0 (unilateral contact)
    f, _ = force_torque(-5e-3, OMEGA_100_RPM, _law(name))
    assert f > 0.0


@pytest.mark.parametrize("name", STATELESS)
def test_bit_bounces_off_and_returns(name):
    # thrown upwards at 5 cm/s the bit leaves the rock for a few ms, flies with zero load and
    # lands again (stored every ms to see the flight)
    import drillstring
    cfg = with_overrides(axial_torsional_config(),
                         [f'bitrock.law="{name}"', "operation.initial_axial_speed=-0.05",
                          "simulation.output_interval=0.001"])
    r = drillstring.simulate(cfg, t_end=1.0, lift_off="bounce")
    ds = r.dataset
    contact = ds["in_contact"].values
    assert contact.min() == 0 and contact[-1] == 1
    off = contact == 0
    assert np.all(ds["weight_on_bit"].values[off] == 0.0)
    assert np.all(ds["torque_on_bit"].values[off] == 0.0)
    assert r.summary["bit_lift_off"]


def test_figure_3_9_torques_are_close_in_the_drilling_range():
    w = np.linspace(4.0, 20.0, 33)
    t31, t33 = figure_3_9_torques(w)
    g = np.tanh(w) + w / (1 + w**2)
    np.testing.assert_allclose(t33, 0.04 * -100e3 * g, rtol=1e-14)
    # Fig. 3.9: "close to each other" for -100 kN; here within 20 % from 4 to 20 rad/s
    np.testing.assert_array_less(np.abs(t31 / t33 - 1), 0.2)
    assert t31[-1] < 0 and t33[-1] < 0


def test_unknown_law_is_refused_in_one_line():
    with pytest.raises(ConfigError, match=r"^config: bitrock\.law: Input should be"):
        with_overrides(axial_torsional_config(), ['bitrock.law="coulomb"'])
    with pytest.raises(ConfigError, match=r"^config: bitrock\.detournay\.radius"):
        with_overrides(axial_torsional_config(), ["bitrock.detournay.radius=-1.0"])


def test_random_factors_of_the_other_laws_are_the_germ_diagonal():
    # the stochastic layer for laws other than thesis: F = G11 f, T = G22 t (G12 unused)
    for name in STATELESS[1:]:
        br = _law(name)
        det = bit_law(3e-3, 9.0, law_parameters(br))
        rnd = bit_law(3e-3, 9.0, law_parameters(br, GERM))
        assert rnd[0] == pytest.approx(GERM[0, 0] * det[0], rel=1e-15)
        assert rnd[1] == pytest.approx(GERM[1, 1] * det[1], rel=1e-15)


def test_germ_diagonal_is_gamma_with_mean_one_and_stated_dispersion():
    # docs/bit-rock-laws.md: G11, G22 of the 2x2 SE+ germ are independent Gamma variables,
    # mean 1, coefficient of variation delta sqrt(2/3)
    from drillstring.stochastic.random_matrices import se_plus
    delta = 0.3
    g = se_plus(2, delta, 40000, np.random.default_rng(0))
    for x in (g[:, 0, 0], g[:, 1, 1]):
        assert x.mean() == pytest.approx(1.0, abs=0.005)   # 4 standard errors of the mean
        assert x.std() / x.mean() == pytest.approx(delta * math.sqrt(2 / 3), rel=0.02)
    assert abs(np.corrcoef(g[:, 0, 0], g[:, 1, 1])[0, 1]) < 0.02


def test_monte_carlo_runs_with_another_law(tmp_path):
    import drillstring
    cfg = with_overrides(axial_torsional_config(), ["simulation.t_end=4.0",
                                                    "simulation.window=[2.0, 4.0]"])
    mc = drillstring.monte_carlo(cfg, samples=2, delta_bitrock=0.1, out=tmp_path / "s.zarr",
                                 workers=1, bit_law="stribeck")
    assert mc.done == 2 and mc.config.bitrock.law == "stribeck"


def test_figure_3_9_is_written(tmp_path):
    from drillstring.output.plots.bitlaws import plot_figure_3_9
    path = plot_figure_3_9(tmp_path / "fig_3_9.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_command_line_lists_every_law():
    from drillstring.cli import calibrate, common
    assert common.BIT_LAWS == BIT_LAWS
    assert calibrate.LAWS == STATELESS
