"""The top drive: the reduced basis [Phi r] of both models, and the time integration of the
axial-torsional model with it (the full model's is :mod:`drillstring.dynamics.full`).

With a speed controller instead of the imposed top speed (``top_drive.controller``; issue 15,
docs/top-drive.md) the top rotation is free, the top drive's inertia I_td lumped on it.  The
basis is that of Craig and Bampton with the top rotation as the interface DOF: the fixed-
interface modes [Phi] of the imposed-speed model (top rotation fixed) and the static
constraint mode of a unit top rotation, which for a string free in torsion at the bit is the
rigid rotation r itself.  Working in the frame that turns at the set point omega_sp keeps the
lifting: the displacement about u_S is

    u(t) = omega_sp t r + [Phi] q(t) + r q_r(t),     omega_td = omega_sp + q_r'

so the imposed case is the same model with q_r = 0, and [Phi] is the very basis of the thesis'
runs.  Projected on B = [Phi r]: M_B = B^T M B + I_td e_r e_r^T, K_B = B^T K B (K r = 0:
its last row and column vanish), C_B = B^T C B ([C] = alpha M + beta K; the top drive adds no
damping), and the source of the frame rotation g_B = -omega_sp C_B e_r.  The motor torque
acts on q_r (r is 1 at the top DOF), the bit loads on the rows of B at the bit.

The torque at the top of the string tau_top is the elastic torque of the top element,
k_0 (theta_0 - theta_1), k_0 = G J / l_0: what a torque sub under the top drive measures
(Z-Torque's feedback signal).
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass

import numpy as np
from numba.core.errors import NumbaIRAssumptionWarning

from drillstring.config import BitRock, Config, Simulation
from drillstring.dynamics.integrate import (
    Response,
    diverged,
    finished,
    output_times,
    progress_bar,
    response_dataset,
    run_chunks,
    step_chunks,
    stepping_of,
)
from drillstring.dynamics.kernels import topdrive
from drillstring.dynamics.reduced import ReducedModel
from drillstring.fem.geometry import Mesh
from drillstring.fem.modes import Modes
from drillstring.interactions.bit.laws import law_parameters
from drillstring.interactions.top import controller
from drillstring.interactions.top.tuning import Gains, controller_gains, torsional_impedance

__all__ = ["TopDriveModel", "add_top_drive_outputs", "has_controller", "integrate_top_drive",
           "top_element_stiffness", "tuned_gains", "with_string_matrices", "with_top_drive"]


@dataclass(frozen=True)
class TopDriveModel:
    """The reduced model on B = [Phi r] (module docstring) and what the step needs.

    reduced : the ReducedModel on B (mass with I_td; the last coordinate is q_r)
    top_torque_row : b_top, tau_top = b_top . q, N m per generalised coordinate
    gains : the controller's constants
    """

    reduced: ReducedModel
    top_torque_row: np.ndarray
    gains: Gains


def has_controller(config: Config) -> bool:
    """A speed controller turns the top (``top_drive.controller`` is not ``imposed``)."""
    return config.top_drive.controller != "imposed"


def top_element_stiffness(mesh: Mesh) -> float:
    """k_0 = G J / l_0 of the top element, N m/rad: tau_top = k_0 (theta_0 - theta_1)."""
    return mesh.shear_modulus * float(mesh.polar_inertia[0]) / float(mesh.length[0])


def tuned_gains(config: Config, mesh: Mesh, first_torsional_hz: float) -> Gains:
    """The controller's constants (:func:`drillstring.interactions.top.tuning.controller_gains`)
    with zeta = J sqrt(G rho) of the top element and f_c = ``first_torsional_hz``, the first
    torsional frequency with the top rotation fixed (``top_drive`` settings replace the
    rules)."""
    zeta = torsional_impedance(float(mesh.polar_inertia[0]), mesh.shear_modulus, mesh.density)
    return controller_gains(config.top_drive, zeta, first_torsional_hz)


def with_top_drive(red: ReducedModel, mass, stiffness, damping_alpha: float,
                   damping_beta: float, modal: bool, top_rotation_dof: int,
                   below_top_rotation_dof: int, top_element_stiffness: float,
                   gains: Gains, rotation_damping: np.ndarray | None = None) -> TopDriveModel:
    """The model on B = [Phi r] of the imposed-speed reduced model ``red`` (module docstring).

    Parameters
    ----------
    red : the reduced model of the imposed top speed; its (M_r, C_r, K_r) may be random
    mass, stiffness : the global [M] and [K] + [K_g] (for the rigid column)
    damping_alpha, damping_beta : Rayleigh coefficients; ``modal``: modal damping (the rigid
        rotation is then undamped, as in the imposed case)
    top_rotation_dof, below_top_rotation_dof : theta_x of the top node and of the next one
    top_element_stiffness : k_0 = G J / l_0 of the top element, N m/rad
    rotation_damping : [C_x] r of a damping [C_x] beyond Rayleigh's that ``red`` holds
        (the full model's fluid damping C_f), global; its source is already in ``red``
    """
    r = red.lifting
    phi = red.basis
    n = red.size
    mr, kr = mass @ r, stiffness @ r
    m_b = np.zeros((n + 1, n + 1))
    m_b[:n, :n] = red.mass
    m_b[:n, n] = m_b[n, :n] = phi.T @ mr
    m_b[n, n] = r @ mr + gains.inertia
    k_b = np.zeros((n + 1, n + 1))
    k_b[:n, :n] = red.stiffness
    c_b = np.zeros((n + 1, n + 1))
    c_b[:n, :n] = red.damping
    if not modal:
        c_col = phi.T @ (damping_alpha * mr + damping_beta * kr)
        c_b[:n, n] = c_b[n, :n] = c_col
        c_b[n, n] = r @ (damping_alpha * mr + damping_beta * kr)
    if rotation_damping is not None:
        c_b[:n, n] += phi.T @ rotation_damping
        c_b[n, :n] = c_b[:n, n]
        c_b[n, n] += r @ rotation_damping
    source = -red.top_speed * c_b[:, n]
    if modal:
        source[:n] = red.source
    basis = np.column_stack([phi, r])
    top_row = np.zeros(n + 1)
    top_row[:n] = -top_element_stiffness * (phi[below_top_rotation_dof]
                                            - phi[top_rotation_dof])
    m = red.modes
    modes = Modes(eigenvalues=np.append(m.eigenvalues, 0.0), shapes=basis,
                  types=[*m.types, "rigid"], energy_share=np.vstack([m.energy_share,
                                                                     [0.0, 1.0, 0.0]]),
                  pair=np.append(m.pair, -1), x=m.x, label=m.label + ", top drive")
    ext = dataclasses.replace(
        red, mass=m_b, damping=c_b, stiffness=k_b, basis=basis, source=source,
        bit_axial=np.append(red.bit_axial, 0.0), bit_rotation=np.append(red.bit_rotation, 1.0),
        initial_velocity=np.append(red.initial_velocity, 0.0), modes=modes)
    return TopDriveModel(reduced=ext, top_torque_row=top_row, gains=gains)


def with_string_matrices(model: TopDriveModel, mass: np.ndarray, damping: np.ndarray,
                         stiffness: np.ndarray) -> ReducedModel:
    """The reduced model on B of ``model`` with the string's (M_r, C_r, K_r) (n, n) replaced
    by ``mass``, ``damping``, ``stiffness`` (random ones, 4-2): the top drive's inertia and
    the couplings of the rigid rotation stay those of the deterministic model, as
    :func:`with_top_drive` builds them from a random ``red``."""
    red = model.reduced
    n = red.size - 1
    m_b, c_b, k_b = red.mass.copy(), red.damping.copy(), red.stiffness.copy()
    m_b[:n, :n], c_b[:n, :n], k_b[:n, :n] = mass, damping, stiffness
    return dataclasses.replace(red, mass=m_b, damping=c_b, stiffness=k_b)


def add_top_drive_outputs(ds, gains: Gains, top_speed: np.ndarray, motor_torque: np.ndarray,
                          surface_torque: np.ndarray) -> None:
    """Add ``top_drive_speed``, ``motor_torque`` and ``surface_torque`` (rad/s, N m; on the
    dimension ``time``) and the controller's constants (attrs) to the response ``ds``."""
    ds["top_drive_speed"] = ("time", top_speed,
                             {"units": "rad/s", "long_name": "top-drive speed omega_td"})
    ds["motor_torque"] = ("time", motor_torque, {"units": "N m",
                                                 "long_name": "motor torque tau_m"})
    ds["surface_torque"] = ("time", surface_torque, {"units": "N m", "long_name": "torque at "
                                                     "the top of the string tau_top (top "
                                                     "element)"})
    g = gains
    ds.attrs.update({"top_drive_controller": g.controller, "top_drive_inertia_kg_m2": g.inertia,
                     "top_drive_kp_n_m_s": g.proportional, "top_drive_ki_n_m": g.integral,
                     "top_drive_z_rad_n_m_s": g.torque_feedback,
                     "top_drive_max_torque_n_m": g.max_torque,
                     "torsional_impedance_n_m_s": g.impedance})


def integrate_top_drive(model: TopDriveModel, sim: Simulation, bitrock: BitRock,
                        t_end: float | None = None, progress: bool = False,
                        bitrock_germ: np.ndarray | None = None) -> Response:
    """Integrate the model with the top drive from rest about u_S, the top drive turning at
    the set point (:func:`drillstring.dynamics.kernels.topdrive.initial_state`), over
    [0, t_end] (default ``sim.t_end``).  The response is that of
    :func:`drillstring.dynamics.integrate.integrate` plus ``top_drive_speed``,
    ``motor_torque`` and ``surface_torque``.

    Raises
    ------
    IntegrationError
        when a step does not converge even after 12 halvings (names the time).
    """
    red, g = model.reduced, model.gains
    t_end, n_steps, stepping = stepping_of(sim, t_end)
    out_every = stepping.out_every
    ctl = controller.constants_of(g)
    kernel = topdrive.bundle(red.mass, red.damping, red.stiffness, red.source, red.bit_axial,
                             red.bit_rotation, model.top_torque_row, red.top_speed,
                             red.static_bit_force, law_parameters(bitrock, bitrock_germ), ctl)
    n = red.size
    q = np.zeros(n)
    v = red.initial_velocity.copy()
    n_out = n_steps // out_every + 1
    out = topdrive.Output(q=np.zeros((n_out, n)), v=np.zeros((n_out, n)), f=np.zeros(n_out),
                          t=np.zeros(n_out), tau_m=np.zeros(n_out), tau_top=np.zeros(n_out),
                          contact=np.zeros(n_out, dtype=np.int8))
    try:
        a, st, f0, t0, c = topdrive.initial_state(kernel, q, v)
    except np.linalg.LinAlgError:
        raise diverged(0.0) from None
    state = topdrive.State(q, v, a, c)
    trial = topdrive.State(np.empty(n), np.empty(n), np.empty(n), c.copy())
    out.q[0], out.v[0], out.f[0], out.t[0], out.contact[0] = q, v, f0, t0, 1
    out.tau_m[0], out.tau_top[0] = c[controller.TAU_M], c[controller.TAU_TOP]
    bounds = step_chunks(n_steps, out_every, 100 if progress else 1 + n_steps // 10**6)
    with warnings.catch_warnings():
        # the step is inlined into the loop (kernels/topdrive.py: a call costs 25 % of the
        # run); numba's pedantic SSA check then warns about loop variables at compile time
        warnings.simplefilter("ignore", NumbaIRAssumptionWarning)
        stored, status, event, wall = run_chunks(
            topdrive.advance, (kernel, state, trial, out), st, stepping, bounds,
            progress_bar(t_end, progress, "simulating"))
    t = output_times(status, event, stored, out_every, sim,
                     "simulation.time_step or scheme = 'newton'")
    qs, vs, fs, ts, tm, tt, cs = (x[:stored] for x in out)
    ds = response_dataset(red, sim, st, t, qs, vs, fs, ts, cs)
    add_top_drive_outputs(ds, g, red.top_speed + vs[:, -1], tm, tt)
    return finished(ds, status, st, n_steps, wall)
