"""Start-up costs that a user sees: `drillstring --help` imports no numerical library, and
`wall_time_s` of the first run in a process is not inflated by loading the compiled kernels.

Both run in a fresh interpreter (a subprocess): the test session itself has imported
everything already. No wall time is asserted against a fixed budget (machines are noisy);
what is checked is what the time depends on: the modules imported, and first against
later runs in the same process.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import drillstring
from drillstring.cli import build_parser

SRC = str(Path(drillstring.__file__).resolve().parents[1])
# What `drillstring --help` must not import: each costs 0.1 to 0.7 s (numba, xarray with
# pandas, Dask, matplotlib), together the 1.3 s that --help took before the commands were
# made lazy.
HEAVY = ("numpy", "scipy", "pydantic", "pandas", "xarray", "dask", "distributed", "zarr",
         "numba", "llvmlite", "matplotlib", "netCDF4", "tqdm", "rainflow", "threadpoolctl")


def _python(code: str) -> str:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [SRC, *filter(None, [os.environ.get("PYTHONPATH")])])}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=600, check=True)
    return done.stdout


def test_help_of_every_command_imports_no_numerical_library():
    commands = sorted(next(a for a in build_parser()._actions if a.dest == "command").choices)
    out = _python(f"""
import contextlib, io, json, sys
from drillstring.cli import main
for argv in [["--help"], *[[c, "--help"] for c in {commands!r}]]:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
        main(argv)
print(json.dumps(sorted(sys.modules)))
""")
    loaded = json.loads(out)
    assert "drillstring.cli.simulate" in loaded          # the parsers were built
    heavy = sorted({m.split(".")[0] for m in loaded} & set(HEAVY))
    assert heavy == [], f"--help imports {heavy}"
    ours = [m for m in loaded if m.startswith("drillstring.") and
            not m.startswith("drillstring.cli")]
    assert ours == [], f"--help imports {ours}"


def test_montecarlo_help_states_the_runners_flush_interval(capsys):
    # The parser states the default without importing the runner (Dask, Zarr).
    from drillstring.stochastic.runner import FLUSH_INTERVAL

    parser = next(a for a in build_parser()._actions if a.dest == "command").choices
    assert f"(default {FLUSH_INTERVAL:g} s;" in " ".join(
        parser["montecarlo"].format_help().split())


@pytest.mark.parametrize("model", ["axial-torsional", "full"])
def test_first_run_in_a_process_reports_the_time_stepping_only(model):
    # Loading a cached kernel costs ~0.2 s (axial-torsional) to ~1 s (full) in a fresh
    # process, five times a whole 100 s axial-torsional run: it must happen before the clock
    # of wall_time_s starts. Runs of a few steps make any loading inside the clock stand out
    # (they take milliseconds). The bound is the 20 % plus a slack for a busy machine
    # (the full model's first steps vary by ~0.1 s there), below the loading time; a second
    # fresh process gets a second chance against that noise, not against loading.
    module, cls, case, t_end, slack = (
        ("axial_torsional", "AxialTorsionalString", "axial_torsional_config", 2.0, 0.05)
        if model == "axial-torsional" else ("full", "FullString", "thesis_config", 0.05, 0.15))
    code = f"""
import json
import drillstring
from drillstring.dynamics.{module} import {cls}
string = {cls}(drillstring.{case}())
print(json.dumps([string.simulate(t_end={t_end}).wall_time_s for _ in range(3)]))
"""
    tries = []
    for _ in range(2):
        first, *later = json.loads(_python(code))
        tries.append((first, later))
        if first <= 1.2 * min(later) + slack:
            return
    pytest.fail(f"first run vs the next ones, in two fresh processes: {tries}")


def test_netcdf_files_are_those_of_to_netcdf_without_importing_dask_distributed(tmp_path):
    # xarray's to_netcdf without a lock asks Dask for the active scheduler, which imports
    # dask.distributed (~1 s); write_netcdf names the lock and must write the same bytes.
    out = _python(f"""
import json, sys
import numpy as np
import xarray as xr
from drillstring.output.netcdf import write_netcdf
ds = xr.Dataset({{"bit_speed": ("time", np.linspace(0.0, 1.0, 7), {{"units": "rad/s"}})}},
                coords={{"time": ("time", np.arange(7) * 0.01, {{"units": "s"}})}},
                attrs={{"summary": json.dumps({{"status": "ok"}})}})
write_netcdf(ds, {str(tmp_path / "a.nc")!r})
before = "distributed" in sys.modules
ds.to_netcdf({str(tmp_path / "b.nc")!r})
print(json.dumps([before, "distributed" in sys.modules]))
""")
    assert json.loads(out) == [False, True]   # to_netcdf imports it: the check can fail
    assert (tmp_path / "a.nc").read_bytes() == (tmp_path / "b.nc").read_bytes()


def test_log_axes_of_the_simulate_figures_are_labelled_without_mathtext():
    # mathtext's parser costs ~0.1 s per new label, more than the rest of a figure; a label
    # in $...$ is mathtext (matplotlib's default log labels are '$\mathdefault{10^{-3}}$')
    from drillstring.output.plots.common import plain_log_labels, plt

    fig, ax = plt.subplots()
    ax.semilogy([0.0, 1.0, 2.0], [2e-3, 1.0, 300.0])
    plain_log_labels(ax.yaxis)
    fig.canvas.draw()
    labels = {t.get_text() for t in ax.get_yticklabels() + ax.get_yminorticklabels()} - {""}
    plt.close(fig)
    assert {"10⁻³", "10⁻²", "10⁻¹", "10⁰", "10¹", "10²", "10³"} <= labels
    assert not any("$" in label for label in labels)
    fmt = ax.yaxis.get_minor_formatter()
    assert fmt._num_to_string(2e-3, 1e-3, 1e-2) == "2×10⁻³"


def test_responses_are_built_without_importing_dask_array_and_dask_arrays_still_work():
    # xarray imports dask.array (~0.4 s) to ask whether data is a Dask array; the stand-in of
    # drillstring.dynamics.xarray_dask answers no while dask.array is not imported, and
    # xarray's own answer once it is.
    out = _python("""
import json, sys
import numpy as np
import xarray as xr
from xarray.namedarray import pycompat
from drillstring.dynamics.xarray_dask import defer_dask_array_import
def dataset(data):
    return xr.Dataset({"bit_speed": ("time", data, {"units": "rad/s"})},
                      coords={"time": ("time", np.arange(4) * 0.01)})
seen = [defer_dask_array_import()]
dataset(np.ones(4)).bit_speed.values.sum()
seen.append("dask.array" in sys.modules)
own = pycompat._cached_duck_array_modules.pop("dask")     # xarray's own check, to compare
dataset(np.ones(4))
seen.append("dask.array" in sys.modules)
pycompat._cached_duck_array_modules["dask"] = own         # installed before dask.array was
import dask.array as da
lazy = dataset(da.ones(4, chunks=2))
seen += [type(lazy.bit_speed.variable._data).__name__, lazy.chunks["time"],
         float(lazy.bit_speed.sum().compute()), defer_dask_array_import()]
print(json.dumps(seen))
""")
    assert json.loads(out) == [True, False, True, "Array", [2, 2], 4.0, True]


def test_a_saved_figure_is_laid_out_as_tight_layout_does_and_drawn_once(tmp_path, monkeypatch):
    # Figure.tight_layout() leaves a placeholder layout engine behind, for which savefig lays
    # the figure out once more before drawing it (~a fifth of the figures' time); _save lays
    # out with the same engine without leaving it, so the only draw is the one that renders.
    from matplotlib.figure import Figure

    from drillstring.output.plots.common import _save, plt

    def figure():
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
        a1.plot([0.0, 100.0], [0.0, 0.32])
        a2.plot([0.0, 100.0], [3e3, -1e4])
        a1.set_ylabel("bit displacement (m)")
        a2.set_ylabel("ROP (m/h)")
        a2.set_xlabel("time (s)")
        a1.set_title("axial motion of the bit (Fig. 4.17)", fontsize=10)
        fig.set_dpi(120)
        return fig

    reference = figure()
    reference.tight_layout()
    expected = vars(reference.subplotpars).copy()
    plt.close(reference)
    draws = []
    draw = Figure.draw
    monkeypatch.setattr(Figure, "draw", lambda self, renderer: (draws.append(self),
                                                                 draw(self, renderer))[1])
    fig = figure()
    _save(fig, tmp_path / "bit_axial.png")
    assert vars(fig.subplotpars) == expected
    assert len(draws) == 1


def _series_dataset():
    """A response with the variables and attributes plot_simulation draws, in the ranges of
    the Table 4.1 run (bit speed 0 to 230 RPM, weight on bit about 100 kN)."""
    import numpy as np
    import xarray as xr

    t = np.linspace(0.0, 100.0, 2001)
    speed = 10.5 * (1.0 + np.sin(2 * np.pi * 0.37 * t))
    return xr.Dataset(
        {"bit_displacement": ("time", 3.2e-3 * t), "rop": ("time", 1e-3 * (1.5 + np.sin(t))),
         "bit_speed": ("time", speed), "weight_on_bit": ("time", 1e5 + 2e4 * np.sin(t))},
        coords={"time": t}, attrs={"top_speed_rad_s": 10.47, "static_bit_force_n": 1e5})


def _counting_draws(monkeypatch) -> list:
    from matplotlib.figure import Figure

    draws = []
    draw = Figure.draw
    monkeypatch.setattr(Figure, "draw", lambda self, renderer: (draws.append(self),
                                                                 draw(self, renderer))[1])
    return draws


def _inside(fig) -> bool:
    # matplotlib's own extent of everything drawn (what bbox_inches="tight" crops to)
    return fig.bbox.padded(0.5).count_contains(fig.get_tightbbox().get_points() * fig.dpi) == 2


def test_simulation_figures_are_drawn_once_in_fixed_margins_that_cut_no_label(tmp_path,
                                                                              monkeypatch):
    # tight_layout measures every tick label in a pass of its own before the draw (a third
    # of the figures' time); the simulation's figures have fixed margins instead, and the
    # draw itself shows whether every label fits them
    import numpy as np

    from drillstring.output.plots.simulation import SERIES_MARGINS, plot_simulation

    draws = _counting_draws(monkeypatch)
    ds = _series_dataset()
    paths = plot_simulation(ds, 2e8 + 3e7 * np.sin(ds.time.values), (60.0, 100.0), tmp_path,
                            {"stress_limit": 2.5e8})
    assert [p.name for p in paths] == ["bit_axial.png", "bit_speed.png", "weight_on_bit.png",
                                       "von_mises.png", "bit_speed_spectrum.png"]
    assert len(draws) == len(paths)                        # no measuring pass, no second draw
    for fig in draws:
        width, height = fig.get_size_inches()
        assert fig.subplotpars.left * width == pytest.approx(SERIES_MARGINS.left)
        assert (1.0 - fig.subplotpars.top) * height == pytest.approx(SERIES_MARGINS.top)
        assert _inside(fig)


@pytest.mark.parametrize("case", ["wide tick labels", "rows touching"])
def test_a_label_that_does_not_fit_the_fixed_margins_gets_tight_layout(tmp_path, monkeypatch,
                                                                       case):
    from matplotlib.ticker import FuncFormatter

    from drillstring.output.plots.common import Margins, _save, figure

    def make():
        fig, (a1, a2) = figure(2, 1, figsize=(6, 4), sharex=True)
        for ax in (a1, a2):
            ax.plot([0.0, 1.0], [0.0, 1.0])
            ax.set_ylim(0.0, 1.0)       # tick labels at the axes' top and bottom edges
            ax.set_ylabel("y (m)")
            if case == "wide tick labels":
                ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:.1f} (a long label)"))
        a1.set_title("title")
        fig.set_dpi(120)
        return fig

    reference = make()
    reference.tight_layout()
    expected = vars(reference.subplotpars).copy()
    draws = _counting_draws(monkeypatch)
    fig = make()
    gap = 0.3 if case == "wide tick labels" else 0.0
    _save(fig, tmp_path / "f.png", margins=Margins(left=0.8, right=0.15, bottom=0.6, top=0.35,
                                                   gap=gap))
    assert len(draws) == 2                # the fixed margins' draw, then tight_layout's
    assert vars(fig.subplotpars) == pytest.approx(expected)
    assert _inside(fig)


def test_simulation_figures_need_no_pyplot():
    # pyplot's own imports cost ~0.15 s of a `drillstring simulate`; its figures are drawn
    # by the Agg canvas directly, and drillstring.output.plots imports no other figure module
    out = _python("""
import json, sys, tempfile
sys.path.insert(0, TESTS)
from test_startup import _series_dataset
from drillstring.output.plots import plot_simulation
with tempfile.TemporaryDirectory() as tmp:
    n = len(plot_simulation(_series_dataset(), None, (60.0, 100.0), tmp))
print(json.dumps([n, "matplotlib.pyplot" in sys.modules,
                  sorted(m for m in sys.modules if m.startswith("drillstring.output.plots."))]))
""".replace("TESTS", repr(str(Path(__file__).parent))))
    assert json.loads(out) == [4, False, ["drillstring.output.plots.common",
                                          "drillstring.output.plots.simulation"]]


def test_responses_are_built_and_written_without_importing_dask(tmp_path):
    # xarray asks whether an index, or a variable it writes, is a Dask collection, and that
    # imports dask (dask.base with psutil, Jinja2, toolz: ~0.15 s); the stand-in of
    # drillstring.dynamics.xarray_dask says no while dask is not imported, and xarray's own
    # function answers once it is
    out = _python(f"""
import json, sys
import numpy as np
import xarray as xr
from xarray.namedarray import utils
from drillstring.dynamics.xarray_dask import defer_dask_array_import, defer_dask_import
from drillstring.output.netcdf import write_netcdf
seen = [defer_dask_array_import(), defer_dask_import(), defer_dask_import()]
ds = xr.Dataset({{"bit_speed": ("time", np.ones(4), {{"units": "rad/s"}})}},
                coords={{"time": ("time", np.arange(4) * 0.01), "mode": np.arange(2)}})
write_netcdf(ds, {str(tmp_path / "a.nc")!r})
seen.append("dask" in sys.modules)
import dask.array as da
lazy = xr.Dataset({{"bit_speed": ("time", da.ones(4, chunks=2))}},
                  coords={{"time": ("time", da.arange(4, chunks=2) * 0.01)}})
seen += [utils.is_dask_collection(da.ones(2)), utils.is_dask_collection(np.ones(2)),
         lazy.chunks["time"], float(lazy.bit_speed.sum().compute())]
print(json.dumps(seen))
""")
    assert json.loads(out) == [True, True, True, False, True, False, [2, 2], 4.0]


def test_the_command_collects_garbage_less_often_and_skips_the_final_collections(monkeypatch):
    # console() (the `drillstring` script and `python -m drillstring`) sets the collector
    # for a process that imports much and then computes, and freezes the heap before the
    # interpreter's teardown; main(), which tests and scripts call, leaves the collector alone
    import gc

    from drillstring import cli

    before = gc.get_threshold()
    monkeypatch.setattr(cli, "main", lambda: 3)
    try:
        with pytest.raises(SystemExit) as ended:
            cli.console()
        assert ended.value.code == 3
        assert gc.get_threshold() == (10_000, *before[1:])
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()
        gc.set_threshold(*before)
