"""fotsm: full-order terminal sliding mode control with neural-network adaptation.

The paper: Cao, Cao, Wang, Liu, Sun, "Robust Adaptive Full-Order TSM Control Based on Neural
Network", Symmetry 10 (2018) 726. Equation numbers in docstrings are the paper's.

    >>> import fotsm
    >>> result = fotsm.simulate(fotsm.paper_case(2))
    >>> fotsm.metrics.convergence_time(result.t, result.x, tol=1e-3) < 2.0
    True
"""

from . import metrics as metrics
from . import signals as signals
from .checks import check_controller as check_controller
from .checks import check_plant as check_plant
from .controllers import BackwardDifference as BackwardDifference
from .controllers import ComputedTorquePD as ComputedTorquePD
from .controllers import DecentralisedModelFreeController as DecentralisedModelFreeController
from .controllers import FengFOTSMController as FengFOTSMController
from .controllers import FilteredDifference as FilteredDifference
from .controllers import JointLinearSMC as JointLinearSMC
from .controllers import LinearSlidingModeController as LinearSlidingModeController
from .controllers import ModelBasedController as ModelBasedController
from .controllers import ModelFreeController as ModelFreeController
from .controllers import MultiJointModelBasedController as MultiJointModelBasedController
from .controllers import NonsingularTSMController as NonsingularTSMController
from .controllers import SampledController as SampledController
from .controllers import SuperTwistingController as SuperTwistingController
from .controllers.persistence import load_controller as load_controller
from .controllers.persistence import save_controller as save_controller
from .errors import ConfigurationError as ConfigurationError
from .errors import ControllerFileError as ControllerFileError
from .errors import DivergenceError as DivergenceError
from .errors import FotsmError as FotsmError
from .errors import NonFiniteError as NonFiniteError
from .errors import NotHurwitzError as NotHurwitzError
from .errors import SimulationError as SimulationError
from .experiments import load_experiment as load_experiment
from .experiments import manipulator_experiment as manipulator_experiment
from .experiments import paper_case as paper_case
from .experiments import paper_claim as paper_claim
from .manifold import FOTSMManifold as FOTSMManifold
from .manifold import admissible_alpha_range as admissible_alpha_range
from .manifold import beta_from_poles as beta_from_poles
from .manifold import exponents as exponents
from .networks import RBFNetwork as RBFNetwork
from .signals import Signal as Signal
from .signals import SignalVector as SignalVector
from .simulation import Actuator as Actuator
from .simulation import ActuatorModel as ActuatorModel
from .simulation import Experiment as Experiment
from .simulation import Sensor as Sensor
from .simulation import SensorModel as SensorModel
from .simulation import SimulationResult as SimulationResult
from .simulation import simulate as simulate
from .systems import ChainSystem as ChainSystem
from .systems import ExpressionSystem as ExpressionSystem
from .systems import Link as Link
from .systems import PlanarManipulator as PlanarManipulator
from .systems import Plant as Plant
from .systems import SinusoidallyDisturbedChain as SinusoidallyDisturbedChain
from .systems import feng_two_link_arm as feng_two_link_arm
from .systems import paper_second_order as paper_second_order
from .systems import paper_third_order as paper_third_order

__version__ = "0.1.0"
