"""Initial prestressed configuration (Section 3.3, Eq. 3-45).

The string is lowered until the bit touches the rock: gravity, the axial fluid force and the
reaction f_c of the rock at the bit load it, and the top holds it.  With the top clamped,
u_S = [K]^-1 (f_g + f_c + f_f); elements above the neutral point are in tension, below in
compression.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from drillstring.fem.assembly import free_dofs
from drillstring.fem.geometry import Mesh

__all__ = ["Prestress", "solve_prestress"]


@dataclass(frozen=True)
class Prestress:
    """Static prestressed state.

    Attributes
    ----------
    displacement : u_S, global vector (n_dof,), m (only the axial DOFs are non-zero)
    axial_strain : (u_2 - u_1) / l_e per element, - (positive in tension)
    axial_force : E A (u_2 - u_1) / l_e per element, N (positive in tension)
    element_x : element mid-points, m (where the element force is exact)
    hook_load : force with which the top holds the string, N
    bit_force : static reaction of the rock on the bit f_c, N
    """

    displacement: np.ndarray
    axial_strain: np.ndarray
    axial_force: np.ndarray
    element_x: np.ndarray
    hook_load: float
    bit_force: float
    length: float

    @property
    def in_tension(self) -> np.ndarray:
        """True for the elements in tension (u_2 > u_1), Section 3.3."""
        return self.axial_strain > 0

    @property
    def neutral_point(self) -> float | None:
        """Depth where the axial force changes from tension to compression, m (None if the
        whole string is in tension or in compression)."""
        x = np.concatenate([[0.0], self.element_x, [self.length]])
        f = np.concatenate([[self.hook_load], self.axial_force, [-self.bit_force]])
        change = np.flatnonzero((f[:-1] > 0) & (f[1:] <= 0))
        if change.size == 0:
            return None
        i = change[0]
        return float(x[i] + (x[i + 1] - x[i]) * f[i] / (f[i] - f[i + 1]))


def solve_prestress(mesh: Mesh, stiffness: sp.spmatrix, load: np.ndarray, bit_force: float,
                    node_dofs: int = 6) -> Prestress:
    """Solve (3-45) / (4-44) with the top clamped.

    Parameters
    ----------
    stiffness : global elastic stiffness [K], N/m
    load : f_g + f_c + f_f, global vector, N
    bit_force : f_c, N (already contained in ``load``; kept for the force diagram)
    node_dofs : DOFs per node (6: Timoshenko, u first; 2: axial-torsional, u first)
    """
    n = stiffness.shape[0]
    free = free_dofs(n, np.arange(node_dofs))
    u = np.zeros(n)
    kff = sp.csc_matrix(stiffness)[free][:, free]
    u[free] = spla.spsolve(kff, load[free])
    axial = node_dofs * np.arange(mesh.n_nodes)
    strain = np.diff(u[axial]) / mesh.length
    force = mesh.young_modulus * mesh.area * strain
    hook = float(load[axial].sum())
    return Prestress(displacement=u, axial_strain=strain, axial_force=force,
                     element_x=mesh.mid_x, hook_load=hook, bit_force=float(bit_force),
                     length=float(mesh.x[-1]))
