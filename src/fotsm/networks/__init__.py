"""Neural networks that estimate the unknown part of the dynamics online."""

from fotsm.networks.rbf import RBFNetwork as RBFNetwork
