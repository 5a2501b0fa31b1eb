"""Property-based tests of the configuration (issue 18, item 4): random configuration files
built from the schema -- valid and plausible values, implausible ones, NaN, inf, negative,
huge, wrong types, missing and extra keys -- through ``drillstring modes`` and a short
``drillstring simulate`` (both models) in-process.  Every input gives either a result (a
status of :data:`drillstring.post.status.STATUSES`; NaN-free when ``ok``), or exit 2 with one
line, or, for a run whose integration fails, exit 1 with one line naming it: never a
traceback, a hang, or a Python exception's name in the message.

The same with ``--allow-implausible`` and values far outside their plausible ranges: a
result with a true status, or one line.

Deterministic (``derandomize``, no example database) and small models (about ten elements,
a few modes, 0.2 s simulated) keep the suites to about a minute.
"""

import contextlib
import copy
import io
import math
import re
import signal
import tempfile
from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np
import tomli_w
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from drillstring.api.simulation_result import SimulationResult
from drillstring.cli import main
from drillstring.config import Config, axial_torsional_config, plausible_range, with_overrides
from drillstring.post.status import INFINITE_ALLOWED, STATUSES

SETTINGS = {"derandomize": True, "database": None, "deadline": None,
            "suppress_health_check": [HealthCheck.too_slow]}
SECONDS_PER_EXAMPLE = 60     # an example taking longer is a hang
T_END = "0.2"

SMALL = ["sections.0.elements=5", "sections.1.elements=3", "simulation.modes.axial=2",
         "simulation.modes.torsional=2"]
BASES = {
    "axial-torsional": with_overrides(axial_torsional_config(), SMALL).model_dump(),
    "full": with_overrides(Config(), [*SMALL, "simulation.modes.lateral=6",
                                      "full_model.fluid=false"]).model_dump(),
}
# cheap sub-ranges of the plausible ranges (the run time grows with them)
CHEAP = {"elements": (1, 10), "axial": (0, 6), "torsional": (0, 6), "lateral": (0, 12),
         "time_step": (1e-4, 1e-2), "output_interval": (1e-3, 0.1), "t_end": (0.05, 1.0),
         "max_iterations": (1, 60), "initial_deflection_mode": (1, 8),
         "max_frequency_hz": (0.0, 50.0)}
SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, -1e300, 1e300, 5e-324, 10**19,
           10**30, -(10**19)]
WRONG_TYPES = st.one_of(st.text(max_size=6), st.booleans(),
                        st.lists(st.floats(allow_nan=True), max_size=2),
                        st.dictionaries(st.text(max_size=3), st.integers(), max_size=1))


def _field(path: tuple) -> Any:
    """The pydantic field info of a dotted path of the dumped configuration."""
    model: Any = Config
    info = None
    for part in path:
        if isinstance(part, int):
            continue
        if model is None or part not in model.model_fields:    # an extra key
            return None
        info = model.model_fields[part]
        ann = info.annotation
        args = getattr(ann, "__args__", ())
        model = next((a for a in (ann, *args) if isinstance(a, type)
                      and hasattr(a, "model_fields")), None)
    return info


def _leaves(node: Any, path: tuple = ()) -> list[tuple]:
    if isinstance(node, dict):
        return [p for k, v in node.items() for p in _leaves(v, (*path, k))]
    if isinstance(node, list) and node and isinstance(node[0], dict):
        return [p for i, v in enumerate(node) for p in _leaves(v, (*path, i))]
    if isinstance(node, list):
        return [path] + [(*path, i) for i in range(len(node))]
    return [path]


@st.composite
def _values(draw, path: tuple, current: Any) -> Any:
    """A value for the leaf at ``path``: plausible (in a cheap sub-range; 2/3 of the draws
    where the field has one), implausible, a special float, or a wrong type."""
    info = _field(path)
    rng = plausible_range(info) if info is not None else None
    name = next(p for p in reversed(path) if isinstance(p, str))
    good, bad = None, {"special": st.sampled_from(SPECIAL), "wrong type": WRONG_TYPES}
    if isinstance(current, bool):
        good = st.booleans()
    elif isinstance(current, str):
        good = st.sampled_from(["newton", "fixed-point", "bounce", "stop", "modal", "rayleigh",
                                "rainflow", "pipe", "collar", "thesis", "field", "drill pipe"])
    elif isinstance(current, list):                    # a whole list: lengths 1 to 3
        good = st.lists(st.floats(0.0, 2000.0), min_size=1, max_size=3)
    elif rng is not None:
        lo, hi = CHEAP.get(name, rng[:2])
        if isinstance(current, int):
            good = st.integers(int(lo), int(hi))
            bad["implausible"] = st.integers(int(rng[1]) + 1, 10**6)
        else:
            good = st.floats(lo, hi)
            bad["implausible"] = st.sampled_from([rng[1] * 10 + 1, rng[0] - 1.0, -rng[1]])
    kinds = list(bad) + (["plausible"] * (2 * len(bad)) if good is not None else [])
    kind = draw(st.sampled_from(kinds))
    event(f"value: {kind}")
    return draw(good if kind == "plausible" else bad[kind])


def _parent(data: Any, path: tuple) -> tuple[Any, Any]:
    node = data
    for part in path[:-1]:
        node = node[part]
    return node, path[-1]


@st.composite
def documents(draw, base: dict) -> dict:
    """A configuration document: ``base`` with up to 3 mutations (set, delete, add a key,
    change a list of sections or stabilizers)."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.sampled_from([0, 1, 1, 1, 2, 2, 3]))):
        leaves = _leaves(data)
        if not leaves:
            break
        kind = draw(st.sampled_from(["set"] * 8 + ["delete", "extra", "list"]))
        path = draw(st.sampled_from(leaves))
        node, key = _parent(data, path)
        if kind == "set":
            node[key] = draw(_values(path, node[key]))
        elif kind == "delete":
            depth = draw(st.integers(1, len(path)))          # the leaf or a group above it
            node, key = _parent(data, path[:depth])
            del node[key]
        elif kind == "extra" and isinstance(node, dict):
            node[draw(st.sampled_from(["colour", "timestep", "Sections", "lenght"]))] = 1.0
        elif kind == "list" and isinstance(data.get("sections"), list):
            which = draw(st.sampled_from(["sections", "stabilizers"]))
            entries = data.get(which)
            if isinstance(entries, list):
                action = draw(st.sampled_from(["empty", "more"]))
                if action == "empty":
                    entries.clear()
                elif which == "sections" and entries:
                    entries.append(copy.deepcopy(entries[-1]))
                else:
                    entries.append({"position": draw(st.floats(0.0, 3000.0)),
                                    "stiffness": draw(st.floats(1e4, 1e10))})
    return data


@st.composite
def implausible_documents(draw, base: dict) -> dict:
    """``base`` with about one value in six (of those that do not set the cost of a run)
    far outside its plausible range, for ``--allow-implausible``: 10 to 1e6 times the upper
    bound, a tenth of the lower one, zero, 1e-300 or 1e300."""
    data = copy.deepcopy(base)
    for path in _leaves(data):
        node, key = _parent(data, path)
        info = _field(path)
        rng = plausible_range(info) if info is not None else None
        name = next(p for p in reversed(path) if isinstance(p, str))
        if rng is None or name in CHEAP or isinstance(node[key], bool | str | list) \
                or draw(st.integers(0, 5)) != 0:
            continue
        lo, hi = rng[:2]
        x = draw(st.sampled_from([hi * 10, hi * 1e3, hi * 1e6, lo / 10 if lo > 0 else hi * 1e9,
                                  0.0, 1e-300, 1e300]))
        node[key] = int(min(x, 10**6)) if isinstance(node[key], int) else x
    return data


class Hang(Exception):
    pass


@contextlib.contextmanager
def _time_limit(seconds: int):
    def stop(signum, frame):
        raise Hang(f"no answer within {seconds} s")
    old = signal.signal(signal.SIGALRM, stop)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _run(document: dict, *args: str) -> tuple[int, list[str], list[SimulationResult]]:
    """``drillstring ARGS --config FILE`` in-process on the document: (exit status, stderr
    lines, the simulation results).  The figures are not drawn (they are not what is
    fuzzed, and take seconds)."""
    results: list[SimulationResult] = []
    err = io.StringIO()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.toml"
        path.write_text(tomli_w.dumps(document))
        out = ("--out", str(Path(tmp) / "out")) if args[0] == "simulate" else ()
        with mock.patch.object(SimulationResult, "plot", lambda self, d: results.append(self)
                               or []), contextlib.redirect_stderr(err), \
                contextlib.redirect_stdout(io.StringIO()), _time_limit(SECONDS_PER_EXAMPLE):
            rc = main(["-q", *args, "--config", str(path), *out])
    return rc, err.getvalue().strip().splitlines(), results


_PYTHON_EXCEPTION = re.compile(r"^drillstring: error: [A-Z]\w*(Error|Exception|Warning): ")


def _non_finite(value: Any, key: str = "") -> list[str]:
    if isinstance(value, dict):
        return [k for n, v in value.items() for k in _non_finite(v, f"{key}.{n}".lstrip("."))]
    if isinstance(value, list | tuple):
        return [k for i, v in enumerate(value) for k in _non_finite(v, f"{key}.{i}")]
    if isinstance(value, float) and not math.isfinite(value):
        return [] if value == math.inf and key.startswith(INFINITE_ALLOWED) else [key]
    return []


def _check(rc: int, lines: list[str], results: list[SimulationResult],
           allowed: bool = False) -> None:
    """The outcome of one input: ``allowed`` when it ran with --allow-implausible (then
    warnings may come before an error)."""
    event(f"exit {rc}")
    warned = [ln for ln in lines if ln.startswith("drillstring: warning: ")]
    errors = [ln for ln in lines if ln not in warned]
    assert "Traceback" not in "\n".join(lines)
    if rc == 2:                                   # bad input: one line, nothing before it
        assert len(errors) == 1 and errors[0].startswith("drillstring: error: "), lines
        assert allowed or len(lines) == 1, lines
        assert not _PYTHON_EXCEPTION.match(errors[0]), lines
        event("refused: " + ("implausible" if "plausible range" in errors[0]
                             or "steps per period" in errors[0] or "rad per step" in errors[0]
                             else "invalid"))
    elif rc == 1:                                 # a failed integration, named
        assert len(errors) == 1 and "time integration failed" in errors[0], lines
    else:
        assert rc == 0 and errors == [], lines
        for r in results:
            event(f"status {r.status}")
            assert r.status in STATUSES and r.summary["status"] == r.status
            if r.status == "ok":
                assert _non_finite(r.summary) == [], r.summary
                for name, v in r.dataset.data_vars.items():
                    assert np.isfinite(v.values).all(), name


@settings(max_examples=150, **SETTINGS)
@given(st.sampled_from(sorted(BASES)).flatmap(lambda b: documents(BASES[b])))
def test_random_configurations_through_modes(document):
    _check(*_run(document, "modes", "--count", "6"))


@settings(max_examples=120, **SETTINGS)
@given(documents(BASES["axial-torsional"]))
def test_random_configurations_through_a_short_axial_torsional_simulation(document):
    _check(*_run(document, "simulate", "--t-end", T_END))


@settings(max_examples=40, **SETTINGS)
@given(documents(BASES["full"]))
def test_random_configurations_through_a_short_full_simulation(document):
    _check(*_run(document, "simulate", "--model", "full", "--t-end", T_END))


@settings(max_examples=80, **SETTINGS)
@given(implausible_documents(BASES["axial-torsional"]))
def test_implausible_configurations_run_anyway_have_a_true_status(document):
    _check(*_run(document, "simulate", "--t-end", T_END, "--allow-implausible"), allowed=True)
