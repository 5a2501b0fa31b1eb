"""The uncertainty of an ensemble and one realisation of it (Sections 4.1-4.4).

A realisation is a pure function (model, uncertainty levels, seed, index) -> response: its
generator is ``SeedSequence(seed, spawn_key=(index,))`` (the index-th child of
``SeedSequence(seed).spawn``), so the numbers do not depend on the number of workers or on the
order in which realisations finish.
"""

from __future__ import annotations

import math
import time
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from drillstring.config import ConfigError
from drillstring.dynamics.integrate import IntegrationError
from drillstring.post.top_drive import top_drive_status
from drillstring.stochastic.adapters import adapter_for
from drillstring.stochastic.random_matrices import (
    dispersion_bound,
    random_reduced_matrices,
    se_plus,
    valid_dispersion,
)
from drillstring.stochastic.store import (
    DONE,
    FAILED,
    INTEGRATION_FAILED,
    LIFTED_OFF,
    MEASURES_UNDEFINED,
    NO_FAILURE,
    NOT_DRILLING,
    TOP_DRIVE_OFF,
)

__all__ = ["Uncertainty", "draws", "friction_factor", "realisation"]


@dataclass(frozen=True)
class Uncertainty:
    """Dispersion parameters: delta_G of the bit-rock law (4-16) and delta_M, delta_C, delta_K
    of the reduced matrices (4-7); ``friction``: the coefficient of variation delta_f of a
    random factor on the friction coefficients along a deviated string (mu_k and mu_s of
    every node, one factor for the cased and the open hole alike: docs/deviated-dynamics.md
    says why), Gamma-distributed with mean 1, shape 1/delta_f^2
    and scale delta_f^2 (positive; the maximum-entropy law of a positive factor of given
    mean and dispersion, as the diagonal of the SE+ germs)."""

    bitrock: float = 0.0
    mass: float = 0.0
    damping: float = 0.0
    stiffness: float = 0.0
    friction: float = 0.0

    def check(self, n_modes: int) -> None:
        """Each dispersion within the range of its SE+ ensemble (4-7, 4-16): the 2 x 2 germ of
        the bit-rock law, ``n_modes`` x ``n_modes`` reduced mass and damping matrices and the
        stiffness without its rigid-body mode.

        Raises
        ------
        ConfigError : naming the attribute, e.g. ``uncertainty.bitrock``.
        """
        if not (math.isfinite(self.friction) and self.friction >= 0.0):
            raise ConfigError(f"uncertainty.friction = {self.friction} must be >= 0 (the "
                              "coefficient of variation of the friction factor)",
                              parameter="uncertainty.friction")
        for name, d, n in (("bitrock", self.bitrock, 2), ("mass", self.mass, n_modes),
                           ("damping", self.damping, n_modes),
                           ("stiffness", self.stiffness, n_modes - 1)):
            if not valid_dispersion(d, n):
                raise ConfigError(f"uncertainty.{name} = {d} is outside "
                                  f"[0, {dispersion_bound(n):.4f}) for SE+ of dimension {n} "
                                  "(delta < sqrt((n+1)/(n+5)))", parameter=f"uncertainty.{name}")


def friction_factor(dispersion: float, rng: np.random.Generator) -> float:
    """The random factor on the friction coefficients along the string: Gamma of mean 1 and
    coefficient of variation ``dispersion`` (1 when it is 0, drawing nothing)."""
    if dispersion == 0.0:
        return 1.0
    return float(rng.gamma(1.0 / dispersion**2, dispersion**2))


def draws(adapter, uncertainty: Uncertainty, seed: int, index: int
          ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray], float]:
    """The random inputs of realisation ``index`` of the model of ``adapter``
    (:mod:`drillstring.stochastic.adapters`): [G_b] (4-15), (M_r, C_r, K_r) (4-2) and the
    friction factor (:func:`friction_factor`), drawn in that order from
    ``SeedSequence(seed, spawn_key=(index,))``; nothing is integrated."""
    mass, damping, stiffness = adapter.matrices()
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    # the eigen-decompositions of large reduced matrices (full model: 166) depend on the BLAS
    # thread count at round-off: one thread, as in the Dask workers
    with threadpool_limits(limits=1) if adapter.single_blas_thread else nullcontext():
        germ = se_plus(2, uncertainty.bitrock, 1, rng)[0]
        matrices = random_reduced_matrices(mass, damping, stiffness,
                                           (uncertainty.mass, uncertainty.damping,
                                            uncertainty.stiffness), rng,
                                           factors=adapter.factors)
    return germ, matrices, friction_factor(uncertainty.friction, rng)


def realisation(model, uncertainty: Uncertainty, seed: int, index: int) -> dict:
    """Simulate realisation ``index``: random [G_b] (4-15), random M_r, C_r, K_r (4-2) and
    the friction factor (:func:`friction_factor`), drawn in that order from the index's own
    generator (:func:`draws`); the factor is in the row (``friction_factor``, stored where it
    is random).

    ``model`` is an :class:`~drillstring.dynamics.axial_torsional.AxialTorsionalString`, a
    :class:`~drillstring.dynamics.full.FullString` or their adapter
    (:mod:`drillstring.stochastic.adapters`), which runs the solver and gives the rows."""
    adapter = adapter_for(model)
    spec = adapter.spec
    germ, (m, c, k), friction = draws(adapter, uncertainty, seed, index)
    out = {"index": index, "status": DONE, "failure": NO_FAILURE, "reason": "", "germ": germ,
           "friction_factor": friction}
    start = time.perf_counter()
    try:
        response = adapter.simulate(germ, (m, c, k), friction_factor=friction)
    except IntegrationError as err:
        return {**out, "status": FAILED, "failure": INTEGRATION_FAILED, "reason": str(err)}
    ds = response.dataset
    out["series"] = {q: ds.variables[q].values for q in (*spec.series, *spec.fields)}
    if response.status != "ok":
        return {**out, "status": FAILED, "failure": LIFTED_OFF,
                "reason": f"bit lifted off at t = {response.lift_off_time:.4g} s"}
    cfg = adapter.config        # with a top drive: is it holding its set point?
    _, reason = top_drive_status(ds.variables["time"].values, ds.get("top_drive_speed"),
                                 tuple(cfg.simulation.window),
                                 2 * math.pi * cfg.operation.top_speed_hz)
    if reason is not None:
        return {**out, "status": FAILED, "failure": TOP_DRIVE_OFF, "reason": reason}
    try:
        out["summary"] = adapter.summarize(response)
    except ValueError as err:
        return {**out, "status": FAILED, "failure": MEASURES_UNDEFINED, "reason": str(err)}
    # measures that exist may still not describe drilling: a bit that lifted off at the
    # first step and bounces, one off the rock, a stuck one, a non-finite response (off
    # bottom: a stuck or non-finite one)
    status, reason = adapter.status(response)
    if status != "ok":
        return {**out, "status": FAILED, "failure": NOT_DRILLING, "reason": f"{status}: {reason}"}
    out["wall_time_s"] = time.perf_counter() - start
    return out
