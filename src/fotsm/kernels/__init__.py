"""The bottom layer: numba options and function types (`jit`), user functions compiled for the
kernels (`functions`), RK4 (`rk4`), and the statuses compiled code returns (`status`)."""
