"""The baselines the paper's laws are compared with: Feng, Han and Yu (2014), conventional sliding
mode (sgn and boundary layer), NTSM (Feng, Yu and Man 2002) and super-twisting (Levant 1993)."""
