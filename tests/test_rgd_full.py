"""The regenerative law (rgd) in the full 3D model: the bit node's hole-bottom history, the
depth of cut it gives against one computed from the recorded bit series, the command line and
the Monte Carlo run; and every stateless law runs in the full model too.

The runs use the small basis of tests/test_full_model.py (20 lateral + 2 torsional + 2 axial
modes): about a second each once the kernels are compiled.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from drillstring.config import BIT_LAWS, Config, with_overrides
from drillstring.dynamics.full import FullString
from drillstring.interactions.bit import rgd
from drillstring.interactions.bit.laws import law_parameters, with_history

STATELESS = tuple(n for n in BIT_LAWS if n != "rgd")
SMALL = ["simulation.modes.lateral=20", "simulation.modes.torsional=2",
         "simulation.modes.axial=2"]


def _full(*overrides: str) -> FullString:
    return FullString(with_overrides(Config(), [*SMALL, 'bitrock.law="rgd"', *overrides]))


def test_bit_node_history_at_constant_speeds_gives_the_delay_and_depth_of_cut():
    # the full model's accept (rgd.accept_bit with the bit node's rows of [Phi] and the
    # lifting at Omega): the bit node moved at constant (v, w) through reduced coordinates
    fs = _full()
    red = fs.reduced_model.reduced
    rows = fs.reduced_model.interface[:2]
    lift = np.linalg.pinv(rows)          # q with the bit's (u, theta_x) prescribed
    br = fs.config.bitrock
    blades = br.rgd.blades
    v, w, h = 3e-3, 7.5, 1e-3
    omega_top = red.top_speed
    p = with_history(law_parameters(br), br, 0.0, 5e-3, 12.0)
    q_dot = lift @ np.array([v, w - omega_top])
    n = round((2.5 * 2 * math.pi / (blades * w) + 0.01) / h)
    for k in range(1, n + 1):
        q = lift @ np.array([v * k * h, (w - omega_top) * k * h])
        rgd.accept_bit(p, rows[0], rows[1], omega_top, q, q_dot, h)
    d, tau, _ = rgd.depth_and_delay(p, p[rgd.U], p[rgd.THETA], p[rgd.TIME])
    # the angle integrates the bit speed omega_top + W_1 q' (trapezoidal; from 12 rad/s)
    assert p[rgd.THETA] == pytest.approx(w * n * h + 0.5 * h * (12.0 - w), rel=1e-12)
    assert tau == pytest.approx(2 * math.pi / (blades * w), rel=1e-9)
    assert d == pytest.approx(2 * math.pi * v / (blades * w), rel=1e-7)


@pytest.fixture(scope="module")
def run():
    fs = _full("simulation.output_interval=0.001")
    # 0.75 s: the bit slows down from the initial 50 RPM but still turns forwards
    return fs.config.bitrock, fs.simulate(t_end=0.75).dataset


def test_forces_follow_the_depth_of_cut_of_the_recorded_bit_path(run):
    # independent of the ring: the profile under the lagging blade is the recorded bit path
    # u(theta) (the bit turns forwards and cuts all along), before theta = 0 the steady
    # profile of the initial speeds; the forces are then those of the law at that depth
    br, ds = run
    g = br.rgd
    u, omega, rop = (ds[k].values for k in ("bit_displacement", "bit_speed", "rop"))
    theta = ds["bit_rotation"].values - ds["bit_rotation"].values[0]
    assert np.all(omega > 0)
    lag = theta - 2 * math.pi / g.blades
    surface = np.where(lag >= 0, np.interp(lag, theta, u),
                       u[0] + rop[0] * lag / omega[0])
    d = g.blades * (u - surface)
    assert d.min() > 0
    w_f = (g.contact_strength * g.radius * g.wear_flat_length
           * d / np.hypot(d, g.depth_regularization)
           * rop.clip(0) / np.hypot(rop, g.contact_regularization))
    wob = g.force_ratio * g.specific_energy * g.radius * d + w_f
    z = omega / np.hypot(omega, br.regularization)
    tob = (0.5 * g.specific_energy * g.radius**2 * d
           + 0.5 * g.friction * g.gamma * g.radius * w_f * z)
    # the run moves the bit far from steady drilling (the torque varies by more than 30 %)
    assert np.ptp(ds["torque_on_bit"].values[1:]) > 0.3 * tob.mean()
    # row 0 holds no bit force (the full model stores the state only at t = 0)
    np.testing.assert_allclose(ds["weight_on_bit"].values[1:], wob[1:], rtol=1e-9)
    np.testing.assert_allclose(ds["torque_on_bit"].values[1:], tob[1:], rtol=1e-9)


@pytest.mark.slow   # ~20 s, the figures mostly; the full model's CLI is in test_full_model.py
def test_simulate_full_with_rgd_from_the_command_line(tmp_path, capsys):
    from drillstring.cli import main
    small = [a for o in SMALL for a in ("--set", o)]
    assert main(["simulate", "--model", "full", "--bit-law", "rgd", "--t-end", "1", *small,
                 "--out", str(tmp_path), "--quiet"]) == 0, capsys.readouterr().err
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["model"] == "full" and s["mean_rop_m_s"] > 0 and s["n_steps"] == 1000


def test_monte_carlo_of_the_full_model_with_rgd(tmp_path):
    import drillstring
    cfg = with_overrides(Config(), [*SMALL, "simulation.t_end=1.0",
                                    "simulation.window=[0.5, 1.0]"])
    mc = drillstring.monte_carlo(cfg, model="full", samples=2, delta_bitrock=0.1,
                                 out=tmp_path / "s.zarr", workers=1, bit_law="rgd")
    assert mc.done == 2 and mc.config.bitrock.law == "rgd"


@pytest.mark.parametrize("law", STATELESS)
def test_every_stateless_law_drills_in_the_full_model(law):
    fs = FullString(with_overrides(Config(), [*SMALL, f'bitrock.law="{law}"',
                                              "simulation.output_interval=0.05"]))
    r = fs.simulate(t_end=1.0)
    ds = r.dataset
    assert r.status == "ok" and ds.attrs["step_halvings"] == 0
    assert ds["rop"][1:].min() > 0 and ds["torque_on_bit"][1:].min() > 0
