"""The static state of a string in a deviated well: soft-string torque and drag (Johancsik,
Friesen & Dawson, SPE 11380, 1984), written as an ODE along the measured depth s.

The string lies on the wall of the hole (no bending stiffness: a cable).  With the unit
tangent t(s) down the hole, the effective tension T (positive in tension), the buoyed weight
per length w = (rho_s - rho_f) g A, A = pi/4 (D_o^2 - D_i^2), acting along the vertical e_z,
the balance of a piece ds is d(T t)/ds + w e_z + n + f = 0: the wall's normal force n (per
length, normal to t) and the friction f.  Its normal part gives the normal force per length

    N = |T dt/ds + w (e_z - cos(theta) t)| = sqrt((T sin(theta) dphi/ds)^2
                                                 + (T dtheta/ds - w sin(theta))^2),

Johancsik's N (their Delta theta is taken from the station below to the one above, hence
their "+"), and its tangential part, integrated from the bit (s = L) up,

    dT/ds = -w cos(theta) - sigma mu N,     dM/ds = -rho mu N r,

with sigma = +1 when the string moves up (pick-up: friction opposes the motion, the hook
load grows), -1 down (slack-off), 0 when it turns (all the friction goes into the torque
M, rho = 1; r the contact radius).  At the bit T = -WOB and M = TOB (0 off bottom).  The
ODE is integrated by classical Runge-Kutta (RK4) on a grid that holds every survey
station, section end and friction-interval end, so that its right-hand side is smooth
within each step.  Not modelled: buckling (a string in compression still lies on the low
side), the bending stiffness (stiff string), the fluid's viscous drag, the block weight.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from drillstring.config import Config
from drillstring.fem.trajectory import WellPath

__all__ = ["FrictionProfile", "LoadCase", "SoftString", "StringSections", "load_cases",
           "run_in_hole", "soft_string"]


class LoadCase(NamedTuple):
    """One load case: ``sigma`` +1 pick-up, -1 slack-off, 0 rotating; ``rotating``: the
    friction goes into the torque; the tension (N) and torque (N m) at the bit."""

    name: str
    sigma: float
    rotating: bool
    bit_tension: float = 0.0
    bit_torque: float = 0.0


def load_cases(wob: float, tob: float) -> list[LoadCase]:
    """Pick-up, slack-off, rotating off bottom and drilling (on bottom, WOB N, TOB N m)."""
    return [LoadCase("pickup", 1.0, False), LoadCase("slackoff", -1.0, False),
            LoadCase("rotating", 0.0, True), LoadCase("drilling", 0.0, True, -wob, tob)]


@dataclass(frozen=True)
class StringSections:
    """What the soft string needs of each section, from the top down.

    Attributes
    ----------
    top : distance of each section's top from the top of the string, m
    length : total length L, m
    weight : buoyed weight per length w = (rho_s - rho_f) g A, N/m
    radius : contact radius r (half the tool-joint diameter), m
    """

    top: np.ndarray
    length: float
    weight: np.ndarray
    radius: np.ndarray

    @classmethod
    def of_config(cls, cfg: Config) -> StringSections:
        do = np.array([s.outer_diameter for s in cfg.sections])
        di = np.array([s.inner_diameter for s in cfg.sections])
        area = np.pi / 4.0 * (do**2 - di**2)
        joints = cfg.trajectory.tool_joint_diameters
        contact = np.asarray(joints, dtype=float) if joints else do
        lengths = np.array([s.length for s in cfg.sections])
        return cls(top=np.concatenate([[0.0], np.cumsum(lengths)[:-1]]), length=cfg.length,
                   weight=(cfg.material.density - cfg.fluid.density) * cfg.gravity * area,
                   radius=contact / 2.0)

    def at(self, x: np.ndarray) -> np.ndarray:
        """Section index at the distance x from the top of the string, m."""
        return np.clip(np.searchsorted(self.top, x, side="right") - 1, 0, self.top.size - 1)

    @property
    def buoyed_weight(self) -> float:
        """Buoyed weight of the whole string, N."""
        ends = np.append(self.top[1:], self.length)
        return float(np.sum(self.weight * (ends - self.top)))


@dataclass(frozen=True)
class FrictionProfile:
    """Sliding friction coefficient mu against the measured depth of the hole: ``default``
    outside the intervals [top_i, bottom_i] (m), ``values_i`` inside."""

    default: float
    tops: np.ndarray
    bottoms: np.ndarray
    values: np.ndarray

    @classmethod
    def of_config(cls, cfg: Config) -> FrictionProfile:
        t = cfg.trajectory
        return cls(t.friction_coefficient,
                   np.array([f.top for f in t.friction_intervals], dtype=float),
                   np.array([f.bottom for f in t.friction_intervals], dtype=float),
                   np.array([f.friction_coefficient for f in t.friction_intervals], dtype=float))

    @classmethod
    def uniform(cls, mu: float) -> FrictionProfile:
        empty = np.zeros(0)
        return cls(float(mu), empty, empty, empty)

    def at(self, md: np.ndarray) -> np.ndarray:
        md = np.asarray(md, dtype=float)
        mu = np.full(md.shape, self.default)
        for top, bottom, value in zip(self.tops, self.bottoms, self.values, strict=True):
            mu = np.where((md >= top) & (md < bottom), value, mu)
        return mu

    @property
    def ends(self) -> np.ndarray:
        return np.concatenate([self.tops, self.bottoms])


@dataclass(frozen=True)
class SoftString:
    """The soft-string solution of each load case along the string.

    Attributes
    ----------
    md : nodes from the top (0) to the bit, m
    cases : the load cases, in the order of the first axis below
    tension : effective tension T, N, shape (n_cases, n_nodes), positive in tension
    torque : torque M, N m, shape (n_cases, n_nodes)
    normal_force : normal force per length N, N/m, shape (n_cases, n_nodes)
    """

    md: np.ndarray
    cases: list[LoadCase]
    tension: np.ndarray
    torque: np.ndarray
    normal_force: np.ndarray

    def case(self, name: str) -> int:
        return [c.name for c in self.cases].index(name)


def _grid(breaks: np.ndarray, end: float, step: float) -> np.ndarray:
    """Nodes from 0 to ``end``: every break inside, and steps of at most ``step`` between."""
    b = np.unique(np.concatenate([[0.0, end], breaks[(breaks > 0.0) & (breaks < end)]]))
    pieces = [np.linspace(a, c, max(1, int(np.ceil((c - a) / step - 1e-9))) + 1)[:-1]
              for a, c in itertools.pairwise(b)]
    return np.concatenate([*pieces, [end]])


def _geometry(trajectory: WellPath, md_points: np.ndarray, md_mid: np.ndarray):
    """cos(theta), |dt/ds|^2, d cos(theta)/ds, sin^2(theta) at ``md_points`` (n_steps, 3,
    ...: the bottom, middle and top of each step), on the arc of the interval that holds the
    step's middle ``md_mid`` (n_steps, ...): a step across a station keeps one arc."""
    interval = np.broadcast_to(trajectory.interval(md_mid)[:, None], md_points.shape)
    t, dt = trajectory.tangent(md_points, interval)
    cos = t[..., 2]
    return cos, np.einsum("...i,...i->...", dt, dt), dt[..., 2], np.clip(1.0 - cos**2, 0, 1)


def _trailing(x: np.ndarray, ndim: int) -> np.ndarray:
    """``x`` with unit axes appended up to ``ndim`` axes (per-step data against the batch)."""
    return x.reshape(x.shape + (1,) * (ndim - x.ndim))


def _march(h, cos, a, b, c, w, r, mu, sigma, rotating, t_bit, m_bit, active=None):
    """RK4 from the bit (the last step) up: dT/du = w cos + sigma mu N, dM/du = rho mu N r
    with u = -s.  Geometry arrays (n_steps, 3, *batch), step data (n_steps, *batch) or
    (n_steps,); ``active`` (n_steps, *batch): steps inside the hole.  Returns T, M, N at the
    nodes, (n_steps + 1, *batch)."""
    n = h.size
    shape = np.broadcast(sigma, t_bit, mu[0], cos[0, 0]).shape
    tension = np.zeros((n + 1, *shape))
    torque = np.zeros_like(tension)
    normal = np.zeros_like(tension)
    T = np.broadcast_to(np.asarray(t_bit, dtype=float), shape).copy()
    M = np.broadcast_to(np.asarray(m_bit, dtype=float), shape).copy()
    # N^2 = T^2 a + 2 T w b + w^2 c = T (T a + b2) + c2; the products formed once, not per
    # Runge-Kutta stage (the march is a Python loop over the steps)
    w3 = _trailing(w.reshape(w.shape[0], 1, *w.shape[1:]), b.ndim)    # a stage axis
    b2, c2, wcos = 2.0 * w3 * b, w3 * w3 * c, w3 * cos
    sigma_mu = sigma * mu
    rho_mu_r = np.asarray(rotating, dtype=float) * mu * _trailing(r, mu.ndim)

    def normal_force(k, j, T):
        return np.sqrt(np.maximum(T * (T * a[k, j] + b2[k, j]) + c2[k, j], 0.0))

    tension[n], torque[n] = T, M
    normal[n] = normal_force(n - 1, 0, T)
    for k in range(n - 1, -1, -1):
        hk, sk, rk = h[k], sigma_mu[k], rho_mu_r[k]
        n1 = normal_force(k, 0, T)
        f1 = wcos[k, 0] + sk * n1
        n2 = normal_force(k, 1, T + 0.5 * hk * f1)
        f2 = wcos[k, 1] + sk * n2
        n3 = normal_force(k, 1, T + 0.5 * hk * f2)
        f3 = wcos[k, 1] + sk * n3
        n4 = normal_force(k, 2, T + hk * f3)
        f4 = wcos[k, 2] + sk * n4
        T_new = T + hk / 6.0 * (f1 + 2.0 * f2 + 2.0 * f3 + f4)
        M_new = M + hk / 6.0 * rk * (n1 + 2.0 * n2 + 2.0 * n3 + n4)
        n_top = normal_force(k, 2, T_new)
        if active is not None:
            T_new, M_new = np.where(active[k], T_new, T), np.where(active[k], M_new, M)
            n_top = np.where(active[k], n_top, 0.0)
        T, M = T_new, M_new
        tension[k], torque[k], normal[k] = T, M, n_top
    return tension, torque, normal


def soft_string(trajectory: WellPath, sections: StringSections, friction: FrictionProfile,
                cases: list[LoadCase], step: float = 5.0) -> SoftString:
    """Tension, torque and normal force along the string with its bit at the bottom of the
    string (md = L), for each load case; RK4 with steps of at most ``step`` m."""
    length = sections.length
    breaks = np.concatenate([trajectory.md, sections.top, friction.ends])
    md = _grid(breaks, length, step)
    top, bottom = md[:-1], md[1:]
    mid = 0.5 * (top + bottom)
    points = np.stack([bottom, mid, top], axis=1)
    cos, a, b, c = _geometry(trajectory, points, mid)
    sec = sections.at(mid)
    sigma = np.array([lc.sigma for lc in cases])
    tension, torque, normal = _march(
        np.diff(md), cos[..., None], a[..., None], b[..., None], c[..., None],
        sections.weight[sec], sections.radius[sec], friction.at(mid)[:, None], sigma,
        np.array([lc.rotating for lc in cases]), np.array([lc.bit_tension for lc in cases]),
        np.array([lc.bit_torque for lc in cases]))
    return SoftString(md=md, cases=list(cases), tension=tension.T, torque=torque.T,
                      normal_force=normal.T)


def run_in_hole(trajectory: WellPath, sections: StringSections, depths: np.ndarray,
                friction: np.ndarray, cases: list[LoadCase], step: float = 5.0
                ) -> tuple[np.ndarray, np.ndarray]:
    """Hook load (N) and surface torque (N m) with the bit at each of ``depths`` (m): the
    bottom ``depth`` metres of the string in the hole, for each uniform friction coefficient
    of ``friction`` and each load case; shapes (n_depths, n_friction, n_cases).  The
    broomstick plot of a run into the hole."""
    depths = np.asarray(depths, dtype=float)
    length = sections.length
    # u: distance above the bit; the section at u is the one at length - u from the top.
    # The steps are numbered from the top down (reversed), as _march expects.
    u = _grid(np.concatenate([length - sections.top, depths]), float(depths.max()), step)
    lo, hi = u[:-1][::-1], u[1:][::-1]
    mid = 0.5 * (lo + hi)
    sec = sections.at(length - mid)
    md_points = depths[None, None, :] - np.stack([lo, mid, hi], axis=1)[:, :, None]
    cos, a, b, c = _geometry(trajectory, md_points, depths[None, :] - mid[:, None])
    active = (hi[:, None] <= depths[None, :] + 1e-9)[:, :, None, None]
    expand = (slice(None), slice(None), slice(None), None, None)
    per_step = (slice(None), None, None, None)
    mu = np.asarray(friction, dtype=float)[None, None, :, None]
    tension, torque, _ = _march(
        hi - lo, cos[expand], a[expand], b[expand], c[expand], sections.weight[sec][per_step],
        sections.radius[sec][per_step], np.broadcast_to(mu, (lo.size, *mu.shape[1:])),
        np.array([lc.sigma for lc in cases]), np.array([lc.rotating for lc in cases]),
        np.array([lc.bit_tension for lc in cases]), np.array([lc.bit_torque for lc in cases]),
        active=active)
    return tension[0], torque[0]
