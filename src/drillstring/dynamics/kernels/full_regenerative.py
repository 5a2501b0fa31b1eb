"""The full model's step with the regenerative bit-rock law ``rgd``.

The law keeps the hole-bottom profile cut by the bit (:mod:`drillstring.interactions.bit.rgd`,
its history in ``Model.p``): the step of :mod:`drillstring.dynamics.kernels.full` stores h for
it before the interface solve, and the accepted step advances the profile.  A type of its own,
:class:`Regenerative`, registered with the driver, so that every other law's step is compiled
without these updates; :func:`drillstring.dynamics.kernels.full.advance` runs either.
"""

from __future__ import annotations

from numba import njit

from drillstring.dynamics.kernels import driver
from drillstring.dynamics.kernels.full import Model, _step, accept, prepare, record
from drillstring.interactions.bit import rgd

__all__ = ["Regenerative", "accept_regenerative", "step_regenerative"]


class Regenerative(Model):
    """The :class:`.full.Model` of the regenerative law ``rgd``
    (:mod:`drillstring.interactions.bit.rgd`, its hole-bottom history in ``p``): its own type,
    so that the step of every other law is compiled without the history's updates (as
    :class:`.newmark.Regenerative`)."""


def step_regenerative(model, plan, stepping, state, trial, h, contact, st):
    """:func:`.full.step`, with h stored for the law (:func:`.rgd.begin_step`): the interface Newton
    evaluates it, with its exact Jacobian, at the bit's end-of-step speeds."""
    rgd.begin_step(model.p, h)
    return _step(model, plan, stepping, state, trial, h, contact, st)


# accept as a compiled function, for accept_regenerative (the registered accept is plain
# Python: the driver inlines it, a compiled body cannot call it)
_accept = njit(inline="always")(accept)


def accept_regenerative(model, state, trial, h, st):
    """:func:`.full.accept`, and the hole-bottom profile advanced to the accepted state of the bit
    node (rows Wt[0], Wt[1]: its u and theta_x; :func:`.rgd.accept_bit`, shared with the
    axial-torsional model)."""
    _accept(model, state, trial, h, st)
    rgd.accept_bit(model.p, model.Wt[0], model.Wt[1], model.omega_top, state.q, state.v, h)


driver.register(Regenerative, driver.ModelFunctions(prepare, step_regenerative,
                                                    accept_regenerative, record))
