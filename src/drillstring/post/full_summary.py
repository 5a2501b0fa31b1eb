"""Summary measures of a full 3D response (Section 3.7.2): frequencies, ROP, lateral motion.

Works on the Dataset written by :meth:`drillstring.dynamics.full.FullString.simulate`.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from drillstring.post.measures import steady_rotation
from drillstring.post.spectra import dominant_frequency

__all__ = ["summarize_full"]

F_MAX_HZ = 3.0   # the band searched for spectral peaks (the thesis' figures stop at 2-5 Hz)


def _peak(t: np.ndarray, x: np.ndarray, window: tuple[float, float]) -> float | None:
    try:
        return dominant_frequency(t, x, *window, f_max=F_MAX_HZ)
    except ValueError:    # constant signal (e.g. no lateral motion) or peak at the band edge
        return None


def summarize_full(ds: xr.Dataset, window: tuple[float, float],
                   first_torsional_hz: float | None = None) -> dict:
    """Measures over the steady window [t0, t1] (s) of a full-model response.

    Returns a JSON-ready dict: mean rate of penetration (m/s, 3-53), the fundamental
    (self-excited) frequency of the rotation and axial speeds at every output position (Hz),
    the dominant frequency of v and theta_z (Hz), radial displacement extremes against the
    local clearance (m), wall-contact counts, bit-speed range (rad/s) and the field stick-slip
    index (omega_max - omega_min) / (2 omega_mean).
    """
    t = ds.time.values
    t0, t1 = window
    steady = (t >= t0) & (t <= t1)
    bit = ds.bit_speed.values[steady]
    # a steady rotation (e.g. under a top drive that removed the stick-slip) has no
    # fundamental: what oscillates is a decaying transient (post.measures.STEADY_AMPLITUDE)
    steady_reason = steady_rotation(t, ds.bit_speed.values, t0, t1)
    out: dict = {
        "window_s": [float(t0), float(t1)],
        "mean_rop_m_s": float(np.mean(ds.rop.values[steady])),
        "mean_weight_on_bit_n": float(np.mean(ds.weight_on_bit.values[steady])),
        "mean_torque_on_bit_n_m": float(np.mean(ds.torque_on_bit.values[steady])),
        "bit_speed_min_rad_s": float(bit.min()), "bit_speed_max_rad_s": float(bit.max()),
        "stick_slip_field_index": float((bit.max() - bit.min()) / (2.0 * bit.mean())),
        "fundamental_frequency_hz": None if steady_reason else _peak(t, ds.bit_speed.values,
                                                                     window),
        "fundamental_frequency_reason": steady_reason,
        "first_torsional_frequency_hz": first_torsional_hz,
        "steps_with_wall_contact": int(ds.attrs.get("steps_with_wall_contact", 0)),
        "max_nodes_on_wall": int(ds.nodes_on_wall.max()),
        "max_wall_force_n": float(ds.wall_force_max.max()),
        "positions": [],
    }
    for x in ds.position.values:
        p = ds.sel(position=x)
        r = p.radial.values
        out["positions"].append({
            "x_m": float(x), "clearance_m": float(p.clearance),
            "axial_speed_frequency_hz": _peak(t, p.axial_speed.values, window),
            "rotation_speed_frequency_hz": _peak(t, p.rotation_speed.values, window),
            "v_frequency_hz": _peak(t, p.v.values, window),
            "theta_z_frequency_hz": _peak(t, p.theta_z.values, window),
            "radial_max_m": float(r.max()), "radial_max_steady_m": float(r[steady].max()),
            "radial_rms_steady_m": float(np.sqrt(np.mean(r[steady] ** 2))),
            "wall_contact_fraction": float(np.mean(p.wall_contact.values[steady])),
        })
    return out
