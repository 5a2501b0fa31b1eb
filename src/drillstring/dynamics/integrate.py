"""Time integration of a reduced model with the bit-rock law (Appendix D) -> Response.

Implicit Newmark, average acceleration (alpha_NM = 1/4, delta_NM = 1/2), with either the
fixed-point iterations of Appendix D or Newton iterations on the exact Jacobian of the bit-rock
law; a step whose iterations do not converge is halved (up to 12 times) before the run fails
with a clear error naming the time.
"""

from __future__ import annotations

import itertools
import time as _time
import warnings
from dataclasses import dataclass

import numba
import numpy as np
import xarray as xr
from numba.core.errors import NumbaIRAssumptionWarning
from tqdm.auto import tqdm

from drillstring.config import BitRock, Simulation
from drillstring.dynamics.kernels import driver, newmark
from drillstring.dynamics.reduced import ReducedModel
from drillstring.dynamics.xarray_dask import defer_dask_array_import, defer_dask_import
from drillstring.interactions.bit.laws import law_parameters, with_history

defer_dask_array_import()   # the responses are NumPy arrays: no dask.array import for them
defer_dask_import()         # nor a dask import, while nothing else imports it

__all__ = ["IntegrationError", "Response", "diverged", "finished", "integrate", "load_compiled",
           "not_converged", "output_times", "progress_bar", "response_dataset", "run_chunks",
           "step_chunks", "stepping_of"]


class IntegrationError(RuntimeError):
    """The time integration could not continue (message names the time and the cause)."""


@dataclass
class Response:
    """Result of a simulation: an xarray Dataset with dims (time,) and (time, mode), plus the
    run's status.  ``dataset`` attributes hold units, the configuration and the solver."""

    dataset: xr.Dataset
    status: str
    lift_off_time: float | None
    lift_off_count: int
    n_steps: int
    wall_time_s: float

    def to_netcdf(self, path) -> None:
        self.dataset.to_netcdf(path)


def step_chunks(n_steps: int, out_every: int, most: int = 100) -> np.ndarray:
    """Step bounds of the compiled calls: whole output intervals, at most ``most`` chunks, so
    that a progress bar can follow a long run."""
    n_chunks = min(most, max(1, n_steps // (out_every * 10)))
    bounds = np.linspace(0, n_steps // out_every, n_chunks + 1).round().astype(int) * out_every
    bounds[-1] = n_steps
    return bounds


def progress_bar(t_end: float, show: bool, desc: str):
    """Progress bar in simulated seconds."""
    return tqdm(total=round(t_end, 6), unit="s", disable=not show, leave=False, desc=desc,
                bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")


def load_compiled(kernel, *args) -> None:
    """Load the numba kernel ``kernel`` for the types of ``args`` (from numba's cache on disk,
    or compile it), without running it.

    Called before the clock of ``wall_time_s`` starts, so that it measures the time stepping
    only: in a fresh process the first call of a cached kernel spends ~0.2 s loading it, five
    times the 100 s axial-torsional run itself.  Once loaded for arguments of the same kinds
    (:func:`_kinds`) nothing is done: numba's typing of the arguments alone costs about 1 % of
    a Monte Carlo realisation.
    """
    key = (id(kernel), _kinds(args))
    if key not in _LOADED:
        kernel.compile(tuple(numba.typeof(x) for x in args))
        _LOADED.add(key)


#: (id of a kernel, kinds of its arguments) already loaded by :func:`load_compiled`
_LOADED: set[tuple] = set()


def _kinds(x) -> tuple | type:
    """What numba's type of ``x`` depends on (an array's dtype, dimensions, layout, whether
    it is writeable and aligned; a tuple's class and items; a scalar's class, and an int's
    size), at least as finely: a kind met before has the same numba type."""
    if isinstance(x, np.ndarray):
        f = x.flags
        return (x.dtype, x.ndim, f.c_contiguous, f.f_contiguous, f.writeable, f.aligned)
    if isinstance(x, tuple):
        return (type(x), *(_kinds(item) for item in x))
    if type(x) is int:     # int64, or uint64 from 2**63 on
        return (int, x.bit_length() < 64)
    return type(x)


def not_converged(event: float, sim: Simulation, hint: str) -> IntegrationError:
    """The error of a step that did not converge even after the halvings (names the time)."""
    return IntegrationError(
        f"time integration failed at t = {event:.6g} s: the {sim.scheme} iterations did not "
        f"converge within {sim.max_iterations} iterations even after {driver.MAX_HALVINGS} "
        f"halvings of the step {sim.time_step:g} s; try a smaller {hint}")


def diverged(event: float) -> IntegrationError:
    """The error of a response that became NaN or infinite (a linear solve of a compiled step
    met non-finite values), naming the time."""
    return IntegrationError(
        f"time integration failed at t = {event:.6g} s: the response became NaN or infinite "
        "(it diverged); try a smaller simulation.time_step, or check the configuration")



def run_chunks(advance, bundles: tuple, st: np.ndarray, stepping, bounds: np.ndarray,
               bar) -> tuple[int, int, float, float]:
    """Run a model's compiled ``advance`` (the shared driver of :mod:`.kernels.driver`) over
    the step chunks ``bounds``, from the one stored row at t = 0, updating ``bar``.  The
    kernel is loaded before the clock of ``wall_time_s`` starts; a solve that meets NaN is a
    diverged response (:func:`diverged`).  Returns (rows stored, driver status, time of the
    event or -1, wall time of the stepping, s)."""
    stored, status, event = 1, driver.STEP_OK, -1.0
    load_compiled(advance, *bundles, st, stored, 1, stepping)
    start = _time.perf_counter()
    for k0, k1 in itertools.pairwise(bounds):
        try:
            res = advance(*bundles, st, stored, int(k1 - k0), stepping)
        except np.linalg.LinAlgError:     # a solve met NaN: the response diverged
            bar.close()
            raise diverged(float(st[driver.TIME])) from None
        stored, status, event = res.rows, res.status, res.event
        bar.update(round((k1 - k0) * stepping.dt, 6))
        if status != driver.STEP_OK:
            break
    bar.close()
    return stored, status, event, _time.perf_counter() - start

def integrate(model: ReducedModel, sim: Simulation, bitrock: BitRock,
              t_end: float | None = None, progress: bool = False,
              bitrock_germ: np.ndarray | None = None) -> Response:
    """Integrate the reduced model from rest about u_S (q(0) = 0, every point moving down at
    the initial axial speed and turning at Omega) over [0, t_end] (default ``sim.t_end``).

    Raises
    ------
    IntegrationError
        when a step does not converge even after 12 halvings (names the time).
    """
    t_end, n_steps, stepping = stepping_of(sim, t_end)
    out_every = stepping.out_every
    p = with_history(law_parameters(bitrock, bitrock_germ), bitrock, 0.0,
                     float(model.bit_axial @ model.initial_velocity),
                     float(model.top_speed + model.bit_rotation @ model.initial_velocity))
    kernel = newmark.bundle(model.mass, model.damping, model.stiffness, model.source,
                            model.bit_axial, model.bit_rotation, model.top_speed,
                            model.static_bit_force, p)
    if bitrock.law == "rgd":     # a law with a state: the step that keeps it
        kernel = newmark.Regenerative(*kernel)
    n = model.size
    q = np.zeros(n)
    v = model.initial_velocity.copy()
    n_out = n_steps // out_every + 1
    out = newmark.Output(q=np.zeros((n_out, n)), v=np.zeros((n_out, n)), f=np.zeros(n_out),
                         t=np.zeros(n_out), contact=np.zeros(n_out, dtype=np.int8))
    try:
        init = newmark.initial_state(kernel, q, v)
    except np.linalg.LinAlgError:
        raise diverged(0.0) from None
    state = newmark.State(q, v, init.a)
    trial = newmark.State(np.empty(n), np.empty(n), np.empty(n))
    st = init.st
    out.q[0], out.v[0], out.f[0], out.t[0], out.contact[0] = q, v, init.f_bit, init.t_bit, 1
    # without a progress bar, a compiled call per million steps (~0.4 s): every return needs
    # the GIL back, which a busy thread (the Monte Carlo writer) may hold for a switch interval
    bounds = step_chunks(n_steps, out_every, 100 if progress else 1 + n_steps // 10**6)
    with warnings.catch_warnings():
        # the step is inlined into the loop (kernels/newmark.py: a call costs a third of the
        # run); numba's pedantic SSA check then warns about loop variables at compile time
        warnings.simplefilter("ignore", NumbaIRAssumptionWarning)
        stored, status, event, wall = run_chunks(newmark.advance, (kernel, state, trial, out),
                                                 st, stepping, bounds,
                                                 progress_bar(t_end, progress, "simulating"))
    t = output_times(status, event, stored, out_every, sim,
                     "simulation.time_step or scheme = 'newton'")
    qs, vs, fs, ts, cs = (x[:stored] for x in out)
    ds = response_dataset(model, sim, st, t, qs, vs, fs, ts, cs)
    return finished(ds, status, st, n_steps, wall)


def stepping_of(sim: Simulation, t_end: float | None, bit_rock: bool = True
                ) -> tuple[float, int, driver.Stepping]:
    """(t_end, number of steps, the driver's Stepping) of the settings ``sim`` over
    [0, t_end] (default ``sim.t_end``), the bit-rock law acting or not (``bit_rock``).

    Raises
    ------
    IntegrationError
        when t_end is shorter than one time step.
    """
    t_end = sim.t_end if t_end is None else t_end
    dt = sim.time_step
    n_steps = round(t_end / dt)
    if n_steps < 1:
        raise IntegrationError(f"t_end ({t_end} s) is shorter than one time step ({dt} s)")
    return t_end, n_steps, driver.Stepping(
        dt=dt, out_every=max(1, round(sim.output_interval / dt)), tolerance=sim.tolerance,
        max_iterations=sim.max_iterations, newton=sim.scheme == "newton", bit_rock=bit_rock,
        bounce=sim.lift_off == "bounce")


def output_times(status: int, event: float, stored: int, out_every: int, sim: Simulation,
                 remedy: str) -> np.ndarray:
    """Times (s) of the ``stored`` output rows of a run that ended with the driver's
    ``status`` at ``event``; the last row of a stop at lift-off is the lift-off instant.

    Raises
    ------
    IntegrationError
        when a step did not converge (:func:`not_converged`, naming ``remedy``).
    """
    if status == driver.STEP_NOT_CONVERGED:
        raise not_converged(event, sim, remedy)
    t = np.arange(stored) * out_every * sim.time_step
    if status == driver.STEP_LIFTED_OFF:
        t[-1] = event
    return t


def finished(ds: xr.Dataset, status: int, st: np.ndarray, n_steps: int, wall: float
             ) -> Response:
    """The Response of a run that ended with the driver's ``status`` and scalar state ``st``."""
    first = st[driver.FIRST_LIFT]
    return Response(dataset=ds, status="ok" if status == driver.STEP_OK else "lifted-off",
                    lift_off_time=None if first < 0 else float(first),
                    lift_off_count=int(st[driver.N_LIFT]), n_steps=n_steps, wall_time_s=wall)


def response_dataset(model: ReducedModel, sim: Simulation, st: np.ndarray, t: np.ndarray,
                     qs: np.ndarray, vs: np.ndarray, fs: np.ndarray, ts: np.ndarray,
                     cs: np.ndarray) -> xr.Dataset:
    """The response Dataset of the stored rows (q, q', f_bit, t_bit, contact at times t) of a
    reduced model, with the driver's counters ``st`` in the attributes."""
    dt = sim.time_step
    omega_bit = model.top_speed + vs @ model.bit_rotation
    ds = xr.Dataset(
        {"q": (("time", "mode"), qs, {"units": "generalised (mass-normalised modes)",
                                      "long_name": "reduced coordinates"}),
         "q_dot": (("time", "mode"), vs, {"units": "generalised / s"}),
         "bit_displacement": ("time", qs @ model.bit_axial,
                              {"units": "m", "long_name": "axial bit displacement about u_S"}),
         "rop": ("time", vs @ model.bit_axial,
                 {"units": "m/s", "long_name": "rate of penetration u_dot_bit"}),
         "bit_speed": ("time", omega_bit, {"units": "rad/s", "long_name": "omega_bit"}),
         "bit_rotation": ("time", model.top_speed * t + qs @ model.bit_rotation,
                          {"units": "rad", "long_name": "rotation of the bit theta_bit"}),
         "weight_on_bit": ("time", -fs, {"units": "N", "long_name": "-f_bit (3-31)"}),
         "torque_on_bit": ("time", -ts, {"units": "N m", "long_name": "-t_bit (3-31)"}),
         "in_contact": ("time", cs, {"units": "1", "long_name": "bit on the rock"})},
        coords={"time": ("time", t, {"units": "s"}),
                "mode": np.arange(model.size),
                "mode_frequency": ("mode", model.modes.frequency_hz, {"units": "Hz"}),
                "mode_type": ("mode", np.array(model.modes.types, dtype=str))},
        attrs={"scheme": sim.scheme, "time_step_s": dt,
               "iterations": int(st[driver.ITERATIONS]),
               "step_halvings": int(st[driver.HALVINGS]), "top_speed_rad_s": model.top_speed,
               "static_bit_force_n": model.static_bit_force, "lift_off": sim.lift_off})
    return ds
