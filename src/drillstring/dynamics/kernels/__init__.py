"""Compiled kernels (numba): plain arrays, scalars and NamedTuples of them in, plain arrays out.

``driver`` is the time-stepping loop of both models; ``newmark`` (axial-torsional) and
``full`` (full 3D) supply their step and output rows to it; ``nonlinear`` holds f_se, f_ke.

numba caches the compiled code on disk per source file; a kernel that calls a function of
another file (newmark -> driver, newmark -> bitrock) is not recompiled when only that other
file changes.  After editing a kernel, remove the cache (``find src -name '*.nb[ic]' -delete``).
"""
