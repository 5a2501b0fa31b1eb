"""Stored reference runs of both models: the time-stepping driver must reproduce them.

Each case is a short run that exercises a part of the stepping state machine: Newton and the
fixed point of Appendix D, step halving (fixed point at a large step, Newton with few
iterations), bit lift-off with ``lift_off = "bounce"`` (unilateral contact, redo of the step at
each switch) and ``"stop"`` (the run ends at the lift-off instant), the random bit-rock germ
(4-15), and for the full 3D model the interface Newton with wall contact and the outer fixed
point on f_NL = f_se + f_ke.  For each case ``tests/data/reference_runs.json`` holds the run's
scalars (status, lift-off time and count, iteration and halving counters), about 40 evenly
spaced rows of the bit series (and, for the full model, of the radial displacement at the
output positions and the wall-contact series) and the final q, q'.

The references were written by the code before the driver refactor (issue 14, item 3)::

    PYTHONPATH=src python tests/test_reference_runs.py      # rewrites the JSON file

Tolerance: counters, status and the contact flags must be equal; floats must agree to
rtol = 1e-8 with an absolute floor of 1e-8 times the series' largest magnitude.  On the
machine that wrote them the refactored code reproduces them bit for bit; the margin is for a
different BLAS or CPU: these runs amplify round-off (a 1-ulp change of the initial velocity
moves the stored floats by up to 3.6e-10 of their largest magnitude, measured over all cases),
while a change of the stepping logic moves them by far more.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from drillstring.config import Config, axial_torsional_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.full import FullString
from drillstring.dynamics.integrate import integrate

DATA = Path(__file__).parent / "data" / "reference_runs.json"
RTOL = 1e-8
N_SAMPLES = 40
# a germ [G_b] of the random law (4-15), upper triangular as the generator draws it
GERM = np.array([[1.05, -0.08], [0.0, 0.93]])
SMALL = ["simulation.modes.lateral=20", "simulation.modes.torsional=2",
         "simulation.modes.axial=2"]

# name -> (model, overrides, t_end s, random germ)
CASES: dict[str, tuple[str, list[str], float, bool]] = {
    "at_newton": ("axial-torsional", [], 10.0, False),
    "at_fixed_point_halving": ("axial-torsional", ['simulation.scheme="fixed-point"'], 5.0,
                               False),
    "at_newton_halving": ("axial-torsional", ["simulation.time_step=1e-2",
                                              "simulation.max_iterations=3"], 5.0, False),
    "at_bounce": ("axial-torsional", ["operation.static_bit_force=1000.0",
                                      "simulation.output_interval=1e-3"], 5.0, False),
    "at_bounce_fixed_point": ("axial-torsional", ["operation.static_bit_force=1000.0",
                                                  'simulation.scheme="fixed-point"'], 5.0,
                              False),
    "at_stop": ("axial-torsional", ["operation.static_bit_force=1000.0",
                                    'simulation.lift_off="stop"'], 5.0, False),
    "at_germ": ("axial-torsional", [], 5.0, True),
    "full_thesis": ("full", [], 2.0, False),
    "full_wall": ("full", [*SMALL, "full_model.initial_deflection=0.09",
                           "simulation.output_interval=0.01"], 2.0, False),
    "full_bounce": ("full", [*SMALL, "operation.static_bit_force=1000.0"], 3.0, False),
    "full_stop": ("full", [*SMALL, "operation.static_bit_force=1000.0",
                           'simulation.lift_off="stop"'], 3.0, False),
    "full_linear_germ": ("full", [*SMALL, "full_model.geometric_nonlinearity=false"], 2.0,
                         True),
    "full_fixed_point": ("full", [*SMALL, "full_model.wall_contact=false",
                                  'simulation.scheme="fixed-point"'], 0.5, False),
    "full_halving_wall": ("full", [*SMALL, "simulation.max_iterations=2",
                                   "full_model.initial_deflection=0.09"], 2.0, False),
}
BIT_SERIES = ("bit_displacement", "rop", "bit_speed", "weight_on_bit", "torque_on_bit",
              "in_contact")
FULL_SERIES = ("radial", "nodes_on_wall", "wall_force_max")
COUNTERS = ("iterations", "step_halvings", "outer_iterations", "steps_with_wall_contact")


def run_case(name: str) -> dict:
    """Run one case and return its record (the layout of the JSON file)."""
    model, overrides, t_end, random_germ = CASES[name]
    germ = GERM if random_germ else None
    if model == "full":
        cfg = with_overrides(Config(), overrides)
        resp = FullString(cfg).simulate(t_end=t_end, bitrock_germ=germ)
        names = BIT_SERIES + FULL_SERIES
    else:
        cfg = with_overrides(axial_torsional_config(), overrides)
        sim = cfg.simulation.model_copy(update={"window": [0.0, t_end]})
        resp = integrate(AxialTorsionalString(cfg).reduced(), sim, cfg.bitrock, t_end=t_end,
                         bitrock_germ=germ)
        names = BIT_SERIES
    ds = resp.dataset
    n = ds.sizes["time"]
    rows = np.unique(np.linspace(0, n - 1, N_SAMPLES + 1).round().astype(int))
    summary = {"status": resp.status, "lift_off_time": resp.lift_off_time,
               "lift_off_count": resp.lift_off_count, "n_steps": resp.n_steps, "n_rows": n,
               "t_last": float(ds.time.values[-1]),
               **{k: int(ds.attrs[k]) for k in COUNTERS if k in ds.attrs}}
    return {"summary": summary, "rows": rows.tolist(),
            "samples": {k: ds[k].values[rows].tolist() for k in names},
            "final": {"q": ds.q.values[-1].tolist(), "q_dot": ds.q_dot.values[-1].tolist()}}


def _close(actual, expected, what: str) -> None:
    a, e = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert a.shape == e.shape, what
    np.testing.assert_allclose(a, e, rtol=RTOL, atol=RTOL * np.abs(e).max(), err_msg=what)


@pytest.fixture(scope="module")
def references() -> dict:
    return json.loads(DATA.read_text())


@pytest.mark.parametrize("name", list(CASES))
def test_run_reproduces_its_stored_reference(name, references):
    ref, got = references[name], run_case(name)
    s_ref, s_got = ref["summary"], got["summary"]
    for key in ("status", "lift_off_count", "n_steps", "n_rows", *COUNTERS):
        assert s_got.get(key) == s_ref.get(key), key
    if s_ref["lift_off_time"] is None:
        assert s_got["lift_off_time"] is None
    else:
        assert s_got["lift_off_time"] == pytest.approx(s_ref["lift_off_time"], rel=RTOL)
    assert s_got["t_last"] == pytest.approx(s_ref["t_last"], rel=RTOL)
    assert got["rows"] == ref["rows"]
    for key, values in ref["samples"].items():
        if key in ("in_contact", "nodes_on_wall"):
            assert got["samples"][key] == values, key
        else:
            _close(got["samples"][key], values, key)
    for key, values in ref["final"].items():
        _close(got["final"][key], values, key)


def test_reference_cases_exercise_the_state_machine(references):
    """The stored runs cover what they are meant to: halvings, lift-offs with both settings,
    wall contact and the outer f_NL iterations (a reference that silently stopped covering a
    branch would prove nothing about it)."""
    s = {k: v["summary"] for k, v in references.items()}
    assert s["at_fixed_point_halving"]["step_halvings"] > 0
    assert s["at_newton_halving"]["step_halvings"] > 0
    assert s["full_halving_wall"]["step_halvings"] > 0
    assert s["full_halving_wall"]["steps_with_wall_contact"] > 0
    for name in ("at_bounce", "at_bounce_fixed_point", "full_bounce"):
        assert s[name]["status"] == "ok" and s[name]["lift_off_count"] >= 2, name
    for name in ("at_stop", "full_stop"):
        assert s[name]["status"] == "lifted-off" and s[name]["lift_off_count"] == 1, name
    assert s["full_wall"]["steps_with_wall_contact"] > 0
    assert s["full_thesis"]["outer_iterations"] > 0


def write() -> None:
    """Rewrite the references (run on the code whose results they pin)."""
    out = {name: run_case(name) for name in CASES}
    DATA.write_text(json.dumps(out, indent=1) + "\n")
    print(f"written {DATA} ({DATA.stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    sys.exit(write())
