"""From a Config to objects and runs: robot, trajectory, controller, plant, one simulation.

The CLI calls these; so can a user of the API. Controllers, paths, plants, scenarios and
timing profiles are looked up by name in their registries, so new ones need no change here.
This is also where the names a configuration gives are checked against those registries
(:func:`check_names`; :func:`load_config` and :func:`config_from_dict` are the configuration
layer's plus these checks): the components below know nothing of the configuration.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect

from mecanum.config import Config, to_toml
from mecanum.config import config_from_dict as _config_from_dict
from mecanum.config import load_config as _load_config
from mecanum.controllers import CONTROLLERS
from mecanum.errors import ConfigError
from mecanum.fields import closest
from mecanum.model.robot import Robot
from mecanum.paths import PATHS
from mecanum.plants import PLANTS
from mecanum.sensors import SENSORS
from mecanum.sensors import check as check_sensors

__all__ = ["build_robot", "build_curve", "build_trajectory", "build_controller", "build_plant", "build_simulation",
           "run_config", "run_scenario", "write_config", "check_names", "load_config", "config_from_dict",
           "build_sensor"]


def check_names(cfg: Config) -> Config:
    """Refuse names no registry knows: ``controller.type``, ``trajectory.path``, entry points; and sensor
    settings that contradict each other (:func:`mecanum.sensors.check`). Returns ``cfg``.

    A ``"package.module:attr"`` controller or plant is imported here, so a bad one fails before
    any run (a ConfigError naming the field).
    """
    kind = cfg.controller.type
    if not CONTROLLERS.is_known(kind):
        names = CONTROLLERS.names()
        raise ConfigError(f"controller.type: must be one of {', '.join(names)} "
                          f"(got {kind!r}){closest(kind, names, False)}")
    if kind not in CONTROLLERS:
        CONTROLLERS.get(kind)
    if cfg.simulation.plant not in PLANTS:
        PLANTS.get(cfg.simulation.plant)
    if cfg.simulation.sensor not in SENSORS:
        SENSORS.get(cfg.simulation.sensor)
    check_sensors(cfg.simulation.sensor, cfg.sensors, cfg.trajectory.dt)
    if cfg.trajectory.control_points is None and cfg.trajectory.waypoints is None and cfg.trajectory.path not in PATHS:
        path = cfg.trajectory.path
        raise ConfigError(f"trajectory.path: unknown path {path!r}{closest(path, PATHS.names())}")
    return cfg


def config_from_dict(data: dict) -> Config:
    """:func:`mecanum.config.config_from_dict` plus :func:`check_names`."""
    return check_names(_config_from_dict(data))


def load_config(path=None) -> Config:
    """Load and validate the TOML configuration file at ``path`` (None: the defaults), names included."""
    return check_names(_load_config(path))


def build_robot(cfg: Config) -> Robot:
    """The controller's robot model from ``[robot]``."""
    return _robot(cfg.robot)


# Robots are frozen and their floats validated, so an equal section gives an equal Robot: one made per
# distinct section (and limit) serves every simulation (a bench rollout made three; docs/decisions.md#rollout-overhead).
@functools.lru_cache(maxsize=32)
def _robot(r) -> Robot:
    return Robot(r.wheel_radius, r.wheelbase, r.track, r.max_wheel_speed, r.max_wheel_accel)


@functools.lru_cache(maxsize=64)
def _limited(robot: Robot, max_wheel_speed) -> Robot:
    """``robot`` with ``max_wheel_speed`` (None: unlimited)."""
    return dataclasses.replace(robot, max_wheel_speed=max_wheel_speed)


def _wants_trajectory(factory) -> bool:
    """Whether a plant factory declares a ``trajectory`` parameter (its signature read once per factory)."""
    try:
        return _signature_has_trajectory(factory)
    except TypeError:  # an unhashable factory: read its signature each time
        return _signature_has_trajectory.__wrapped__(factory)


@functools.lru_cache(maxsize=64)
def _signature_has_trajectory(factory) -> bool:
    try:
        return "trajectory" in inspect.signature(factory).parameters
    except (TypeError, ValueError):  # pragma: no cover - a builtin without a signature
        return False


def build_curve(cfg: Config):
    """The path: ``trajectory.control_points`` as a Bezier curve (or cubic pieces, ``bezier = "cubic"``),
    ``trajectory.waypoints`` as the spline through them, else the named path."""
    from mecanum.paths.bezier import Bezier, cubic_pieces
    from mecanum.paths.spline import through

    t = cfg.trajectory
    if t.control_points is not None and t.waypoints is not None:
        raise ConfigError("trajectory.waypoints: set either control_points or waypoints, not both")
    if t.waypoints is not None:
        return through(t.waypoints)
    if t.control_points is None:
        return PATHS.create(t.path)
    return cubic_pieces(t.control_points) if t.bezier == "cubic" else Bezier(t.control_points)


def build_trajectory(cfg: Config):
    """The sampled trajectory from ``[trajectory]``."""
    from mecanum.paths.heading import heading_of
    from mecanum.paths.trajectory import make_trajectory, paper_readings

    t = cfg.trajectory
    if t.choreo is not None and t.pathplanner is not None:
        raise ConfigError("trajectory.pathplanner: set either trajectory.choreo or trajectory.pathplanner, not both")
    if t.pathplanner is not None:
        from mecanum.formats.pathplanner import pathplanner_trajectory

        return pathplanner_trajectory(t.pathplanner, t.dt)
    if t.choreo is not None:
        from mecanum.formats.choreo import read_choreo

        return read_choreo(t.choreo, t.dt)
    curve = build_curve(cfg)
    return make_trajectory(curve, t.profile, t.max_speed, t.dt, t.max_accel, heading_of(t, curve), t.reference_twist,
                           robot=build_robot(cfg), zones=t.zones, start_speed=t.start_speed, end_speed=t.end_speed,
                           limit_margin=t.limit_margin,
                           **paper_readings(t))


def build_controller(cfg: Config, name: str | None = None):
    """A fresh controller (``controller.type`` unless ``name`` is given)."""
    from mecanum.controllers import create

    return create(name or cfg.controller.type, cfg)


def build_plant(cfg: Config, robot: Robot | None = None, options: dict | None = None):
    """The plant named by ``simulation.plant``, with scenario ``options`` applied through its ``perturb()``.

    A plant factory that declares a ``trajectory`` parameter gets the configured trajectory
    (the MuJoCo plant's ``physics.start = "moving"`` starts at its first reference twist).
    """
    name = cfg.simulation.plant
    factory = PLANTS.get(name)
    robot = robot or build_robot(cfg)
    plant = factory(cfg, robot, trajectory=build_trajectory(cfg)) if _wants_trajectory(factory) else factory(cfg, robot)
    if options:
        if not hasattr(plant, "perturb"):
            raise ConfigError(f"scenario: plant {name!r} cannot apply {', '.join(sorted(options))} "
                              "(it has no perturb() method)")
        plant.perturb(**options)
    return plant


def build_sensor(cfg: Config, robot: Robot | None = None, sensor: str | None = None):
    """The sensor named by ``simulation.sensor`` (or ``sensor``) on the controller's model ``robot``."""
    return SENSORS.get(sensor or cfg.simulation.sensor)(cfg, robot or build_robot(cfg))


def build_simulation(cfg: Config, trajectory, controller, scenario: str | None = None,
                     time_controller: bool = False, references=None):
    """A :class:`~mecanum.sim.loop.Simulation` of ``controller`` on ``trajectory`` under a scenario.

    ``scenario`` defaults to ``cfg.scenario.name``; its parameters come from ``cfg.scenario``.
    An explicit ``simulation.initial_pose`` is kept unless the scenario sets the start.
    ``references``: ``trajectory.references()`` if already made (the Simulation's, only read).
    """
    from mecanum.sim.loop import Simulation
    from mecanum.sim.scenarios import setup

    model = build_robot(cfg)
    s = setup(scenario or cfg.scenario.name, cfg.scenario, trajectory, model)
    if s.max_wheel_speed is not None:
        model = _limited(model, s.max_wheel_speed)
    true_robot = _limited(model, None)
    start = s.initial_pose if s.initial_pose is not None else cfg.simulation.initial_pose
    sc = cfg.simulation
    plant = build_plant(cfg, true_robot, s.plant_options)
    return Simulation(trajectory, controller, plant, model, start, s.noise, time_controller=time_controller,
                      on_bad_pose=sc.on_bad_pose, max_pose_jump=sc.max_pose_jump, sensor=build_sensor(cfg, model),
                      references=references)


def run_scenario(cfg: Config, scenario: str | None = None, controller: str | None = None, trajectory=None,
                 time_controller: bool = False, cancel=None):
    """Run the configured experiment once under a scenario (seed ``simulation.seed``); return the Result.

    ``cancel``: a ``threading.Event`` (or None) that stops the run with RunCancelled once set
    (:meth:`mecanum.sim.loop.Simulation.run`).
    """
    traj = trajectory if trajectory is not None else build_trajectory(cfg)
    sim = build_simulation(cfg, traj, build_controller(cfg, controller), scenario, time_controller)
    return sim.run(cfg.simulation.seed, cancel)


def run_config(cfg: Config, controller: str | None = None, trajectory=None, time_controller: bool = False,
               cancel=None):
    """Simulate the configured experiment once (under ``scenario.name``, nominal by default).

    Returns the :class:`~mecanum.sim.loop.Result`; ``cancel`` as for :func:`run_scenario`.
    """
    return run_scenario(cfg, None, controller, trajectory, time_controller, cancel)


def write_config(cfg: Config, path, note: str = "") -> None:
    """Write the resolved configuration beside an output, loadable with ``--config``."""
    from mecanum.version import __version__
    from mecanum.io.files import atomic_writer

    header = f"Resolved mecanum {__version__} configuration: every field, defaults filled in.\n" + note
    with atomic_writer(path) as fh:
        fh.write(to_toml(cfg, header))
