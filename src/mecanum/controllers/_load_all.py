"""Importing this module registers every built-in controller (each module registers itself)."""

from . import feedforward, neural, reference  # noqa: F401
from . import holonomic, mpc, nn_variants, pid  # noqa: F401  (baselines; mpc imports osqp lazily)
