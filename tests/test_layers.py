"""The package's folders are the stages of the data flow, and imports point down it: a module
imports only from its own stage or the stages above it (README, Layout).  Checked statically
over every import statement, including those inside functions."""

from __future__ import annotations

import ast
from pathlib import Path

import drillstring

# the stages in the order the data flows (a stage may import from those before it)
STAGES = ["config", "fem", "interactions", "dynamics", "post", "stochastic", "identification",
          "studies", "output", "api", "cli"]
ROOT = Path(drillstring.__file__).parent


def _stage(module: str) -> str | None:
    """The stage of ``drillstring.X...`` (None for the package root and __main__)."""
    parts = module.split(".")
    if len(parts) < 2 or parts[0] != "drillstring" or parts[1] in ("__main__",):
        return None
    return parts[1]


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.lineno, node.module))
            if node.module == "drillstring":   # from drillstring import X: X is the stage
                found += [(node.lineno, f"drillstring.{a.name}") for a in node.names]
    return found


def test_every_module_belongs_to_a_stage():
    stray = [p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*.py")
             if p.relative_to(ROOT).parts[0].removesuffix(".py")
             not in (*STAGES, "__init__", "__main__")]
    assert stray == []


def test_imports_point_down_the_pipeline():
    upward = []
    for path in ROOT.rglob("*.py"):
        rel = path.relative_to(ROOT)
        own = rel.parts[0].removesuffix(".py")
        if own not in STAGES:
            continue
        for line, module in _imports(path):
            target = _stage(module)
            if target in STAGES and STAGES.index(target) > STAGES.index(own):
                upward.append(f"{rel}:{line} imports {module}")
    assert upward == []
