"""xarray without ``dask.array`` until a Dask array can exist.

Whenever xarray builds a variable it asks whether the data is a Dask array
(``isinstance(data, dask.array.Array)``), and when Dask is installed (it is: the Monte Carlo
runner uses it) that question imports ``dask.array`` the first time, with ``scipy.fft`` and
the docstrings of every Dask array function: about 0.4 s of a ``drillstring simulate`` that
uses no Dask.  No object can be a ``dask.array.Array`` before ``dask.array`` has been
imported, so until then the answer is no without the import; once something has imported
``dask.array`` (the Monte Carlo runner, a user's script), xarray's own record is built and
used from then on, and Dask arrays are recognised as before.

The record is xarray's cache of the array libraries it knows
(``xarray.namedarray.pycompat._cached_duck_array_modules``, a private name): where a later
xarray has no such cache, :func:`defer_dask_array_import` leaves xarray as it is.

The same holds one level down: before it asks whether an index or a variable written to a
file is a Dask array, xarray asks whether it is a Dask collection
(``xarray.namedarray.utils.is_dask_collection``), and that imports ``dask`` itself
(``dask.base``, with psutil, Jinja2 and toolz: about 0.15 s).  A Dask collection has a task
graph, and every one comes from a library that imports ``dask`` (Dask's arrays, data frames,
bags and delayed objects; an xarray object has a graph only when it holds one of those), so
while ``dask`` is not imported the answer is no without the import
(:func:`defer_dask_import`); once it is, xarray's own function answers.
"""

from __future__ import annotations

import sys

__all__ = ["defer_dask_array_import", "defer_dask_import"]


class _DaskOnceImported:
    """Stands in xarray's cache for its record of Dask (``DuckArrayModule("dask")``): the
    array type is ``()`` (no object is a Dask array) while ``dask.array`` is not imported;
    anything else, or the type once ``dask.array`` is imported, is read from the real record,
    built on first use and then put in the cache in this object's place."""

    def __init__(self, pycompat):
        self._pycompat = pycompat
        self._record = None

    def _real(self):
        if self._record is None:
            self._record = self._pycompat.DuckArrayModule("dask")
            self._pycompat._cached_duck_array_modules["dask"] = self._record
        return self._record

    @property
    def type(self) -> tuple[type, ...]:
        if self._record is None and "dask.array" not in sys.modules:
            return ()
        return self._real().type

    @property
    def module(self):
        return self._real().module

    @property
    def version(self):
        return self._real().version

    @property
    def available(self) -> bool:
        return self._real().available


def defer_dask_array_import() -> bool:
    """Let xarray build variables without importing ``dask.array`` while no Dask array can
    exist (the module docstring says why and how).  True when installed (or already
    installed, or xarray's record of Dask already built); False where this xarray has no
    cache to install it in."""
    try:
        from xarray.namedarray import pycompat
        cache = pycompat._cached_duck_array_modules
        pycompat.DuckArrayModule   # noqa: B018  (the record the stand-in builds later)
    except (ImportError, AttributeError):
        return False
    if not isinstance(cache, dict):
        return False
    cache.setdefault("dask", _DaskOnceImported(pycompat))
    return True


def defer_dask_import() -> bool:
    """Let xarray ask whether an object is a Dask collection without importing ``dask``
    while ``dask`` is not imported (the module docstring says why); xarray's own function
    answers once it is.  True when installed (or already installed); False where this xarray
    has no such function, which is then left as it is."""
    try:
        from xarray.namedarray import utils
        own = utils.is_dask_collection
    except (ImportError, AttributeError):
        return False
    if getattr(own, "_before_dask", False):
        return True

    def is_dask_collection(x: object) -> bool:
        return "dask" in sys.modules and own(x)

    is_dask_collection._before_dask = True
    is_dask_collection.__doc__ = own.__doc__
    utils.is_dask_collection = is_dask_collection
    return True
