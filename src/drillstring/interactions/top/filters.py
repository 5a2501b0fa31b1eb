"""Tustin (trapezoidal) discretisation of the Z-Torque filters and of the PI integral.

Discretised with the same trapezoidal rule as the average-acceleration Newmark step, each
filter output at the end of a step is affine in its input there, so the step's condensed
Newton system keeps an exact Jacobian (:mod:`drillstring.dynamics.kernels.topdrive`).

Low-pass, time constant t_lp:  y' = (x - y) / t_lp, with r = h / (2 t_lp)
    y1 = a y0 + b (x0 + x1),  a = (1 - r) / (1 + r),  b = r / (1 + r)
High-pass, time constant t_hp:  z' = y' - z / t_hp, with r = h / (2 t_hp)
    z1 = c z0 + d (y1 - y0),  c = (1 - r) / (1 + r),  d = 1 / (1 + r)
PI integral:  xi1 = xi0 + h/2 (e0 + e1).
"""

from __future__ import annotations

from numba import njit

__all__ = ["highpass_coefficients", "lowpass_coefficients"]


@njit(cache=True)
def lowpass_coefficients(h: float, t_lp: float):
    """(a, b) of the Tustin low-pass y1 = a y0 + b (x0 + x1) (module docstring)."""
    r = 0.5 * h / t_lp
    return (1.0 - r) / (1.0 + r), r / (1.0 + r)


@njit(cache=True)
def highpass_coefficients(h: float, t_hp: float):
    """(c, d) of the Tustin high-pass z1 = c z0 + d (y1 - y0) (module docstring)."""
    r = 0.5 * h / t_hp
    return (1.0 - r) / (1.0 + r), 1.0 / (1.0 + r)
