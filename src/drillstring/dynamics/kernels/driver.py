"""The time-stepping driver of both models (Appendix D): one compiled loop.

:func:`advance` takes n_steps steps of dt of the implicit average-acceleration Newmark scheme
and owns everything that is not the physics of a step:

* **step halving**: a step whose iterations do not converge is retried with half the step, up
  to MAX_HALVINGS times; sub-steps are counted in integer units of dt / 2^MAX_HALVINGS, so
  that they add up to dt exactly;
* **lift-off and bounce** of the bit (not modelled in the thesis): when the law would pull the
  bit (f_bit > 0) the bit leaves the rock; with ``bounce`` the rock is a unilateral contact
  (no force until the bit comes back down to the hole bottom, which stays where the bit left
  it), otherwise the run stops at the lift-off instant.  A step across a contact switch is
  redone with the new contact state;
* **output sampling**: a row every ``out_every`` steps.

A model supplies four plain functions over its own bundles (numba-compatible NamedTuples:
``model`` its constant arrays, ``state``/``trial`` the Newmark state (q, q', q'', ...) at the
start and at the end of a step, ``out`` the output arrays, with a field ``q`` (rows, n)) and
registers them for its bundle's class with :func:`register`:

``prepare(model, h) -> plan``
    what a step of size h needs, computed once per step size (K_eff^-1 products, D-4);
``step(model, plan, stepping, state, trial, h, contact, st) -> StepResult``
    one Newmark step of size h from ``state`` into ``trial``, the bit on the rock or not
    (``contact``); it adds its iteration counts to ``st``;
``accept(model, state, trial, h, st)``
    state <- trial, with the model's own tallies;
``record(model, out, row, src, f_bit, t_bit, contact)``
    output row ``row`` from ``src`` (a state, or the trial of a lift-off).

The loop calls them through the generic functions of the same names, which dispatch on the
class of ``model`` at compile time (``numba.extending.overload``) and are inlined into it: keep
a model's functions to assignments, loops and calls of its compiled kernels (numba warns,
NumbaIRAssumptionWarning, when inlined code merges values from branches).  The loop itself
is inlined into each model's cached entry point
(:func:`drillstring.dynamics.kernels.newmark.advance`,
:func:`drillstring.dynamics.kernels.full.advance`), so it is compiled once per model, and it
runs on borrowed views of the bundles (:func:`borrow`): passing them costs no reference
counting.  numba checks a cache against its own source file only: after an edit of this file
remove the caches (``find src -name '*.nb[ic]' -delete``).

Passing the model's functions to the loop as arguments instead would make the entry points
uncacheable (numba embeds the address of a function passed as a value, a "dynamic global",
and recompiles in every process); a separate compiled loop would be optimised twice (numba
optimises each function again with everything it calls).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

from numba import njit, types
from numba.core import cgutils, ir_utils
from numba.extending import intrinsic, overload

__all__ = ["CONTACT", "FIRST_LIFT", "HALVINGS", "HOLE", "ITERATIONS", "MAX_HALVINGS",
           "N_LIFT", "STEP_LIFTED_OFF", "STEP_NOT_CONVERGED", "STEP_OK", "ST_SIZE", "TIME",
           "Advance", "ModelFunctions", "StepResult", "Stepping", "accept", "advance", "borrow",
           "prepare", "record", "register", "step"]

# status of a call of advance (STEP_: not the stores' run status, stochastic/store.py)
STEP_OK, STEP_LIFTED_OFF, STEP_NOT_CONVERGED = 0, 1, 2
MAX_HALVINGS = 12
# layout of the driver's scalar state st (a model may append its own counters after ST_SIZE):
# time, bit on the rock (1/0), hole bottom (axial bit displacement, m), first lift-off time
# (-1: none), lift-off count, iterations, halvings
TIME, CONTACT, HOLE, FIRST_LIFT, N_LIFT, ITERATIONS, HALVINGS, ST_SIZE = range(8)


class Stepping(NamedTuple):
    """Settings of the stepping, common to the models."""

    dt: float              # time step, s
    out_every: int         # steps between output rows
    tolerance: float       # relative convergence tolerance of a step's iterations
    max_iterations: int    # iterations of a step before it is halved
    newton: bool           # Newton (True) or the fixed point of Appendix D
    bit_rock: bool         # the bit-rock law acts: lift-off and the hole bottom are tracked
    bounce: bool           # at lift-off: unilateral contact (True) or stop the run


class StepResult(NamedTuple):
    """What the driver needs from a step."""

    converged: bool
    f_bit: float           # bit force at the end of the step, N (> 0: the law pulls)
    t_bit: float           # bit torque, N m
    u_bit: float           # axial bit displacement at the end of the step, m


class Advance(NamedTuple):
    """Result of :func:`advance`."""

    status: int            # STEP_OK, STEP_LIFTED_OFF or STEP_NOT_CONVERGED
    rows: int              # output rows stored so far
    event: float           # time of the lift-off (``bounce`` False) or of the failure, s; -1


def _borrowed(context, builder, ty, value):
    """``value`` of numba type ``ty`` with every array in it made a borrowed view (meminfo
    NULL: reference counting skips it); other members keep their (incremented) reference."""
    if isinstance(ty, types.Array):
        meminfo = builder.extract_value(value, 0)
        return builder.insert_value(value, cgutils.get_null_value(meminfo.type), 0)
    if isinstance(ty, types.BaseTuple):
        for i, member in enumerate(ty.types):
            value = builder.insert_value(
                value, _borrowed(context, builder, member, builder.extract_value(value, i)), i)
        return value
    context.nrt.incref(builder, ty, value)
    return value


@intrinsic
def borrow(typingctx, bundle):
    """``bundle`` (an array, or a tuple or NamedTuple holding arrays) with its arrays as
    borrowed views: the same data, not reference-counted.

    numba counts the references to an array (atomic operations) whenever a variable takes it,
    and an inlined function takes every array of the bundles it is given: at each step, the
    axial-torsional case would run 1.7 times slower.  The owner must outlive the views: borrow
    arguments, or a value used after the views.  numba's alias analysis is told that the
    result aliases the argument (:func:`_borrow_aliases`)."""
    def codegen(context, builder, signature, args):
        return _borrowed(context, builder, signature.args[0], args[0])
    return bundle(bundle), codegen


def _borrow_aliases(lhs, args, alias_map, arg_aliases):
    """For numba's alias analysis: the result of :func:`borrow` aliases its argument (else
    the dead-code elimination takes it for a new object and drops writes into it that are not
    read again, e.g. the output rows)."""
    if args[0].name in arg_aliases:
        arg_aliases.add(lhs)
    else:
        alias_map.setdefault(args[0].name, set()).add(lhs)
        alias_map.setdefault(lhs, set()).add(args[0].name)


ir_utils.alias_func_extensions[("borrow", __name__)] = _borrow_aliases


class ModelFunctions(NamedTuple):
    """A model's part of the stepping (module docstring), plain Python functions."""

    prepare: Callable
    step: Callable
    accept: Callable
    record: Callable


_MODELS: dict[type, ModelFunctions] = {}


def register(cls: type, functions: ModelFunctions) -> None:
    """Make ``functions`` the model functions of bundles (``model``) of class ``cls``."""
    _MODELS[cls] = functions


def prepare(model, h):
    """What a step of size h needs (the model's ``prepare``)."""
    return _MODELS[type(model)].prepare(model, h)


def step(model, plan, stepping, state, trial, h, contact, st):
    """One step of size h from ``state`` into ``trial`` (the model's ``step``)."""
    return _MODELS[type(model)].step(model, plan, stepping, state, trial, h, contact, st)


def accept(model, state, trial, h, st):
    """state <- trial (the model's ``accept``)."""
    return _MODELS[type(model)].accept(model, state, trial, h, st)


def record(model, out, row, src, f_bit, t_bit, contact):
    """Output row ``row`` from ``src`` (the model's ``record``)."""
    return _MODELS[type(model)].record(model, out, row, src, f_bit, t_bit, contact)


def _implementation(model, name: str):
    """The registered function ``name`` for the numba type of ``model`` (None: not a model)."""
    functions = _MODELS.get(getattr(model, "instance_class", None))
    return None if functions is None else getattr(functions, name)


@overload(prepare, inline="always")
def _prepare(model, h):
    return _implementation(model, "prepare")


@overload(step, inline="always")
def _step(model, plan, stepping, state, trial, h, contact, st):
    return _implementation(model, "step")


@overload(accept, inline="always")
def _accept(model, state, trial, h, st):
    return _implementation(model, "accept")


@overload(record, inline="always")
def _record(model, out, row, src, f_bit, t_bit, contact):
    return _implementation(model, "record")


@njit(inline="always")
def advance(model, state, trial, out, st, rows, n_steps, stepping):
    """Advance ``state`` and ``st`` (in place) by n_steps steps of ``stepping.dt``, storing a
    row into ``out`` every ``stepping.out_every`` steps from row ``rows`` on.

    ``model``, ``state``, ``trial`` and ``out`` are the model's bundles (module docstring), st
    the scalar state (TIME ... HALVINGS, then the model's counters).  A stop at lift-off
    stores the lift-off instant (the trial, zero bit load) as the last row and leaves
    ``state`` at the start of that step.

    Inlined into the model's entry point, which compiles it (and releases the GIL or not).

    Returns
    -------
    Advance(status, rows, event)
    """
    # borrowed views: no reference counting in the loop (see borrow); the caller holds them
    model = borrow(model)
    state = borrow(state)
    trial = borrow(trial)
    out = borrow(out)
    st = borrow(st)
    dt = stepping.dt
    plan_dt = prepare(model, dt)    # owned here, borrowed (read only) in the loop
    contact = st[CONTACT] > 0.5
    f = t = 0.0
    full = 1 << MAX_HALVINGS   # a step in integer units, so sub-steps add up exactly
    for _ in range(n_steps):
        remaining, units, depth = full, full, 0
        while remaining > 0:
            units = min(units, remaining)
            h = dt if units == full else dt * units / full     # the same float: full = 2^k
            plan = borrow(plan_dt) if units == full else prepare(model, h)
            # the step, and once more with the other contact state if the bit lifts off or
            # lands in it: one call site, so each model's step is inlined (compiled) once
            for redo in range(2):
                res = step(model, plan, stepping, state, trial, h, contact, st)
                ok = res.converged
                if redo:
                    if not ok:
                        contact = not contact
                    break
                if not (ok and stepping.bit_rock):
                    break
                if contact and res.f_bit > 0.0:      # the law would pull: the bit lifts off
                    now = st[TIME] + dt * (full - remaining + units) / full
                    if st[FIRST_LIFT] < 0.0:
                        st[FIRST_LIFT] = now
                    st[N_LIFT] += 1
                    if not stepping.bounce:  # the contact force has just fallen to zero
                        record(model, out, rows, trial, 0.0, 0.0, True)
                        st[TIME] = now
                        return Advance(STEP_LIFTED_OFF, rows + 1, now)
                    contact = False
                    st[HOLE] = res.u_bit
                elif not contact and res.u_bit >= st[HOLE]:    # back on the rock
                    contact = True
                else:
                    break
            if ok:
                accept(model, state, trial, h, st)
                f, t = res.f_bit, res.t_bit
                if contact:
                    st[HOLE] = max(st[HOLE], res.u_bit)
                remaining -= units
            else:
                depth += 1
                st[HALVINGS] += 1
                units //= 2
                if depth > MAX_HALVINGS:
                    st[CONTACT] = 1.0 if contact else 0.0
                    return Advance(STEP_NOT_CONVERGED, rows,
                                   st[TIME] + dt * (full - remaining) / full)
        st[TIME] += dt
        st[CONTACT] = 1.0 if contact else 0.0
        k = round(st[TIME] / dt)
        if k % stepping.out_every == 0 and rows < out.q.shape[0]:
            record(model, out, rows, state, f, t, contact)
            rows += 1
    return Advance(STEP_OK, rows, -1.0)
