"""The examples in the docstrings of the public API (``drillstring.api``) run and print what
they show: the documentation cannot drift from the code.  Every module of the package is
collected, so a new analysis module's examples run too; each example is a few seconds."""

import doctest
import importlib
import pkgutil

import pytest

import drillstring.api

MODULES = sorted(m.name for m in pkgutil.iter_modules(drillstring.api.__path__,
                                                      "drillstring.api."))
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _examples(name: str) -> list[doctest.DocTest]:
    return [t for t in doctest.DocTestFinder().find(importlib.import_module(name)) if t.examples]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_print_what_they_show(name):
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    report: list[str] = []
    for test in _examples(name):
        runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)


@pytest.mark.parametrize("name", ["drillstring.api.modes", "drillstring.api.simulation"])
def test_the_analysis_functions_have_examples(name):
    # guards the test above against passing on a module whose examples were lost
    examples = _examples(name)
    function = name.rsplit(".", 1)[1].replace("simulation", "simulate")
    assert any(t.name.endswith(f".{function}") for t in examples)
