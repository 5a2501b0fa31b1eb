"""The "Python API" page of the documentation (docs/python-api.md) runs as written: its
Python blocks, in order, as one script in a fresh interpreter (about 20 s of CPU: the
Table 4.1 run, a 2 s run of the full model, the figures and a report)."""

import re
import subprocess
import sys
from pathlib import Path

PAGE = Path(__file__).resolve().parent.parent / "docs" / "python-api.md"


def test_the_python_api_page_runs_and_writes_its_run_folders(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", PAGE.read_text(), flags=re.S)
    assert len(blocks) >= 5
    script = tmp_path / "walk.py"
    script.write_text("\n".join(blocks))
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                       timeout=600, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "0.2144" in p.stdout and "torsional" in p.stdout
    out = tmp_path / "out" / "api"
    for name in ("modes/modes_lateral.png", "modes/prestress.png", "simulate/response.nc",
                 "simulate/summary.json", "simulate/run.json", "full/report.html",
                 "full/config.toml"):
        assert (out / name).is_file(), name
