"""Controllers on one discrete-time base (`base.SampledController`): the paper's two adaptive
FOTSM laws and its linear case (`paper/`), the baselines (`baselines/`), and the joint-space
laws for manipulators of Remark 7 (`joint/`). `fotsm.catalog` knows them by name."""

from fotsm.controllers.anti_windup import AntiWindup as AntiWindup
from fotsm.controllers.base import LawParts as LawParts
from fotsm.controllers.base import SampledController as SampledController
from fotsm.controllers.baselines.continuous_twisting import (
    ContinuousTwistingController as ContinuousTwistingController,
)
from fotsm.controllers.baselines.continuous_twisting import (
    continuous_twisting_gains as continuous_twisting_gains,
)
from fotsm.controllers.baselines.feng import FengFOTSMController as FengFOTSMController
from fotsm.controllers.baselines.linear_smc import (
    LinearSlidingModeController as LinearSlidingModeController,
)
from fotsm.controllers.baselines.ntsm import (
    NonsingularTSMController as NonsingularTSMController,
)
from fotsm.controllers.baselines.super_twisting import (
    SuperTwistingController as SuperTwistingController,
)
from fotsm.controllers.baselines.super_twisting import levant_gains as levant_gains
from fotsm.controllers.derivative import BackwardDifference as BackwardDifference
from fotsm.controllers.derivative import FilteredDifference as FilteredDifference
from fotsm.controllers.derivative import LevantDifferentiator as LevantDifferentiator
from fotsm.controllers.joint.baselines import ComputedTorquePD as ComputedTorquePD
from fotsm.controllers.joint.baselines import JointLinearSMC as JointLinearSMC
from fotsm.controllers.joint.multi_joint import (
    DecentralisedModelFreeController as DecentralisedModelFreeController,
)
from fotsm.controllers.joint.multi_joint import (
    MultiJointModelBasedController as MultiJointModelBasedController,
)
from fotsm.controllers.paper.linear_case import linear_manifold as linear_manifold
from fotsm.controllers.paper.linear_case import (
    with_linear_manifold as with_linear_manifold,
)
from fotsm.controllers.paper.model_based import (
    ModelBasedController as ModelBasedController,
)
from fotsm.controllers.paper.model_free import (
    ModelFreeController as ModelFreeController,
)
