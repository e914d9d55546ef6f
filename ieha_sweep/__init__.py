"""Design sweeps of the IEHA FMU on Dask: `python -m ieha_sweep --help`."""
