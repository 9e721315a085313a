"""The C of each law family, one module each: `paper` (the paper's two laws), `baselines`
(the chain baselines), `joint` (the joint-space laws of Remark 7). `law_code` picks the
family of a controller; the catalog's kinds it knows are `SUPPORTED_KINDS`."""

from __future__ import annotations

from collections.abc import Callable

from fotsm.controllers.base import SampledController
from fotsm.controllers.baselines.feng import FengFOTSMController
from fotsm.controllers.baselines.linear_smc import LinearSlidingModeController
from fotsm.controllers.baselines.ntsm import NonsingularTSMController
from fotsm.controllers.baselines.super_twisting import SuperTwistingController
from fotsm.controllers.joint.multi_joint import (
    DecentralisedModelFreeController,
    MultiJointModelBasedController,
)
from fotsm.controllers.paper.model_based import ModelBasedController
from fotsm.controllers.paper.model_free import ModelFreeController
from fotsm.errors import ConfigurationError
from fotsm.export.laws import baselines, joint, paper
from fotsm.transpile.precision import Precision
from fotsm.export.program import LawCode

Family = Callable[[SampledController, Precision, str, bool], LawCode]

#: controller class: (the catalog's kinds it serves, the family's emitter)
FAMILIES: dict[type, tuple[tuple[str, ...], Family]] = {
    ModelFreeController: (("model-free", "model-free-linear"), paper.paper_law),  # type: ignore[dict-item]
    ModelBasedController: (("model-based", "model-based-linear"), paper.paper_law),  # type: ignore[dict-item]
    FengFOTSMController: (("feng-2014",), baselines.baseline_law),  # type: ignore[dict-item]
    LinearSlidingModeController: (("linear-smc", "linear-smc-sat"), baselines.baseline_law),  # type: ignore[dict-item]
    NonsingularTSMController: (("ntsm",), baselines.baseline_law),  # type: ignore[dict-item]
    SuperTwistingController: (("super-twisting",), baselines.baseline_law),  # type: ignore[dict-item]
    DecentralisedModelFreeController: (("decentralised-model-free",), joint.joint_law),  # type: ignore[dict-item]
    MultiJointModelBasedController: (("multi-joint-model-based",), joint.joint_law),  # type: ignore[dict-item]
}
SUPPORTED_KINDS = tuple(kind for kinds, _ in FAMILIES.values() for kind in kinds)


def law_code(controller: object, precision: Precision, prefix: str, frozen: bool) -> LawCode:
    """The C of `controller`'s law, or a refusal that lists the controllers C export knows."""
    family = FAMILIES.get(type(controller))
    if family is None:
        shown = type(controller).__name__
        raise ConfigurationError(
            f"C export does not know the controller {shown}; it exports the kinds {', '.join(SUPPORTED_KINDS)}"
        )
    return family[1](controller, precision, prefix, frozen)  # type: ignore[arg-type]
