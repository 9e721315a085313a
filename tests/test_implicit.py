"""The implicit (backward-Euler) discretization of the sign (docs/digital-sliding-mode.md): what it
promises in the sampled loop, the closed forms of each law, and its errors."""

from __future__ import annotations

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.controllers.baselines.super_twisting import implicit_super_twisting
from fotsm.errors import ConfigurationError
from helpers import fotsm_cli

AMPLITUDE = 0.5
PLANT = fotsm.ChainSystem(2, d=lambda t, x: AMPLITUDE * np.sin(3 * t), name="disturbed double integrator")


def sliding_run(kind: str, discretization: str, Ts: float, **gains: float) -> tuple[float, float, int]:
    """(max|s|, total variation of u per second, sign flips of u) over t in [3, 5] s, after reaching."""
    controllers = {"linear-smc": fotsm.LinearSlidingModeController, "super-twisting": fotsm.SuperTwistingController}
    controller = controllers[kind]([1.0], f=0.0, b=1.0, Ts=Ts, discretization=discretization, **gains)
    run = fotsm.simulate(fotsm.Experiment(PLANT, controller, [1.0, 0.0], 5.0, substeps=10)).columns()
    late = np.asarray(run["t"]) >= 3.0
    u, s = np.asarray(run["u"])[late], np.asarray(run["s"])[late]
    return float(np.max(np.abs(s))), float(np.sum(np.abs(np.diff(u))) / 2.0), int(np.count_nonzero(np.diff(np.sign(u))))


@pytest.mark.parametrize("Ts", [1e-2, 1e-3])
def test_implicit_linear_smc_slides_without_switching_and_its_gain_sets_no_chattering(Ts: float) -> None:
    """In the layer |s| <= Ts K the implicit u is the equivalent control: s_{k+1} = Ts d, so the band is
    Ts max|d| whatever K; u changes sign only where -d does (twice in [3, 5] s); its total variation is
    that of the equivalent control, the same at every Ts and K. The explicit u switches at nearly every
    sample: band about Ts (K + |d|), total variation about K / Ts."""
    for K in (2.0, 20.0):
        band, variation, flips = sliding_run("linear-smc", "implicit", Ts, K=K)
        assert AMPLITUDE * Ts * 0.99 <= band <= AMPLITUDE * Ts * 1.01
        assert flips == 2
        assert 0.9 <= variation <= 1.0
        band, variation, flips = sliding_run("linear-smc", "explicit", Ts, K=K)
        assert band >= 0.8 * Ts * K
        assert variation >= 0.8 * K / Ts
        assert flips >= 0.4 * 2.0 / Ts


def test_implicit_super_twisting_chatters_less_but_its_band_is_first_order() -> None:
    """Brogliato, Polyakov and Efimov's implicit super-twisting with the cancelled model's prediction
    (d left out): u's total variation stays that of the equivalent control, below the explicit one's.
    The price: near s = 0 the implicit sig^(1/2) term is deadbeat, s_{k+1} = Ts d, so the band is
    Ts max|d| (first order), where the explicit super-twisting's is second order (smaller)."""
    gains = {"k1": 1.5 * np.sqrt(1.5), "k2": 1.1 * 1.5}
    bands = []
    for Ts in (1e-2, 1e-3):
        band, variation, flips = sliding_run("super-twisting", "implicit", Ts, **gains)
        explicit_band, explicit_variation, _ = sliding_run("super-twisting", "explicit", Ts, **gains)
        assert flips <= 4 and variation <= 1.2
        assert variation < explicit_variation
        assert AMPLITUDE * Ts * 0.99 <= band <= AMPLITUDE * Ts * 1.01
        assert explicit_band < 0.1 * band
        bands.append(band)
    assert 8 <= bands[0] / bands[1] <= 12


@pytest.mark.parametrize("seed", range(5))
def test_the_implicit_super_twisting_step_solves_its_implicit_equation(seed: int) -> None:
    """s_{k+1} = s + Ts w - Ts^2 k2 zeta - Ts k1 sig^(1/2)(s_{k+1}) with zeta in Sgn(s_{k+1})."""
    rng = np.random.default_rng(seed)
    for _ in range(200):
        s, w = rng.normal(scale=10.0 ** rng.uniform(-6, 1), size=2)
        period, k1, k2 = 10.0 ** rng.uniform(-4, -1), rng.uniform(0.1, 10), rng.uniform(0.1, 10)
        s_next, zeta = implicit_super_twisting(s, w, period, k1, k2)
        residual = s + period * w - period**2 * k2 * zeta - period * k1 * np.sign(s_next) * np.sqrt(abs(s_next)) - s_next
        assert abs(residual) <= 1e-12 * max(1.0, abs(s), abs(period * w))
        assert abs(zeta) <= 1.0
        if s_next != 0.0:
            assert zeta == np.sign(s_next)


def first_sample(kind: str, x: list[float], **params: object) -> tuple[float, float, float]:
    """(s, the integrator or filter state, W^T phi) after one step of a paper law at Ts = 1 ms."""
    controller = build_controller(kind, fotsm.paper_second_order(), 1e-3, alpha="9/16", beta=[10, 7], gamma=50, **params)
    controller.step(0.0, x)
    return (
        controller.signal("s"),
        controller.state[controller.state_names.index("u2" if kind == "model-based" else "u_filter")],
        controller.network_output,
    )


def test_the_model_based_law_inside_the_layer_steps_u2_to_cancel_s() -> None:
    """|s| <= Ts (k + eta): zeta = s / (Ts (k + eta)), so u2 moves by -Ts W^T phi - s (Eq. 8 implicit);
    outside the layer it is the explicit law."""
    k_eta = 3.0
    for x, inside in (([1e-12, 0.0], True), ([0.5, 0.2], False)):
        s, u2, output = first_sample("model-based", x, k_eta=k_eta, discretization="implicit")
        assert (abs(s) <= 1e-3 * k_eta) == inside
        expected = -1e-3 * output - (s if inside else 1e-3 * k_eta * np.sign(s))
        assert u2 == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_the_model_free_law_inside_the_layer_moves_u_by_s_over_the_nominal_b() -> None:
    """h = b^ (1 - e^{-chi Ts}) (k + eta): inside |s| <= h, tau = -s / (b^ (1 - a)) - W^T phi / chi."""
    k_eta, chi, nominal_b = 40.0, 5.0, 2.0
    a = np.exp(-chi * 1e-3)
    step = nominal_b * (1 - a) * k_eta
    s, u, output = first_sample("model-free", [1e-4, 0.0], k_eta=k_eta, chi=chi, discretization="implicit", nominal_b=nominal_b)
    assert abs(s) <= step
    tau = -k_eta * s / step - output / chi
    assert u == pytest.approx((1 - a) * tau, rel=1e-12)


def model_free_case2(**params: object) -> tuple[float, float, int]:
    """(band over the last 2 s, TV of u per second there, sign flips there) of Case 2's model-free law."""
    plant = fotsm.paper_second_order()
    controller = build_controller("model-free", plant, 1e-3, alpha="9/16", beta=[10, 7], k_eta=40, gamma=50, chi=5, **params)
    run = fotsm.simulate(fotsm.Experiment(plant, controller, [1.0, 0.0], 6.0))
    late = run.t >= 4.0
    u = np.ravel(run.u)[late]
    return (
        float(np.max(np.abs(run.x[late]))),
        float(np.sum(np.abs(np.diff(u))) / 2.0),
        int(np.count_nonzero(np.diff(np.sign(u)))),
    )


def test_the_implicit_model_free_law_needs_a_nominal_b_above_half_the_true_one() -> None:
    """In the layer s_{k+1} = (1 - b / b^) s_k: b^ >= b slides without switching; b^ = b/3 (< b/2) is unstable
    in the layer and falls back to the explicit law's chattering."""
    _, explicit_tv, explicit_flips = model_free_case2()
    _, exact_tv, exact_flips = model_free_case2(discretization="implicit", nominal_b=1.0)
    _, safe_tv, safe_flips = model_free_case2(discretization="implicit", nominal_b=3.0)
    _, low_tv, _ = model_free_case2(discretization="implicit", nominal_b=1.0 / 3.0)
    assert exact_tv < 0.1 * explicit_tv and safe_tv < 0.1 * explicit_tv
    assert max(exact_flips, safe_flips) < 0.1 * explicit_flips
    assert low_tv > 0.5 * explicit_tv


@pytest.mark.parametrize(
    ("kind", "params", "message"),
    [
        ("linear-smc", {"discretization": "implicite"}, "discretization must be one of 'explicit', 'implicit'; got 'implicite'"),
        ("model-free", {"discretization": "implicit"}, "needs nominal_b"),
        ("model-free", {"nominal_b": 1.0}, "nominal_b is used only by discretization = 'implicit'"),
        ("model-free", {"discretization": "implicit", "nominal_b": -1.0}, "nominal_b"),
    ],
)
def test_bad_discretizations_are_refused_naming_the_value(kind: str, params: dict[str, object], message: str) -> None:
    gains = (
        {"poles": [-3], "K": 1.0}
        if kind == "linear-smc"
        else {"alpha": "9/16", "beta": [10, 7], "k_eta": 4, "gamma": 5, "chi": 5}
    )
    with pytest.raises(ConfigurationError, match=message.replace("(", r"\(").replace(")", r"\)")):
        build_controller(kind, fotsm.paper_second_order(), 1e-3, **gains, **params)


def test_the_implicit_sign_and_a_boundary_layer_are_refused_together() -> None:
    with pytest.raises(ConfigurationError, match="replaces the boundary layer"):
        fotsm.LinearSlidingModeController([2.0], K=1.0, boundary_layer=0.1, f=0.0, Ts=1e-3, discretization="implicit")
    with pytest.raises(ConfigurationError, match="discretization"):
        build_controller(
            "linear-smc-sat", fotsm.paper_second_order(), 1e-3, poles=[-3], K=1.0, boundary_layer=0.1, discretization="implicit"
        )


def test_the_cli_refuses_a_bad_discretization_in_one_line(
    tmp_path: object, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    code, _, err = fotsm_cli(
        capsys,
        monkeypatch,
        "run",
        "examples/paper_case2.toml",
        "--set",
        "controller.discretization=backward",
        "--set",
        "simulation.T=0.01",
    )
    assert code == 2
    assert "controller.discretization must be 'explicit' or 'implicit'; got 'backward'" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_an_implicit_controller_file_is_written_and_loaded_with_its_discretization(tmp_path: object) -> None:
    from pathlib import Path

    plant = fotsm.paper_second_order()
    controller = build_controller(
        "model-free", plant, 1e-3, alpha="9/16", beta=[10, 7], k_eta=40, gamma=50, chi=5, discretization="implicit", nominal_b=1.5
    )
    path = Path(str(tmp_path)) / "implicit.json"
    fotsm.save_controller(controller, path)
    restored = fotsm.load_controller(path)
    assert restored.config["discretization"] == "implicit" and restored.config["nominal_b"] == 1.5
    assert np.array_equal(restored.law_parts().params, controller.law_parts().params)
