"""One example of every registered controller kind, with a built-in plant it suits: for the
conformance checks of every kind (`test_checks.py`)."""

from __future__ import annotations

from typing import Any

#: kind -> (built-in plant, parameters of `build_controller`)
KIND_EXAMPLES: dict[str, tuple[str, dict[str, Any]]] = {
    "model-based": ("paper-2nd-order", {"alpha": "9/16", "beta": [10, 7], "k_eta": 3, "gamma": 50}),
    "model-free": ("paper-2nd-order", {"alpha": "9/16", "beta": [10, 7], "k_eta": 40, "gamma": 50, "chi": 5}),
    "model-based-linear": ("paper-3rd-order", {"poles": [-2, -5, -8], "k_eta": 3, "gamma": 50}),
    "model-free-linear": ("paper-2nd-order", {"beta": [10, 7], "k_eta": 40, "gamma": 50, "chi": 5}),
    "feng-2014": ("paper-3rd-order", {"alpha": 0.8, "poles": [-2, -5, -8], "T": 1.0, "k_d": 2.0, "k_T": 0.1, "eta": 0.5}),
    "linear-smc": ("paper-2nd-order", {"poles": [-3], "K": 1.0, "q": 2.0}),
    "linear-smc-sat": ("paper-3rd-order", {"c": [6, 5], "K": 1.0, "boundary_layer": 0.05}),
    "ntsm": ("paper-2nd-order", {"beta": 2.0, "p": 5, "q": 3, "K": 1.0}),
    "super-twisting": ("mismatch-2nd-order", {"poles": [-3], "k1": 3.0, "k2": 4.4}),
    "continuous-twisting": ("paper-3rd-order", {"poles": [-2], "k1": 13.7, "k2": 8.3, "k3": 6.3, "k4": 3.0}),
    "decentralised-model-free": (
        "manipulator-2link",
        {"reference": "feng-2002", "alpha": "9/16", "beta": [10, 7], "k_eta": 40, "gamma": 50, "chi": 5},
    ),
    "multi-joint-model-based": (
        "manipulator-2link",
        {"reference": "feng-2002", "alpha": "9/16", "beta": [10, 7], "k_eta": [20, 10], "gamma": 50},
    ),
    "computed-torque-pd": ("manipulator-2link", {"reference": "feng-2002", "kp": 100, "kd": [20, 25]}),
    "joint-linear-smc": (
        "manipulator-2link",
        {
            "reference": {"kind": "sinusoids", "offset": 1.0, "amplitude": 0.2, "omega": 2.0},
            "lam": 5,
            "k": 10,
            "boundary_layer": 0.1,
        },
    ),
}

#: The implicit discretization of the sign (docs/digital-sliding-mode.md), for every kind that
#: has it, and with the paper's laws' real-loop options: label -> (kind, plant, parameters).
IMPLICIT_EXAMPLES: dict[str, tuple[str, str, dict[str, Any]]] = {
    "linear-smc": ("linear-smc", "paper-2nd-order", {"poles": [-3], "K": 1.0, "q": 2.0, "discretization": "implicit"}),
    "super-twisting": (
        "super-twisting",
        "mismatch-2nd-order",
        {"poles": [-3], "k1": 3.0, "k2": 4.4, "discretization": "implicit"},
    ),
    "model-based": (
        "model-based",
        "paper-2nd-order",
        {"alpha": "9/16", "beta": [10, 7], "k_eta": 3, "gamma": 50, "discretization": "implicit"},
    ),
    "model-free": (
        "model-free",
        "paper-2nd-order",
        {"alpha": "9/16", "beta": [10, 7], "k_eta": 40, "gamma": 50, "chi": 5, "discretization": "implicit", "nominal_b": 1},
    ),
    "model-based with regularisation, Levant and anti-windup": (
        "model-based",
        "paper-2nd-order",
        {
            "alpha": "9/16",
            "beta": [10, 7],
            "k_eta": 3,
            "gamma": 50,
            "discretization": "implicit",
            "regularization": 1e-3,
            "derivative": "levant",
            "levant_lipschitz": 100,
            "anti_windup": "back-calculation",
            "u_max": 5,
            "tracking_time": 0.05,
        },
    ),
    "decentralised-model-free": (
        "decentralised-model-free",
        "manipulator-2link",
        {
            "reference": "feng-2002",
            "alpha": "9/16",
            "beta": [10, 7],
            "k_eta": 40,
            "gamma": 50,
            "chi": 5,
            "discretization": "implicit",
            "nominal_b": [0.18, 0.18],
        },
    ),
    "multi-joint-model-based": (
        "multi-joint-model-based",
        "manipulator-2link",
        {
            "reference": "feng-2002",
            "alpha": "9/16",
            "beta": [10, 7],
            "k_eta": [20, 10],
            "gamma": 50,
            "discretization": "implicit",
        },
    ),
    "model-free-linear with the filtered difference and clamping": (
        "model-free-linear",
        "paper-3rd-order",
        {
            "poles": [-2, -5, -8],
            "k_eta": 40,
            "gamma": 50,
            "chi": 5,
            "discretization": "implicit",
            "nominal_b": 2,
            "derivative": "filtered",
            "derivative_time_constant": 1e-3,
            "anti_windup": "clamping",
            "u_max": 20,
        },
    ),
}
