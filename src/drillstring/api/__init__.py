"""The public analysis functions and their typed results (exported from ``drillstring``).

Each analysis is one function that takes a ``Config`` (default: the thesis case of the
analysis) and keyword options named as on the command line, and returns a result object with
named attributes, ``to_json()`` (what ``--json`` prints) and ``plot(out_dir)`` (the figures
the command writes).  This layer sits above the physics and the figures; the command line is
a thin layer over it.
"""
