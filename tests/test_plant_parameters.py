"""Built-in plants' named parameters: what they set in params, a sweep of them against single
runs of the plant built with those values, the controller's model kept nominal, and errors."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.catalog.plants import builtin_plant
from fotsm.controllers.joint.tracking import tracking_reference
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_file import build_experiment, config_toml, parse_config
from fotsm.metrics.tracking import angle_error_result
from fotsm.studies.sweep.study import Study
from fotsm.studies.sweep.summary import worst_case_document
from fotsm.systems.base import parameter_columns
from fotsm.systems.manipulator import FENG_PARAMETERS, Link, PlanarManipulator, feng_two_link_arm, uniform_arm
from helpers import fotsm_cli, same_row, stored_row

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

GAINS = 'alpha = "9/16"\nbeta = [10, 7]\nk_eta = 40\ngamma = 50\nchi = 5\n'
#: 3 trajectories of 1.5 s on the exact kernel, whose rows equal simulate()'s.
EXACT_SWEEP = (
    "[simulation]\nTs = 1e-3\nT = 1.5\nsubsteps = 2\n[sweep]\ntrajectories = 3\nseed = 3\ntolerance = 1e-2\nexact = true\n"
)

ARM_SWEEP = f"""
name = "arm over payload"
[system]
builtin = "manipulator-2link"
x0 = [1.0, 1.5, 0.0, 0.0]
[controller]
kind = "decentralised-model-free"
reference = "feng-2002"
{GAINS}{EXACT_SWEEP}[sweep.system.parameters.payload]
distribution = "uniform"
low = 0.0
high = 2.0
"""

COMPUTED_TORQUE = """[controller]
kind = "computed-torque-pd"
reference = "feng-2002"
kp = 100
kd = 20
"""

CHAIN_SWEEP = f"""
name = "paper's plant over its disturbance"
[system]
builtin = "paper-2nd-order"
x0 = [1.0, 0.0]
[controller]
kind = "model-free"
{GAINS}{EXACT_SWEEP}[sweep.system.parameters.amplitude]
distribution = "uniform"
low = 0.0
high = 2.0
[sweep.system.parameters.frequency]
distribution = "grid"
values = [5.0, 40.0]
"""


def arm_built_with(name: str, value: float) -> PlanarManipulator:
    """The two-link arm with one of its named parameters changed, through its constructor."""
    arm = feng_two_link_arm()
    links = list(arm.links)
    if name == "payload":
        return arm.replace(payload=value)
    if name == "g":
        return arm.replace(gravity=value)
    field, joint = {"m": "mass", "r": "length", "J": "rotor_inertia"}[name[0]], int(name[1]) - 1
    changes = {field: value, "com": value} if field == "length" else {field: value}
    links[joint] = links[joint].replace(**changes)
    return arm.replace(links=tuple(links))


@pytest.mark.parametrize(
    ("name", "value"),
    [("m1", 0.7), ("m2", 2.5), ("r1", 1.3), ("r2", 0.6), ("J1", 4.0), ("J2", 6.5), ("g", 9.0), ("payload", 1.2)],
)
def test_each_named_parameter_of_the_arm_sets_what_its_model_means(name: str, value: float) -> None:
    arm = feng_two_link_arm()
    params = arm.params.copy()
    params[list(arm.parameter_columns[name])] = value
    np.testing.assert_array_equal(params, arm_built_with(name, value).params)
    np.testing.assert_array_equal(params, arm.with_parameters({name: value}).params)
    assert tuple(arm.parameter_columns) == tuple(FENG_PARAMETERS)


def test_a_payload_is_the_last_link_made_heavier_by_the_parallel_axis_theorem() -> None:
    """m' = m + m_p, c' = (m c + m_p l) / m', I' = I + m c^2 + m_p l^2 - m' c'^2 (the docstring)."""
    mp, q, qd = 0.8, np.array([0.4, -1.1, 0.7]), np.array([0.3, -0.5, 1.2])
    arm = uniform_arm(3, mass=1.2, length=0.6).replace(payload=mp)
    tip = arm.links[-1]
    heavier = tip.mass + mp
    com = (tip.mass * tip.com + mp * tip.length) / heavier
    inertia = tip.inertia + tip.mass * tip.com**2 + mp * tip.length**2 - heavier * com**2
    equivalent = arm.replace(
        links=(*arm.links[:-1], Link(mass=heavier, length=tip.length, com=com, inertia=inertia)), payload=0.0
    )
    np.testing.assert_allclose(arm.mass_matrix(q), equivalent.mass_matrix(q), rtol=1e-13)
    np.testing.assert_allclose(arm.bias_torques(q, qd), equivalent.bias_torques(q, qd), rtol=1e-12)
    feng = feng_two_link_arm()
    assert arm_built_with("payload", mp).mass_matrix(q[:2]) == pytest.approx(
        arm_built_with("m2", 1.5 + mp).mass_matrix(q[:2]), rel=1e-14
    )
    assert feng.links[1].com == feng.links[1].length and feng.links[1].inertia == 0.0  # the point mass at the tip


def test_a_manipulator_without_names_has_its_plain_entries_and_the_names_are_checked() -> None:
    arm = uniform_arm(2)
    assert set(arm.parameter_columns) == {
        "gravity",
        "payload",
        *(f"{field}{i}" for field in ("mass", "length", "com", "inertia", "rotor_inertia", "viscous", "coulomb") for i in (1, 2)),
    }
    assert arm.params[arm.parameter_columns["inertia2"][0]] == pytest.approx(1.0 * 0.5**2 / 12)
    assert arm.scaled(0.5).parameter_columns == arm.parameter_columns
    with pytest.raises(
        ConfigurationError, match=r"named_parameters\['m'\] must list entries among gravity, mass1, .*; got \['mass9'\]"
    ):
        PlanarManipulator(arm.links, named_parameters={"m": ["mass9"]})


def test_the_sinusoidal_chains_name_amplitude_and_frequency() -> None:
    plant = builtin_plant("paper-2nd-order")
    columns = plant.parameter_columns
    assert plant.params[list(columns["amplitude"])].tolist() == [0.1] and plant.params[list(columns["frequency"])].tolist() == [
        20.0
    ]
    assert plant.with_parameters({"frequency": 3.0}).params.tolist() == [0.1, 3.0]
    assert parameter_columns(object()) == {}
    expression = fotsm.ExpressionSystem(2, f="x2**3", d="a*sin(w*t)", parameters={"a": 0.1, "w": 20.0})
    assert expression.parameter_columns == {"a": (0,), "w": (1,)} and expression.with_parameters({"w": 5.0}).params.tolist() == [
        0.1,
        5.0,
    ]


def test_a_file_gives_a_builtin_plants_parameters_and_its_worst_cases_rerun_alone() -> None:
    given = parse_config(ARM_SWEEP.replace("[controller]", "[system.parameters]\nm2 = 2.0\npayload = 0.5\n[controller]"))
    study = Study(given)
    np.testing.assert_array_equal(
        study.plant.params, feng_two_link_arm().replace(payload=0.5).with_parameters({"m2": 2.0}).params
    )
    assert study.parameters[0].base == 0.5  # the file's value is the nominal one
    values = study.sample(0, 1)
    row = study.run_values(values)[0]
    document = worst_case_document(study, "arm", 0, {"system.parameters.payload": values[0, 0]})
    alone = build_experiment(parse_config(config_toml(document)))
    assert alone.plant.payload == ((0.0, values[0, 0]),) and alone.plant.links[1].mass == 2.0
    assert same_row(row, stored_row(angle_error_result(fotsm.simulate(alone), tracking_reference(alone.controller)), 1e-2))
    with pytest.raises(ConfigurationError, match=r"^system.parameters: payload mass must be >= 0"):
        build_experiment(parse_config(ARM_SWEEP.replace("[controller]", "[system.parameters]\npayload = -1.0\n[controller]")))


def test_a_sweep_of_the_payload_gives_the_rows_of_the_arm_built_with_each_payload() -> None:
    study = Study(parse_config(ARM_SWEEP))
    values = study.sample(0, 3)
    rows = study.run_values(values)
    reference = tracking_reference(study.experiment.controller)
    assert study.columns == ("system.parameters.payload",) and len(set(values[:, 0])) == 3
    for payload, row in zip(values[:, 0], rows, strict=True):
        run = fotsm.simulate(study.experiment.replace(plant=feng_two_link_arm().replace(payload=float(payload))))
        assert same_row(row, stored_row(angle_error_result(run, reference), 1e-2))
    assert len(set(rows[:, 4])) == 3  # the payload changes the torque each run needs


def test_a_sweep_of_the_chains_disturbance_gives_the_rows_of_each_disturbance() -> None:
    study = Study(parse_config(CHAIN_SWEEP))
    values = study.sample(0, 3)
    rows = study.run_values(values)
    for (amplitude, frequency), row in zip(values, rows, strict=True):
        plant = study.plant.with_disturbance(float(amplitude), float(frequency))
        assert same_row(row, stored_row(fotsm.simulate(study.experiment.replace(plant=plant)), 1e-2))


def test_the_controllers_model_stays_nominal_when_the_sweep_varies_the_plant() -> None:
    study = Study(parse_config(re.sub(r"\[controller\].*?(?=\[simulation\])", COMPUTED_TORQUE, ARM_SWEEP, flags=re.DOTALL)))
    values = study.sample(0, 3)
    arrays, _ = study.arrays(values)
    assert arrays["plant_params"].shape[0] == 3 and arrays["prepare_params"].shape[0] == 1
    np.testing.assert_array_equal(arrays["prepare_params"][0], study.experiment.controller.law_parts().prepare_params)
    rows = study.run_values(values)
    reference = tracking_reference(study.experiment.controller)
    for payload, row in zip(values[:, 0], rows, strict=True):
        heavy = feng_two_link_arm().replace(payload=float(payload))
        unaware = fotsm.simulate(study.experiment.replace(plant=heavy))  # the controller of the nominal arm
        assert same_row(row, stored_row(angle_error_result(unaware, reference), 1e-2))
        knowing = build_controller("computed-torque-pd", heavy, 1e-3, reference="feng-2002", kp=100, kd=20)
        informed = fotsm.simulate(study.experiment.replace(plant=heavy, controller=knowing))
        assert not same_row(row, stored_row(angle_error_result(informed, reference), 1e-2))


@pytest.mark.parametrize(
    ("command", "name", "message"),
    [
        (
            "sweep",
            "mass",
            "sweep.system.parameters.mass: the builtin plant 'manipulator-2link' has no parameter 'mass'; "
            "its parameters: m1, m2, r1, r2, J1, J2, g, payload",
        ),
        ("tune", "m3", "has no parameter 'm3'; its parameters: m1, m2, r1, r2, J1, J2, g, payload"),
    ],
)
def test_a_parameter_the_builtin_plant_lacks_is_refused_in_one_line(
    command: str, name: str, message: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    source = EXAMPLES / ("tune_manipulator.toml" if command == "tune" else "manipulator_2link.toml")
    text = source.read_text().replace(
        "[controller]", "[sweep.system.parameters.NAME]\ndistribution = 'uniform'\nlow = 0\nhigh = 1\n[controller]", 1
    )
    if command == "sweep":
        text += "[sweep]\ntrajectories = 2\n"
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("NAME", name))
    code, _, err = fotsm_cli(capsys, monkeypatch, command, str(bad), "--workers", "0", "--out", str(tmp_path / "out"))
    assert code == 2 and err.startswith("error: ") and message in err and err.count("\n") == 1
