"""``mecanum bench``: run the controller x trajectory x profile x scenario matrix; write the leaderboard."""

from __future__ import annotations

import shlex

from mecanum.cli.common import add_config_option, add_out_option, check_workers, load, out_dir


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench", help="benchmark every controller on the trajectory and scenario suite; write a leaderboard",
        description="Run every (controller, trajectory, profile, scenario) rollout (in one worker process per core "
                    "for a large matrix, --workers), timing each "
                    "controller step alike, and write bench.json (a row per rollout), report.md (leaderboards, "
                    "findings, figures/), traces.npz and config.toml; print the summary table. Selections take "
                    "names or groups: all; for trajectories also named, random. See docs/bench.md.")
    add_config_option(p)
    add_out_option(p, "bench_out")
    p.add_argument("--quick", action="store_true",
                   help="a subset that runs in seconds: paths circle and s_curve, profiles paper and arc_length, all "
                        "scenarios")
    p.add_argument("--controllers", nargs="+", metavar="NAME", help="controllers (default: [bench] controllers)")
    p.add_argument("--trajectories", nargs="+", metavar="NAME", help="named paths or groups all, named, random")
    from mecanum.paths.trajectory import TIMING

    p.add_argument("--profiles", nargs="+", metavar="NAME", help=f"timing profiles: {', '.join(TIMING.names())}, all")
    p.add_argument("--scenarios", nargs="+", metavar="NAME",
                   help="nominal, offset, noise, lag_saturation, wheel_mismatch, push, all")
    p.add_argument("--sensors", nargs="+", metavar="NAME",
                   help="the sensing axis: truth, odometry, odometry_gyro, fused, all (default: [bench] sensors, "
                        "truth)")
    from mecanum.plants import PLANTS

    p.add_argument("--plant", choices=tuple(PLANTS.names()), help="plant (default: simulation.plant)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="processes running the rollouts side by side (default: one per core for a matrix of 8 or "
                        "more trajectory x profile blocks and 200 or more rollouts; 1: all in this process); "
                        "bench.json's rows are the same")
    p.add_argument("--report", metavar="DIR", help="only rebuild report.md and figures of an existing bench folder")
    p.set_defaults(func=run)


def prefork(argv):
    """For a command line ``argv`` (``["bench", ...]``) that will draw the report: a
    :class:`~mecanum.analysis.drawing.DrawingProcess` forked now, before the library is imported, so that
    its imports (numpy, matplotlib) overlap this process' start-up instead of the rollouts; else None
    (help, ``--report``, which draws here, or a prefix of them). A head start only, as for
    :func:`mecanum.cli.run.prefork` (docs/decisions.md#bench-early-fork)."""
    if any(a == "-h" or a.startswith(("--h", "--r")) for a in argv[1:]):
        return None
    from mecanum.analysis.drawing import DrawingProcess

    return DrawingProcess()


def run(args) -> int:
    from mecanum.experiments.bench import check_plant, resolve_matrix, run_bench
    from mecanum.analysis.report import regenerate, summary_text, write_outputs

    if args.report:
        files = regenerate(args.report)
        print(f"rebuilt {args.report}/: {len(files)} files (report.md, figures/)")
        return 0
    check_workers(args.workers)
    cfg = load(args)
    if args.plant:
        cfg = cfg.replace(**{"simulation.plant": args.plant})
    m = resolve_matrix(cfg, args.controllers, args.trajectories, args.profiles, args.scenarios, quick=args.quick,
                       sensors=args.sensors)
    cfg = cfg.replace(**{"bench.controllers": ",".join(m.controllers), "bench.trajectories": ",".join(m.trajectories),
                         "bench.profiles": ",".join(m.profiles), "bench.scenarios": ",".join(m.scenarios),
                         "bench.sensors": ",".join(m.sensors)})
    check_plant(cfg)
    out = out_dir(args)
    words = ["mecanum", "bench", "--out", str(args.out)] + (["--config", args.config] if args.config else [])
    words += ["--quick"] if args.quick else []
    for opt in ("controllers", "trajectories", "profiles", "scenarios", "sensors"):
        words += [f"--{opt}", *getattr(args, opt)] if getattr(args, opt) else []
    words += ["--plant", args.plant] if args.plant else []
    words += ["--workers", str(args.workers)] if args.workers is not None else []
    command = shlex.join(words)
    sensing = f" x {len(m.sensors)} sensors" if m.sensing else ""
    print(f"bench: {m.size} rollouts ({len(m.controllers)} controllers x {len(m.trajectories)} trajectories x "
          f"{len(m.profiles)} profiles x {len(m.scenarios)} scenarios{sensing}), plant {cfg.simulation.plant}")
    drawing = getattr(args, "drawing", None)
    if drawing is None:  # (main forks one first: prefork)
        from mecanum.analysis.drawing import DrawingProcess

        drawing = DrawingProcess()
    with drawing:  # it has imported matplotlib meanwhile; it draws the report
        result = run_bench(cfg, m, workers=args.workers)
        result.meta["command"] = command
        write_outputs(out, result, cfg, command, drawing)
    doc = result.to_dict()
    print(summary_text(doc))
    failed = sum(r["status"] != "ok" for r in doc["rows"])
    if failed:
        print(f"{failed} rollouts failed (listed in report.md and bench.json)")
    print(f"wrote {out}/: bench.json report.md figures/ traces.npz config.toml ({result.meta['elapsed_s']:.1f} s)")
    return 0
