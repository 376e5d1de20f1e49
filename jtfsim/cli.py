"""Command-line shell over jtfsim: parse arguments, call the library, print or save.

Bad input prints one line `error: <field or option>: <rule>` and exits 2 without writing
anything; an internal error prints one line and exits 1 (`--debug` shows the traceback).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import warnings
from pathlib import Path

from jtfsim import limits, outputs, plots, results, scenario, setup
from jtfsim.errors import JtfsimError, one_line
from jtfsim.plots import runs as run_plots
from jtfsim.sim import single

EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 1


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one-line JtfsimErrors (exit 2 through `main`)."""

    def error(self, message: str):
        raise JtfsimError(f"{message} (see `{self.prog} --help`)")


def _count(text: str) -> int:
    """A whole number, also written as 1e4."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or value != int(value):
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}")
    return int(value)


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _add_output_args(parser: argparse.ArgumentParser, overwrite: bool = True) -> None:
    if overwrite:
        parser.add_argument(
            "--overwrite", action="store_true", help="replace an output directory jtfsim wrote before"
        )
    parser.add_argument(
        "--allow-large", action="store_true", help="lift the size limits (run length, cases, grid, order)"
    )


def _add_scenario_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario YAML file")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override a scenario value (YAML syntax), e.g. --set plant.link.load_inertia=1.9",
    )


def _cmd_run(args: argparse.Namespace) -> int:
    scen = scenario.load(args.scenario, args.overrides)
    limits.check_scenario(scen, limits.Limits.of(args.allow_large))
    out = Path(args.out) if args.out else outputs.default_directory(scen.name)
    # everything that can reject the input happens before the output directory exists
    target = outputs.check(out, kind="run", overwrite=args.overwrite)
    compiled = setup.compile(scen)
    result = single.run(compiled)
    m = result.metrics
    with outputs.writing(target, "run") as stage:
        results.write_run(stage, result)
        plots.save(
            run_plots.tracking_error(result.timeseries, scen.name, f"({m.verdict})"),
            stage / "tracking_error.png",
        )
        plots.save(run_plots.torques(result.timeseries, scen.name), stage / "torques.png")
    growth = m.growth_rate_per_s
    print(
        f"{scen.name}: {m.verdict}"
        + (f" ({m.divergence})" if m.divergence else "")
        + f", rms error {m.rms_error_rad:.3g} rad, growth "
        + ("n/a" if growth is None else f"{growth:+.3g} /s")
        + f", {m.final_time_s:g} s -> {out}"
    )
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from jtfsim.experiments import report, reproduce

    out = Path(args.out)
    target = outputs.check(out, kind="reproduce", overwrite=args.overwrite)
    rep = reproduce.reproduce(quick=args.quick, design_from_identified=args.design_from_identified)
    with outputs.writing(target, "reproduce") as stage:
        report.write(rep, stage)
    ramp = rep.summary["ramp"]
    print(
        f"H-inf attenuation {ramp['attenuation_db_5_30hz']['hinf']:.1f} dB (5-30 Hz), "
        f"unity {ramp['attenuation_db_5_30hz']['unity']:.1f} dB; dynamic-load verdicts match Fig. 8: "
        f"{rep.summary['dynamic_load']['verdicts_match_fig8']} -> {out / 'report.md'}"
    )
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    from jtfsim.hinf import export
    from jtfsim.plots import design as design_plots

    scen = scenario.load(args.scenario, args.overrides)
    if not isinstance(scen.controller.torque_feedback, scenario.Hinf):
        raise JtfsimError(
            f"controller.torque_feedback: `jtfsim design` needs {{hinf: {{...}}}}, "
            f"found {scen.controller.torque_feedback!r}"
        )
    limits.check_scenario(scen, limits.Limits.of(args.allow_large))
    target = outputs.check(args.out, kind="design", overwrite=args.overwrite) if args.out else None
    result = setup.compile(scen).design
    summary = export.design_summary(result)
    if target is not None:
        with outputs.writing(target, "design") as stage:
            results.write_yaml(stage / "scenario.yaml", scen.to_dict())
            results.write_json(stage / "design.json", summary)
            results.write_json(stage / "q_sos.json", export.sos_json(result))
            (stage / "q_filter.h").write_text(export.c_header(result, "jtf_q"))
            for name, fig in design_plots.design_figures(scen, result).items():
                plots.save(fig, stage / f"{name}.png")
    if args.json:
        print(results.json_text(summary))
    else:
        print(
            f"{scen.name}: Q of order {summary['order']} ({'stable' if summary['stable'] else 'UNSTABLE'}), "
            f"gamma {summary['gamma']:.4g}, achieved norm {summary['achieved_norm']:.4g} (exact delay), "
            f"Tustin mismatch {100 * summary['mismatch']:.2g} % below {summary['mismatch_below_hz']:g} Hz"
            + (f" -> {args.out}" if args.out else "")
        )
    return 0


def _cmd_analyze(args: argparse.Namespace) -> int:
    from jtfsim import analysis

    scen = scenario.load(args.scenario, args.overrides)
    lo, hi = args.inertia_range
    if not 0 < lo < hi:
        raise JtfsimError(f"--inertia-range {lo:g} {hi:g}: need 0 < LO < HI")
    bounds = limits.Limits.of(args.allow_large)
    limits.check_grid_points(args.grid_points, bounds)
    limits.check_scenario(scen, bounds)  # compiling makes the run's signals
    report = analysis.analyze(scen, setup.compile(scen).torque_filter, (lo, hi), args.grid_points)
    if args.json:
        print(results.json_text(report))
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
    from jtfsim.sweep import run_sweep

    out = Path(args.out) if args.out else outputs.default_directory(Path(args.sweep).stem, "sweep")
    result = run_sweep(
        args.sweep,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        limits=limits.Limits.of(args.allow_large),
    )
    for name, fig in sweep_plots.figures(result.rows, result.boundaries.to_json()).items():
        plots.save(fig, out / f"{name}.png")
    print(
        f"{len(result.rows)} cases ({result.computed} run, {result.reused} reused, {result.failed} failed) "
        f"-> {result.table_path}, {result.boundaries_path}"
    )
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    print(results.json_text(scenario.json_schema()))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="jtfsim", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate one scenario and write its results")
    _add_scenario_args(run)
    run.add_argument("--out", help="output directory (default runs/<slug of the scenario name>)")
    _add_output_args(run)
    run.set_defaults(func=_cmd_run)

    des = sub.add_parser("design", help="synthesise the H-inf torque feedback filter of a scenario")
    _add_scenario_args(des)
    des.add_argument("--json", action="store_true", help="print the design as one JSON object")
    des.add_argument("--out", help="write design.json, q_sos.json, q_filter.h and plots here")
    _add_output_args(des)
    des.set_defaults(func=_cmd_design)

    ana = sub.add_parser("analyze", help="linear analysis of the scenario's sampled loop")
    _add_scenario_args(ana)
    ana.add_argument("--json", action="store_true", help="print one JSON object")
    ana.add_argument(
        "--inertia-range",
        nargs=2,
        type=_finite,
        default=(0.05, 5.0),
        metavar=("LO", "HI"),
        help="load inertias searched for stability transitions [kg m^2] (default 0.05 5.0)",
    )
    ana.add_argument("--grid-points", type=_count, default=60, help="log-spaced grid before bisection")
    _add_output_args(ana, overwrite=False)
    ana.set_defaults(func=_cmd_analyze)

    rep = sub.add_parser("reproduce", help="run the paper's experiments and write a report")
    rep.add_argument("--out", default="runs/reproduce", help="output directory (default runs/reproduce)")
    rep.add_argument("--quick", action="store_true", help="shorter runs (under a minute)")
    rep.add_argument(
        "--design-from-identified",
        action="store_true",
        help="design the H-inf disturbance filter from the identified actuator (the paper's workflow)",
    )
    rep.add_argument(
        "--overwrite", action="store_true", help="replace an output directory jtfsim wrote before"
    )
    rep.set_defaults(func=_cmd_reproduce)

    swp = sub.add_parser("sweep", help="run a grid / Monte Carlo sweep of scenarios (resumable)")
    swp.add_argument("sweep", help="sweep YAML file (base: scenario, grid: {key.path: [values]})")
    swp.add_argument("--out", help="output directory (default runs/<sweep file name>)")
    swp.add_argument("--workers", type=_count, help="threads (batch engine) or Dask workers")
    swp.add_argument("--scheduler", help="Dask scheduler address, or 'local' for a local cluster")
    _add_output_args(swp, overwrite=False)
    swp.set_defaults(func=_cmd_sweep)

    schema = sub.add_parser("schema", help="print the JSON Schema of scenario files")
    schema.set_defaults(func=_cmd_schema)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `jtfsim` console script."""
    debug = "--debug" in (sys.argv[1:] if argv is None else argv)
    caught: list[warnings.WarningMessage] = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            args = build_parser().parse_args(argv)
            code = args.func(args)
            sys.stdout.flush()
    except JtfsimError as err:
        return _fail(f"error: {one_line(err)}", EXIT_BAD_INPUT)
    except KeyboardInterrupt:
        return _fail("error: interrupted", 130)
    except OSError as err:  # a full disk, a closed pipe, a file that vanished
        where = err.filename or "output"
        return _fail(f"error: {one_line(where, 120)}: {err.strerror or type(err).__name__}", EXIT_BAD_INPUT)
    except MemoryError:
        return _fail("error: out of memory; lower duration_s or the size of the sweep", EXIT_BAD_INPUT)
    except Exception as err:
        if debug:
            raise
        return _fail(
            f"error: internal error ({one_line(f'{type(err).__name__}: {err}', 160)}); "
            "rerun with --debug for the traceback",
            EXIT_INTERNAL,
        )
    # on success the warnings, one line each (on failure only the error line is printed)
    for w in caught:
        print(f"warning: {one_line(w.message)}", file=sys.stderr)
    return code


def _fail(line: str, code: int) -> int:
    try:
        sys.stdout.flush()
    except OSError:  # stdout cannot take what is buffered: drop it, or exit would fail again
        try:
            with open(os.devnull, "w") as devnull:
                os.dup2(devnull.fileno(), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
    print(line, file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
