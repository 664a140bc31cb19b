"""The installed package's version (a leaf: every layer may stamp its outputs with it).

``__version__`` is looked up on first use (PEP 562): importlib.metadata costs about 50 ms of
start-up, which a command that never stamps anything should not pay (docs/decisions.md#lazy-package).
"""

__all__ = ["__version__"]


def __getattr__(name: str):
    if name != "__version__":
        raise AttributeError(f"module 'mecanum.version' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        value = version("mecanum")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        value = "0.0.0"
    globals()["__version__"] = value
    return value
