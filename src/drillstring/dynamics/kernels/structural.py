"""The structural nonlinear force f_NL = f_se + f_ke of the full model (Eq. 3-46).

The strain-energy remainder f_se (3-26, :mod:`drillstring.dynamics.kernels.remainder`) and the
gyroscopic force f_ke (3-11, :mod:`drillstring.dynamics.kernels.nonlinear`) summed over all
DOFs (:func:`structural_force`) and projected on the reduced basis (:func:`nonlinear_force`), as
the step of :mod:`drillstring.dynamics.kernels.full` iterates on them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from drillstring.dynamics.kernels import blocks
from drillstring.dynamics.kernels.nonlinear import kinetic_force_kernel
from drillstring.dynamics.kernels.remainder import remainder_force_kernel

__all__ = ["nonlinear_force", "structural_force"]


@njit(cache=True)
def structural_force(u, u_dot, u_ddot, nl_data):
    """f_NL = f_se + f_ke (3-46) over all DOFs, N: the strain-energy remainder (3-26) and the
    gyroscopic force (3-11) of :mod:`drillstring.dynamics.kernels.remainder` and
    :mod:`drillstring.dynamics.kernels.nonlinear`.  ``nl_data`` = (RemainderData, nk, wlk,
    rho_ip)."""
    rd, nk, wlk, rho_ip = nl_data
    out = np.empty(u.size)
    kin = np.empty(u.size)
    remainder_force_kernel(u, rd, out)
    kinetic_force_kernel(u, u_dot, u_ddot, nk, wlk, rho_ip, kin)
    out += kin
    return out


@njit(cache=True)
def nonlinear_force(basis, lift_rows, omega_top, q, v, a, nl_data):
    """Reduced -Phi^T f_NL at (q, q', q'') with u = Phi q, u' = Phi q' + Omega r (the lifting
    spins every theta_x), u'' = Phi q''; ``basis`` is [Phi] as a blocks.BlockOperator."""
    u, ud, ua = np.empty(basis.n_rows), np.empty(basis.n_rows), np.empty(basis.n_rows)
    blocks.apply3(basis, q, v, a, u, ud, ua)      # one pass over [Phi] for u, u', u''
    ud[lift_rows] += omega_top
    out = np.empty(q.size)
    blocks.apply_transpose(basis, structural_force(u, ud, ua, nl_data), out, -1.0)
    return out
