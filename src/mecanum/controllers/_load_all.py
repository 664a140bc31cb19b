"""Importing this module registers every built-in controller (each module registers itself)."""

from . import feedforward, neural, reference  # noqa: F401
