"""The simulation engine: experiments, the compiled sampled-data loop, results."""

from fotsm.simulation.engine import simulate as simulate
from fotsm.simulation.experiment import Experiment as Experiment
from fotsm.simulation.result import SimulationResult as SimulationResult
