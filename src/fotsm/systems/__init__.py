"""Plants: the chain of integrators of Eq. (1) (by functions, or by expressions as text), the
paper's second- and third-order systems, the chain with a sinusoidal disturbance the
comparisons sweep, and n-link planar manipulators (Remark 7)."""

from fotsm.systems.base import Plant as Plant
from fotsm.systems.chain import ChainSystem as ChainSystem
from fotsm.systems.expression_system import ExpressionSystem as ExpressionSystem
from fotsm.systems.manipulator import Link as Link
from fotsm.systems.manipulator import PlanarManipulator as PlanarManipulator
from fotsm.systems.manipulator import feng_two_link_arm as feng_two_link_arm
from fotsm.systems.paper import paper_second_order as paper_second_order
from fotsm.systems.paper import paper_third_order as paper_third_order
from fotsm.systems.sinusoidal import (
    SinusoidallyDisturbedChain as SinusoidallyDisturbedChain,
)
