"""Helpers shared by the test modules: running the command line, comparing Monte Carlo
stores."""

import subprocess
import sys

import numpy as np

from drillstring.stochastic.store import open_store


def run_drillstring(*args, timeout=300):
    """``python -m drillstring ARGS`` to completion, output captured as text."""
    return subprocess.run([sys.executable, "-m", "drillstring", *args], capture_output=True,
                          text=True, timeout=timeout)


def store_arrays(path):
    ds = open_store(path).load()
    return {v: ds[v].values for v in ds.data_vars}


def assert_same_store(a, b):
    """Two Monte Carlo stores hold the same variables with bit-identical values."""
    xa, xb = store_arrays(a), store_arrays(b)
    assert xa.keys() == xb.keys()
    for k in xa:
        np.testing.assert_array_equal(xa[k], xb[k], err_msg=k)


def run_identify(*args, timeout=300):
    """``python -m drillstring identify ARGS``."""
    return run_drillstring("identify", *args, timeout=timeout)
