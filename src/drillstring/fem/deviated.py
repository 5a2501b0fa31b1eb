"""The static state of the axial-torsional string in a deviated well, from torque and drag.

For the dynamics along a curved well (docs/deviated-dynamics.md) the string of the
axial-torsional model (4-35 to 4-47) keeps its straight finite elements along the measured
depth s, loaded by

* gravity along the local tangent: the buoyed weight per length w = (rho_s - rho_f) g A of
  the soft string (:mod:`drillstring.fem.torque_drag`) times cos(theta(s)), the axial load
  f_g(s) = w cos theta, lumped consistently on the linear shape functions of (4-36);
  with it and the bit reaction f_c the prestress (4-44), top clamped, is the soft string's
  tension of the rotating case (dT/ds = -w cos theta: all the friction goes to the torque);
* the wall's normal force of that soft-string solution (rotating, tension -f_c at the bit:
  off bottom f_c = 0), lumped on the nodes: N_i = int N(s) phi_i(s) ds (N), with phi_i the
  hat function of node i.  Held at its static value during the run (docs: the choice).

The contact radius of a node is the N-weighted mean over its hat function and its friction
coefficients the N r-weighted ones, so that sum_i mu_i N_i r_i = int mu N r ds: the soft
string's rotating torque (to the lumping's round-off).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillstring.config import Config
from drillstring.fem.geometry import Mesh
from drillstring.fem.torque_drag import (
    FrictionProfile,
    LoadCase,
    StringSections,
    soft_string,
)
from drillstring.fem.trajectory import WellPath

__all__ = ["WallContact", "axial_gravity_load", "buoyed_weight", "static_friction_profile",
           "wall_contact"]

# points per element of the integrals along the string (trapezoidal rule on the T&D profile)
_POINTS = 16


def static_friction_profile(cfg: Config) -> FrictionProfile:
    """The static friction coefficient mu_s against the measured depth (the trajectory's
    ``static_friction_coefficient`` and its intervals')."""
    t = cfg.trajectory
    return FrictionProfile(t.static_friction_coefficient,
                           np.array([f.top for f in t.friction_intervals], dtype=float),
                           np.array([f.bottom for f in t.friction_intervals], dtype=float),
                           np.array([f.static_friction_coefficient
                                     for f in t.friction_intervals], dtype=float))


def _element_points(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Points xi in [0, 1] (n_points,) and the trapezoidal weights of each element's
    integral, times l_e: (n_el, n_points)."""
    xi = np.linspace(0.0, 1.0, _POINTS + 1)
    w = np.full(xi.size, 1.0 / _POINTS)
    w[[0, -1]] *= 0.5
    return xi, w[None, :] * mesh.length[:, None]


def _lumped(mesh: Mesh, values: np.ndarray) -> np.ndarray:
    """int values(s) phi_i(s) ds per node of ``values`` at the element points (n_el, n_pts)."""
    xi, w = _element_points(mesh)
    out = np.zeros(mesh.n_nodes)
    out[:-1] += np.sum(values * w * (1.0 - xi), axis=1)
    out[1:] += np.sum(values * w * xi, axis=1)
    return out


def _points_md(mesh: Mesh) -> np.ndarray:
    xi, _ = _element_points(mesh)
    return mesh.x[:-1, None] + mesh.length[:, None] * xi[None, :]


def buoyed_weight(mesh: Mesh, cfg: Config) -> np.ndarray:
    """w = (rho_s - rho_f) g A per element, N/m (the soft string's weight)."""
    return (mesh.density - cfg.fluid.density) * cfg.gravity * mesh.area


def axial_gravity_load(mesh: Mesh, cfg: Config) -> np.ndarray:
    """Nodal axial loads int phi_i w cos(theta) ds (N, (n_nodes,)): gravity along the local
    tangent of ``cfg.trajectory``'s well path."""
    md = _points_md(mesh)
    t, _ = WellPath.of_config(cfg).tangent(md)
    return _lumped(mesh, buoyed_weight(mesh, cfg)[:, None] * t[..., 2])


@dataclass(frozen=True)
class WallContact:
    """The nodes' contact with the wall (module docstring), per node from the top.

    normal : N_i, N; radius : contact radius r_i, m; mu_k, mu_s : friction coefficients
    hook_load : the soft string's tension at the top of the rotating case, N
    surface_torque : its torque at the top (int mu_k N r ds + the bit torque 0), N m
    eps, v_s : the law's regularisation and Stribeck speeds, m/s
        (:mod:`drillstring.interactions.wall.along_string`)
    """

    normal: np.ndarray
    radius: np.ndarray
    mu_k: np.ndarray
    mu_s: np.ndarray
    hook_load: float
    surface_torque: float
    eps: float
    v_s: float

    @property
    def break_off_torque(self) -> float:
        """tau_max = sum_i mu_s,i N_i r_i (Aarsnes & Shor 2018: int mu_s N r ds), N m."""
        return float(np.sum(self.mu_s * self.normal * self.radius))


def wall_contact(mesh: Mesh, cfg: Config, bit_force: float, step: float = 5.0) -> WallContact:
    """The :class:`WallContact` of the string of ``cfg`` in its well with the static bit
    reaction ``bit_force`` (N; 0 off bottom), from the soft string's rotating case (RK4 steps
    of at most ``step`` m)."""
    path = WellPath.of_config(cfg)
    sections = StringSections.of_config(cfg)
    kinetic = FrictionProfile.of_config(cfg)
    case = LoadCase("rotating", 0.0, True, -float(bit_force), 0.0)
    sol = soft_string(path, sections, kinetic, [case],
                      step=min(step, float(mesh.length.min())))
    md = _points_md(mesh)
    n_s = np.interp(md, sol.md, sol.normal_force[0])
    r = sections.radius[sections.at(md)]
    normal = _lumped(mesh, n_s)
    on = normal > 0.0
    radius = np.where(on, _lumped(mesh, n_s * r) / np.where(on, normal, 1.0),
                      sections.radius[sections.at(mesh.x)])
    moment = np.where(on, normal * radius, 1.0)       # mu_i N_i r_i = int mu N r phi_i ds
    mu_k = np.where(on, _lumped(mesh, n_s * r * kinetic.at(md)) / moment, kinetic.at(mesh.x))
    static = static_friction_profile(cfg)
    mu_s = np.where(on, _lumped(mesh, n_s * r * static.at(md)) / moment, static.at(mesh.x))
    return WallContact(normal=normal, radius=radius, mu_k=mu_k, mu_s=mu_s,
                       hook_load=float(sol.tension[0, 0]), surface_torque=float(sol.torque[0, 0]),
                       eps=cfg.trajectory.friction_regularisation_speed,
                       v_s=cfg.trajectory.stribeck_speed)
