"""The regenerative law (rgd): the stored hole-bottom profile, its delay and depth of cut, the
Jacobian of the step's end speeds, the blades leaving the rock."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring.config import BitRock, ConfigError, axial_torsional_config, with_overrides
from drillstring.interactions.bit import rgd
from drillstring.interactions.bit.laws import bit_law, force_torque, law_parameters, with_history


def _state(v0=4e-3, w0=10.0, blades=4, **rgd_over):
    br = BitRock.model_validate(BitRock().model_dump() | {
        "law": "rgd", "rgd": BitRock().rgd.model_dump() | {"blades": blades} | rgd_over})
    return br, with_history(law_parameters(br), br, 0.0, v0, w0)


def _drill(p, v, w, t_end, h=1e-3):
    """Accept steps of size h at constant speeds (v m/s, w rad/s) from the state of p."""
    for _ in range(round(t_end / h)):
        rgd.advance_history(p, p[rgd.U] + v * h, v, w, h)


@pytest.mark.parametrize("blades", [1, 4, 6])
def test_constant_speeds_give_the_delay_and_depth_of_steady_drilling(blades):
    # start on the profile of other speeds, then drill long enough at (v, w) for the profile
    # under the lagging blade to be cut at (v, w): delay 2 pi/(N w), depth 2 pi v/(N w)
    v, w = 3e-3, 7.5
    _, p = _state(v0=5e-3, w0=12.0, blades=blades)
    _drill(p, v, w, 2.5 * 2 * math.pi / (blades * w) + 0.01)
    d, tau, slope = rgd.depth_and_delay(p, p[rgd.U], p[rgd.THETA], p[rgd.TIME])
    # linear interpolation of a linear profile on bins: exact to round-off of the sums
    assert tau == pytest.approx(2 * math.pi / (blades * w), rel=1e-9)
    assert d == pytest.approx(2 * math.pi * v / (blades * w), rel=1e-7)
    assert slope == pytest.approx(v / w, rel=1e-6)


def test_initial_profile_is_steady_drilling_at_the_initial_speeds():
    _, p = _state(v0=4e-3, w0=10.0, blades=4)
    d, tau, _ = rgd.depth_and_delay(p, 0.0, 0.0, 0.0)
    assert d == pytest.approx(2 * math.pi * 4e-3 / (4 * 10.0), rel=1e-12)
    assert tau == pytest.approx(2 * math.pi / (4 * 10.0), rel=1e-12)


def test_steady_forces_are_detournay_with_the_total_depth_of_cut():
    br, p = _state(v0=4e-3, w0=10.0, blades=4, depth_regularization=1e-9,
                   contact_regularization=1e-9)
    p[rgd.H] = 0.0     # the law at the state itself
    f, t = bit_law(4e-3, 10.0, p)[:2]
    g = br.rgd
    d = 2 * math.pi * 4e-3 / 10.0
    w_f = g.contact_strength * g.radius * g.wear_flat_length
    z = 10.0 / math.sqrt(100.0 + br.regularization**2)
    assert -f == pytest.approx(g.force_ratio * g.specific_energy * g.radius * d + w_f, rel=1e-9)
    assert -t == pytest.approx(0.5 * g.specific_energy * g.radius**2 * d
                               + 0.5 * g.friction * g.gamma * g.radius * w_f * z, rel=1e-9)


def test_jacobian_of_the_step_end_speeds_matches_finite_differences():
    _, p = _state()
    _drill(p, 3.5e-3, 9.0, 0.2)
    p[rgd.H] = 1e-3
    for u, w in [(3.6e-3, 10.5), (1e-3, 2.0), (6e-3, 9.0)]:
        _, _, fu, fw, tu, tw = bit_law(u, w, p)
        hu, hw = 1e-9, 1e-6
        fp, tp = bit_law(u + hu, w, p)[:2]
        fm, tm = bit_law(u - hu, w, p)[:2]
        fwp, twp = bit_law(u, w + hw, p)[:2]
        fwm, twm = bit_law(u, w - hw, p)[:2]
        assert fu == pytest.approx((fp - fm) / (2 * hu), rel=1e-5)
        assert tu == pytest.approx((tp - tm) / (2 * hu), rel=1e-5)
        assert fw == pytest.approx((fwp - fwm) / (2 * hw), rel=1e-5, abs=1e-3)
        assert tw == pytest.approx((twp - twm) / (2 * hw), rel=1e-5, abs=1e-3)


def test_blades_above_the_profile_neither_cut_nor_rub():
    _, p = _state()
    p[rgd.H] = 1e-3
    # going up fast: the end position lies above the surface cut one blade earlier
    assert bit_law(-20.0, 10.0, p)[:2] == (0.0, 0.0)
    assert bit_law(4e-3, 10.0, p)[0] < 0.0      # drilling: the rock pushes the bit up


def test_bit_thrown_up_flies_and_lands_on_its_profile():
    import drillstring
    cfg = with_overrides(axial_torsional_config(),
                         ['bitrock.law="rgd"', "operation.initial_axial_speed=-0.05",
                          "simulation.output_interval=0.001"])
    r = drillstring.simulate(cfg, t_end=1.0)
    wob = r.dataset["weight_on_bit"].values
    flying = wob == 0.0
    assert flying.any() and wob[-1] > 0.0
    assert np.all(r.dataset["torque_on_bit"].values[flying] == 0.0)


def test_rgd_is_refused_where_it_has_no_state():
    with pytest.raises(ConfigError, match="rgd"):
        force_torque(4e-3, 10.0, _state()[0])
    from drillstring.identification.calibration import fitted_names
    with pytest.raises(ConfigError, match=r"^law = 'rgd': calibrate fits the stateless"):
        fitted_names("rgd", BitRock(), True)

