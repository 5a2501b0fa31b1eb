"""Convergence of the full model with the mesh and the reduced basis (Appendix E, E-1 to E-8).

The error measure is the Sobolev H1 norm along the string (E-1, E-2 with k = 1, p = 2),

    ||f||_{1,2} = ( ||f||^2 + ||df/dx||^2 )^(1/2),   ||f||^2 = int_0^L f(x)^2 dx,

applied at each stored instant t_i to the difference of two approximations of a field
u_r(x, t), r in {u, v, w, theta_x, theta_y, theta_z}:

    error_r(t) = ||u_r^ref(t) - u_r(t)||_{1,2} / ||u_r^ref(t)||_{1,2}        (E-3, E-6)
    ER_r       = (1/n_t) sum_i error_r(t_i)                                 (E-4, E-7)
    converged  : ER_r < 1e-3                                                (E-5, E-8)

For meshes the thesis compares each mesh m with the next coarser one m - 1 (E-3, normalised
by the finer); for the reduced basis it takes the finite-element response as the reference
(E-6).  Both are computed here: ``previous`` (E-3) and ``reference`` (against the finest case
of the study: the finest mesh, or the largest basis; ``all`` modes is the unreduced FE
response of that mesh).

The fields are the dynamic displacements about the prestressed state u - u_S = [Phi] q (the
axial rigid-body motion included; theta_x without the imposed rigid rotation Omega t, which is
identical in every case), or their velocities [Phi] q_dot.  They are evaluated with the
element shape functions (Appendix A), so different meshes are compared at the same physical
points: Gauss points (4 per interval, exact for the squared cubics) on the union of all the
meshes' nodes.  x is in m, so ||f|| is in [f] m^(1/2) and ||df/dx|| in [f] m^(-1/2); E-2 adds
them as printed.  Instants where the reference norm vanishes (t = 0 for fields at rest) are
left out of the mean.  A lateral field whose size is below 1e-3 of its partner's (w beside v
when the initial deflection lies in x-y and the x-z motion stays at round-off level) is
reported but left out of the maxima and of the criterion.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from drillstring.config import Config, ConfigError, with_overrides
from drillstring.fem.geometry import Mesh
from drillstring.fem.timoshenko import FIELDS, gauss, shape_functions

__all__ = ["CRITERION", "FIELDS", "ConvergenceStudy", "Variant", "common_grid", "field_operators",
           "h1_norm", "mean_error", "mesh_variants", "mode_variants", "negligible_fields",
           "parse_elements", "parse_modes", "relative_h1_error", "run_study"]

CRITERION = 1e-3  # (E-5), (E-8)
ALL_MODES = "all"
NEGLIGIBLE = 1e-3  # a lateral field below 1e-3 of its partner's size is left out of the maxima


# --- the measures (E-1 to E-8) -------------------------------------------------------------
def h1_norm(f: np.ndarray, df: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """||f||_{1,2} = (||f||^2 + ||f'||^2)^(1/2) along x, Eq. (E-2), at each instant.

    Parameters
    ----------
    f, df : field and its x-derivative at the quadrature points, shape (n_t, n_x)
    weights : quadrature weights, m, shape (n_x,) (sum = L)
    """
    return np.sqrt((f**2 + df**2) @ weights)


def relative_h1_error(f_ref: np.ndarray, df_ref: np.ndarray, f: np.ndarray, df: np.ndarray,
                      weights: np.ndarray) -> np.ndarray:
    """error(t) = ||f_ref - f||_{1,2} / ||f_ref||_{1,2}, Eqs. (E-3), (E-6), shape (n_t,).

    NaN where ||f_ref||_{1,2} = 0 (the ratio is undefined there; :func:`mean_error` skips it).
    """
    num = h1_norm(f_ref - f, df_ref - df, weights)
    den = h1_norm(f_ref, df_ref, weights)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), np.nan)


def mean_error(error: np.ndarray) -> float:
    """ER = (1/n_t) sum_i error(t_i), Eqs. (E-4), (E-7), over the instants where it is
    defined; NaN if none is."""
    e = np.asarray(error, dtype=float)
    ok = np.isfinite(e)
    return float(e[ok].mean()) if ok.any() else float("nan")


# --- common points and the fields of a run -------------------------------------------------
def common_grid(meshes: list[Mesh], n_gauss: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Gauss points x (m) and weights (m) on the union of the meshes' nodes.

    Every interval of the union lies inside one element of each mesh, so the fields of all
    the meshes are polynomials there and n_gauss = 4 integrates their squares exactly.
    """
    nodes = np.unique(np.round(np.concatenate([m.x for m in meshes]), 9))
    xi, wq = gauss(n_gauss)
    h = np.diff(nodes)
    x = (nodes[:-1, None] + h[:, None] * xi[None, :]).ravel()
    return x, (h[:, None] * wq[None, :]).ravel()


def field_operators(mesh: Mesh, basis: np.ndarray, x: np.ndarray) -> dict:
    """For each field r, matrices (A_r, D_r) of shape (n_x, n) such that u_r(x) = A_r q and
    du_r/dx(x) = D_r q, from the shape functions of Appendix A and the basis [Phi]
    (n_dof, n; 6 DOFs per node, order u, v, theta_z, w, theta_y, theta_x)."""
    e = np.clip(np.searchsorted(mesh.x, x, side="right") - 1, 0, mesh.n_elements - 1)
    xi = (x - mesh.x[e]) / mesh.length[e]
    ops = {r: (np.zeros((x.size, basis.shape[1])), np.zeros((x.size, basis.shape[1])))
           for r in FIELDS}
    for k in np.unique(e):
        sel = np.flatnonzero(e == k)
        N, dN = shape_functions(xi[sel], mesh.length[k:k + 1], mesh.shear_parameter[k:k + 1])
        block = basis[6 * k:6 * k + 12]
        for r in FIELDS:
            ops[r][0][sel] = getattr(N, r)[0] @ block
            ops[r][1][sel] = getattr(dN, r)[0] @ block / mesh.length[k]
    return ops


def negligible_fields(norms: dict, ratio: float = NEGLIGIBLE) -> list[str]:
    """Fields of a lateral pair, (v, w) or (theta_z, theta_y), whose mean reference norm is
    below ``ratio`` times its partner's: e.g. w when the string is deflected in x-y only and
    the x-z motion stays at round-off level; its relative error measures noise."""
    out = []
    for a, b in (("v", "w"), ("theta_z", "theta_y")):
        for f, g in ((a, b), (b, a)):
            if norms.get(f, 0.0) < ratio * norms.get(g, 0.0):
                out.append(f)
    return out


# --- the variants --------------------------------------------------------------------------
@dataclass(frozen=True)
class Variant:
    """One case of a study: a label, the overrides that make it and its size."""

    label: str
    overrides: tuple[str, ...]
    elements: tuple[int, ...]
    n_modes: int | None = None  # thesis count (rigid + lifting included); None: by frequency


def _split(total: int, counts: list[int]) -> tuple[int, ...]:
    """``total`` elements over the sections in proportion to ``counts`` (largest
    remainders, at least one per section)."""
    n = len(counts)
    if total < n:
        raise ConfigError(f"elements: {total} elements cannot mesh {n} sections",
                          parameter="elements")
    share = np.asarray(counts, float) / sum(counts) * total
    out = np.maximum(np.floor(share).astype(int), 1)
    while out.sum() < total:
        out[np.argmax(share - out)] += 1
    while out.sum() > total:
        out[np.argmax(np.where(out > 1, out - share, -np.inf))] -= 1
    return tuple(int(v) for v in out)


def _tokens(text: str, name: str) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise ConfigError(f"{name} = {text!r} is an empty list", parameter=name)
    return items


def _range(token: str, name: str) -> list[int]:
    parts = token.split(":")
    try:
        vals = [int(p) for p in parts]
    except ValueError:
        raise ConfigError(f"{name}: {token!r} is none of N, START:STOP:STEP or A+B (integers)",
                          parameter=name) from None
    if len(vals) == 1:
        return vals
    if len(vals) != 3 or vals[2] < 1 or vals[0] > vals[1]:
        raise ConfigError(f"{name}: {token!r} is not a range START:STOP:STEP with START <= "
                          "STOP and STEP >= 1", parameter=name)
    return list(range(vals[0], vals[1] + 1, vals[2]))


def parse_elements(text: str, cfg: Config) -> list[tuple[int, ...]]:
    """``20:80:4`` (inclusive), ``28,40,56,80`` (totals, split over the sections in the
    proportion of ``cfg``: 32 + 24 for the thesis) or ``16+12,32+24`` (per section)."""
    counts = [s.elements for s in cfg.sections]
    out: list[tuple[int, ...]] = []
    for tok in _tokens(text, "elements"):
        if "+" in tok:
            try:
                split = tuple(int(p) for p in tok.split("+"))
            except ValueError:
                raise ConfigError(f"elements: {tok!r} is not of the form A+B (integers)",
                                  parameter="elements") from None
            if len(split) != len(counts) or min(split) < 1:
                raise ConfigError(f"elements: {tok!r} needs {len(counts)} positive counts "
                                  "(one per section)", parameter="elements")
            out.append(split)
        else:
            out += [_split(n, counts) for n in _range(tok, "elements")]
    out = sorted(set(out), key=lambda s: (sum(s), s))
    if len(out) < 2:
        raise ConfigError(f"elements = {text!r} gives a single mesh; a convergence study "
                          "needs at least two", parameter="elements")
    return out


def parse_modes(text: str) -> list[int | str]:
    """``50,100,167`` or ``50:150:50`` (thesis counts, the two rigid-body modes included) and
    ``all`` (every mode: the unreduced finite-element response)."""
    out: set[int | str] = set()
    for tok in _tokens(text, "modes"):
        if tok.lower() == ALL_MODES:
            out.add(ALL_MODES)
        else:
            out.update(_range(tok, "modes"))
    ints = sorted(v for v in out if isinstance(v, int))
    res: list[int | str] = [*ints, *([ALL_MODES] if ALL_MODES in out else [])]
    if len(res) < 2:
        raise ConfigError(f"modes = {text!r} gives a single basis; a convergence study needs "
                          "at least two", parameter="modes")
    return res


def mesh_variants(cfg: Config, meshes: list[tuple[int, ...]],
                  max_frequency_hz: float | None) -> list[Variant]:
    """Meshes with the basis of every mode below ``max_frequency_hz`` (the same physical
    modes on every mesh; Appendix E: about 3 x the excitation frequency), or, when it is
    None or 0, the mode counts of ``cfg.simulation.modes`` on every mesh."""
    if len(meshes[0]) != len(cfg.sections):
        raise ConfigError(f"meshes: {meshes[0]} has {len(meshes[0])} counts for "
                          f"{len(cfg.sections)} sections", parameter="meshes")
    basis = (f"simulation.modes.max_frequency_hz={max_frequency_hz!r}",) \
        if max_frequency_hz else ()
    return [Variant(label="+".join(map(str, m)), elements=m,
                    overrides=(*(f"sections.{i}.elements={n}" for i, n in enumerate(m)),
                               *basis)) for m in meshes]


def mode_variants(cfg: Config, counts: list[int | str]) -> list[Variant]:
    """Bases of n modes as the thesis counts them (167 = 158 lateral + 4 torsional + 3 axial
    + the axial and torsional rigid-body modes): the axial and torsional counts of ``cfg`` and
    n - 2 - axial - torsional lateral modes; ``all``: every mode of the mesh."""
    m = cfg.simulation.modes
    fixed = 2 + m.axial + m.torsional
    elements = tuple(s.elements for s in cfg.sections)
    out = []
    for n in counts:
        if n == ALL_MODES:
            out.append(Variant(label="all", overrides=("simulation.modes.max_frequency_hz=1e12",),
                               elements=elements))
            continue
        if n < fixed:
            raise ConfigError(f"counts: {n} modes is fewer than the {fixed} rigid, axial and "
                              "torsional modes of simulation.modes", parameter="counts")
        out.append(Variant(label=str(n), elements=elements, n_modes=int(n),
                           overrides=(f"simulation.modes.lateral={n - fixed}",
                                      "simulation.modes.max_frequency_hz=0.0")))
    return out


# --- running ---------------------------------------------------------------------------------
def _run_one(cfg: Config, t_end: float, quantity: str) -> dict:
    """Simulate one variant (in a worker process); plain arrays back."""
    from threadpoolctl import threadpool_limits

    from drillstring.dynamics.full import FullString

    with threadpool_limits(limits=1):
        fs = FullString(cfg)
        resp = fs.simulate(t_end=t_end)
    ds = resp.dataset
    state = ds.q.values if quantity == "displacement" else ds.q_dot.values
    return {"time": ds.time.values, "state": state, "basis": fs.reduced_model.reduced.basis,
            "status": resp.status, "wall_time_s": resp.wall_time_s,
            "mean_rop_m_s": float(ds.rop.mean()), "columns": int(state.shape[1])}


@dataclass
class ConvergenceStudy:
    """Result of :func:`run_study`: one record per variant, in increasing size.

    records[i] : label, elements, n_modes (thesis count: basis columns + the lifting),
        columns, status, wall_time_s, reference (ER_r against the finest case, E-4/E-7),
        previous (ER_r against the next coarser case, normalised by this one, E-3/E-4;
        absent for the first), max_reference / max_previous (the largest ER_r over the
        fields that are not negligible), converged (max_reference < 1e-3, E-5 / E-8)
    reference_norm[r] : time mean of ||u_r^ref||_{1,2} (the size of each field)
    negligible : the fields left out of the maxima (:func:`negligible_fields`)
    """

    kind: str
    quantity: str
    t_end: float
    reference: str
    t_from: float = 0.0
    records: list[dict] = field(default_factory=list)
    reference_norm: dict = field(default_factory=dict)
    negligible: list = field(default_factory=list)
    n_instants: int = 0
    n_points: int = 0
    wall_time_s: float = 0.0

    def to_dict(self) -> dict:
        return {**dataclasses.asdict(self), "criterion": CRITERION, "fields": list(FIELDS)}


def run_study(cfg: Config, variants: list[Variant], kind: str, t_end: float = 20.0,
              quantity: str = "displacement", workers: int = 1, t_from: float = 0.0,
              progress=None) -> ConvergenceStudy:
    """Run every variant (in ``workers`` processes) over [0, t_end] s and compute the
    H1 errors (E-3 to E-8) of the fields against the last (finest) variant and between
    consecutive variants, averaged over the stored instants t_i >= t_from.

    Raises
    ------
    ConfigError for an invalid variant; IntegrationError / ValueError from a failed run.
    """
    if quantity not in ("displacement", "velocity"):
        raise ConfigError(f"quantity must be 'displacement' or 'velocity', got {quantity!r}")
    start = time.perf_counter()
    cfgs = [with_overrides(cfg, list(v.overrides)) for v in variants]
    results: list[dict | None] = [None] * len(variants)
    if progress:
        progress(0, len(cfgs))
    if workers <= 1:
        for i, c in enumerate(cfgs):
            results[i] = _run_one(c, t_end, quantity)
            if progress:
                progress(i + 1, len(cfgs))
    else:
        with cf.ProcessPoolExecutor(max_workers=workers) as pool:
            futs = {pool.submit(_run_one, c, t_end, quantity): i for i, c in enumerate(cfgs)}
            for k, fut in enumerate(cf.as_completed(futs)):
                results[futs[fut]] = fut.result()
                if progress:
                    progress(k + 1, len(cfgs))
    res: list[dict] = [r for r in results if r is not None]
    n_t = min(r["time"].size for r in res)
    t = res[0]["time"][:n_t]
    if any(not np.allclose(r["time"][:n_t], t) for r in res):
        raise ValueError("the variants were not stored at the same instants (same "
                         "simulation.time_step and output_interval needed)")
    keep = np.flatnonzero(t >= t_from - 1e-9)
    if keep.size == 0:
        raise ConfigError(f"t_from = {t_from} s is after the last stored instant (the runs "
                          f"end at {t[-1]:g} s)", parameter="t_from")
    meshes = [Mesh.from_config(c) for c in cfgs]
    x, w = common_grid(meshes)
    study = ConvergenceStudy(kind=kind, quantity=quantity, t_end=float(t_end),
                             t_from=float(t_from), reference=variants[-1].label,
                             n_instants=int(keep.size),
                             n_points=int(x.size))
    ops = [field_operators(m, r["basis"], x) for m, r in zip(meshes, res, strict=True)]
    errs_ref: list[dict] = [{} for _ in variants]
    errs_prev: list[dict] = [{} for _ in variants]
    for r in FIELDS:
        vals = [(s["state"][keep] @ o[r][0].T, s["state"][keep] @ o[r][1].T)
                for s, o in zip(res, ops, strict=True)]
        f_ref, d_ref = vals[-1]
        study.reference_norm[r] = float(np.mean(h1_norm(f_ref, d_ref, w)))
        for i, (f, d) in enumerate(vals):
            errs_ref[i][r] = mean_error(relative_h1_error(f_ref, d_ref, f, d, w))
            if i > 0:
                errs_prev[i][r] = mean_error(relative_h1_error(f, d, *vals[i - 1], w))
        del vals
    study.negligible = negligible_fields(study.reference_norm)
    judged = [f for f in FIELDS if f not in study.negligible]
    for i, (v, r) in enumerate(zip(variants, res, strict=True)):
        worst = max(errs_ref[i][f] for f in judged)
        rec = {"label": v.label, "elements": list(v.elements),
               "total_elements": int(sum(v.elements)), "columns": r["columns"],
               "n_modes": r["columns"] + 1, "status": r["status"],
               "wall_time_s": round(r["wall_time_s"], 3), "mean_rop_m_s": r["mean_rop_m_s"],
               "reference": errs_ref[i], "max_reference": worst,
               "converged": bool(worst < CRITERION)}
        if i > 0:
            rec["previous"] = errs_prev[i]
            rec["max_previous"] = max(errs_prev[i][f] for f in judged)
        study.records.append(rec)
    study.wall_time_s = round(time.perf_counter() - start, 3)
    return study

