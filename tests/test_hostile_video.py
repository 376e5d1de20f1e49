"""Videos under hostile conditions (issue 23 items 2, 16, 18, 19): a full disk, a look-alike file,
a kill -9, ffmpeg's own messages."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_helpers import assert_one_error_line, run_cli
from conftest import ROOT, SCENARIOS

from jtfsim.errors import JtfsimError
from jtfsim.viz import backend, encode, video

imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A directory with a scenario, a run of it and a good video of the run."""
    try:
        backend.choose_backend()
    except JtfsimError as err:
        pytest.skip(str(err))
    root = tmp_path_factory.mktemp("video")
    shutil.copy(SCENARIOS / "dynamic_load_0.7_unity.yaml", root / "s.yaml")
    assert run_cli("run", "s.yaml", "--set", "duration_s=0.5", "--out", "r", "--no-plots", cwd=root)[0] == 0
    assert run_cli("render", "r", "--out", "good.mp4", "--width", "320", cwd=root)[0] == 0
    return root


def _jtfsim(root: Path, *args: str, fsize: int | None = None, **popen) -> subprocess.Popen:
    """`python -m jtfsim ARGS` in root; with `fsize`, files it (and the encoder) write stop at that many
    bytes, as on a full disk: the encoder's writes fail ("File too large") instead of it being killed."""
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    if fsize is not None:
        wrapper = root / "ffmpeg.sh"
        wrapper.write_text(f'#!/bin/sh\ntrap "" XFSZ\nexec {imageio_ffmpeg.get_ffmpeg_exe()} "$@"\n')
        wrapper.chmod(0o755)
        env["IMAGEIO_FFMPEG_EXE"] = str(wrapper)

    def limit():
        if fsize is not None:
            import resource

            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    env["PYTHONPATH"] = str(ROOT)
    return subprocess.Popen(
        [sys.executable, "-m", "jtfsim", *args], cwd=root, env=env, preexec_fn=limit, text=True, **popen
    )


@pytest.mark.slow  # about 4-5 s (the default run's five minutes)
def test_a_full_disk_fails_the_render_and_replaces_nothing(made):
    # issue 23 item 2: ffmpeg's "Error writing trailer" went unnoticed; exit 0 and a broken video
    shutil.copy(made / "good.mp4", made / "v.mp4")
    before = (made / "v.mp4").read_bytes()
    proc = _jtfsim(
        made,
        "render",
        "r",
        "--out",
        "v.mp4",
        "--width",
        "320",
        "--overwrite",
        "-q",
        fsize=20_000,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    out, err = proc.communicate(timeout=120)
    assert_one_error_line(proc.returncode, err, "v.mp4", "the video encoder failed", "File too large")
    assert (made / "v.mp4").read_bytes() == before
    assert not [p.name for p in made.iterdir() if p.name.startswith(".v.mp4")]  # item 18: no partial left


def test_a_text_file_with_the_tag_is_not_a_video_jtfsim_wrote(made):
    # issue 23 item 16: a byte search in the first 8 MiB took a note as jtfsim's video
    note = made / "note.mp4"
    note.write_text("minutes of the meeting: comment=written by jtfsim\n")
    code, _, err = run_cli("render", "r", "--out", "note.mp4", "--width", "320", "--overwrite", cwd=made)
    assert_one_error_line(code, err, "note.mp4", "jtfsim did not write it")
    assert note.read_text().startswith("minutes")
    assert video.written_by_jtfsim(made / "good.mp4") and not video.written_by_jtfsim(note)


@pytest.mark.slow  # about 4-5 s (the default run's five minutes)
def test_the_encoder_dies_with_a_killed_render(made):
    # issue 23 item 18: after kill -9 of jtfsim its ffmpeg wrote on and finished the file
    args = [
        "render",
        "s.yaml",
        "--set",
        "duration_s=3",
        "--speed",
        "0.05",
        "--width",
        "320",
        "--out",
        "k.mp4",
    ]
    proc = _jtfsim(made, *args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    partial = []
    while time.monotonic() < deadline and not partial:
        partial = [p for p in made.iterdir() if p.name.startswith(".k.mp4.") and p.stat().st_size > 0]
        time.sleep(0.05)
    assert partial, "the encoder never started"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    time.sleep(2)
    encoders = [pid for pid in os.listdir("/proc") if pid.isdigit() and _cmdline(pid).count(partial[0].name)]
    assert encoders == []
    assert encode.frame_count(partial[0]) is None  # killed mid-file: never finished as a video
    assert not (made / "k.mp4").exists()


def _cmdline(pid: str) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode("utf-8", "replace")
    except OSError:
        return ""


@pytest.mark.slow  # 5-6 s (the default run's five minutes)
def test_ffmpeg_prints_nothing_and_an_absurd_rate_is_refused_before_any_work(made):
    # issue 23 item 19: --fps 1e-300 printed six ffmpeg lines before the error
    code, _, err = run_cli("render", "r", "--out", "f.mp4", "--fps", "1e-300", cwd=made)
    assert_one_error_line(code, err, "--fps", "frames per second")
    assert not (made / "f.mp4").exists()
    proc = _jtfsim(
        made,
        "render",
        "r",
        "--out",
        "q.mp4",
        "--width",
        "320",
        "-q",
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    out, err = proc.communicate(timeout=120)
    assert (proc.returncode, out, err) == (0, "", "")
