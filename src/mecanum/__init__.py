"""mecanum: trajectory tracking control of four-mecanum-wheel mobile robots.

The public names, nothing else. See the README for a tour and ``docs/`` for decisions.

Each name is imported on first use (PEP 562 module ``__getattr__``), so ``import mecanum`` and the
command line's start-up pay only for what they use (docs/decisions.md#lazy-package).
"""

#: Public name -> the module that defines it.
_PUBLIC = {
    "Bezier": "mecanum.paths.bezier",
    "ConfigError": "mecanum.errors", "DivergenceError": "mecanum.errors", "PlantError": "mecanum.errors",
    "PoseError": "mecanum.errors",
    "Config": "mecanum.config",
    "load_config": "mecanum.sim.build",
    "ConstantGains": "mecanum.controllers", "ErrorGains": "mecanum.controllers", "FeedForward": "mecanum.controllers",
    "NeuralController": "mecanum.controllers", "ReferenceController": "mecanum.controllers",
    "SpeedGains": "mecanum.controllers",
    "Circle": "mecanum.paths.curves", "Lemniscate": "mecanum.paths.curves",
    "integrate_twist": "mecanum.model.geometry", "robot_frame_error": "mecanum.model.geometry",
    "tracking_error": "mecanum.model.geometry", "wrap_angle": "mecanum.model.geometry",
    "KinematicPlant": "mecanum.plants",
    "Robot": "mecanum.model.robot",
    "Result": "mecanum.sim.loop", "Simulation": "mecanum.sim.loop", "simulate": "mecanum.sim.loop",
    "Trajectory": "mecanum.paths.trajectory", "make_trajectory": "mecanum.paths.trajectory",
    "__version__": "mecanum.version",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'mecanum' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # imported once: later look-ups are plain attributes
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
