"""The simulation engine: experiments, the compiled sampled-data loop, results."""

from fotsm.simulation.engine import simulate as simulate
from fotsm.simulation.experiment import Experiment as Experiment
from fotsm.simulation.loop_models import Actuator as Actuator
from fotsm.simulation.loop_models import ActuatorModel as ActuatorModel
from fotsm.simulation.loop_models import Sensor as Sensor
from fotsm.simulation.loop_models import SensorModel as SensorModel
from fotsm.simulation.result import SimulationResult as SimulationResult
