"""Compiled kernels (numba): plain arrays and scalars in, plain arrays out.

numba caches the compiled code on disk per source file; a kernel that calls a function of
another file (newmark -> bitrock) is not recompiled when only that other file changes.  After
editing a kernel, remove the cache (``find src -name '*.nb[ic]' -delete``).
"""
