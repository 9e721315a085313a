"""The FMU's tunable parameters: the law's run-time entries (those NAME_step_with reads) as
FMI tunable parameters named after their entries, started at the design's values; fmi2SetReal
changes u from the next sample exactly as `SampledController.with_law_params` does in Python;
the entries fixed at export (and the sample period) are constants a master cannot set."""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.export.files import param_names
from fotsm.export.fmu import export_fmu, tunable_names
from fotsm.export.fmu_check import FmuController
from fotsm.kernels.status import Status

pytest.importorskip("fmpy")


def scalar_variables(fmu: Path) -> dict[str, ET.Element]:
    with zipfile.ZipFile(fmu) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    return {v.get("name", ""): v for v in root.iter("ScalarVariable")}


def measurements(k: int) -> np.ndarray:
    return np.array([0.5 * np.cos(3e-3 * k), -0.4 * np.sin(5e-3 * k), 0.2 * np.cos(7e-3 * k)])


def test_the_run_time_entries_are_tunable_parameters_started_at_the_design_and_the_fixed_ones_constants(tmp_path: Path) -> None:
    controller = fotsm.paper_case(2).controller
    written = export_fmu(controller, "law", tmp_path)
    found = scalar_variables(written.fmu)
    design = controller.law_parts().params
    names = param_names(controller)
    for name in ("gain", "adapt_rate", "chi", "filter", "beta[1]", "beta[2]", "alphas[2]", "centres[15]"):
        variable = found[name]
        assert (variable.get("causality"), variable.get("variability")) == ("parameter", "tunable")
        assert "tunable, read by law_step_with" in variable.get("description", "")
    assert float(found["gain"][0].get("start", "")) == design[names.index("gain")] == 40.0  # k + eta of Case 2
    assert float(found["beta[2]"][0].get("start", "")) == 7.0
    for name in ("order", "nodes", "deriv_mode", "Ts"):
        assert (found[name].get("causality"), found[name].get("variability")) == ("local", "constant")
    assert "fixed in the C at export" in found["order"].get("description", "")
    assert "sample period" in found["Ts"].get("description", "")
    master = FmuController(written)
    every = [name for name in found if found[name].get("causality") in ("parameter", "local")]
    assert master.parameters(every) == [float(found[name][0].get("start", "")) for name in every]
    for fixed in ("order", "Ts"):
        with pytest.raises(Exception, match="fmi2SetReal"):
            master.set_parameters({fixed: 3.0})
    with pytest.raises(Exception, match="fmi2SetReal"):
        master.set_parameters({"gain": float("nan")})
    master.close()


@pytest.mark.parametrize(
    ("case", "changes", "fmi"),
    [
        (2, {"gain": 55.0, "beta[2]": 8.5, "adapt_rate": 0.0}, 2),
        (4, {"chi": 2.0, "filter": 0.9998, "alphas[1]": 0.55}, 3),
        ("arm", {"joint2.gain": 12.0}, 2),
    ],
)
def test_a_gain_set_mid_run_changes_u_from_the_next_sample_exactly_as_with_law_params(
    case: int | str, changes: dict[str, float], fmi: int, tmp_path: Path
) -> None:
    controller = fotsm.manipulator_experiment().controller if case == "arm" else fotsm.paper_case(case).controller
    written = export_fmu(controller, "law", tmp_path, fmi=fmi)
    master = FmuController(written)
    master.reset()
    python = controller.replace()
    n, Ts = controller.n_states, controller.Ts
    x = [np.resize(measurements(k), n) for k in range(400)]
    theirs, ours = [], []
    for k in range(200):
        assert master.step(k * Ts, x[k]) == Status.OK
        theirs.append(master.u)
        ours.append(np.atleast_1d(python.step(k * Ts, x[k])).copy())
    params = python.law_parts().params.copy()
    entries = tunable_names(written.files)
    for name, value in changes.items():
        params[entries[name]] = value
    untuned = python.with_law_params(python.law_parts().params)
    python = python.with_law_params(params)
    master.set_parameters(changes)
    assert master.parameters(list(changes)) == list(changes.values())
    before = []
    for k in range(200, 400):
        assert master.step(k * Ts, x[k]) == Status.OK
        theirs.append(master.u)
        ours.append(np.atleast_1d(python.step(k * Ts, x[k])).copy())
        before.append(np.atleast_1d(untuned.step(k * Ts, x[k])).copy())
    assert np.array_equal(np.array(theirs), np.array(ours))
    assert np.all(np.any(np.array(ours[200:]) != np.array(before), axis=1))  # the change took effect at once
    master.close()


def test_reset_and_the_fmu_states_carry_the_parameters(tmp_path: Path) -> None:
    controller = fotsm.paper_case(1).controller
    written = export_fmu(controller, "law", tmp_path)
    design = [float(controller.law_parts().params[tunable_names(written.files)[name]]) for name in ("gain", "beta[1]")]
    master = FmuController(written)
    master.reset()
    slave = master._slave
    saved = slave.getFMUstate()
    master.set_parameters({"gain": 70.0, "beta[1]": 2.0})
    tuned = slave.getFMUstate()
    slave.setFMUstate(saved)
    assert master.parameters(["gain", "beta[1]"]) == design
    slave.setFMUstate(tuned)
    assert master.parameters(["gain", "beta[1]"]) == [70.0, 2.0]
    slave.reset()
    assert master.parameters(["gain", "beta[1]"]) == design
    slave.freeFMUstate(saved)
    slave.freeFMUstate(tuned)
    master.close()


def test_a_single_precision_fmu_starts_its_parameters_at_their_float_values(tmp_path: Path) -> None:
    written = export_fmu(fotsm.paper_case(3).controller, "law", tmp_path, "single")
    found = scalar_variables(written.fmu)
    names = [name for name in found if found[name].get("causality") == "parameter"]
    starts = [float(found[name][0].get("start", "")) for name in names]
    assert starts == [float(np.float32(v)) for v in starts]
    assert float(found["filter"][0].get("start", "")) != float(np.exp(-5.0 * 1e-4))  # rounded to float
    master = FmuController(written)
    assert master.parameters(names) == starts
    master.set_parameters({"gain": 0.1})
    assert master.parameters(["gain"]) == [float(np.float32(0.1))]
    master.close()


def test_a_frozen_fmu_starts_the_adaptation_rate_at_zero_and_keeps_it_tunable(tmp_path: Path) -> None:
    controller = fotsm.paper_case(2).controller
    found = scalar_variables(export_fmu(controller, "law", tmp_path, frozen=True).fmu)
    assert float(found["adapt_rate"][0].get("start", "")) == 0.0 and found["adapt_rate"].get("variability") == "tunable"
    assert float(found["gain"][0].get("start", "")) == 40.0
