"""From a Config to objects and runs: robot, trajectory, controller, plant, one simulation.

The CLI calls these; so can a user of the API. Plants and controllers are looked up by
name in their registries, so new ones need no change here.
"""

from __future__ import annotations

from .config import Config, to_toml
from .robot import Robot

__all__ = ["build_robot", "build_trajectory", "build_controller", "build_plant", "run_config", "write_config",
           "register_plant"]

_PLANTS: dict = {}


def register_plant(name: str, factory) -> None:
    """Register ``factory(config, robot) -> Plant`` under ``simulation.plant = name``."""
    _PLANTS[name] = factory


def build_robot(cfg: Config) -> Robot:
    """The controller's robot model from ``[robot]``."""
    r = cfg.robot
    return Robot(r.wheel_radius, r.wheelbase, r.track, r.max_wheel_speed)


def build_curve(cfg: Config):
    """The path: ``trajectory.control_points`` as a Bezier curve, else the named path."""
    from .bezier import Bezier
    from .paths import get

    t = cfg.trajectory
    return Bezier(t.control_points) if t.control_points is not None else get(t.path)


def build_trajectory(cfg: Config):
    """The sampled trajectory from ``[trajectory]``."""
    from .trajectory import make_trajectory

    t = cfg.trajectory
    return make_trajectory(build_curve(cfg), t.profile, t.max_speed, t.dt, t.max_accel)


def build_controller(cfg: Config, name: str | None = None):
    """A fresh controller (``controller.type`` unless ``name`` is given)."""
    from .controllers import create

    return create(name or cfg.controller.type, cfg)


def _kinematic(cfg: Config, robot: Robot):
    from .plants.kinematic import KinematicPlant

    return KinematicPlant(robot, integrator=cfg.simulation.integrator)


register_plant("kinematic", _kinematic)


def build_plant(cfg: Config, robot: Robot | None = None):
    """The plant named by ``simulation.plant``."""
    from .config import ConfigError

    name = cfg.simulation.plant
    if name == "mujoco" and name not in _PLANTS:
        try:
            from .plants import mujoco as _  # noqa: F401  (registers itself)
        except ImportError as exc:
            raise ConfigError("simulation.plant: 'mujoco' needs the physics extra: pip install 'mecanum[physics]' "
                              f"({exc})") from None
    if name not in _PLANTS:
        raise ConfigError(f"simulation.plant: unknown plant {name!r}; valid: {', '.join(_PLANTS)}")
    return _PLANTS[name](cfg, robot or build_robot(cfg))


def run_config(cfg: Config, controller: str | None = None, trajectory=None, time_controller: bool = False):
    """Simulate the configured experiment once (under ``scenario.name``, nominal by default).

    Returns the :class:`~mecanum.simulate.Result`.
    """
    from .scenarios import build_simulation

    traj = trajectory if trajectory is not None else build_trajectory(cfg)
    return build_simulation(cfg, traj, build_controller(cfg, controller), time_controller=time_controller).run(
        cfg.simulation.seed)


def write_config(cfg: Config, path, note: str = "") -> None:
    """Write the resolved configuration beside an output, loadable with ``--config``."""
    from . import __version__
    from .io import atomic_writer

    header = f"Resolved mecanum {__version__} configuration: every field, defaults filled in.\n" + note
    with atomic_writer(path) as fh:
        fh.write(to_toml(cfg, header))


def pretrain(cfg: Config):
    """Offline-train the network on reference-controller runs of the configured path (seeded).

    Returns a :class:`~mecanum.training.FitReport`; see :mod:`mecanum.training`.
    """
    from .training import collect_dataset, fit

    data = collect_dataset(cfg, seed=cfg.simulation.seed)  # 8 offset runs + nominal, docs/decisions.md
    return fit(data, cfg.network.hidden, seed=cfg.simulation.seed)


def comparison(cfg: Config, trajectory=None, pretrained=None) -> list[tuple[str, object]]:
    """The paper's table on one path (and scenario): the network's four variants, the reference law, feed-forward.

    ``pretrained`` is a flat parameter list (from :func:`pretrain` or a weights file);
    without it the two pre-trained rows are left out. Returns (label, Result) pairs.
    """
    from .controllers.neural import from_config
    from .scenarios import build_simulation

    traj = trajectory if trajectory is not None else build_trajectory(cfg)
    n = cfg.network
    zero = [0.0] * (7 * n.hidden + 3)

    def sim(ctl):
        return build_simulation(cfg, traj, ctl).run(cfg.simulation.seed)

    def nn(params, lr):
        return from_config(cfg, params=params, learning_rate=lr, guard="fallback")

    rows = [("nn: zero start, online learning", sim(nn(zero, n.learning_rate or 1.0))),
            ("nn: zero start, frozen", sim(nn(zero, 0.0)))]
    if pretrained is not None:
        rows += [("nn: pre-trained, online learning", sim(nn(pretrained, n.learning_rate or 1.0))),
                 ("nn: pre-trained, frozen", sim(nn(pretrained, 0.0)))]
    rows += [("reference controller alone", sim(build_controller(cfg, "reference"))),
             ("feed-forward only", sim(build_controller(cfg, "feedforward")))]
    return rows
