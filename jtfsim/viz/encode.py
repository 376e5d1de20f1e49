"""Driving the ffmpeg that imageio-ffmpeg ships: encode raw frames, read a video's tag, count its frames.

The encoder is our own child process, not imageio-ffmpeg's writer, so that: its exit status is
checked (a full disk that breaks the trailer is an error, not a video); its messages are
captured, never printed, and only its last line is told on failure; it dies with jtfsim
(Linux ``PR_SET_PDEATHSIG``), so a killed render leaves no encoder writing on.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import tempfile
from collections.abc import Iterable
from fractions import Fraction
from pathlib import Path

import numpy as np

from jtfsim.errors import JtfsimError, one_line

TAG_KEY = "comment"  # the container metadata field jtfsim's videos carry
TAG = "written by jtfsim"
MAX_FPS = 1000.0
MIN_FPS = 0.01  # ffmpeg's frame-rate fraction needs a few significant digits


def _exe() -> str:
    import imageio_ffmpeg

    return imageio_ffmpeg.get_ffmpeg_exe()


def _die_with_parent():
    """A preexec_fn: the child gets SIGKILL when its parent dies (Linux), and its own process group."""
    parent = os.getpid()
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl  # looked up before the fork
    except (AttributeError, OSError):
        prctl = None

    def setup() -> None:
        os.setpgid(0, 0)  # Ctrl-C reaches jtfsim, which stops the encoder itself
        if prctl is not None:
            prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the parent died before the line above
            os._exit(1)

    return setup


def _last_line(log) -> str:
    log.seek(0)
    lines = [line.strip() for line in log.read().decode("utf-8", "replace").splitlines() if line.strip()]
    return one_line(lines[-1], 120) if lines else "no message"


def encode(
    frames: Iterable[np.ndarray], path: Path, size: tuple[int, int], fps: float, label: str = ""
) -> None:
    """H.264 of the RGB frames (each `size` = (width, height)) into `path`, tagged as jtfsim's.

    JtfsimError (with ffmpeg's last message, e.g. "No space left on device") if the encoder
    does not finish cleanly, naming `label` (default: the path); the encoder is stopped whatever happens.
    """
    rate = str(Fraction(fps).limit_denominator())  # as imageio-ffmpeg passed it
    command = [_exe(), "-y", "-f", "rawvideo", "-vcodec", "rawvideo", "-s", f"{size[0]}x{size[1]}"]
    command += [
        "-pix_fmt",
        "rgb24",
        "-r",
        rate,
        "-i",
        "-",
        "-an",
        "-vcodec",
        "libx264",
        "-pix_fmt",
        "yuv420p",
    ]
    command += [
        "-crf",
        "15",
        "-v",
        "error",
        "-movflags",
        "+faststart",
        "-metadata",
        f"{TAG_KEY}={TAG}",
        str(path),
    ]
    with tempfile.TemporaryFile() as log:
        process = subprocess.Popen(
            command,
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=log,
            preexec_fn=_die_with_parent(),
        )
        try:
            try:
                for frame in frames:
                    process.stdin.write(np.ascontiguousarray(frame, np.uint8).tobytes())
                process.stdin.close()
            except BrokenPipeError:
                pass  # the encoder stopped: its status and message say why
            status = process.wait()
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()
            with contextlib.suppress(OSError):
                process.stdin.close()
        if status != 0:
            raise JtfsimError(
                f"{one_line(label or path, 120)}: the video encoder failed ({_last_line(log)}); nothing written"
            )


def _probe(command: list[str]) -> tuple[int, str]:
    try:
        done = subprocess.run(command, capture_output=True, stdin=subprocess.DEVNULL, timeout=600)
    except (OSError, subprocess.TimeoutExpired):
        return 1, ""
    return done.returncode, (done.stdout + done.stderr).decode("utf-8", "replace")


def tagged(path: Path) -> bool:
    """True if `path` is a video container whose metadata field `comment` is jtfsim's tag (parsed
    by ffmpeg from the container, so a text file holding the words is not one)."""
    status, text = _probe([_exe(), "-nostdin", "-v", "error", "-i", str(path), "-f", "ffmetadata", "-"])
    return status == 0 and f"{TAG_KEY}={TAG}" in text.splitlines()


def frame_count(path: Path) -> int | None:
    """Frames of the video stream, counted by ffmpeg reading the whole file; None if it cannot."""
    command = [_exe(), "-nostdin", "-v", "error", "-stats", "-i", str(path), "-map", "0:v:0"]
    status, text = _probe(command + ["-c", "copy", "-f", "null", "-"])
    if status != 0:
        return None
    counts = [part.split()[0] for part in text.replace("\r", "\n").split("frame=")[1:] if part.split()]
    return int(counts[-1]) if counts and counts[-1].isdigit() else None
