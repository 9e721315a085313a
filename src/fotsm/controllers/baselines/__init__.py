"""The baselines the paper's laws are compared with, one module each, citing its source with the
formula: Feng, Han and Yu (2014), conventional sliding mode (sgn and boundary layer), NTSM and
the super-twisting family; `fotsm.catalog.controllers.KINDS` lists every kind."""
