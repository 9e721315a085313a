"""Metrics of a run: convergence, reaching, residual band, chattering and effort."""

from fotsm.metrics.chattering import control_energy as control_energy
from fotsm.metrics.chattering import high_frequency_share as high_frequency_share
from fotsm.metrics.chattering import max_abs_control as max_abs_control
from fotsm.metrics.chattering import max_jump as max_jump
from fotsm.metrics.chattering import total_variation_rate as total_variation_rate
from fotsm.metrics.convergence import convergence_time as convergence_time
from fotsm.metrics.convergence import reaching_time as reaching_time
from fotsm.metrics.convergence import residual_band as residual_band
from fotsm.metrics.online import NOT_REACHED as NOT_REACHED
from fotsm.metrics.summary import RunMetrics as RunMetrics
from fotsm.metrics.summary import summarize as summarize
