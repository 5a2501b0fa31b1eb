"""The full 3D nonlinear drill string (Sections 3.1-3.7, Eq. 3-46) and its time response.

Reduced model (3-48 to 3-51) on the normal modes of the prestressed system with fluid (by
default 158 lateral + 4 torsional + 3 axial + the axial rigid-body mode; the imposed top
rotation is the lifting of :mod:`drillstring.dynamics.reduced`), integrated by
:func:`drillstring.dynamics.kernels.full.advance` (the step of
:mod:`drillstring.dynamics.kernels.full` in the driver of
:mod:`drillstring.dynamics.kernels.driver`) with the bit-rock law (3-31), impacts and rubbing
against the borehole (3-27, 3-28) and the geometric and gyroscopic forces f_se, f_ke
(3-11, 3-26; :mod:`drillstring.dynamics.kernels.nonlinear`).

With a top drive (``top_drive.controller`` not ``imposed``; issue 15, docs/top-drive.md) the
basis is [Phi r], the rigid rotation r of the string about its axis added to the modes with
the top rotation fixed (:func:`drillstring.dynamics.top_drive.with_top_drive`), and the
motor torque of the speed controller is one more interface force of the step
(:mod:`drillstring.dynamics.kernels.interface`).

>>> fs = FullString(Config())
>>> resp = fs.simulate(t_end=20.0)
>>> resp.dataset.radial.sel(position=700.0)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from drillstring.config import Config, ConfigError
from drillstring.dynamics.integrate import (
    Response,
    diverged,
    finished,
    output_times,
    progress_bar,
    run_chunks,
    step_chunks,
    stepping_of,
)
from drillstring.dynamics.kernels import blocks, driver, nonlinear, topdrive
from drillstring.dynamics.kernels import full as kernel
from drillstring.dynamics.kernels.remainder import remainder_data
from drillstring.dynamics.reduced import ReducedModel, reduce, select_modes
from drillstring.dynamics.top_drive import (
    TopDriveModel,
    add_top_drive_outputs,
    with_string_matrices,
    with_top_drive,
)
from drillstring.fem import assembly
from drillstring.fem.fluid import FluidTerms
from drillstring.fem.linear_string import DrillString
from drillstring.fem.timoshenko import shape_functions
from drillstring.interactions.bit.laws import law_parameters, with_history
from drillstring.interactions.top.tuning import Gains, controller_gains, torsional_impedance

__all__ = ["FullReduced", "FullString"]

FIELDS = ("u", "v", "w", "theta_x", "theta_y", "theta_z")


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
    (:func:`drillstring.dynamics.kernels.full.structural_force`)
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


class FullString:
    """Full 3D model of a configuration (default: the thesis case, Appendix F)."""

    def __init__(self, config: Config | None = None):
        self.config = config if config is not None else Config()
        length = self.config.length
        positions = self.config.full_model.positions
        for i, x in enumerate(positions):
            # checked here, not in Config: the positions matter for this model only, and the
            # thesis' defaults must not forbid a shorter string in the other analyses
            if x > length:
                raise ConfigError(f"config: full_model.positions.{i}: {x} m lies outside the "
                                  f"string (length {length} m)",
                                  parameter=f"full_model.positions.{i}")
            if x in positions[:i]:      # the response is indexed by depth
                raise ConfigError(f"config: full_model.positions.{i}: {x} m is given twice",
                                  parameter=f"full_model.positions.{i}")
        self.string = DrillString(self.config)
        self.mesh = self.string.mesh

    @property
    def fluid_terms(self) -> FluidTerms:
        return FluidTerms() if self.config.full_model.fluid else FluidTerms.none()

    @cached_property
    def reduced_model(self) -> FullReduced:
        # One BLAS thread: the modes must not depend on the process' BLAS threading.
        with threadpool_limits(limits=1):
            return self._build()

    def _build(self) -> FullReduced:
        cfg, mesh, ds = self.config, self.mesh, self.string
        terms = self.fluid_terms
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
        if self.has_top_drive:    # the basis [Phi r] (docs/top-drive.md, the full model)
            d, k0 = cfg.damping, mesh.shear_modulus * float(mesh.polar_inertia[0]) / float(
                mesh.length[0])
            top_drive = with_top_drive(red, mats.total_mass, mats.total_stiffness, d.alpha,
                                       d.beta, d.model == "modal", int(assembly.dof(0, "theta_x")),
                                       int(assembly.dof(1, "theta_x")), k0,
                                       self._gains(red), rotation_damping=cf_r)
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

    # --- the top drive (issue 15; docs/top-drive.md) --------------------------------------
    @property
    def has_top_drive(self) -> bool:
        """A speed controller turns the top (``top_drive.controller`` is not ``imposed``)."""
        return self.config.top_drive.controller != "imposed"

    def _gains(self, red: ReducedModel) -> Gains:
        """The controller's constants: zeta = J sqrt(G rho) of the top element, f_c = the
        first torsional frequency of ``red`` (the string's model, top rotation fixed)."""
        m = self.mesh
        zeta = torsional_impedance(float(m.polar_inertia[0]), m.shear_modulus, m.density)
        return controller_gains(self.config.top_drive, zeta,
                                float(red.modes.frequencies_of("torsional")[0]))

    @property
    def top_drive_gains(self) -> Gains | None:
        """The controller's constants (None for the imposed top speed)."""
        td = self.reduced_model.top_drive
        return None if td is None else td.gains

    @property
    def response_basis(self) -> np.ndarray:
        """The basis of the response's coordinates q: [Phi], or [Phi r] with a top drive."""
        return self.reduced_model.integrated.basis

    @staticmethod
    def dof(node: int | np.ndarray, name: str):
        """Global index of DOF ``name`` at ``node`` (:func:`drillstring.fem.assembly.dof`)."""
        return assembly.dof(node, name)

    # --- time response ------------------------------------------------------------------
    def simulate(self, t_end: float | None = None, progress: bool = False,
                 bitrock_germ: np.ndarray | None = None,
                 matrices: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> Response:
        """Integrate (3-49) from the initial conditions of 3.7.2 over [0, t_end] (default
        ``simulation.t_end``): every point moving down at the initial axial speed and turning
        at the top speed, the string deflected laterally (``full_model.initial_deflection``).

        ``bitrock_germ`` is the 2 x 2 germ [G_b] of the random bit-rock law (4-15) and
        ``matrices`` random reduced (M_r, C_r, K_r) (4-2) replacing the deterministic ones:
        the stochastic layer wraps this solver through these two arguments.

        Raises
        ------
        IntegrationError
            when a step does not converge even after 12 halvings (names the time).
        """
        cfg = self.config
        sim, fm, br = cfg.simulation, cfg.full_model, cfg.bitrock
        fr = self.reduced_model
        red = fr.integrated        # on [Phi], or [Phi r] with a top drive
        t_end, n_steps, stepping = stepping_of(sim, t_end, bit_rock=fm.bit_rock)
        out_every = stepping.out_every
        q = fr.initial_q.copy()
        v = red.initial_velocity.copy()
        # rgd: the hole-bottom profile of steady drilling at the bit node's initial speeds
        p = with_history(law_parameters(br, bitrock_germ), br, float(red.bit_axial @ q),
                         float(red.bit_axial @ v), float(red.top_speed + red.bit_rotation @ v))
        string = fr.reduced
        mass, damping, stiffness = (string.mass, string.damping, string.stiffness) \
            if matrices is None else (np.ascontiguousarray(m, dtype=float) for m in matrices)
        td = fr.top_drive
        ctl = np.zeros(7)
        if td is not None:      # the string's matrices (maybe random) within [Phi r]
            red = with_string_matrices(td, mass, damping, stiffness)
            mass, damping, stiffness = red.mass, red.damping, red.stiffness
            g = td.gains
            ctl = topdrive.controller_constants(g.proportional, g.integral, g.torque_feedback,
                                                g.highpass_time, g.lowpass_time, g.max_torque,
                                                g.min_torque)
        groups, group_ptr = blocks.coupled_groups((mass, damping, stiffness))
        model = kernel.Model(
            M=mass, C=damping, K=stiffness, W=np.ascontiguousarray(fr.interface.T),
            Wt=fr.interface, basis=fr.basis_blocks, lateral=fr.lateral_blocks, groups=groups,
            group_ptr=group_ptr, lift_rows=fr.lift_rows, g=red.source, omega_top=red.top_speed,
            f_c=red.static_bit_force if fm.bit_rock else 0.0,  # acts whether or not it touches
            p=p, clearance=fr.clearance, r_out=fr.outer_radius,
            k_ip=cfg.contact.impact_stiffness, mu_ip=cfg.contact.rubbing_friction,
            bit_on=fm.bit_rock, wall_on=fm.wall_contact, nonlinear_on=fm.geometric_nonlinearity,
            nl_data=fr.nl_data, top_drive=td is not None, ctl=ctl)
        if br.law == "rgd":   # a law with a state: the step that keeps it
            model = kernel.Regenerative(*model)
        n = red.size
        n_out = n_steps // out_every + 1
        out = kernel.Output(q=np.zeros((n_out, n)), v=np.zeros((n_out, n)), f=np.zeros(n_out),
                            t=np.zeros(n_out), contact=np.zeros(n_out, np.int8),
                            nodes_on_wall=np.zeros(n_out, np.int64), wall_force=np.zeros(n_out),
                            tau_m=np.zeros(n_out), tau_top=np.zeros(n_out))
        try:
            init = kernel.initial_state(model, q, v)
        except np.linalg.LinAlgError:
            raise diverged(0.0) from None
        state = kernel.State(q=q, v=v, a=init.a, fnl=init.fnl, fnl_rate=np.zeros(n),
                             wall=np.zeros(2), c=init.c)
        trial = kernel.State(*(np.empty(n) for _ in range(5)), wall=np.zeros(2),
                             c=init.c.copy())
        st = init.st
        out.q[0], out.v[0], out.contact[0] = q, v, 1
        out.tau_m[0], out.tau_top[0] = init.c[topdrive.TAU_M], init.c[topdrive.TAU_TOP]
        bounds = step_chunks(n_steps, out_every, most=200)
        stored, status, event, wall = run_chunks(
            kernel.advance, (model, state, trial, out), st, stepping, bounds,
            progress_bar(t_end, progress, "simulating (full 3D)"))
        t = output_times(status, event, stored, out_every, sim, "simulation.time_step")
        return finished(self._dataset(t, *(x[:stored] for x in out), st), status, st,
                        n_steps, wall)

    def _dataset(self, t, qs, vs, fs, ts, cs, ws, fw, tm, tt, st) -> xr.Dataset:
        cfg, fr = self.config, self.reduced_model
        red, P = fr.integrated, fr.probe
        omega = red.top_speed
        pos = ("time", "position")
        v, w = qs @ P["v"].T, qs @ P["w"].T
        radial = np.hypot(v, w)
        k_ip = cfg.contact.impact_stiffness
        wall_force = k_ip * np.clip(radial - fr.position_clearance, 0.0, None)
        data = {
            "q": (("time", "mode"), qs, {"units": "generalised (mass-normalised modes)"}),
            "q_dot": (("time", "mode"), vs, {"units": "generalised / s"}),
            "axial_displacement": (pos, qs @ P["u"].T, {"units": "m",
                                                        "long_name": "u about u_S"}),
            "axial_speed": (pos, vs @ P["u"].T, {"units": "m/s", "long_name": "u dot"}),
            "rotation_speed": (pos, omega + vs @ P["theta_x"].T,
                               {"units": "rad/s", "long_name": "theta_x dot"}),
            "v": (pos, v, {"units": "m", "long_name": "lateral displacement v"}),
            "w": (pos, w, {"units": "m", "long_name": "lateral displacement w"}),
            "radial": (pos, radial, {"units": "m", "long_name": "r = sqrt(v^2 + w^2)"}),
            "theta_z": (pos, qs @ P["theta_z"].T, {"units": "rad"}),
            "theta_y": (pos, qs @ P["theta_y"].T, {"units": "rad"}),
            "wall_contact": (pos, (radial > fr.position_clearance).astype(np.int8),
                             {"units": "1", "long_name": "impact indicator 1_ip(r) (3-27)"}),
            "wall_force": (pos, wall_force, {"units": "N", "long_name": "normal wall force "
                                                                        "F_n (3-27)"}),
            "rop": ("time", vs @ red.bit_axial, {"units": "m/s",
                                                 "long_name": "rate of penetration"}),
            "bit_displacement": ("time", qs @ red.bit_axial, {"units": "m"}),
            "bit_speed": ("time", omega + vs @ red.bit_rotation,
                          {"units": "rad/s", "long_name": "omega_bit"}),
            "bit_rotation": ("time", omega * t + qs @ red.bit_rotation, {"units": "rad"}),
            "weight_on_bit": ("time", -fs, {"units": "N", "long_name": "-f_bit (3-31)"}),
            "torque_on_bit": ("time", -ts, {"units": "N m", "long_name": "-t_bit (3-31)"}),
            "in_contact": ("time", cs, {"units": "1", "long_name": "bit on the rock"}),
            "nodes_on_wall": ("time", ws, {"units": "1", "long_name": "largest number of nodes "
                                           "touching the wall over the output interval"}),
            "wall_force_max": ("time", fw, {"units": "N", "long_name": "largest normal wall "
                                            "force over the output interval"}),
        }
        coords = {"time": ("time", t, {"units": "s"}),
                  "position": ("position", fr.positions, {"units": "m",
                                                          "long_name": "depth from the top"}),
                  "clearance": ("position", fr.position_clearance, {"units": "m"}),
                  "mode": np.arange(red.size),
                  "mode_frequency": ("mode", red.modes.frequency_hz, {"units": "Hz"}),
                  "mode_type": ("mode", np.array(red.modes.types, dtype=str))}
        sim = cfg.simulation
        attrs = {"model": "full", "scheme": sim.scheme, "time_step_s": sim.time_step,
                 "iterations": int(st[driver.ITERATIONS]),
                 "outer_iterations": int(st[kernel.OUTER]),
                 "step_halvings": int(st[driver.HALVINGS]),
                 "steps_with_wall_contact": int(st[kernel.WALL_STEPS]),
                 "top_speed_rad_s": omega, "static_bit_force_n": red.static_bit_force,
                 "lift_off": sim.lift_off, "config": cfg.to_toml(),
                 **{f"full_model_{k}": str(v) for k, v in cfg.full_model.model_dump().items()}}
        ds = xr.Dataset(data, coords=coords, attrs=attrs)
        if fr.top_drive is not None:
            add_top_drive_outputs(ds, fr.top_drive.gains, omega + vs[:, -1], tm, tt)
        return ds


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

