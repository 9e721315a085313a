"""The application layer: the paper's reproduction, controller comparisons, the manipulator
study, Monte Carlo sweeps of experiment files, gain tuning, and `fotsm run` of a file."""
