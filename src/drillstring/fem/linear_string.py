"""The drill-string model: global matrices, prestress and normal modes of a configuration.

>>> ds = DrillString.from_config(Config())
>>> ps = ds.prestress()
>>> modes = ds.modes(count=30)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from drillstring.config import Config, load_config
from drillstring.fem import assembly, fluid, timoshenko
from drillstring.fem.fluid import FluidTerms
from drillstring.fem.geometry import Mesh
from drillstring.fem.modes import Modes, solve_modes
from drillstring.fem.prestress import Prestress, solve_prestress
from drillstring.fem.trajectory import require_vertical

__all__ = ["DrillString", "FluidTerms", "Matrices"]


@dataclass(frozen=True)
class Matrices:
    """Global matrices over all DOFs (boundary conditions not yet applied).

    mass [M] (3-10), fluid_mass [M_f] (3-41), stiffness [K] (3-24) with the stabilizer springs
    (3-29), geometric [K_g(u_S)] (3-25), fluid_stiffness [K_f] (3-42), fluid_damping [C_f]
    (3-43); SI units (kg, N/m, N s/m).  ``free`` are the DOFs kept by Section 3.4.
    """

    mass: sp.csr_matrix
    fluid_mass: sp.csr_matrix
    stiffness: sp.csr_matrix
    geometric: sp.csr_matrix
    fluid_stiffness: sp.csr_matrix
    fluid_damping: sp.csr_matrix
    free: np.ndarray
    alpha: float
    beta: float

    @property
    def total_mass(self) -> sp.csr_matrix:
        """[M] + [M_f]."""
        return (self.mass + self.fluid_mass).tocsr()

    @property
    def total_stiffness(self) -> sp.csr_matrix:
        """[K] + [K_f] + [K_g(u_S)], the stiffness of (3-46) and (3-47)."""
        return (self.stiffness + self.fluid_stiffness + self.geometric).tocsr()

    @property
    def damping(self) -> sp.csr_matrix:
        """Proportional damping [C] = alpha ([M] + [M_f]) + beta ([K] + [K_f] + [K_g]) (3-46)."""
        return (self.alpha * self.total_mass + self.beta * self.total_stiffness).tocsr()


class DrillString:
    """A drill string built from a :class:`~drillstring.config.Config`."""

    def __init__(self, config: Config):
        require_vertical(config, "the modes and the full 3D dynamics")
        self.config = config
        self.mesh = Mesh.from_config(config)
        self.flow = fluid.flow(self.mesh, config)

    @classmethod
    def from_config(cls, config: Config | None = None) -> DrillString:
        return cls(config if config is not None else Config())

    @classmethod
    def from_toml(cls, path: str | Path) -> DrillString:
        return cls(load_config(path))

    @property
    def n_dof(self) -> int:
        return 6 * self.mesh.n_nodes

    # --- matrices ---------------------------------------------------------------------
    def _assemble(self, element_matrices: np.ndarray) -> sp.csr_matrix:
        return assembly.assemble_matrix(self.mesh, element_matrices)

    @cached_property
    def mass_matrix(self) -> sp.csr_matrix:
        """[M], Eq. (3-10)."""
        return self._assemble(timoshenko.mass(self.mesh))

    @cached_property
    def stiffness_matrix(self) -> sp.csr_matrix:
        """[K], Eq. (3-24), plus the stabilizer springs (3-29)."""
        return (self._assemble(timoshenko.stiffness(self.mesh))
                + assembly.stabilizer_stiffness(self.mesh, self.config.stabilizers)).tocsr()

    def static_load(self, terms: FluidTerms = FluidTerms()) -> np.ndarray:
        """f_g + f_c + f_f of (3-45), N: gravity (3-5), the rock reaction -f_c on the bit's
        axial DOF and the axial fluid force (3-44)."""
        f = assembly.assemble_vector(self.mesh, timoshenko.gravity_load(self.mesh,
                                                                        self.config.gravity))
        if terms.any:
            f = f + assembly.assemble_vector(self.mesh,
                                             fluid.axial_load(self.mesh, self.flow, terms))
        f[assembly.dof(self.mesh.n_nodes - 1, "u")] -= self.config.operation.static_bit_force
        return f

    def prestress(self, fluid_terms: FluidTerms | bool = True) -> Prestress:
        """Prestressed configuration u_S (3-45), top clamped."""
        terms = FluidTerms.of(fluid_terms)
        return solve_prestress(self.mesh, self.stiffness_matrix, self.static_load(terms),
                               self.config.operation.static_bit_force)

    def matrices(self, fluid_terms: FluidTerms | bool = True,
                 prestress: bool | Prestress = True) -> Matrices:
        """Global matrices of (3-46) for one variant of the model.

        Parameters
        ----------
        fluid_terms : which fluid terms to include (True: all, False: none)
        prestress : include [K_g(u_S)] (True computes u_S; a :class:`Prestress` is used as is)
        """
        terms = FluidTerms.of(fluid_terms)
        mesh, n = self.mesh, self.n_dof
        zero = sp.csr_matrix((n, n))
        if prestress is False:
            kg = zero
        else:
            ps = prestress if isinstance(prestress, Prestress) else self.prestress(terms)
            kg = self._assemble(timoshenko.geometric_stiffness(mesh, ps.axial_strain))
        mf = self._assemble(fluid.added_mass(mesh, self.flow, terms)) \
            if terms.any and terms.mass else zero
        kf = self._assemble(fluid.added_stiffness(mesh, self.flow, terms)) \
            if terms.any and terms.stiffness else zero
        cf = self._assemble(fluid.fluid_damping(mesh, self.flow, terms)) \
            if terms.any and terms.damping else zero
        free = assembly.free_dofs(n, assembly.dynamic_fixed_dofs(mesh))
        d = self.config.damping
        return Matrices(mass=self.mass_matrix, fluid_mass=mf, stiffness=self.stiffness_matrix,
                        geometric=kg, fluid_stiffness=kf, fluid_damping=cf, free=free,
                        alpha=d.alpha, beta=d.beta)

    # --- modes ------------------------------------------------------------------------
    def modes(self, count: int | None = None, fluid_terms: FluidTerms | bool = True,
              prestress: bool = True) -> Modes:
        """Lowest ``count`` normal modes (3-47) of the linearised system about u_S."""
        terms = FluidTerms.of(fluid_terms)
        mats = self.matrices(terms, prestress)
        label = describe_variant(terms, prestress)
        m = solve_modes(mats.total_stiffness, mats.total_mass, mats.free,
                        assembly.family_of_dofs(self.mesh.n_nodes), self.mesh.x, count,
                        label=label)
        m.attrs["config"] = self.config.to_toml()
        return m


def describe_variant(terms: FluidTerms, prestress: bool) -> str:
    parts = ["prestress" if prestress else "no prestress"]
    if not terms.any:
        parts.append("no fluid")
    else:
        flows = [n for n, on in (("inner", terms.inner), ("outer", terms.outer)) if on]
        mats = [n for n, on in (("mass", terms.mass), ("stiffness", terms.stiffness)) if on]
        parts.append(f"fluid ({'+'.join(flows)} flow; added {'+'.join(mats) or 'nothing'})")
    return ", ".join(parts)
