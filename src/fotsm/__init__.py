"""fotsm: full-order terminal sliding mode control with neural-network adaptation.

The paper: Cao, Cao, Wang, Liu, Sun, "Robust Adaptive Full-Order TSM Control Based on Neural
Network", Symmetry 10 (2018) 726. Equation numbers in docstrings are the paper's.

    >>> import fotsm
    >>> result = fotsm.simulate(fotsm.paper_case(2))
    >>> fotsm.metrics.convergence_time(result.t, result.x, tol=1e-3) < 2.0
    True

`fotsm.sweep` and `fotsm.tune` (the studies of experiment files, with their `SweepResult` and
`TuneResult`) are loaded when first used, so that `import fotsm` stays light; `fotsm.gym`
(Gymnasium environments) is a module of its own, for the `gym` extra.
"""

from typing import TYPE_CHECKING, Any

from fotsm import metrics as metrics
from fotsm import signals as signals
from fotsm._version import __version__ as __version__
from fotsm.catalog.paper import paper_case as paper_case
from fotsm.controllers import AntiWindup as AntiWindup
from fotsm.controllers import BackwardDifference as BackwardDifference
from fotsm.controllers import ComputedTorquePD as ComputedTorquePD
from fotsm.controllers import ContinuousTwistingController as ContinuousTwistingController
from fotsm.controllers import (
    DecentralisedModelFreeController as DecentralisedModelFreeController,
)
from fotsm.controllers import FengFOTSMController as FengFOTSMController
from fotsm.controllers import FilteredDifference as FilteredDifference
from fotsm.controllers import JointLinearSMC as JointLinearSMC
from fotsm.controllers import LevantDifferentiator as LevantDifferentiator
from fotsm.controllers import LinearSlidingModeController as LinearSlidingModeController
from fotsm.controllers import ModelBasedController as ModelBasedController
from fotsm.controllers import ModelFreeController as ModelFreeController
from fotsm.controllers import (
    MultiJointModelBasedController as MultiJointModelBasedController,
)
from fotsm.controllers import NonsingularTSMController as NonsingularTSMController
from fotsm.controllers import SampledController as SampledController
from fotsm.controllers import SuperTwistingController as SuperTwistingController
from fotsm.errors import ConfigurationError as ConfigurationError
from fotsm.errors import ControllerFileError as ControllerFileError
from fotsm.errors import DivergenceError as DivergenceError
from fotsm.errors import FotsmError as FotsmError
from fotsm.errors import NonFiniteError as NonFiniteError
from fotsm.errors import NotHurwitzError as NotHurwitzError
from fotsm.errors import SimulationError as SimulationError
from fotsm.files.controller_file import load_controller as load_controller
from fotsm.files.controller_file import load_controller_state as load_controller_state
from fotsm.files.controller_file import save_controller as save_controller
from fotsm.files.experiment_file import load_experiment as load_experiment
from fotsm.manifold import FOTSMManifold as FOTSMManifold
from fotsm.manifold import admissible_alpha_range as admissible_alpha_range
from fotsm.manifold import beta_from_poles as beta_from_poles
from fotsm.manifold import exponents as exponents
from fotsm.networks import RBFNetwork as RBFNetwork
from fotsm.signals import Signal as Signal
from fotsm.signals import SignalVector as SignalVector
from fotsm.simulation import Actuator as Actuator
from fotsm.simulation import ActuatorModel as ActuatorModel
from fotsm.simulation import Experiment as Experiment
from fotsm.simulation import Sensor as Sensor
from fotsm.simulation import SensorModel as SensorModel
from fotsm.simulation import SimulationResult as SimulationResult
from fotsm.simulation import simulate as simulate
from fotsm.simulation.checks import check_controller as check_controller
from fotsm.simulation.checks import check_plant as check_plant
from fotsm.studies.claims import paper_claim as paper_claim
from fotsm.studies.manipulator import manipulator_experiment as manipulator_experiment
from fotsm.systems import ChainSystem as ChainSystem
from fotsm.systems import ExpressionSystem as ExpressionSystem
from fotsm.systems import Link as Link
from fotsm.systems import PlanarManipulator as PlanarManipulator
from fotsm.systems import Plant as Plant
from fotsm.systems import SinusoidallyDisturbedChain as SinusoidallyDisturbedChain
from fotsm.systems import feng_two_link_arm as feng_two_link_arm
from fotsm.systems import paper_second_order as paper_second_order
from fotsm.systems import paper_third_order as paper_third_order

if TYPE_CHECKING:
    from fotsm.studies.sweep.result import SweepResult as SweepResult
    from fotsm.studies.sweep.result import sweep as sweep
    from fotsm.studies.tune.result import TuneResult as TuneResult
    from fotsm.studies.tune.result import tune as tune

#: Public names whose modules load pyarrow, Dask or optuna: imported when first used.
_LAZY = {
    "sweep": "fotsm.studies.sweep.result",
    "SweepResult": "fotsm.studies.sweep.result",
    "tune": "fotsm.studies.tune.result",
    "TuneResult": "fotsm.studies.tune.result",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'fotsm' has no attribute {name!r}")
