"""The full-order terminal sliding manifold: Eq. (2), its exponents (Eq. 3) and its gains."""

from fotsm.kernels.power import sig_power as sig_power
from fotsm.manifold.admissibility import AlphaRange as AlphaRange
from fotsm.manifold.admissibility import (
    admissible_alpha_range as admissible_alpha_range,
)
from fotsm.manifold.exponents import exponents as exponents
from fotsm.manifold.hurwitz import beta_from_poles as beta_from_poles
from fotsm.manifold.hurwitz import closed_loop_poles as closed_loop_poles
from fotsm.manifold.hurwitz import is_hurwitz as is_hurwitz
from fotsm.manifold.kernels import sliding_variable as sliding_variable
from fotsm.manifold.surface import FOTSMManifold as FOTSMManifold
