"""`fotsm list`: what an experiment file can name, read from where it is defined (the catalog,
the schema), as text and as JSON; a bad WHAT is one line."""

import json

import pytest

from fotsm.catalog.controllers import KINDS
from fotsm.catalog.plants import builtin_plant
from fotsm.files.experiment_schema import ExperimentConfig
from fotsm.files.listing import LISTS, listing
from helpers import fotsm_cli


def test_every_kind_plant_and_reference_is_listed_as_the_catalog_has_it(capsys, monkeypatch) -> None:
    code, out, _ = fotsm_cli(capsys, monkeypatch, "list", "kinds", "--json")
    kinds = json.loads(out)
    assert code == 0 and [k["name"] for k in kinds] == [k.name for k in KINDS]
    assert {key: kinds[0][key] for key in ("name", "description", "needs")} == {
        "name": "model-based",
        "description": "the paper's Eqs. (6)-(9)",
        "needs": ["model f, b"],
    }
    parameters = {p["name"]: p for p in kinds[0]["parameters"]}
    assert [p.name for p in KINDS[0].parameters] == list(parameters)  # as the declaration has them, in order
    assert parameters["k_eta"]["default"] == "required" and parameters["k_eta"]["runtime"]
    assert parameters["n_nodes"] == {
        "name": "n_nodes",
        "type": "int",
        "default": 5,
        "bounds": None,
        "unit": None,
        "description": "the number l of Gaussian nodes of Eq. (5), at most 10000",
        "runtime": False,
    }
    assert parameters["derivative_time_constant"]["unit"] == "s" and parameters["initial_u2"]["default"] == 0.0
    twisting = {p["name"]: p for p in kinds[-1]["parameters"]}
    assert kinds[-1]["name"] == "continuous-twisting" and set(twisting) == {
        "c",
        "poles",
        "k1",
        "k2",
        "k3",
        "k4",
        "f",
        "b",
        "initial_eta",
    }
    plants = {p["name"]: p for p in listing("plants")}
    arm = builtin_plant("manipulator-2link")
    assert plants["manipulator-2link"]["parameters"]["payload"] == 0.0 and plants["manipulator-2link"]["states"] == list(
        arm.state_names
    )
    assert plants["paper-2nd-order"]["parameters"] == {"amplitude": 0.1, "frequency": 20.0}
    references = {r["name"]: r for r in listing("references")}
    assert (
        references["point-to-point"]["fields"] == ["start", "end", "t0", "duration"]
        and references["feng-2002"]["components"] == 2
    )


def test_the_fields_are_the_schemas(capsys, monkeypatch) -> None:
    fields = {f["name"]: f for f in listing("fields")}
    assert fields["simulation.Ts"] == {
        "name": "simulation.Ts",
        "type": "float",
        "default": "required",
        "bounds": "> 0",
        "table": "[simulation]: sample period, horizon, start time, RK4 steps per sample, divergence bound.",
    }
    assert fields["sensor.noise_std"]["type"] == "float | list[float]" and fields["simulation.substeps"]["default"] == 1
    assert fields["tune.constraints.success_rate"]["bounds"] == "> 0, <= 1" and "tune.free.NAME.scale" in fields
    assert {"sweep.system.x0", "sweep.controller.NAME", "sweep.actuator.NAME", "controller.kind", "controller.NAME"} <= set(
        fields
    )
    assert "'continuous-twisting'" in fields["controller.kind"]["type"] and "controller.k_eta" not in fields
    tables = {name.split(".")[0] for name in fields}
    assert tables <= set(ExperimentConfig.model_fields) and tables >= {
        "system",
        "simulation",
        "sensor",
        "actuator",
        "sweep",
        "tune",
    }
    code, out, _ = fotsm_cli(capsys, monkeypatch, "list", "fields")
    assert code == 0 and "simulation.Ts: float (required), > 0" in out.splitlines()
    assert "# [simulation]: sample period, horizon, start time, RK4 steps per sample, divergence bound." in out


@pytest.mark.parametrize("what", sorted(LISTS))
def test_each_list_prints_as_text_and_as_json(what: str, capsys, monkeypatch) -> None:
    code, out, err = fotsm_cli(capsys, monkeypatch, "list", what)
    assert code == 0 and out.strip() and err == ""
    code, out, _ = fotsm_cli(capsys, monkeypatch, "list", what, "--json")
    assert code == 0 and json.loads(out) == json.loads(json.dumps(listing(what), default=str))


def test_a_bad_list_is_one_line(capsys, monkeypatch) -> None:
    code, out, err = fotsm_cli(capsys, monkeypatch, "list", "kindz")
    assert (
        code == 2
        and out == ""
        and err == "error: WHAT must be one of kinds, plants, references, fields, distributions; got 'kindz'\n"
    )
