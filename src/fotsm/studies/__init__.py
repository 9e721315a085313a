"""Studies built on the library: reproductions, comparisons, sweeps, tuning."""
