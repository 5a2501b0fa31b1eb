"""Fluid-structure interaction of the drilling mud (Section 3.2, Eqs. 3-34 to 3-44).

The mud flows down the bore (inviscid, speed U_i) and up the annulus (viscous, speed U_o).
Interpretations (docs/interpretation.md):

* U_i0 is the bore speed of the top section; the other bore speeds and the annular speeds follow
  from continuity of the volume flow Q = U_i0 A_i(top).
* The hydraulic diameter D_h = 4 A_ch / (pi D_ch + pi D_o) with A_ch read as the annulus area,
  i.e. D_h = D_ch - D_o.
* The annular pressure (3-39) is integrated along x with the local slope of each section, so it
  stays continuous where the section changes (the printed formula, slope times x, is the same
  within the top section).
* M_f = rho_f A_i is the mass per unit length of the bore fluid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillstring.config import Config
from drillstring.fem.geometry import Mesh
from drillstring.fem.timoshenko import at_gauss, column, gauss, outer, shape_functions

__all__ = [
    "Flow",
    "FluidTerms",
    "added_mass",
    "added_stiffness",
    "axial_load",
    "flow",
    "fluid_damping",
]


@dataclass(frozen=True)
class FluidTerms:
    """Which parts of the fluid model are switched on (for Tables 3.4 to 3.7).

    inner / outer : the bore flow and the annular flow.
    mass / stiffness / damping : the added matrices M_f (3-41), K_f (3-42), C_f (3-43).
    """

    inner: bool = True
    outer: bool = True
    mass: bool = True
    stiffness: bool = True
    damping: bool = True

    @classmethod
    def none(cls) -> FluidTerms:
        return cls(inner=False, outer=False)

    @classmethod
    def of(cls, terms: FluidTerms | bool) -> FluidTerms:
        """``terms`` itself, or every term (True) or none (False)."""
        if isinstance(terms, FluidTerms):
            return terms
        return cls() if terms else cls.none()

    @property
    def any(self) -> bool:
        return self.inner or self.outer


@dataclass(frozen=True)
class Flow:
    """Flow quantities per element (arrays of shape (n_elements,)) and pressures at the nodes.

    inner_speed U_i and annular_speed U_o (m/s, U_o positive upwards); chi (-), hydraulic
    diameter D_h (m); inner_pressure p_i and annular_pressure p_o at the nodes (Pa) with their
    slopes dp/dx per element (Pa/m); inner_mass M_f = rho_f A_i (kg/m); annular friction
    F_L = C_f rho_f D_o U_o^2 / 2 (N/m^2 per unit length, Eq. 3-36); rho_f (kg/m^3).
    """

    inner_speed: np.ndarray
    annular_speed: np.ndarray
    chi: np.ndarray
    hydraulic_diameter: np.ndarray
    inner_pressure: np.ndarray
    annular_pressure: np.ndarray
    inner_pressure_slope: np.ndarray
    annular_pressure_slope: np.ndarray
    inner_mass: np.ndarray
    annular_friction: np.ndarray
    fluid_density: float
    friction_coefficient: float
    viscous_damping: float
    gravity: float


def flow(mesh: Mesh, cfg: Config) -> Flow:
    """Flow speeds, pressures (3-38, 3-39) and chi of Eq. (3-35) for every element."""
    f, g = cfg.fluid, cfg.gravity
    ai, ao = mesh.inner_area, mesh.outer_area
    a_hole = np.pi / 4.0 * cfg.borehole_diameter**2
    q = f.inlet_flow_velocity * ai[0]                  # volume flow, m^3/s
    ui = q / ai
    uo = q / (a_hole - ao)
    ratio2 = (cfg.borehole_diameter / mesh.outer_diameter) ** 2
    chi = (ratio2 + 1.0) / (ratio2 - 1.0)
    dh = cfg.borehole_diameter - mesh.outer_diameter
    fl = 0.5 * f.friction_coefficient * f.density * mesh.outer_diameter * uo**2   # (3-36)
    dpi = np.full(mesh.n_elements, f.density * g)                               # (3-38)
    dpo = f.density * g + fl / ao * mesh.outer_diameter / dh                     # (3-39)
    pi_nodes = f.density * g * mesh.x + f.pump_pressure
    po_nodes = np.concatenate([[0.0], np.cumsum(dpo * mesh.length)])
    return Flow(inner_speed=ui, annular_speed=uo, chi=chi, hydraulic_diameter=dh,
                inner_pressure=pi_nodes, annular_pressure=po_nodes, inner_pressure_slope=dpi,
                annular_pressure_slope=dpo, inner_mass=f.density * ai, annular_friction=fl,
                fluid_density=f.density, friction_coefficient=f.friction_coefficient,
                viscous_damping=f.viscous_damping, gravity=g)


def _switch(on: bool) -> float:
    return 1.0 if on else 0.0


def added_mass(mesh: Mesh, fl: Flow, terms: FluidTerms = FluidTerms()) -> np.ndarray:
    """Fluid mass matrix [M_f]^(e) = int (M_f + chi rho_f A_o)(N_w^T N_w + N_v^T N_v) l_e dxi,
    Eq. (3-41), kg.  Degree 6: 4 Gauss points."""
    N, _, w = at_gauss(mesh, 4)
    m = (_switch(terms.inner) * fl.inner_mass
         + _switch(terms.outer) * fl.chi * fl.fluid_density * mesh.outer_area)
    wl = w * column(m * mesh.length)
    return outer(N.w, N.w, wl) + outer(N.v, N.v, wl)


def added_stiffness(mesh: Mesh, fl: Flow, terms: FluidTerms = FluidTerms()) -> np.ndarray:
    """Fluid stiffness matrix [K_f]^(e), Eq. (3-42), N/m, exactly as printed:

    int (-M_f U_i^2 - A_i p_i + A_o p_o - chi rho_f A_o U_o^2)(N_w'^T N_w' + N_v'^T N_v')/l_e dxi
    + int (-A_i dp_i/dx + A_o dp_o/dx)(N_ty^T N_ty + N_tz^T N_tz) l_e dxi.

    The pressures vary linearly along the element: degree 5, 3 Gauss points.
    """
    xi, wq = gauss(3)
    N, dN = shape_functions(xi, mesh.length, mesh.shear_parameter)
    si, so = _switch(terms.inner), _switch(terms.outer)
    ai, ao, le = column(mesh.inner_area), column(mesh.outer_area), column(mesh.length)
    p_i = fl.inner_pressure[:-1, None] + xi[None, :] * np.diff(fl.inner_pressure)[:, None]
    p_o = fl.annular_pressure[:-1, None] + xi[None, :] * np.diff(fl.annular_pressure)[:, None]
    rho = fl.fluid_density
    tension = (si * (-column(fl.inner_mass * fl.inner_speed**2) - ai * p_i)
               + so * (ao * p_o - rho * column(fl.chi) * ao * column(fl.annular_speed**2)))
    w1 = wq[None, :] * tension / le
    slope = (-si * column(mesh.inner_area * fl.inner_pressure_slope)
             + so * column(mesh.outer_area * fl.annular_pressure_slope))
    w2 = np.broadcast_to(wq[None, :] * slope * le, w1.shape)
    return (outer(dN.w, dN.w, w1) + outer(dN.v, dN.v, w1)
            + outer(N.theta_y, N.theta_y, w2) + outer(N.theta_z, N.theta_z, w2))


def fluid_damping(mesh: Mesh, fl: Flow, terms: FluidTerms = FluidTerms()) -> np.ndarray:
    """Fluid damping matrix [C_f]^(e), Eq. (3-43), N s/m, as printed:

    int (-2 M_f U_i + 2 chi rho_f A_o U_o)(N_ty^T N_ty + N_tz^T N_tz) l_e dxi
    + int (C_f rho_f D_o U_o / 2 + k)(N_w^T N_w + N_v^T N_v) l_e dxi.   Degree 6: 4 points.
    """
    N, _, w = at_gauss(mesh, 4)
    si, so = _switch(terms.inner), _switch(terms.outer)
    uo, le = fl.annular_speed, mesh.length
    rot = (-2.0 * si * fl.inner_mass * fl.inner_speed
           + 2.0 * so * fl.chi * fl.fluid_density * mesh.outer_area * uo)
    lat = so * (0.5 * fl.friction_coefficient * fl.fluid_density * mesh.outer_diameter * uo
                + fl.viscous_damping)
    w_rot, w_lat = w * column(rot * le), w * column(lat * le)
    return (outer(N.theta_y, N.theta_y, w_rot) + outer(N.theta_z, N.theta_z, w_rot)
            + outer(N.w, N.w, w_lat) + outer(N.v, N.v, w_lat))


def axial_load(mesh: Mesh, fl: Flow, terms: FluidTerms = FluidTerms()) -> np.ndarray:
    """Axial fluid load (f_f)^(e) = int (M_f g - A_i dp_i/dx - C_f rho_f D_o U_o^2/2) N_u^T l_e
    dxi, Eq. (3-44), N.  Constant integrand: 2 Gauss points."""
    N, _, w = at_gauss(mesh, 2)
    si, so = _switch(terms.inner), _switch(terms.outer)
    q = (si * (fl.inner_mass * fl.gravity - mesh.inner_area * fl.inner_pressure_slope)
         - so * fl.annular_friction)
    return np.einsum("eq,eqi->ei", w * column(q * mesh.length), N.u)
