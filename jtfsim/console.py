"""What the command line shows its users: help with examples, JSON on stdout, progress on stderr.

Results go to stdout (one summary line, or one JSON object with ``--json``); progress and
messages go to stderr, and ``--quiet`` silences both but errors and the JSON. Progress is
drawn in place, so only on a terminal: a log or a pipe gets the results and errors alone. Nothing
here imports the library's heavy parts: the CLI's start stays cheap.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import textwrap
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from jtfsim import repeat_dirs
from jtfsim.formats import DEFAULT_TABLE_FORMATS, json_text

REPRODUCTION_VIDEO = "dynamic_load_1.9.mp4"  # what `reproduce --video` adds to its report

SUMMARY = "Simulate a direct-drive robot joint with H-infinity positive joint torque feedback."

DESCRIPTION = f"""{SUMMARY}

A MuJoCo model of a motor, a compliant torque sensor and a 7.2 kg link under a fixed-rate
PID with torque feedback Q (none, unity or an H-infinity filter), reproducing Aghili,
Buehler and Hollerbach. Scenario files are YAML (`jtfsim schema` lists every key);
shipped ones reproduce the paper's experiments."""

EPILOG = """examples:
  jtfsim reproduce --quick                       # the paper's experiments, report in runs/reproduce
  jtfsim run scenarios/dynamic_load_1.9_hinf.yaml --set plant.link.load_inertia=2.5
  jtfsim analyze scenarios/dynamic_load_0.7_unity.yaml --json
  jtfsim scenarios                               # the shipped scenarios, usable by name
  mkdir -p ~/.local/share/bash-completion/completions && jtfsim --print-completion bash > ~/.local/share/bash-completion/completions/jtfsim

`jtfsim COMMAND --help` shows each command's options and examples."""

# command -> (one-line help, description, examples)
COMMANDS: dict[str, tuple[str, str, str]] = {
    "run": (
        "simulate one scenario and write its results",
        "Simulate one scenario and write, all or nothing, the resolved scenario, the compiled "
        "model, the time series, metrics.json and two plots into the output directory.",
        "jtfsim run scenarios/dynamic_load_1.9_unity.yaml --out runs/unity19\n"
        "jtfsim run my.yaml --set duration_s=2 --set controller.torque_feedback=unity --json\n"
        "jtfsim run my.yaml --format npz,mat,parquet",
    ),
    "design": (
        "synthesise the H-inf torque feedback filter of a scenario",
        "Synthesise Q for a scenario whose controller.torque_feedback is {hinf: {...}}: gamma, "
        "the achieved norm with the exact delay, the Tustin mismatch; --out adds design.json, "
        "second-order sections, a C header and plots. Designs are cached on disk.",
        "jtfsim design scenarios/ramp_disturbance_hinf.yaml\n"
        "jtfsim design scenarios/dynamic_load_0.7_hinf.yaml --json --out runs/q_load",
    ),
    "analyze": (
        "linear analysis of the scenario's sampled loop",
        "Poles of the exact sampled closed loop at the scenario's load, the PID loop's margins, "
        "and every stability transition in load inertia.",
        "jtfsim analyze scenarios/dynamic_load_0.7_unity.yaml\n"
        "jtfsim analyze scenarios/dynamic_load_0.7_none.yaml --inertia-range 1 10 --json",
    ),
    "reproduce": (
        "run the paper's experiments and write a report",
        "Run both experiments of the paper, estimate from the logs what the authors estimated "
        "from their hardware, and write report.md, report.html (one self-contained page), "
        "summary.json, figures and the resolved "
        "scenario of every run.",
        "jtfsim reproduce --quick --out runs/reproduce\njtfsim reproduce --design-from-identified --json\n"
        "jtfsim reproduce --hardware-like --quick --out runs/hardware-like",
    ),
    "experiment": (
        "run one experiment and write its report",
        "Run a named experiment (a section of the reproduction, or one of its own) and write "
        "report.md and report.html with its computed claims, summary.json, figures, data files and the resolved "
        "scenario of every run, as reproduce does.",
        "jtfsim experiment --list\njtfsim experiment dynamic-load --quick --out runs/dyn",
    ),
    "sweep": (
        "run a grid / Monte Carlo sweep of scenarios (resumable)",
        "Run every case of a sweep file and find the stability boundaries along one axis; an "
        "interrupted sweep resumes with the same command and reruns nothing finished.",
        "jtfsim sweep scenarios/sweep_unity_inertia.yaml --out runs/sweep\n"
        "jtfsim sweep my_sweep.yaml --scheduler local --workers 4 --json",
    ),
    "render": (
        "render a run (or a scenario, run first) to a video, offscreen",
        "Replay run directories (or scenario files, simulated first) with MuJoCo's offscreen "
        "renderer and encode an H.264 video with an overlay of time, tracking error and sensor "
        "torque (of each joint, for a run of the two-link arm). Slow motion and angle magnification "
        "are on by default and stated on every frame; "
        "videos need imageio-ffmpeg: pip install imageio-ffmpeg (or, in the checkout, pip install -e '.[video]').",
        "jtfsim render runs/unity19 --out unity19.mp4\n"
        "jtfsim render runs/none19 --side-by-side runs/unity19 runs/hinf19 --out load_1.9.mp4 --speed 0.1",
    ),
    "view": (
        "step a scenario live, or replay a run, in MuJoCo's viewer",
        "Open MuJoCo's passive viewer (needs a display): a scenario file is stepped live by its "
        "fixed-rate loop in real time (perturbations act on the joint), a run directory is "
        "replayed in a loop. An arm scenario or run is shown from the arm's front camera.",
        "jtfsim view scenarios/dynamic_load_1.9_unity.yaml\njtfsim view runs/unity19 --speed 0.25 --magnify 20",
    ),
    "check": (
        "check scenarios against their expect: sections (for CI)",
        "Run every scenario file with an expect: section (files, directories searched recursively, "
        "shipped names), in lockstep where they share a model, evaluate the linear loop and the design "
        "too, and print PASS or FAIL with the reason per scenario and joint. Exit 0 when every "
        "expectation holds, 1 when any does not, 2 for bad input; --junit writes a JUnit XML report.",
        "jtfsim check scenarios/\n"
        "jtfsim check dynamic_load_1.9_unity my_controller/ --junit report.xml\n"
        "jtfsim check scenarios/ --set controller.pid.kp=1000 --workers 2 --json",
    ),
    "scenarios": (
        "list the shipped scenarios, or print one to copy and edit",
        "List the scenario and sweep files shipped with jtfsim (the paper's experiments); every "
        "command that takes a scenario file also takes one of these names. --show NAME prints "
        "the file, to copy and edit.",
        "jtfsim scenarios\n"
        "jtfsim scenarios --show dynamic_load_1.9_unity > my.yaml\n"
        "jtfsim run dynamic_load_1.9_unity --out runs/unity19",
    ),
    "identify": (
        "identify a joint's scenario from its logs",
        "Read logs (csv, npz, mat, parquet with t, u, theta, tau_s; or run directories), check "
        "them, estimate theta/u and tau_s/u (Welch H1 with coherence), fit the sampled joint model "
        "(rotor, sensor, link, gravity, actuator lag and delay) with 95% intervals, and write "
        "identified.yaml (the joint in the log's loop, runnable by jtfsim run), identified_hinf.yaml "
        "(the same joint under H-inf JTF), identification.json and figures.",
        "jtfsim identify bench.csv --columns u=cmd,theta=enc --out runs/my_joint\n"
        "jtfsim identify runs/rehearsal --columns tau_s=tau_s_measured --out runs/ident --json",
    ),
    "excitation": (
        "write the identification excitation as a CSV file",
        "Write the documented multisine (equal lines on a period's harmonics, Schroeder phases) "
        "as t, reference [rad] at the control rate, after checking with the scenario's linear loop "
        "that the command it takes stays within 80% of the torque limit. The shipped "
        "identification scenario runs the same signal.",
        "jtfsim excitation --out signal.csv\njtfsim excitation --out wide.csv --rms 0.0005 --f-max 400 --json",
    ),
    "datasheet": (
        "write a one-page datasheet of a joint (PDF, PNG, JSON)",
        "A one-page datasheet of the scenario's joint under none, unity and H-inf torque feedback: "
        "parameters, S_t, torque bandwidth against load-to-rotor inertia ratio, PID-loop margins, "
        "stability boundaries in load inertia, the H-inf design's gamma and Q, the smallest "
        "resolvable disturbance. Its numbers are those of jtfsim analyze and jtfsim design.",
        "jtfsim datasheet scenarios/dynamic_load_0.7_hinf.yaml --out runs/sheet",
    ),
    "schema": (
        "print the JSON Schema of scenario files",
        "Print the JSON Schema of scenario files (every key, its default and its rule), for "
        "editors that validate YAML.",
        "jtfsim schema > scenario.schema.json",
    ),
}

SHELLS = ("bash", "zsh", "tcsh")
COMPLETION_HELP = (
    "print a completion script for SHELL (bash, zsh, tcsh; not fish), e.g. "
    "mkdir -p ~/.local/share/bash-completion/completions && "
    "jtfsim --print-completion bash > ~/.local/share/bash-completion/completions/jtfsim"
)
FILE = {"bash": "_shtab_compgen_files", "zsh": "_files", "tcsh": "f"}  # shtab's completion hints
# a scenario argument: files, and the shipped scenarios' names (functions in `completion_preamble`;
# tcsh completes files only)
SCENARIO = {"bash": "_jtfsim_scenario_files", "zsh": "_jtfsim_scenario_files", "tcsh": "f"}
DIRECTORY = {"bash": "_shtab_compgen_dirs", "zsh": "_files -/", "tcsh": "d"}


def parser_options() -> dict[str, Any]:
    """Keyword arguments of the top-level ArgumentParser."""
    return {
        "description": DESCRIPTION,
        "epilog": EPILOG,
        "formatter_class": argparse.RawDescriptionHelpFormatter,
    }


def command_options(name: str) -> dict[str, Any]:
    """Keyword arguments of `add_parser` for a command: help, description, examples."""
    help_line, description, examples = COMMANDS[name]
    epilog = "examples:\n" + "\n".join(f"  {line}" for line in examples.splitlines())
    return {
        "help": help_line,
        "description": textwrap.fill(description, 88),
        "epilog": epilog,
        "formatter_class": argparse.RawDescriptionHelpFormatter,
    }


def add_output_options(parser: argparse.ArgumentParser) -> None:
    """--json, -q/--quiet and --no-cache: every command that produces a result may design Q."""
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object on stdout")
    parser.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress and no summary line (errors and --json still print)",
    )
    parser.add_argument(
        "--no-cache",
        action="store_true",
        help="design H-inf filters afresh: neither read nor write the disk cache",
    )


def add_format_option(parser: argparse.ArgumentParser) -> None:
    """--format for the time series files."""
    parser.add_argument(
        "--format",
        default=",".join(DEFAULT_TABLE_FORMATS),
        metavar="LIST",
        help="time series formats, comma-separated from npz, csv, mat, parquet (default npz,csv; "
        "parquet needs pyarrow)",
    )


def completion_preamble(shell: str) -> str:
    """The shell functions behind `SCENARIO`: file names, then the shipped scenarios' names."""
    from jtfsim import resources

    names = " ".join(stem for stem in resources.scenario_stems() if not stem.startswith("sweep"))
    if shell == "bash":
        return f'_jtfsim_scenario_files() {{\n  compgen -f -- "$1"\n  compgen -W "{names}" -- "$1"\n}}\n'
    if shell == "zsh":
        return f"_jtfsim_scenario_files() {{\n  _files\n  compadd -- {names}\n}}\n"
    return ""


def print_completion(parser: argparse.ArgumentParser, shell: str) -> int:
    """--print-completion: the shell's completion script for `parser` on stdout (shtab)."""
    import shtab

    print(shtab.complete(parser, shell=shell, preamble=completion_preamble(shell)))
    return 0


def disable_disk_cache() -> None:
    """--no-cache: this process and the processes it starts design without the disk cache."""
    from jtfsim.hinf.cache import NO_CACHE_VARIABLE, set_default_cache

    os.environ[NO_CACHE_VARIABLE] = "1"
    set_default_cache(None)


def print_json(data: Any) -> None:
    """One JSON object on stdout (inf and NaN as null)."""
    print(json_text(data))


def summary(args: argparse.Namespace, line: str) -> None:
    """The human summary line on stdout, unless --json or --quiet replaced it."""
    if not getattr(args, "json", False) and not getattr(args, "quiet", False):
        print(line)


def message(line: str) -> None:
    """A message for the user on stderr (what a command is doing or reusing), not a result."""
    print(line, file=sys.stderr, flush=True)


def default_output(args: argparse.Namespace, path: Path) -> Path:
    """Where a command without --out writes: `path`, replaced with --overwrite; otherwise, if it holds
    earlier results, the next numbered directory beside it (``runs/<name>-2``), said on stderr."""
    if args.overwrite:
        return path
    chosen = repeat_dirs.unused_default(path)
    if chosen != path and not getattr(args, "quiet", False):
        message(
            f"{path} holds earlier results: writing to {chosen} "
            f"(--overwrite replaces {path}; --out DIR chooses another)"
        )
    return chosen


def stderr_is_terminal() -> bool:
    """Whether stderr is a terminal, the only place a progress line can be erased."""
    return sys.stderr.isatty()


def shows_progress(args: argparse.Namespace) -> bool:
    """Whether progress is drawn: not with --quiet, and only on a terminal."""
    return not getattr(args, "quiet", False) and stderr_is_terminal()


def progress_bar(args: argparse.Namespace, description: str, total: int | None):
    """A tqdm bar on stderr (see `shows_progress`)."""
    from tqdm import tqdm

    return tqdm(
        total=total,
        desc=description,
        unit="step",
        file=sys.stderr,
        disable=not shows_progress(args),
        dynamic_ncols=True,
        leave=False,
    )


@contextlib.contextmanager
def working(args: argparse.Namespace, description: str, after_s: float = 1.0) -> Iterator[None]:
    """A progress line on stderr with the elapsed time, shown only once the work has taken `after_s`."""
    if not shows_progress(args):
        yield
        return
    from tqdm import tqdm

    bar = tqdm(
        total=None,
        desc=description,
        file=sys.stderr,
        bar_format="{desc}: {elapsed}",
        delay=after_s,
        leave=False,
    )
    done, shown = threading.Event(), threading.Event()
    start = time.monotonic()

    def tick() -> None:
        while not done.wait(0.25):
            if time.monotonic() - start >= after_s:
                bar.refresh()
                shown.set()

    ticker = threading.Thread(target=tick, daemon=True)
    ticker.start()
    try:
        yield
    finally:
        done.set()
        ticker.join()
        if shown.is_set():
            bar.clear()  # tqdm's close erases only what it drew itself, not the ticker's refreshes
        bar.close()


def margin_text(value: float | None) -> str:
    """A margin to 3 digits, or n/a where there is none (no crossover, an infinite margin)."""
    return "n/a" if value is None else f"{value:.3g}"


def growth_words(rate: float) -> str:
    """A growth rate as a reader says it: growing at 3 /s, decaying at 8 /s."""
    if rate == 0:
        return "neither growing nor decaying"
    return f"{'growing' if rate > 0 else 'decaying'} at {abs(rate):.3g} /s"
