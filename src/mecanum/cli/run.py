"""``mecanum run``: the paper's experiment (or any configured run), with every output file."""

from __future__ import annotations

import time

from .common import add_config_option, add_out_option, load, out_dir


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="run the paper's experiment (or the configured one)",
                       description="Simulate the configured run (defaults: the paper's experiment) and write "
                                   "metrics.json, log.csv, weights.csv, config.toml, the paper's Figs. 3-12 and "
                                   "an animation into --out; print this run's figures beside the paper's bounds "
                                   "and beside the reference controller and feed-forward on the same path.")
    add_config_option(p)
    add_out_option(p, "runs/paper")
    p.add_argument("--controller", metavar="NAME", help="controller to run (default: controller.type; "
                                                        "e.g. nn, reference, feedforward)")
    p.add_argument("--weights", metavar="FILE", help="start the network from the last row of this weights.csv")
    p.add_argument("--plant", metavar="NAME", help="plant: kinematic (default) or mujoco (physics extra)")
    p.add_argument("--scenario", metavar="NAME", help="disturbance scenario (default: scenario.name, nominal): "
                                                     "nominal, offset, noise, lag_saturation, wheel_mismatch, push")
    p.add_argument("--no-figures", action="store_true", help="skip the figures and the animation")
    p.add_argument("--no-animation", action="store_true", help="skip the animated GIF")
    p.add_argument("--no-compare", action="store_true", help="skip the comparison runs")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..controllers import names as controller_names
    from ..experiment import build_robot, build_trajectory, comparison, pretrain, run_config
    from ..outputs import print_summary, write_run

    cfg = load(args)
    changes = {}
    if args.controller is not None:
        if args.controller not in controller_names():
            from ..config import ConfigError

            raise ConfigError(f"--controller: must be one of {', '.join(controller_names())} (got {args.controller!r})")
        changes["controller.type"] = args.controller
    if args.weights is not None:
        changes["network.weights_file"] = args.weights
    if args.plant is not None:
        changes["simulation.plant"] = args.plant
    if args.scenario is not None:
        changes["scenario.name"] = args.scenario
    if changes:
        cfg = cfg.replace(**changes)
    out = out_dir(args)
    traj = build_trajectory(cfg)
    t0 = time.perf_counter()
    result = run_config(cfg, trajectory=traj)
    sim_s = time.perf_counter() - t0
    rows = []
    pre = None
    if not args.no_compare:
        if cfg.network.weights_file:
            from ..controllers.neural import read_weights_csv

            pre = read_weights_csv(cfg.network.weights_file, cfg.network.hidden)
        elif cfg.simulation.plant == "kinematic":
            pre = pretrain(cfg).params
        rows = comparison(cfg, traj, pre)
    files = write_run(out, cfg, result, traj, [(label, r.metrics()) for label, r in rows], build_robot(cfg),
                      figures=not args.no_figures, animation=not (args.no_figures or args.no_animation))
    print_summary(cfg, result, rows, sim_s)
    print(f"\nwrote {out}/: {' '.join(files)}")
    return 0
