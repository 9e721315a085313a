"""Gain design: a controller's free parameters tuned by optuna against objectives and constraints
over the scenarios of a [sweep], then validated on fresh ones (`fotsm tune`)."""

from fotsm.studies.tune.run import PreparedTune as PreparedTune
from fotsm.studies.tune.run import TuneOutcome as TuneOutcome
from fotsm.studies.tune.run import prepare_tune as prepare_tune
from fotsm.studies.tune.run import run_tune as run_tune
