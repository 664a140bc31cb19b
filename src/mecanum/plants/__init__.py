"""Plants behind one protocol (see :mod:`mecanum.plants.base`)."""

from .base import Plant, PlantError
from .kinematic import KinematicPlant

__all__ = ["Plant", "PlantError", "KinematicPlant"]
