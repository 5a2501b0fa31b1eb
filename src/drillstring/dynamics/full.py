"""The full 3D nonlinear drill string (Sections 3.1-3.7, Eq. 3-46) and its time response.

Reduced model (3-48 to 3-51) on the normal modes of the prestressed system with fluid (by
default 158 lateral + 4 torsional + 3 axial + the axial rigid-body mode; the imposed top
rotation is the lifting of :mod:`drillstring.dynamics.reduced`), integrated by
:func:`drillstring.dynamics.kernels.full.advance` (the step of
:mod:`drillstring.dynamics.kernels.full` in the driver of
:mod:`drillstring.dynamics.kernels.driver`) with the bit-rock law (3-31), impacts and rubbing
against the borehole (3-27, 3-28) and the geometric and gyroscopic forces f_se, f_ke
(3-11, 3-26; :mod:`drillstring.dynamics.kernels.nonlinear`).  The reduced model itself (basis,
interface, probes, initial state) is built by :mod:`drillstring.dynamics.full_reduced`.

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

from functools import cached_property

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from drillstring.config import Config, ConfigError
from drillstring.dynamics.full_reduced import FullReduced, build_reduced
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
from drillstring.dynamics.kernels import blocks, driver
from drillstring.dynamics.kernels import full as kernel
from drillstring.dynamics.kernels.full_regenerative import Regenerative
from drillstring.dynamics.top_drive import (
    add_top_drive_outputs,
    has_controller,
    with_string_matrices,
)
from drillstring.fem import assembly
from drillstring.fem.fluid import FluidTerms
from drillstring.fem.linear_string import DrillString
from drillstring.interactions.bit.laws import law_parameters, with_history
from drillstring.interactions.top import controller
from drillstring.interactions.top.tuning import Gains

__all__ = ["FullString"]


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
        return FluidTerms.of(self.config.full_model.fluid)

    @cached_property
    def reduced_model(self) -> FullReduced:
        # One BLAS thread: the modes must not depend on the process' BLAS threading.
        with threadpool_limits(limits=1):
            return build_reduced(self.config, self.string, self.fluid_terms)

    # --- the top drive (issue 15; docs/top-drive.md) --------------------------------------
    @property
    def has_top_drive(self) -> bool:
        """A speed controller turns the top (``top_drive.controller`` is not ``imposed``)."""
        return has_controller(self.config)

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
            ctl = controller.constants_of(td.gains)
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
            model = Regenerative(*model)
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
        out.tau_m[0], out.tau_top[0] = init.c[controller.TAU_M], init.c[controller.TAU_TOP]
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
