"""Every script of examples/ runs: with small arguments in the default suite, as shipped (each
under two minutes on a 2-core machine) with ``-m slow``."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

# name, arguments of the quick run, files it must write (relative to --out)
CASES = [
    ("thesis_modal_analysis", ["--elements", "8", "4"], ["modes_lateral.png"]),
    ("deterministic_simulation", ["--t-end", "5"], ["report.html", "run.json", "bit_speed.png"]),
    ("monte_carlo_study", ["--samples", "3", "--t-end", "4", "--workers", "1"],
     ["figures/convergence.png", "d0.01_n3-report.html"]),
    ("identification_from_csv", ["--samples", "13", "--t-end", "14", "--workers", "1"],
     ["rig.csv", "identification.json", "log_likelihood.png"]),
    ("robust_optimization", ["--samples", "2", "--t-end", "4", "--workers", "1"],
     ["grid.json", "feasibility.png"]),
    ("bit_rock_laws", ["--t-end", "5"], ["fig_3_9.png", "bit_speed_by_law.png"]),
]


def run_example(name: str, args: list[str], out: Path, timeout: float):
    p = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py"), *args, "--out", str(out)],
                       capture_output=True, text=True, timeout=timeout, cwd=out.parent)
    assert p.returncode == 0, p.stderr[-3000:]
    return p


def test_every_example_is_tested():
    assert {p.stem for p in EXAMPLES.glob("*.py")} == {c[0] for c in CASES}


@pytest.mark.parametrize("name, args, files", CASES, ids=[c[0] for c in CASES])
def test_example_runs_with_small_arguments(name, args, files, tmp_path):
    run_example(name, args, tmp_path / "out", timeout=300)
    for f in files:
        assert (tmp_path / "out" / f).exists(), f


@pytest.mark.slow
@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_example_as_shipped_runs_in_under_two_minutes(name, tmp_path):
    run_example(name, [], tmp_path / "out", timeout=120)
