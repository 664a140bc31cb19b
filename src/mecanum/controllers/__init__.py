"""Controllers behind one protocol (see :mod:`mecanum.controllers.base`)."""

from .base import Controller, DivergenceError, create, describe, names, register
from .feedforward import FeedForward
from .neural import NeuralController
from .reference import ConstantGains, ErrorGains, ReferenceController, SpeedGains

__all__ = ["Controller", "DivergenceError", "create", "describe", "names", "register", "FeedForward",
           "NeuralController", "ReferenceController", "ConstantGains", "ErrorGains", "SpeedGains"]
