"""Importing this module registers every built-in controller (each module registers itself)."""

from . import feedforward, reference, neural, nn_variants, pid, holonomic, mpc  # noqa: F401  (mpc: osqp lazily)
