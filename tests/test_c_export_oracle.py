"""The transpiled C export against the hand-written emitters it replaces (the oracle), while both
exist: for every kind they exported, with and without the real-loop options, the two C
controllers are fed the same measurements (a closed-loop run through a noisy sensor, then
random excursions with non-finite samples) and must give the same status, u, state and log at
every sample, bit for bit, in double precision."""

from __future__ import annotations

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.export import c_files
from fotsm.export.emit import check_name
from fotsm.export.laws import law_code
from fotsm.export.program import assemble
from fotsm.export.verify import CController, load_c_controller, random_excursions, trajectory_samples
from fotsm.studies.compare.design import comparison_plant, matched_design
from fotsm.transpile.precision import precision_named
from test_c_export_options import LOOPS, experiment_of

pytest.importorskip("cffi")


def legacy_files(controller: fotsm.SampledController, name: str) -> object:
    """The C of the hand-written emitters."""
    precision = precision_named("double")
    return assemble(check_name(name), law_code(controller, precision, name, False), precision, "")


def same_sample(old: CController, new: CController, t: float, x: np.ndarray) -> bool:
    status = old.step(t, x)
    if new.step(t, x) != status:
        return False
    return bool(
        np.array_equal(old.u.view(np.uint64), new.u.view(np.uint64))
        and np.array_equal(old.flat_state().view(np.uint64), new.flat_state().view(np.uint64))
        and np.array_equal(old.log.view(np.uint64)[: len(new.files.law.log_names)], new.log.view(np.uint64)[: len(new.files.law.log_names)])
    )


def agree(controller: fotsm.SampledController, experiment: fotsm.Experiment) -> None:
    old = load_c_controller(legacy_files(controller, "old"))  # type: ignore[arg-type]
    new = load_c_controller(c_files(controller, "new"))
    samples = list(trajectory_samples(experiment)) + list(random_excursions(controller.n_states, 1.0, Ts=controller.Ts))
    different = [k for k, (t, x) in enumerate(samples) if not same_sample(old, new, t, x)]
    assert not different, f"{len(different)} of {len(samples)} samples differ, the first at {different[0]}"


def chain_contenders() -> list[tuple[str, int]]:
    return [(c.label, case) for case in (1, 2, 3, 4) for c in matched_design(case, comparison_plant(case)).contenders]


@pytest.mark.parametrize(("label", "case"), chain_contenders())
def test_every_chain_law_of_compare_is_the_oracle_bit_for_bit(label: str, case: int) -> None:
    plant = comparison_plant(case)
    contender = next(c for c in matched_design(case, plant).contenders if c.label == label)
    controller = build_controller(contender.kind, plant, 1e-4, **contender.params)
    agree(controller, fotsm.Experiment(plant, controller, fotsm.paper_case(case).x0, 0.3))


@pytest.mark.parametrize(("kind", "options"), [(kind, name) for kind, (_, options) in LOOPS.items() for name in options])
def test_every_real_loop_option_is_the_oracle_bit_for_bit(kind: str, options: str) -> None:
    experiment = experiment_of(kind, options)
    agree(experiment.controller, experiment)


@pytest.mark.parametrize("kind", ["decentralised-model-free", "multi-joint-model-based"])
def test_the_joint_space_laws_are_the_oracle_bit_for_bit(kind: str) -> None:
    run = fotsm.manipulator_experiment(kind, T=1.0)
    agree(run.controller, run)
