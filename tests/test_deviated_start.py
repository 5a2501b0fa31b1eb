"""The thesis' start (``operation.initial_rotation = "turning"``: untwisted, every point at the
top speed) in a deviated well (docs/deviated-dynamics.md, "Initial state"): the friction along
the string stops it before the twist from the top reaches it, and it slips again once the top
has wound it up.  A status ``stuck`` in that transient says so; off bottom it is a status, not
an error."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import drillstring as dst
from drillstring.config import load_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.post.status import STUCK_AT_START, response_status

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
# the example starts "steady"; here the thesis' start
S_WELL = with_overrides(load_config(EXAMPLES / "s_shaped_well.toml"),
                        ['operation.initial_rotation="turning"'])


def test_the_turning_start_sticks_then_breaks_free_once_wound_up():
    model = AxialTorsionalString(S_WELL)              # 60 RPM, drilling
    response = model.simulate(t_end=7.0)
    t, speed = response.dataset["time"].values, response.dataset["bit_speed"].values
    # the string stops well before the torsional wave from the top reaches the bit (L/c)
    mesh = model.mesh
    wave = float(mesh.x[-1] / np.sqrt(mesh.shear_modulus / mesh.density))
    assert 0.9 < wave < 1.0
    assert np.abs(speed[(t > 0.5) & (t < 2.0)]).max() < 0.01 * 2 * np.pi
    status, reason = response_status(response, S_WELL, (1.0, 2.0))
    assert status == "stuck" and reason.endswith(STUCK_AT_START)
    # wound up (break-off twist / top speed: 4.3 s for the whole string at rest), it slips:
    # the bit turns again from about 3.5 s (15 % of the top speed at 5 s, 34 % at 7 s)
    assert response_status(response, S_WELL, (5.0, 7.0)) == ("ok", None)
    assert speed[t > 5.0].min() > 0.1 * 2 * np.pi
    # (started "steady" there is no such transient: test_along_string.py drills from 0 s)


def test_a_stuck_string_off_bottom_is_a_status_not_an_error():
    r = dst.simulate(with_overrides(S_WELL, ["operation.off_bottom=true"]), t_end=2.0)
    s = r.summary
    assert r.status == "stuck" and s["status_reason"].endswith(STUCK_AT_START)
    # the bit creeps (backwards) at the speeds of the law's regularisation: no stick-slip
    # factor nor frequency, with the reason
    assert s["stick_slip_factor"] is None and s["fundamental_frequency_hz"] is None
    assert "stick-slip factor undefined" in s["fundamental_frequency_reason"]
