"""Design sweeps of the IEHA FMU on Dask (issue 6, item 5): `python -m ieha_sweep --help`."""
