"""`jtfsim render` and `jtfsim view`: a run (or a scenario, run first) as a video offscreen, or live in
MuJoCo's viewer.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from jtfsim.cli import console, options
from jtfsim.registry import COMMANDS


def _render_arguments(parser: argparse.ArgumentParser) -> None:
    from jtfsim.viz import DEFAULT_FPS, DEFAULT_MAGNIFICATION, DEFAULT_SPEED, DEFAULT_WIDTH, MAX_WIDTH

    options.add_scenario_args(parser, "input", "run directory, scenario YAML file or shipped scenario name")
    parser.add_argument("--out", type=options.path, required=True, help="video file to write (.mp4)")
    parser.add_argument(
        "--side-by-side", nargs="+", default=[], metavar="RUN", help="more runs in the same frame"
    )
    parser.add_argument(
        "--speed",
        type=options.positive,
        default=DEFAULT_SPEED,
        help=f"playback speed (default {DEFAULT_SPEED:g}: slow motion)",
    )
    parser.add_argument(
        "--magnify",
        type=options.positive,
        default=DEFAULT_MAGNIFICATION,
        help=f"draw angles at r + M (angle - r), stated on the overlay (default {DEFAULT_MAGNIFICATION:g})",
    )
    parser.add_argument(
        "--width",
        type=options.count,
        default=DEFAULT_WIDTH,
        help=f"frame width in pixels (default {DEFAULT_WIDTH}, at most {MAX_WIDTH})",
    )
    parser.add_argument(
        "--fps", type=options.positive, default=DEFAULT_FPS, help=f"frames per second (default {DEFAULT_FPS:g})"
    )
    parser.add_argument("--duration", type=options.positive, help="simulated seconds to show (default: the whole run)")
    parser.add_argument("--overwrite", action="store_true", help="replace a video file jtfsim wrote before")
    options.add_output_options(parser)
    options.add_limit_args(parser, overwrite=False)


@COMMANDS.add(
    "render",
    order=80,
    arguments=_render_arguments,
    help="render a run (or a scenario, run first) to a video, offscreen",
    description=(
        "Replay run directories (or scenario files, simulated first) with MuJoCo's offscreen renderer and "
        "encode an H.264 video with an overlay of time, tracking error and sensor torque (of each joint, "
        "for a run of a chain or a robot). Slow motion and angle magnification are on by default and stated "
        "on every frame; videos need imageio-ffmpeg: pip install imageio-ffmpeg (or, in the checkout, pip "
        "install -e '.[video]')."
    ),
    examples=(
        "jtfsim render runs/unity19 --out unity19.mp4\n"
        "jtfsim render runs/none19 --side-by-side runs/unity19 runs/hinf19 --out load_1.9.mp4 --speed 0.1"
    ),
)
def render(args: argparse.Namespace) -> int:
    from jtfsim import limits
    from jtfsim.viz import replay, video

    bounds = limits.Limits.of(args.allow_large)
    inputs = [args.input, *args.side_by_side]
    target = video.check_target(args.out, args.overwrite, args.fps, inputs)
    with console.working(args, f"loading {len(inputs)} run(s)"):
        runs = [replay.load(path, args.overrides, run_limits=bounds) for path in inputs]
    with console.working(args, f"rendering {target}"):
        info = video.render_video(
            runs,
            target,
            speed=args.speed,
            fps=args.fps,
            width=args.width,
            magnification=args.magnify,
            duration_s=args.duration,
            overwrite=args.overwrite,
            max_frames=bounds.video_frames,
        )
    if args.json:
        console.print_json(
            {
                "video": str(info.path),
                "runs": len(runs),
                "frames": info.frames,
                "fps": info.fps,
                "width": info.width,
                "height": info.height,
                "simulated_s": info.simulated_s,
                "speed": args.speed,
                "magnification": args.magnify,
            }
        )
    console.summary(
        args,
        f"{len(runs)} run(s), {info.simulated_s:g} s simulated at speed x{args.speed:g}: "
        f"{info.frames} frames {info.width}x{info.height} at {info.fps:g} fps -> {info.path}",
    )
    return 0


def _view_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_scenario_args(parser, "input", "run directory, scenario YAML file or shipped scenario name")
    parser.add_argument("--speed", type=options.positive, default=1.0, help="playback speed (default 1: real time)")
    parser.add_argument(
        "--magnify", type=options.positive, default=1.0, help="draw angles at r + M (angle - r) (default 1)"
    )
    options.add_limit_args(parser, overwrite=False)


@COMMANDS.add(
    "view",
    order=90,
    arguments=_view_arguments,
    help="step a scenario live, or replay a run, in MuJoCo's viewer",
    description=(
        "Open MuJoCo's passive viewer (needs a display): a scenario file is stepped live by its "
        "fixed-rate loop in real time (perturbations act on the joint), a run directory is replayed in a "
        "loop. An arm scenario or run is shown from the arm's front camera."
    ),
    examples=(
        "jtfsim view scenarios/dynamic_load_1.9_unity.yaml\n"
        "jtfsim view runs/unity19 --speed 0.25 --magnify 20"
    ),
)
def view(args: argparse.Namespace) -> int:
    from jtfsim.viz import display

    display.require_display()  # before MuJoCo, the model and the plots are imported
    from jtfsim import assembly
    from jtfsim.viz import replay, viewer

    if Path(args.input).is_dir():
        viewer.view(replay.load(args.input, args.overrides), speed=args.speed, magnification=args.magnify)
    else:
        viewer.live(assembly.assemble(options.checked_scenario(args, args.input)), speed=args.speed)
    return 0
