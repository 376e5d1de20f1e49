"""Command-line shell over jtfsim: parse arguments, call the library, print or save.

Bad input prints one line `error: ...` and exits 2 without writing anything.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from jtfsim import console, formats, plots, results, scenario, setup
from jtfsim.errors import JtfsimError
from jtfsim.plots import runs as run_plots
from jtfsim.sim import single
from jtfsim.version import __version__

EXIT_BAD_INPUT = 2
REPRODUCTION_VIDEO = "dynamic_load_1.9.mp4"


def _add_scenario_args(
    parser: argparse.ArgumentParser, name: str = "scenario", text: str = "scenario YAML file"
) -> None:
    parser.add_argument(name, help=text).complete = console.FILE
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override a scenario value (YAML syntax), e.g. --set plant.link.load_inertia=1.9",
    )


def _add_figure_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--figure-format",
        default="png",
        metavar="png,pdf,svg",
        help="figure file formats, comma-separated (default png)",
    )
    parser.add_argument("--dpi", type=int, default=plots.DEFAULT_DPI, help="raster resolution (default 200)")


def _figure_options(args: argparse.Namespace) -> plots.FigureOptions:
    return plots.FigureOptions.parse(args.figure_format, args.dpi)


def _cmd_run(args: argparse.Namespace) -> int:
    table_formats = formats.table_formats(args.format)
    figures = _figure_options(args)
    scen = scenario.load(args.scenario, args.overrides)
    # everything that can reject the input happens before the output directory exists
    with console.working(args, f"{scen.name}: building the model and Q"):
        compiled = setup.compile(scen)
    out = Path(args.out) if args.out else Path("runs") / scen.name
    with console.working(args, f"{scen.name}: simulating {scen.duration_s:g} s"):
        result = single.run(compiled)
    m = result.metrics
    with results.staged_directory(out) as stage:
        results.write_run(stage, result, table_formats)
        plots.save(
            run_plots.tracking_error(result.timeseries, scen.name, m.verdict),
            stage / "tracking_error",
            figures,
        )
        torques = run_plots.torques(result.timeseries, scen.name, scen.actuator.torque_limit)
        plots.save(torques, stage / "torques", figures)
    growth = m.growth_rate_per_s
    if args.json:
        console.print_json({"scenario": scen.name, "out": str(out), "metrics": m.to_json()})
    console.summary(
        args,
        f"{scen.name}: {m.verdict}"
        + (f" ({m.divergence})" if m.divergence else "")
        + f", rms error {m.rms_error_rad:.3g} rad, growth "
        + ("n/a" if growth is None else f"{growth:+.3g} /s")
        + f", {m.final_time_s:g} s -> {out}",
    )
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from jtfsim.experiments import report, reproduce

    figures = _figure_options(args)
    overrides = scenario.parse_overrides(args.overrides)
    if args.video:
        from jtfsim.viz import video

        video.require_encoder()  # before minutes of simulation, not after
    with console.progress_bar(args, "reproduce", len(reproduce.STEPS)) as bar:

        def step(name: str) -> None:
            bar.set_postfix_str(name, refresh=False)
            bar.update(1)

        rep = reproduce.reproduce(
            quick=args.quick,
            design_from_identified=args.design_from_identified,
            overrides=overrides,
            progress=step,
        )
    out = Path(args.out)
    with results.staged_directory(out) as stage:
        if args.video:
            video.reproduction_video(rep.dynamic, stage / REPRODUCTION_VIDEO)
        report.write(rep, stage, figures, REPRODUCTION_VIDEO if args.video else None)
    claims = rep.summary["claims"]
    failed = report.failed_claims(rep.summary)
    if args.json:
        console.print_json({"out": str(out), "report": str(out / "report.md"), "summary": rep.summary})
    console.summary(
        args, f"{len(claims) - len(failed)} of {len(claims)} claims of the paper hold -> {out / 'report.md'}"
    )
    for claim in failed:
        console.summary(
            args,
            f"claim ({claim['id']}) does not hold: {claim['paper']}: {claim['quantity']} (criterion {claim['criterion']})",
        )
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    from jtfsim.hinf import export
    from jtfsim.plots import design as design_plots

    figures = _figure_options(args)
    scen = scenario.load(args.scenario, args.overrides)
    if not isinstance(scen.controller.torque_feedback, scenario.Hinf):
        raise JtfsimError(
            f"controller.torque_feedback: `jtfsim design` needs {{hinf: {{...}}}}, "
            f"found {scen.controller.torque_feedback!r}"
        )
    with console.working(args, f"{scen.name}: designing Q"):
        result = setup.compile(scen).design
    summary = export.design_summary(result)
    if args.out:
        with results.staged_directory(args.out) as stage:
            export.write_files(stage, result, scen)
            for name, fig in design_plots.design_figures(scen, result).items():
                plots.save(fig, stage / name, figures)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        console.summary(
            args,
            f"{scen.name}: Q of order {summary['order']} ({'stable' if summary['stable'] else 'UNSTABLE'}), "
            f"gamma {summary['gamma']:.4g}, achieved norm {summary['achieved_norm']:.4g} (exact delay), "
            f"Tustin mismatch {100 * summary['mismatch']:.2g} % below {summary['mismatch_below_hz']:g} Hz"
            + (f" -> {args.out}" if args.out else ""),
        )
    return 0


def _cmd_analyze(args: argparse.Namespace) -> int:
    from jtfsim import analysis

    figures = _figure_options(args)
    scen = scenario.load(args.scenario, args.overrides)
    lo, hi = args.inertia_range
    if not 0 < lo < hi:
        raise JtfsimError(f"--inertia-range {lo} {hi}: need 0 < LO < HI")
    q = setup.compile(scen).torque_filter
    report = analysis.analyze(scen, q, (lo, hi), args.grid_points)
    for warning in report["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    if args.out:
        from jtfsim.plots import analysis as analysis_plots

        with results.staged_directory(args.out) as stage:
            results.write_yaml(stage / "scenario.yaml", scen.to_dict())
            results.write_json(stage / "analysis.json", report)
            made = analysis_plots.analysis_figures(scen, q, (lo, hi), report["critical_load_inertia"])
            for name, fig in made.items():
                plots.save(fig, stage / name, figures)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    if args.quiet:
        return 0
    m = report["pid_margins"]
    print(
        f"{scen.name} at {report['load_inertia']:.4g} kg m^2: {'stable' if report['stable'] else 'UNSTABLE'}, "
        f"max |z| {report['max_pole_magnitude']:.6f}, dominant {report['dominant_frequency_hz']:.2f} Hz "
        f"growing {report['growth_rate_per_s']:+.3g} /s"
    )
    print(
        f"PID loop (C H M): gain margin {m['gain_margin_db']:.3g} dB, phase margin {m['phase_margin_deg']:.3g} deg "
        f"at {m['crossover_hz']:.3g} Hz"
    )
    transitions = report["critical_load_inertia"] or [{"load_inertia": None}]
    for t in transitions:
        if t["load_inertia"] is None:
            print(f"no stability transition for load inertia in [{lo:g}, {hi:g}] kg m^2")
        else:
            print(
                f"becomes {t['becomes']} at {t['load_inertia']:.4g} kg m^2 ({t['dominant_frequency_hz']:.2f} Hz mode)"
            )
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from jtfsim.plots import sweep as sweep_plots
    from jtfsim.sweep import load_sweep, run_sweep

    figures = _figure_options(args)
    out = Path(args.out) if args.out else Path("runs") / Path(args.sweep).stem
    result = run_sweep(
        args.sweep, out, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet
    )
    monte_carlo = load_sweep(args.sweep)[0].monte_carlo
    sampled = [*monte_carlo.uniform, *monte_carlo.loguniform] if monte_carlo else []
    for name, fig in sweep_plots.figures(result.rows, result.boundaries.to_json(), sampled=sampled).items():
        plots.save(fig, out / name, figures)
    if args.json:
        console.print_json(
            {
                "out": str(out),
                "table": str(result.table_path),
                "boundaries_file": str(result.boundaries_path),
                "cases": len(result.rows),
                "computed": result.computed,
                "reused": result.reused,
                "failed": result.failed,
                "designed": result.designed,
                "boundaries": result.boundaries.to_json(),
            }
        )
    console.summary(
        args,
        f"{len(result.rows)} cases ({result.computed} run, {result.reused} reused, {result.failed} failed) "
        f"-> {result.table_path}, {result.boundaries_path}",
    )
    return 0


def _cmd_render(args: argparse.Namespace) -> int:
    from jtfsim.viz import replay, video

    target = video.check_target(args.out, args.overwrite)
    inputs = [args.input, *args.side_by_side]
    runs = [replay.load(path, args.overrides) for path in inputs]
    info = video.render_video(
        runs,
        target,
        speed=args.speed,
        fps=args.fps,
        width=args.width,
        magnification=args.magnify,
        duration_s=args.duration,
        overwrite=args.overwrite,
    )
    print(
        f"{len(runs)} run(s), {info.simulated_s:g} s simulated at speed x{args.speed:g}: "
        f"{info.frames} frames {info.width}x{info.height} at {info.fps:g} fps -> {info.path}"
    )
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    from jtfsim.viz import replay, viewer

    viewer.require_display()
    if Path(args.input).is_dir():
        viewer.view(replay.load(args.input, args.overrides), speed=args.speed, magnification=args.magnify)
    else:
        viewer.live(setup.compile(scenario.load(args.input, args.overrides)), speed=args.speed)
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    print(json.dumps(scenario.json_schema(), indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="jtfsim", **console.parser_options())
    parser.add_argument("--version", action="version", version=f"jtfsim {__version__}")
    parser.add_argument(
        "--print-completion", choices=console.SHELLS, metavar="SHELL", help=console.COMPLETION_HELP
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser("run", **console.command_options("run"))
    _add_scenario_args(run)
    run.add_argument(
        "--out", help="output directory (default runs/<scenario name>)"
    ).complete = console.DIRECTORY
    console.add_format_option(run)
    console.add_output_options(run)
    _add_figure_args(run)
    run.set_defaults(func=_cmd_run)

    des = sub.add_parser("design", **console.command_options("design"))
    _add_scenario_args(des)
    des.add_argument(
        "--out", help="write design.json, q_sos.json, q_filter.h and plots here"
    ).complete = console.DIRECTORY
    console.add_output_options(des)
    _add_figure_args(des)
    des.set_defaults(func=_cmd_design)

    ana = sub.add_parser("analyze", **console.command_options("analyze"))
    _add_scenario_args(ana)
    console.add_output_options(ana)
    ana.add_argument(
        "--inertia-range",
        nargs=2,
        type=float,
        default=(0.05, 5.0),
        metavar=("LO", "HI"),
        help="load inertias searched for stability transitions [kg m^2] (default 0.05 5.0)",
    )
    ana.add_argument("--grid-points", type=int, default=60, help="log-spaced grid before bisection")
    ana.add_argument("--out", help="write analysis.json and figures (loop Bode plot, poles, stability) here")
    _add_figure_args(ana)
    ana.set_defaults(func=_cmd_analyze)

    rep = sub.add_parser("reproduce", **console.command_options("reproduce"))
    rep.add_argument(
        "--out", default="runs/reproduce", help="output directory (default runs/reproduce)"
    ).complete = console.DIRECTORY
    rep.add_argument("--quick", action="store_true", help="shorter runs (under a minute)")
    rep.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="set a value in every scenario of the reproduction (YAML syntax), e.g. "
        "--set controller.pid.setpoint_weight.d=0",
    )
    rep.add_argument(
        "--design-from-identified",
        action="store_true",
        help="design the H-inf disturbance filter from the identified actuator (the paper's workflow)",
    )
    rep.add_argument(
        "--video",
        action="store_true",
        help=f"also render {REPRODUCTION_VIDEO} (1.9 kg m^2: none | unity | H-inf)",
    )
    console.add_output_options(rep)
    _add_figure_args(rep)
    rep.set_defaults(func=_cmd_reproduce)

    swp = sub.add_parser("sweep", **console.command_options("sweep"))
    swp.add_argument(
        "sweep", help="sweep YAML file (base: scenario, grid: {key.path: [values]})"
    ).complete = console.FILE
    swp.add_argument(
        "--out", help="output directory (default runs/<sweep file name>)"
    ).complete = console.DIRECTORY
    swp.add_argument("--workers", type=int, help="threads (batch engine) or Dask workers")
    swp.add_argument("--scheduler", help="Dask scheduler address, or 'local' for a local cluster")
    console.add_output_options(swp)
    _add_figure_args(swp)
    swp.set_defaults(func=_cmd_sweep)

    _add_viz_parsers(sub)

    schema = sub.add_parser("schema", **console.command_options("schema"))
    schema.add_argument("--json", action="store_true", help="accepted for symmetry: the schema is JSON")
    schema.set_defaults(func=_cmd_schema)
    return parser


def _add_viz_parsers(sub) -> None:
    from jtfsim.viz import DEFAULT_FPS, DEFAULT_MAGNIFICATION, DEFAULT_SPEED, DEFAULT_WIDTH

    ren = sub.add_parser("render", help="render a run (or a scenario, run first) to a video, offscreen")
    _add_scenario_args(ren, "input", "run directory or scenario YAML file")
    ren.add_argument("--out", required=True, help="video file to write (.mp4)")
    ren.add_argument(
        "--side-by-side", nargs="+", default=[], metavar="RUN", help="more runs in the same frame"
    )
    ren.add_argument(
        "--speed", type=float, default=DEFAULT_SPEED, help="playback speed (default 0.25: slow motion)"
    )
    ren.add_argument(
        "--magnify",
        type=float,
        default=DEFAULT_MAGNIFICATION,
        help=f"draw angles at r + M (angle - r), stated on the overlay (default {DEFAULT_MAGNIFICATION:g})",
    )
    ren.add_argument("--width", type=int, default=DEFAULT_WIDTH, help="frame width in pixels (default 1280)")
    ren.add_argument("--fps", type=float, default=DEFAULT_FPS, help="frames per second (default 30)")
    ren.add_argument("--duration", type=float, help="simulated seconds to show (default: the whole run)")
    ren.add_argument("--overwrite", action="store_true", help="replace the video file if it exists")
    ren.set_defaults(func=_cmd_render)

    view = sub.add_parser("view", help="step a scenario live, or replay a run, in MuJoCo's viewer")
    _add_scenario_args(view, "input", "run directory or scenario YAML file")
    view.add_argument("--speed", type=float, default=1.0, help="playback speed (default 1: real time)")
    view.add_argument(
        "--magnify", type=float, default=1.0, help="draw angles at r + M (angle - r) (default 1)"
    )
    view.set_defaults(func=_cmd_view)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `jtfsim` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.print_completion:
        return console.print_completion(parser, args.print_completion)
    if args.command is None:  # bare `jtfsim`: help, not an error
        parser.print_help()
        return 0
    try:
        if getattr(args, "no_cache", False):
            console.disable_disk_cache()
        return args.func(args)
    except JtfsimError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
