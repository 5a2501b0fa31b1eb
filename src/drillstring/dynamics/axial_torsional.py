"""The simplified axial-torsional drill string of Section 4.7.1 (Eqs. 4-35 to 4-47).

Two DOFs per node (u, theta_x), no fluid, no lateral motion.  Boundary conditions as for the
full model (Section 3.4): the top rotation is imposed (Dirichlet, carried by the lifting of
:mod:`drillstring.dynamics.reduced`), the top axial displacement is free (constant hook load about
the
prestressed state), the bit is free; the prestress (4-44) is solved with the top clamped.
"""

from __future__ import annotations

import copy
import dataclasses
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from drillstring.config import Config, ConfigError, axial_torsional_config
from drillstring.dynamics.along_string import integrate_along_string
from drillstring.dynamics.integrate import Response, integrate
from drillstring.dynamics.reduced import ReducedModel, reduce, select_modes
from drillstring.dynamics.top_drive import (
    TopDriveModel,
    has_controller,
    integrate_top_drive,
    top_element_stiffness,
    tuned_gains,
    with_top_drive,
)
from drillstring.fem import assembly
from drillstring.fem import axial_torsional_element as at
from drillstring.fem.deviated import WallContact, axial_gravity_load, wall_contact
from drillstring.fem.geometry import Mesh
from drillstring.fem.modes import Modes, solve_modes
from drillstring.fem.prestress import Prestress, solve_prestress
from drillstring.interactions.top.tuning import Gains

__all__ = ["AxialTorsionalString"]

NODE_DOFS = 2  # u, theta_x


class AxialTorsionalString:
    """Axial-torsional model of a configuration (default: Table 4.1)."""

    node_dofs = NODE_DOFS

    def __init__(self, config: Config | None = None):
        self.config = config if config is not None else axial_torsional_config()
        self.mesh = Mesh.from_config(self.config)
        if self.config.operation.initial_rotation != "turning" and not self.along_string:
            raise ConfigError("config: operation.initial_rotation: "
                              f"{self.config.operation.initial_rotation!r} applies to friction "
                              "along the string only (a deviated well or off_bottom = true)",
                              parameter="operation.initial_rotation")

    @property
    def n_dof(self) -> int:
        return NODE_DOFS * self.mesh.n_nodes

    def dof(self, node: int | np.ndarray, name: str):
        """Global index of 'u' or 'theta_x' at ``node``."""
        return NODE_DOFS * np.asarray(node) + {"u": 0, "theta_x": 1}[name]

    @property
    def bit_dofs(self) -> tuple[int, int]:
        last = self.mesh.n_nodes - 1
        return int(self.dof(last, "u")), int(self.dof(last, "theta_x"))

    @cached_property
    def mass_matrix(self) -> sp.csr_matrix:
        """[M], Eq. (4-38)."""
        return assembly.assemble_matrix(self.mesh, at.mass(self.mesh))

    @cached_property
    def stiffness_matrix(self) -> sp.csr_matrix:
        """[K], Eq. (4-42)."""
        return assembly.assemble_matrix(self.mesh, at.stiffness(self.mesh))

    # --- a deviated well or rotation off bottom: friction along the string -------------
    @property
    def deviated(self) -> bool:
        """The well is not vertical (``trajectory.survey``): gravity along the local tangent,
        the buoyed weight, and friction with the wall (docs/deviated-dynamics.md)."""
        return not self.config.trajectory.is_vertical

    @property
    def along_string(self) -> bool:
        """The step is the one with friction along the string (a deviated well, or off
        bottom): :mod:`drillstring.dynamics.along_string`."""
        return self.deviated or self.config.operation.off_bottom

    @property
    def bit_force(self) -> float:
        """The static reaction of the rock on the bit f_c, N (0 off bottom)."""
        op = self.config.operation
        return 0.0 if op.off_bottom else op.static_bit_force

    @cached_property
    def wall_contact(self) -> WallContact:
        """The nodes' normal forces, friction coefficients and contact radii from the soft
        string (:func:`drillstring.fem.deviated.wall_contact`)."""
        return wall_contact(self.mesh, self.config, self.bit_force)

    def static_load(self) -> np.ndarray:
        """f_g + f_c of (4-44), N; in a deviated well f_g is the buoyed weight along the
        local tangent (:func:`drillstring.fem.deviated.axial_gravity_load`)."""
        if self.deviated:
            f = np.zeros(self.n_dof)
            f[self.dof(np.arange(self.mesh.n_nodes), "u")] = axial_gravity_load(self.mesh,
                                                                               self.config)
        else:
            f = assembly.assemble_vector(self.mesh, at.gravity_load(self.mesh,
                                                                    self.config.gravity))
        f[self.bit_dofs[0]] -= self.bit_force
        return f

    @cached_property
    def _prestress(self) -> Prestress:
        return solve_prestress(self.mesh, self.stiffness_matrix, self.static_load(),
                               self.bit_force, node_dofs=NODE_DOFS)

    def prestress(self) -> Prestress:
        """u_S = [K]^-1 (f_g + f_c), Eq. (4-44), top clamped."""
        return self._prestress

    def total_stiffness(self, prestress: bool = True) -> sp.csr_matrix:
        """[K] + [K_g(u_S)] (4-43, 4-47)."""
        if not prestress:
            return self.stiffness_matrix
        kg = assembly.assemble_matrix(self.mesh, at.geometric_stiffness(
            self.mesh, self._prestress.axial_strain))
        return (self.stiffness_matrix + kg).tocsr()

    @property
    def free(self) -> np.ndarray:
        """All DOFs but the imposed top rotation."""
        return assembly.free_dofs(self.n_dof, np.array([self.dof(0, "theta_x")]))

    def families(self) -> dict[str, np.ndarray]:
        nodes = np.arange(self.mesh.n_nodes)
        empty = np.zeros(0, dtype=int)
        return {"axial": self.dof(nodes, "u"), "torsional": self.dof(nodes, "theta_x"),
                "lateral_y": empty, "lateral_z": empty}

    def modes(self, count: int | None = None, prestress: bool = True) -> Modes:
        """Normal modes of the linearised system about u_S (top rotation fixed)."""
        m = solve_modes(self.total_stiffness(prestress), self.mass_matrix, self.free,
                        self.families(), self.mesh.x, count,
                        label="axial-torsional, " + ("prestress" if prestress else "no prestress"))
        m.attrs["config"] = self.config.to_toml()
        return m

    def reduced(self) -> ReducedModel:
        """Reduced model (4-46, 4-47) with the basis of ``config.simulation.modes`` (cached)."""
        return self.reduced_model

    @cached_property
    def reduced_model(self) -> ReducedModel:
        # One BLAS thread: the modes and projections must not depend on the BLAS threading of
        # the process (a resumed run, a Dask worker), or results differ at round-off.
        with threadpool_limits(limits=1):
            return self._build_reduced()

    def _build_reduced(self) -> ReducedModel:
        cfg = self.config
        modes = self.modes()
        chosen = select_modes(modes, cfg.simulation.modes, lateral=False)
        if self.along_string and np.any(self.wall_contact.normal > 0.0):
            modes, chosen = self._with_static_correction(modes, chosen)
        lifting = np.zeros(self.n_dof)
        lifting[self.dof(np.arange(self.mesh.n_nodes), "theta_x")] = 1.0
        return reduce(self.mass_matrix, self.total_stiffness(), modes, chosen, lifting,
                      cfg.damping, *self.bit_dofs,
                      top_speed=2 * np.pi * cfg.operation.top_speed_hz,
                      static_bit_force=self.bit_force,
                      initial_axial_speed=(0.0 if cfg.operation.off_bottom
                                           else cfg.operation.initial_axial_speed),
                      axial_dofs=self.dof(np.arange(self.mesh.n_nodes), "u"))

    def simulate(self, t_end: float | None = None, progress: bool = False,
                 bitrock_germ: np.ndarray | None = None,
                 matrices: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> Response:
        """Integrate the reduced model (4-46) from rest about u_S over [0, t_end] (default
        ``simulation.t_end``): every point moving down at the initial axial speed and turning
        at the top speed (:func:`drillstring.dynamics.integrate.integrate`).

        ``bitrock_germ`` is the 2 x 2 germ [G_b] of the random bit-rock law (4-15) and
        ``matrices`` random reduced (M_r, C_r, K_r) (4-2) replacing the deterministic ones,
        as for :meth:`drillstring.dynamics.full.FullString.simulate` (the same interface).

        Raises
        ------
        IntegrationError
            when a step does not converge even after 12 halvings (names the time).
        """
        cfg, red = self.config, self.reduced()
        if matrices is not None:
            m, c, k = (np.ascontiguousarray(a, dtype=float) for a in matrices)
            red = dataclasses.replace(red, mass=m, damping=c, stiffness=k)
        if self.along_string:
            return self._integrate_along_string(red, t_end, progress, bitrock_germ)
        if self.has_top_drive:
            return integrate_top_drive(self._top_drive(red), cfg.simulation, cfg.bitrock,
                                       t_end=t_end, progress=progress,
                                       bitrock_germ=bitrock_germ)
        return integrate(red, cfg.simulation, cfg.bitrock, t_end=t_end, progress=progress,
                         bitrock_germ=bitrock_germ)

    def with_friction_factor(self, factor: float) -> AxialTorsionalString:
        """This model with its friction coefficients along the string times ``factor`` (the
        random factor of :func:`drillstring.stochastic.uncertainty.friction_factor`): a
        shallow copy sharing the reduced model (the static-correction column is the same
        once normalised)."""
        other = copy.copy(self)
        wall = self.wall_contact
        # the rotating case's tension does not depend on mu (all friction goes to torque):
        # the normal forces stay, the soft string's torque int mu_k N r ds scales with mu
        other.__dict__["wall_contact"] = dataclasses.replace(
            wall, mu_k=wall.mu_k * factor, mu_s=wall.mu_s * factor,
            surface_torque=wall.surface_torque * factor)
        return other

    def _integrate_along_string(self, red: ReducedModel, t_end, progress, bitrock_germ
                                ) -> Response:
        cfg, nodes = self.config, np.arange(self.mesh.n_nodes)
        gains, top_row = None, self.top_torque_row(red.basis)
        start = cfg.operation.initial_rotation
        velocity = red.initial_velocity.copy()
        # the generalised speed of the rigid rotation at the top speed: the speeds' scale
        turning = self.reduced_model.basis.T @ (self.mass_matrix @ self.reduced_model.lifting)
        scale = abs(red.top_speed) * float(np.abs(turning).max()) + float(
            np.abs(velocity).max())
        if self.has_top_drive:
            td = self._top_drive(red)
            red, gains, top_row = td.reduced, td.gains, td.top_torque_row
            velocity = red.initial_velocity.copy()
            if start == "rest":     # q_r' = -omega_sp: the whole string at rest
                velocity[-1] -= red.top_speed
        elif start == "rest":
            # the rigid rotation's part in span [Phi] (M-projection) stopped: the string at
            # rest but near the top, where the truncated basis cannot follow the imposed speed
            velocity -= red.top_speed * np.linalg.solve(red.mass, turning)
        return integrate_along_string(red, self.wall_contact, self.dof(nodes, "u"),
                                      self.dof(nodes, "theta_x"), top_row, cfg.simulation,
                                      cfg.bitrock, off_bottom=cfg.operation.off_bottom,
                                      gains=gains, t_end=t_end, progress=progress,
                                      bitrock_germ=bitrock_germ, initial_velocity=velocity,
                                      wound_up=start == "steady", speed_scale=scale)

    def _with_static_correction(self, modes: Modes, chosen: np.ndarray
                                ) -> tuple[Modes, np.ndarray]:
        """The chosen modes and one more column: the static twist under the sliding
        friction torques mu_k N_i r_i (top rotation fixed), M-orthonormalised against them.

        A few torsional modes represent the wound-up string poorly at the top (the elastic
        torque of the top element, the surface torque, came out 6 % above the soft string's
        rotating torque with 4 modes in examples/s_shaped_well.toml); with the correction the
        steady rotation is in the basis.  phi_j^T K psi = lambda_j phi_j^T M psi = 0, so the
        reduced matrices stay diagonal, psi's entry its Rayleigh quotient."""
        w, k, m = self.wall_contact, self.total_stiffness().tocsc(), self.mass_matrix
        nodes = np.arange(self.mesh.n_nodes)
        theta = self.dof(nodes[1:], "theta_x")
        load = (w.mu_k * w.normal * w.radius)[1:]
        psi = np.zeros(self.n_dof)
        psi[theta] = spla.spsolve(k[theta][:, theta], load)
        phi = modes.shapes[:, chosen]
        psi -= phi @ (phi.T @ (m @ psi))
        psi /= np.sqrt(psi @ (m @ psi))
        lam = float(psi @ (k @ psi))
        order = np.append(chosen, -1)
        aug = Modes(eigenvalues=np.append(modes.eigenvalues[chosen], lam),
                    shapes=np.column_stack([phi, psi]),
                    types=[*(modes.types[i] for i in chosen), "torsional"],
                    energy_share=np.vstack([modes.energy_share[chosen], [0.0, 1.0, 0.0]]),
                    pair=np.append(modes.pair[chosen], -1), x=modes.x,
                    label=modes.label + ", friction static correction")
        return aug, np.arange(order.size)

    def top_torque_row(self, basis: np.ndarray) -> np.ndarray:
        """b_top of the surface torque tau_top = b_top . q = k_0 (theta_0 - theta_1) on the
        coordinates of ``basis``, k_0 = G J / l_0 of the top element, N m."""
        k0 = top_element_stiffness(self.mesh)
        return k0 * (basis[self.dof(0, "theta_x")] - basis[self.dof(1, "theta_x")])

    # --- the top drive (issue 15; dynamics/top_drive.py) --------------------------------
    @property
    def has_top_drive(self) -> bool:
        """A speed controller turns the top (``top_drive.controller`` is not ``imposed``)."""
        return has_controller(self.config)

    @cached_property
    def top_drive_gains(self) -> Gains:
        """The controller's constants: zeta = J sqrt(G rho) of the top element and f_c =
        the first torsional frequency of the imposed-speed model (``top_drive`` settings
        replace the rules)."""
        first = float(self.reduced_model.modes.frequencies_of("torsional")[0])
        return tuned_gains(self.config, self.mesh, first)

    def _top_drive(self, red: ReducedModel) -> TopDriveModel:
        d = self.config.damping
        return with_top_drive(red, self.mass_matrix, self.total_stiffness(), d.alpha, d.beta,
                              d.model == "modal", int(self.dof(0, "theta_x")),
                              int(self.dof(1, "theta_x")), top_element_stiffness(self.mesh),
                              self.top_drive_gains)

    @property
    def response_basis(self) -> np.ndarray:
        """The basis of the response's coordinates q: [Phi], or [Phi r] with a top drive."""
        red = self.reduced_model
        return (np.column_stack([red.basis, red.lifting]) if self.has_top_drive
                else red.basis)

    def element_forces(self, du: np.ndarray, dtheta: np.ndarray, element: int
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Axial force (N) and torque (N m) in ``element`` from its elongation du (m) and
        twist dtheta (rad) about u_S: N_S + EA du / l_e and GJ dtheta / l_e (4-42)."""
        m = self.mesh
        le = m.length[element]
        axial = self._prestress.axial_force[element] + m.young_modulus * m.area[element] * du / le
        torque = m.shear_modulus * m.polar_inertia[element] * dtheta / le
        return axial, torque
