"""``mecanum run``: the paper's experiment (or any configured run), with every output file."""

from __future__ import annotations

import time

from mecanum.cli.common import add_config_option, add_mcap_options, add_out_option, load, out_dir, warn, write_mcap_option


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
    from mecanum.plants import PLANTS

    p.add_argument("--plant", metavar="NAME", help=f"plant: {' or '.join(PLANTS.names())} (default: simulation.plant)")
    p.add_argument("--scenario", metavar="NAME", help="disturbance scenario (default: scenario.name, nominal): "
                                                     "nominal, offset, noise, lag_saturation, wheel_mismatch, push")
    p.add_argument("--no-figures", action="store_true", help="skip the figures and the animation")
    p.add_argument("--no-animation", action="store_true", help="skip the animated GIF")
    p.add_argument("--no-compare", action="store_true", help="skip the comparison runs")
    p.add_argument("--no-cache", action="store_true", help="pre-train the comparison's network afresh instead of "
                                                           "reading the weights cache (MECANUM_CACHE_DIR)")
    p.add_argument("--video", metavar="FILE", help="also render the run in the MuJoCo model to FILE.mp4 or FILE.gif "
                                                   "(physics extra and offscreen GL; works for any plant)")
    p.add_argument("--camera", choices=("chase", "top"), default="chase", help="video camera (default chase)")
    add_mcap_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from mecanum.controllers import names as controller_names

    cfg = load(args)
    changes = {}
    if args.controller is not None:
        if args.controller not in controller_names():
            from mecanum.errors import ConfigError
            raise ConfigError(f"--controller: must be one of {', '.join(controller_names())} (got {args.controller!r})")
        changes["controller.type"] = args.controller
    if args.weights is not None:
        from pathlib import Path

        changes["network.weights_file"] = str(Path(args.weights).resolve())  # config.toml must repeat the run
    if args.plant is not None:
        changes["simulation.plant"] = args.plant
    if args.scenario is not None:
        changes["scenario.name"] = args.scenario
    if changes:
        cfg = cfg.replace(**changes)
    if args.video is not None:
        _check_video(args.video)
    if args.mcap is not None:
        from mecanum.formats.mcap_log import check_mcap_option

        check_mcap_option(args.mcap, args.mcap_profile)
    out = out_dir(args)
    import contextlib

    with contextlib.ExitStack() as stack:
        drawing = None
        if not args.no_figures:  # forked at the start: it imports matplotlib while this process simulates
            drawing = getattr(args, "drawing", None)
            if drawing is None:
                from mecanum.analysis.drawing import DrawingProcess

                drawing = DrawingProcess()
            stack.enter_context(drawing)
        return _run(args, cfg, out, drawing)


def prefork(argv):
    """For a command line ``argv`` (``["run", ...]``) that will draw figures: a
    :class:`~mecanum.analysis.drawing.DrawingProcess` forked now, before the command line is parsed
    and the library imported, so that matplotlib's import (half a second) overlaps them; else None.
    A head start only (docs/decisions.md#lazy-package): :func:`run` forks one itself when there is
    none, and an unused one is stopped unstarted."""
    if any(a == "-h" or a.startswith(("--h", "--no-f")) for a in argv[1:]):  # help, --no-figures (or a prefix)
        return None
    from mecanum.analysis.drawing import DrawingProcess

    return DrawingProcess()


def _run(args, cfg, out, drawing) -> int:
    from mecanum.plants import PLANTS
    from mecanum.sim.build import build_robot, build_trajectory, run_config
    from mecanum.experiments.paper import comparison
    from mecanum.experiments.outputs import print_summary, write_run

    traj = build_trajectory(cfg)
    from mecanum.paths.trajectory import wheel_limit_warning

    warn(wheel_limit_warning(traj, build_robot(cfg)))
    t0 = time.perf_counter()
    result = run_config(cfg, trajectory=traj)
    sim_s = time.perf_counter() - t0
    if "qp_fallback" in result and result["qp_fallback"].mean() > 0.5:
        warn(f"the MPC's QP stopped short at {100 * result['qp_fallback'].mean():.0f} % of the steps and reused "
             "its previous plan; raise mpc.max_iter or loosen its tolerances")
    rows = []

    def compare():  # runs while the figures are being drawn
        if args.no_compare:
            return []
        pre = None
        if cfg.network.weights_file:
            from mecanum.controllers.neural import read_weights_csv

            pre = read_weights_csv(cfg.network.weights_file, cfg.network.hidden, cfg.network.weight_bound)
        elif "exact_model" in PLANTS.tags(cfg.simulation.plant):  # pretraining assumes the kinematic model
            pre = pretrained(cfg, args.no_cache)
        rows.extend(comparison(cfg, traj, pre))
        return [(label, r.metrics()) for label, r in rows]

    files = write_run(out, cfg, result, traj, compare, build_robot(cfg),
                      figures=not args.no_figures, animation=not (args.no_figures or args.no_animation),
                      drawing=drawing)
    print_summary(cfg, result, rows, sim_s)
    print(f"\nwrote {out}/: {' '.join(files)}")
    write_mcap_option(args, result, traj, build_robot(cfg))
    if args.video is not None:
        _render(cfg, result, args.video, args.camera)
    return 0


def pretrained(cfg, no_cache: bool = False) -> list:
    """The pre-trained weights of the comparison rows: from the on-disk cache, computed on a miss."""
    from mecanum.experiments.cache import cached_pretrain
    from mecanum.experiments.paper import pretrain

    if no_cache:
        return pretrain(cfg).params
    return cached_pretrain(cfg, pretrain)[0]


def _check_video(path: str) -> None:
    """Refuse a video request that cannot succeed before anything runs."""
    from pathlib import Path

    from mecanum.errors import ConfigError
    if Path(path).suffix.lower() not in (".mp4", ".gif"):
        raise ConfigError(f"--video: must end in .mp4 or .gif (got {path!r})")
    if not Path(path).resolve().parent.is_dir():
        raise ConfigError(f"--video: folder {Path(path).resolve().parent} does not exist")
    try:
        import mujoco  # noqa: F401
    except ImportError:
        raise ConfigError("--video: needs the physics extra: pip install 'mecanum[video]'") from None


def _render(cfg, result, path: str, camera: str) -> None:
    from mecanum.errors import ConfigError
    from mecanum.sim.build import build_robot
    from mecanum.plants.mujoco.plant import params_from_config
    from mecanum.plants.mujoco.render import RenderUnavailable, render_video

    try:
        render_video(result, path, build_robot(cfg), params_from_config(cfg.physics), camera=camera,
                     dt=cfg.trajectory.dt)
    except RenderUnavailable as exc:
        raise ConfigError(f"--video: the run's files are written, but no video: {exc}") from None
    print(f"wrote {path}")
