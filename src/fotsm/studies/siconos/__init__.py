"""The independent check of the implicit discretization against Siconos (`check`), and the
script that runs Siconos's sliding mode controllers (`run_siconos`, for the system python3)."""
