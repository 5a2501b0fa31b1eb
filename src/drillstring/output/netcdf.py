"""NetCDF files of the results (``response.nc``, ``analysis.nc``, ``sweep.nc``, the modes).

One writer for every NetCDF file the package writes.  It writes exactly what
``Dataset.to_netcdf(path)`` writes (NetCDF-4 through the netCDF4 library; the same bytes), but
names the lock itself: without a lock, xarray asks Dask which scheduler is active to choose
one, and that question imports ``dask.distributed`` (about 1 s of start-up, a third of a whole
``drillstring simulate``) although the data are NumPy arrays and no Dask runs.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["write_netcdf"]


def write_netcdf(dataset, path: str | Path) -> Path:
    """Write ``dataset`` (an ``xarray.Dataset`` of NumPy arrays) to ``path`` as NetCDF-4.

    The same file as ``dataset.to_netcdf(path)``; the lock is xarray's own global lock of the
    netCDF4/HDF5 libraries (which are not thread-safe), so that concurrent reads and writes
    through xarray in other threads stay serialised.

    Returns
    -------
    Path
        ``path``.
    """
    from xarray.backends import NetCDF4DataStore
    from xarray.backends.netCDF4_ import NETCDF4_PYTHON_LOCK

    path = Path(path)
    store = NetCDF4DataStore.open(str(path), mode="w", format="NETCDF4",
                                  lock=NETCDF4_PYTHON_LOCK)
    try:
        dataset.dump_to_store(store)
    finally:
        store.close()
    return path
