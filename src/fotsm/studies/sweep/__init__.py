"""Monte Carlo sweeps of experiment files: sampling, the batch kernel's tasks on Dask, results
that resume, and their summary."""
