"""The full 3D model's reduced form: basis, interface, probes and initial state (3-48 to 3-51).

What :class:`drillstring.dynamics.full.FullString` integrates, as plain arrays: the reduced
matrices on the normal modes of the prestressed system with fluid (C_f of 3-43 added to the
damping), the interface rows of [Phi] at the bit and the candidate contact nodes (the bit-rock
law 3-31, the wall contact 3-27, 3-28), the probes giving the fields at the output depths
(Appendix A), the initial lateral deflection (3.7.2) and the arrays of f_NL (3-11, 3-26).
With a top drive (``top_drive.controller`` not ``imposed``; docs/top-drive.md) the basis is
[Phi r] (:func:`drillstring.dynamics.top_drive.with_top_drive`) and the interface has the
motor's two rows (:mod:`drillstring.dynamics.kernels.interface`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from drillstring.config import Config, ConfigError
from drillstring.dynamics.kernels import blocks, nonlinear
from drillstring.dynamics.kernels.remainder import remainder_data
from drillstring.dynamics.reduced import ReducedModel, reduce, select_modes
from drillstring.dynamics.top_drive import (
    TopDriveModel,
    has_controller,
    top_element_stiffness,
    tuned_gains,
    with_top_drive,
)
from drillstring.fem import assembly
from drillstring.fem.fluid import FluidTerms
from drillstring.fem.linear_string import DrillString
from drillstring.fem.timoshenko import FIELDS, shape_functions

__all__ = ["FullReduced", "build_reduced"]


@dataclass(frozen=True)
class FullReduced:
    """Everything the full-model integrator needs, as plain arrays.

    reduced : the reduced matrices, basis and lifting (C_f included in the damping)
    interface : W^T (2 + 3 n_c, n), rows of [Phi] at the bit's u, theta_x, then (v, w, theta_x)
        of each candidate contact node (every node but the top and the bit, where v = w = 0)
    contact_nodes : node index of each candidate; clearance : R_ch - R_o there, m;
        outer_radius : R_o there, m (the larger of the two elements at a section change)
    lift_rows : the theta_x DOFs; initial_q : q(0) with the initial lateral deflection
    probe : field -> (n_positions, n) rows giving the field at the output positions
    nl_data : arrays of the compiled f_NL
    (:func:`drillstring.dynamics.kernels.structural.structural_force`)
    basis_blocks : [Phi] by DOF groups; lateral_blocks : the (v, w) rows of the interface,
        interleaved (:func:`drillstring.dynamics.kernels.blocks.block_operator`)
    top_drive : with a speed controller (``top_drive.controller``), the model on
        B = [Phi r] (:func:`drillstring.dynamics.top_drive.with_top_drive`); the interface,
        probes, initial q and blocks are then over B, and the interface has two more rows,
        e_r (the top drive's q_r) and b_top (tau_top = b_top . q).  ``reduced`` stays the
        string's model on [Phi] (the stochastic layer randomises its matrices)
    """

    reduced: ReducedModel
    interface: np.ndarray
    contact_nodes: np.ndarray
    clearance: np.ndarray
    outer_radius: np.ndarray
    lift_rows: np.ndarray
    initial_q: np.ndarray
    positions: np.ndarray
    position_clearance: np.ndarray
    probe: dict
    nl_data: tuple
    basis_blocks: blocks.BlockOperator
    lateral_blocks: blocks.BlockOperator
    top_drive: TopDriveModel | None = None

    @property
    def integrated(self) -> ReducedModel:
        """The reduced model the integrator runs: on [Phi], or on [Phi r] with a top drive."""
        return self.reduced if self.top_drive is None else self.top_drive.reduced


def build_reduced(config: Config, string: DrillString, fluid_terms: FluidTerms) -> FullReduced:
    """The :class:`FullReduced` of ``config`` on ``string`` with ``fluid_terms`` (Sections
    3.6, 3.7; the basis [Phi r] with a top drive)."""
    cfg, ds = config, string
    mesh = ds.mesh
    terms = fluid_terms
    ps = ds.prestress(terms)
    mats = ds.matrices(terms, ps)
    modes = ds.modes(fluid_terms=terms)
    chosen = select_modes(modes, cfg.simulation.modes, lateral=True)
    nodes = np.arange(mesh.n_nodes)
    lift_rows = assembly.dof(nodes, "theta_x")
    lifting = np.zeros(ds.n_dof)
    lifting[lift_rows] = 1.0
    omega = 2 * np.pi * cfg.operation.top_speed_hz
    bit = mesh.n_nodes - 1
    red = reduce(mats.total_mass, mats.total_stiffness, modes, chosen, lifting, cfg.damping,
                 int(assembly.dof(bit, "u")), int(assembly.dof(bit, "theta_x")),
                 top_speed=omega, static_bit_force=cfg.operation.static_bit_force,
                 initial_axial_speed=cfg.operation.initial_axial_speed,
                 axial_dofs=assembly.dof(nodes, "u"))
    phi = red.basis
    cf_r = None
    if terms.any and terms.damping:  # C_f of (3-43), which (3-46) omits (NOTES.md)
        cf = mats.fluid_damping
        cf_r = cf @ lifting
        red = dataclasses.replace(red, damping=red.damping + phi.T @ (cf @ phi),
                                  source=red.source - omega * (phi.T @ cf_r))
    top_drive = None
    ext = red
    if has_controller(cfg):     # the basis [Phi r] (docs/top-drive.md)
        d, k0 = cfg.damping, top_element_stiffness(mesh)
        # f_c: the first torsional frequency of the string's model (top rotation fixed)
        gains = tuned_gains(cfg, mesh, float(red.modes.frequencies_of("torsional")[0]))
        top_drive = with_top_drive(red, mats.total_mass, mats.total_stiffness, d.alpha,
                                   d.beta, d.model == "modal", int(assembly.dof(0, "theta_x")),
                                   int(assembly.dof(1, "theta_x")), k0, gains,
                                   rotation_damping=cf_r)
        ext = top_drive.reduced
        phi = ext.basis
    contact_nodes = nodes[1:-1]
    cols = [ext.bit_axial, ext.bit_rotation]
    for k in contact_nodes:
        cols += [phi[assembly.dof(k, "v")], phi[assembly.dof(k, "w")],
                 phi[assembly.dof(k, "theta_x")]]
    if top_drive is not None:     # the interface rows of the motor (kernels/interface.py)
        cols += [np.eye(ext.size)[-1], top_drive.top_torque_row]
    W = np.ascontiguousarray(np.vstack(cols))
    r_node = _node_outer_radius(mesh)
    hole = 0.5 * cfg.borehole_diameter
    positions = np.asarray(cfg.full_model.positions, dtype=float)
    probe = _probes(mesh, phi, positions)
    pos_radius = np.array([0.5 * mesh.outer_diameter[mesh.locate(x)[0]] for x in positions])
    q0 = np.zeros(ext.size)
    amp = cfg.full_model.initial_deflection
    if amp > 0:
        lateral = [i for i, t in enumerate(red.modes.types) if t == "lateral"]
        if not lateral:
            raise ConfigError("config: full_model.initial_deflection: > 0 needs lateral "
                              "modes in simulation.modes")
        rank = cfg.full_model.initial_deflection_mode
        pairs = [i for i in lateral if red.modes.pair[i] < 0 or i == lateral[0]
                 or red.modes.pair[i - 1] != red.modes.pair[i]]   # x-y member of a pair
        if rank > len(pairs):
            raise ConfigError(f"config: full_model.initial_deflection_mode: {rank} asked, "
                              f"the basis has {len(pairs)} lateral pairs")
        k = pairs[rank - 1]
        v, w = phi[assembly.dof(nodes, "v"), k], phi[assembly.dof(nodes, "w"), k]
        r = np.hypot(v, w)
        big = int(np.argmax(r))   # deflected towards +y where it is largest, whatever the
        q0[k] = np.copysign(amp / r[big], v[big])   # eigensolver's sign (same on any mesh)
    nl = nonlinear.nonlinear_data(mesh)
    state = nonlinear.prestressed(nl, ps.displacement)
    nl_data = (remainder_data(nl.b_dofs, nl.b_vals, nl.wl, nl.section, *state), nl.nk,
               nl.wlk, nl.rho_ip)
    # the modes move one DOF group each (blocks module): u = Phi q over the groups
    basis_blocks = blocks.block_operator(phi, np.arange(ds.n_dof) % assembly.NODE_DOFS)
    lateral_rows = np.ravel([[2 + 3 * k, 3 + 3 * k] for k in range(contact_nodes.size)])
    lateral_blocks = blocks.block_operator(W[lateral_rows], np.arange(lateral_rows.size) % 2,
                                           scale=np.abs(phi).max(axis=0))
    return FullReduced(reduced=red, interface=W, contact_nodes=contact_nodes,
                       clearance=hole - r_node[contact_nodes],
                       outer_radius=r_node[contact_nodes], lift_rows=lift_rows,
                       initial_q=q0, positions=positions,
                       position_clearance=hole - pos_radius, probe=probe, nl_data=nl_data,
                       basis_blocks=basis_blocks, lateral_blocks=lateral_blocks,
                       top_drive=top_drive)


def _node_outer_radius(mesh) -> np.ndarray:
    """R_o at each node: the larger of the adjacent elements' outer radii (the surface that
    touches the wall at a section change)."""
    r = 0.5 * mesh.outer_diameter
    return np.maximum(np.concatenate([r[:1], r]), np.concatenate([r, r[-1:]]))


def _probes(mesh, phi: np.ndarray, positions: np.ndarray) -> dict:
    """Rows (n_positions, n) that give u, v, w, theta_x, theta_y, theta_z at each depth from
    q, through the element's shape functions (Appendix A)."""
    rows = {f: np.zeros((positions.size, phi.shape[1])) for f in FIELDS}
    for i, x in enumerate(positions):
        e, xi = mesh.locate(float(x))
        N, _ = shape_functions(np.array([xi]), mesh.length[e:e + 1],
                               mesh.shear_parameter[e:e + 1])
        block = phi[6 * e:6 * e + 12]
        for f in FIELDS:
            rows[f][i] = getattr(N, f)[0, 0] @ block
    return rows
