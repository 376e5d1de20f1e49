"""Command-line shell over jtfsim: parse arguments, call the library, print or save.

Bad input prints one line `error: ...` and exits 2 without writing anything.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from jtfsim import model, plots, results, scenario, simulate
from jtfsim.errors import JtfsimError
from jtfsim.feedback import torque_filter

EXIT_BAD_INPUT = 2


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
    # everything that can reject the input happens before the output directory exists
    jm = model.build(scen)
    q = torque_filter(scen)
    out = Path(args.out) if args.out else Path("runs") / scen.name
    result = simulate.run(scen, q=q, jm=jm)
    with results.staged_directory(out) as stage:
        results.write_run(stage, scen.to_dict(), result.model_xml, result.timeseries, result.metrics)
        verdict = result.metrics["verdict"]
        plots.save(
            plots.tracking_error(result.timeseries, scen.name, f"({verdict})"), stage / "tracking_error.png"
        )
        plots.save(plots.torques(result.timeseries, scen.name), stage / "torques.png")
    m = result.metrics
    growth = m["growth_rate_per_s"]
    print(
        f"{scen.name}: {m['verdict']}"
        + (f" ({m['divergence']})" if m["divergence"] else "")
        + f", rms error {m['rms_error_rad']:.3g} rad, growth "
        + ("n/a" if growth is None else f"{growth:+.3g} /s")
        + f", {m['final_time_s']:g} s -> {out}"
    )
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from jtfsim import report, reproduce

    rep = reproduce.reproduce(quick=args.quick, design_from_identified=args.design_from_identified)
    out = Path(args.out)
    with results.staged_directory(out) as stage:
        report.write(rep, stage)
    ramp = rep.summary["ramp"]
    print(
        f"H-inf attenuation {ramp['attenuation_db_5_30hz']['hinf']:.1f} dB (5-30 Hz), "
        f"unity {ramp['attenuation_db_5_30hz']['unity']:.1f} dB; dynamic-load verdicts match Fig. 8: "
        f"{rep.summary['dynamic_load']['verdicts_match_fig8']} -> {out / 'report.md'}"
    )
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    print(json.dumps(scenario.json_schema(), indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="jtfsim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate one scenario and write its results")
    _add_scenario_args(run)
    run.add_argument("--out", help="output directory (default runs/<scenario name>)")
    run.set_defaults(func=_cmd_run)

    rep = sub.add_parser("reproduce", help="run the paper's experiments and write a report")
    rep.add_argument("--out", default="runs/reproduce", help="output directory (default runs/reproduce)")
    rep.add_argument("--quick", action="store_true", help="shorter runs (under a minute)")
    rep.add_argument(
        "--design-from-identified",
        action="store_true",
        help="design the H-inf disturbance filter from the identified actuator (the paper's workflow)",
    )
    rep.set_defaults(func=_cmd_reproduce)

    schema = sub.add_parser("schema", help="print the JSON Schema of scenario files")
    schema.set_defaults(func=_cmd_schema)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `jtfsim` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except JtfsimError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
