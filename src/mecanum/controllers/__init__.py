"""Controllers behind one protocol (see :mod:`mecanum.controllers.base`)."""

# Import order is registration order (what `names()` lists): open loop, the paper's laws, the baselines.
from .base import Controller, DivergenceError, create, describe, names, register
from .feedforward import FeedForward
from .reference import ConstantGains, ErrorGains, ReferenceController, SpeedGains
from .neural import NeuralController
from . import nn_variants  # noqa: F401  (registers nn_random, nn_learn_first)
from .pid import TVPIDController
from .holonomic import HolonomicController
from .mpc import MPCController  # osqp is imported only when an MPC is built

__all__ = ["Controller", "DivergenceError", "create", "describe", "names", "register", "FeedForward",
           "NeuralController", "ReferenceController", "ConstantGains", "ErrorGains", "SpeedGains",
           "TVPIDController", "HolonomicController", "MPCController"]
