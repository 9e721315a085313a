"""Joint-space controllers for manipulators (Remark 7): the paper's laws per joint on the tracking
errors, and two baselines with a nominal model (computed-torque PD, linear SMC)."""
