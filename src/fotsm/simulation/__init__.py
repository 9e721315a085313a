"""The simulation engine: experiments, the compiled sampled-data loop, results."""

from .engine import simulate as simulate
from .experiment import Experiment as Experiment
from .loop_models import Actuator as Actuator
from .loop_models import ActuatorModel as ActuatorModel
from .loop_models import Sensor as Sensor
from .loop_models import SensorModel as SensorModel
from .result import SimulationResult as SimulationResult
