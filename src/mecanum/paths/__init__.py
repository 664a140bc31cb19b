"""Named paths: the default stand-in path (package data) and the trajectory suite.

``get(name)`` returns a curve; ``names()`` lists what exists. The default path's 14
control points live in ``default_path.json`` (designed by ``tools/design_default_path.py``;
docs/decisions.md#default-path).
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

from ..bezier import Bezier
from ..curves import Circle, Lemniscate

__all__ = ["get", "names", "default_path_info", "register"]

_REGISTRY: dict = {}


def register(name: str, factory) -> None:
    """Add a named path: ``factory()`` returns a curve over u in [0, 1]."""
    _REGISTRY[name] = factory


def names() -> list[str]:
    """Every named path, in registration order."""
    return list(_REGISTRY)


def get(name: str):
    """The curve registered as ``name``."""
    from ..config import ConfigError

    try:
        return _REGISTRY[name]()
    except KeyError:
        raise ConfigError(f"trajectory.path: unknown path {name!r}; valid: {', '.join(names())}") from None


@lru_cache(maxsize=1)
def default_path_info() -> dict:
    """The default path's JSON record: control points and their documented properties."""
    return json.loads(resources.files(__package__).joinpath("default_path.json").read_text("utf-8"))


register("default", lambda: Bezier(default_path_info()["control_points"]))
register("circle", lambda: Circle(radius=1.0, turns=1.0))
register("figure_eight", lambda: Lemniscate(a=1.5))
