"""The time-stepping driver (drillstring.dynamics.kernels.driver): compiled once per model, and
loaded from numba's disk cache afterwards.

The driver is compiled into each model's cached entry point (newmark.advance, full.advance).
Passing the model's functions to it as first-class arguments made the entry points
uncacheable (numba embeds the functions' addresses, "dynamic globals") and recompiled ~20 s of
kernels in every process; this pins that they load from the cache.  Results of the driver are
pinned by tests/test_reference_runs.py.
"""

import json
import subprocess
import sys

SCRIPT = """
import json
from drillstring.config import Config, axial_torsional_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.full import FullString
from drillstring.dynamics.integrate import integrate
from drillstring.dynamics.kernels import full, newmark

cfg = axial_torsional_config()
sim = cfg.simulation.model_copy(update={"t_end": 0.1, "window": [0.0, 0.1]})
integrate(AxialTorsionalString(cfg).reduced(), sim, cfg.bitrock)
small = ["simulation.modes.lateral=4", "simulation.modes.torsional=1", "simulation.modes.axial=1",
         "simulation.output_interval=0.01"]
FullString(with_overrides(Config(), small)).simulate(t_end=0.01)
print(json.dumps({name: [sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values())]
                  for name, k in (("newmark", newmark.advance), ("full", full.advance))}))
"""


def _hits_and_misses() -> dict:
    p = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                       timeout=900)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.splitlines()[-1])


def test_entry_points_load_from_the_disk_cache_in_a_new_process():
    _hits_and_misses()                      # compiles and saves, unless already cached
    assert _hits_and_misses() == {"newmark": [1, 0], "full": [1, 0]}
