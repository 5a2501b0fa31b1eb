"""Reduced-order model (Section 3.6, Eqs. 3-48 to 3-51; 4-46, 4-47) with the imposed top
rotation carried by a lifting mode (Section 3.4).

The displacement about the prestressed state on the free DOFs is written

    u(t) = Omega t r + [Phi] q(t)

where r is the rigid rotation of the whole string (theta_x = 1 at every node, including the
top DOF where the rotation Omega t is imposed) and [Phi] holds normal modes of the system with
the top rotation fixed.  Since [K] r = 0 and r'' = 0, the Dirichlet condition enters the reduced
equations only through damping: g_r = -Omega [Phi]^T [C] r.  With [C] = alpha [M] + beta [K] that
is the "additional external dissipation" of the rigid rotation the thesis assumes (3-46).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from drillstring.config import ConfigError, Damping, ReducedBasis
from drillstring.fem.modes import Modes

__all__ = ["ReducedModel", "reduce", "select_modes"]


@dataclass(frozen=True)
class ReducedModel:
    """Reduced matrices and the data the integrator needs.

    mass, damping, stiffness : [M_r], [C_r], [K_r] (n, n) (3-50), SI units of generalised
        coordinates (modes are mass-normalised)
    basis : [Phi] over all DOFs (n_dof, n); lifting : r (n_dof,)
    source : g_r for the imposed top speed (n,), N (generalised)
    bit_axial, bit_rotation : rows of [Phi] at the bit's u and theta_x DOFs (n,)
    top_speed : Omega, rad/s; static_bit_force : f_c, N
    initial_velocity : q'(0) (n,) for every point moving down at the initial axial speed
    modes : the selected modes (frequencies and types of the columns of [Phi])
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    basis: np.ndarray
    lifting: np.ndarray
    source: np.ndarray
    bit_axial: np.ndarray
    bit_rotation: np.ndarray
    top_speed: float
    static_bit_force: float
    initial_velocity: np.ndarray
    modes: Modes

    @property
    def size(self) -> int:
        return self.mass.shape[0]


def select_modes(modes: Modes, basis: ReducedBasis, lateral: bool = True) -> np.ndarray:
    """Indices of the rigid-body modes plus the first ``basis.axial`` axial, ``basis.torsional``
    torsional (and ``basis.lateral`` lateral) modes, in ascending frequency; or, when
    ``basis.max_frequency_hz`` > 0, every mode of these types up to that frequency."""
    chosen = list(modes.of_type("rigid"))
    if basis.max_frequency_hz > 0:
        kinds = {"axial", "torsional"} | ({"lateral"} if lateral else set())
        f = modes.frequency_hz
        chosen += [i for i, t in enumerate(modes.types)
                   if t in kinds and f[i] <= basis.max_frequency_hz]
        return np.sort(np.array(chosen, dtype=int))
    wanted = {"axial": basis.axial, "torsional": basis.torsional,
              "lateral": basis.lateral if lateral else 0}
    for kind, n in wanted.items():
        idx = modes.of_type(kind)
        if idx.size < n:
            raise ConfigError(f"simulation.modes.{kind}: {n} modes asked, only {idx.size} "
                              f"available (refine the mesh or compute more modes)")
        chosen.extend(idx[:n])
    return np.sort(np.array(chosen, dtype=int))


def reduce(mass: sp.spmatrix, stiffness: sp.spmatrix, modes: Modes, chosen: np.ndarray,
           lifting: np.ndarray, damping: Damping, bit_axial_dof: int, bit_rotation_dof: int,
           top_speed: float, static_bit_force: float, initial_axial_speed: float,
           axial_dofs: np.ndarray) -> ReducedModel:
    """Project the linearised system on the chosen modes (3-48 to 3-51).

    Parameters
    ----------
    mass, stiffness : global [M] (+[M_f]) and [K] + [K_g] (+[K_f]) over all DOFs
    lifting : r, the rigid rotation (1 on every theta_x DOF)
    damping : alpha, beta ([C] = alpha M + beta K) or modal ratios (3-51)
    axial_dofs : the u DOFs (for the initial axial speed)
    """
    M, K = sp.csr_matrix(mass), sp.csr_matrix(stiffness)
    phi = modes.shapes[:, chosen]
    mr = phi.T @ (M @ phi)
    kr = phi.T @ (K @ phi)
    if np.abs(K @ lifting).max() > 1e-9 * np.abs(K).max():
        raise ValueError("the lifting is not a rigid rotation of this model")
    if damping.model == "rayleigh":
        cr = damping.alpha * mr + damping.beta * kr
        source = -top_speed * (phi.T @ (damping.alpha * (M @ lifting)
                                        + damping.beta * (K @ lifting)))
    else:
        omega = np.sqrt(np.clip(modes.eigenvalues[chosen], 0.0, None))
        cr = np.diag(2.0 * damping.modal_ratio * omega)
        source = np.zeros(chosen.size)  # modal damping acts on the modes only
    v_init = np.zeros(M.shape[0])
    v_init[axial_dofs] = initial_axial_speed
    # q'(0) = Phi^T M v (modes are M-orthonormal): the uniform axial speed of Section 3.4
    q_dot0 = np.linalg.solve(mr, phi.T @ (M @ v_init))
    return ReducedModel(mass=mr, damping=cr, stiffness=0.5 * (kr + kr.T), basis=phi,
                        lifting=lifting, source=source, bit_axial=phi[bit_axial_dof].copy(),
                        bit_rotation=phi[bit_rotation_dof].copy(), top_speed=float(top_speed),
                        static_bit_force=float(static_bit_force), initial_velocity=q_dot0,
                        modes=Modes(eigenvalues=modes.eigenvalues[chosen], shapes=phi,
                                    types=[modes.types[i] for i in chosen],
                                    energy_share=modes.energy_share[chosen],
                                    pair=modes.pair[chosen], x=modes.x, label=modes.label))
