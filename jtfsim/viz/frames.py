"""Frames of runs, rendered offscreen from the model's camera (the joint's tracking camera, the
arm's front camera), with an overlay.

Each run gets its own panel (its own model: the payload radius differs between runs);
panels sit side by side in one frame. The overlay states time, tracking error, sensor
torque, the playback speed and the angle magnification, and how a run ended; a strip at
the bottom of each panel traces the tracking error so far, on one scale for all panels. An
arm run's overlay gives each joint's error and torque, and each joint has its own strip (one
scale per joint across the panels).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path

import matplotlib
import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from jtfsim.errors import JtfsimError
from jtfsim.plots.style import COLOURS
from jtfsim.viz import MAX_WIDTH, gl, scene
from jtfsim.viz.replay import Replay

BLOCK = 16  # video encoders want frame sizes in whole macroblocks
STRIP_FRACTION = 0.16  # of the panel height: the error trace (of each further joint: half as much more)


def panel_size(width: int, panels: int) -> tuple[int, int]:
    """(panel width, frame height) for a frame about `width` wide: 16:9 overall, whole macroblocks."""
    if width > MAX_WIDTH:
        raise JtfsimError(f"--width {width}: at most {MAX_WIDTH} pixels")
    if width < BLOCK * panels:
        raise JtfsimError(f"--width {width}: need at least {BLOCK * panels} pixels for {panels} panel(s)")
    panel = (width // panels // BLOCK) * BLOCK
    height = max(BLOCK, round(panel * panels * 9 / 16 / BLOCK) * BLOCK)
    return panel, height


@lru_cache(maxsize=8)
def _font(size: int) -> ImageFont.FreeTypeFont:
    # the sans font matplotlib ships has the symbols the overlay writes (τ, ∞, ², ×)
    return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts/ttf/DejaVuSans.ttf"), size)


class Panel:
    """One run's renderer: its model, data and offscreen context."""

    def __init__(self, replay: Replay, width: int, height: int):
        """A renderer of `replay` for panels of width x height pixels."""
        spec = scene.build_spec(replay.scenario)
        spec.visual.global_.offwidth = max(width, spec.visual.global_.offwidth)
        spec.visual.global_.offheight = max(height, spec.visual.global_.offheight)
        self.replay = replay
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.hinges = scene.hinges(self.model, replay.scenario)
        self.camera = scene.camera(replay.scenario)
        self.width, self.height = width, height
        self.renderer = gl.renderer(self.model, height, width)

    def image(self, t: float, magnification: float) -> tuple[np.ndarray, object]:
        """The rendered scene at time t (height x width x 3 uint8) and the pose shown."""
        pose = self.replay.pose(t, magnification)
        scene.set_pose(self.model, self.data, self.hinges, pose.qpos)
        self.renderer.update_scene(self.data, camera=self.camera)
        # the reference is not magnified: errors are drawn about it
        scene.draw_reference(self.renderer.scene, self.replay.scenario, pose.reference)
        return self.renderer.render(), pose

    def close(self) -> None:
        """Free the GL context."""
        self.renderer.close()


class FrameMaker:
    """Frames of several runs side by side, at any time."""

    def __init__(self, replays: Sequence[Replay], width: int, magnification: float, speed: float):
        """Panels for `replays` in a frame about `width` wide."""
        if not replays:
            raise JtfsimError("nothing to render: no run given")
        if magnification <= 0:
            raise JtfsimError(f"--magnify {magnification:g}: need a positive factor")
        if len({len(r.joints) for r in replays}) > 1:
            raise JtfsimError(
                f"{replays[0].label} | {replays[-1].label}: an arm run and a one-joint run cannot share a frame"
            )
        self.panel_width, self.height = panel_size(width, len(replays))
        self.width = self.panel_width * len(replays)
        self.magnification, self.speed = magnification, speed
        self.panels: list[Panel] = []
        try:
            for r in replays:
                self.panels.append(Panel(r, self.panel_width, self.height))
        except BaseException:
            self.close()
            raise
        self.duration_s = max(r.end_s for r in replays)
        self.error_scales = error_scales(replays, self.duration_s)
        self._finished: dict[int, np.ndarray] = {}

    def show_until(self, span_s: float) -> None:
        """Draw the error strip over [0, span_s] only: its time axis and its scale from that span."""
        self.duration_s = span_s
        self.error_scales = error_scales([p.replay for p in self.panels], span_s)

    def frame(self, t: float) -> np.ndarray:
        """The whole frame at time t (height x width x 3 uint8)."""
        images = []
        for i, panel in enumerate(self.panels):
            if i in self._finished:  # a run that has ended shows its last tick from then on
                images.append(self._finished[i])
                continue
            image, pose = panel.image(t, self.magnification)
            image = self._overlay(panel.replay, image, pose, t)
            if pose.ended:
                self._finished[i] = image
            images.append(image)
        return np.concatenate(images, axis=1)

    def _overlay(self, replay: Replay, image: np.ndarray, pose, t: float) -> np.ndarray:
        picture = Image.fromarray(image)
        draw = ImageDraw.Draw(picture, "RGBA")
        w, h = picture.size
        big, small = _font(max(10, round(h / 24))), _font(max(9, round(h / 34)))
        pad = max(4, round(h / 80))
        colour = _rgb(COLOURS.get(replay.kind, COLOURS["other"]))
        draw.rectangle([0, 0, w, round(h / 12) + pad], fill=(255, 255, 255, 200))
        draw.rectangle([0, 0, pad // 2 + 2, round(h / 12) + pad], fill=colour)
        draw.text((2 * pad, pad), replay.label, font=big, fill=(20, 20, 20))
        lines = [f"t = {min(t, replay.end_s):.3f} s"]
        if len(pose.error) == 1:
            lines += [
                f"error r − θ = {1e3 * pose.error[0]:+.2f} mrad",
                f"sensor τs = {pose.tau_s[0]:+.1f} N m",
            ]
        else:
            lines += [
                f"joint {i}: r − θ = {1e3 * e:+.2f} mrad, τs = {tau:+.1f} N m"
                for i, (e, tau) in enumerate(zip(pose.error, pose.tau_s, strict=True), 1)
            ]
        y = round(h / 12) + 2 * pad
        text_w = max(draw.textlength(line, font=small) for line in lines)
        draw.rectangle(
            [pad, y - pad // 2, 3 * pad + text_w, y + len(lines) * round(small.size * 1.3)],
            fill=(255, 255, 255, 160),
        )
        for line in lines:
            draw.text((2 * pad, y), line, font=small, fill=(20, 20, 20))
            y += round(small.size * 1.3)
        footer = (f"speed ×{self.speed:g}", f"angles ×{self.magnification:g} about r (green)")
        joints = len(pose.error)
        strip_top = round(h * (1 - STRIP_FRACTION * (1 + 0.5 * (joints - 1))))
        line_h = round(small.size * 1.3)
        top = strip_top - 2 * line_h - pad
        width = max(draw.textlength(line, font=small) for line in footer)
        draw.rectangle(
            [pad, top - pad // 2, 3 * pad + width, strip_top - pad // 2], fill=(255, 255, 255, 160)
        )
        for i, line in enumerate(footer):
            draw.text((2 * pad, top + i * line_h), line, font=small, fill=(40, 40, 40))
        bounds = np.linspace(strip_top, h, joints + 1).round().astype(int)
        for j in range(joints):
            self._strip(draw, replay, j, t, (int(bounds[j]), int(bounds[j + 1])), w, colour, small)
        if pose.ended:
            note = f"{replay.verdict or 'ended'}: run ended at {replay.end_s:.2f} s"
            draw.rectangle([0, y, w, y + round(small.size * 1.5)], fill=(200, 30, 30, 210))
            draw.text((2 * pad, y + 2), note, font=small, fill=(255, 255, 255))
        return np.asarray(picture)

    def _strip(
        self, draw, replay: Replay, joint: int, t: float, rows: tuple[int, int], w: int, colour, font
    ) -> None:
        """Joint `joint`'s tracking error from 0 to t in the rows (top, bottom), the span shown across,
        one scale for that joint in every panel."""
        top, bottom = rows
        scale = self.error_scales[joint]
        draw.rectangle([0, top, w, bottom], fill=(255, 255, 255, 215))
        if joint:
            draw.line([(0, top), (w, top)], fill=(200, 200, 200), width=1)
        mid = (top + bottom) / 2
        half = (bottom - top) / 2 * 0.85
        draw.line([(0, mid), (w, mid)], fill=(150, 150, 150), width=1)
        shown = replay.t <= t
        if shown.sum() >= 2:
            step = max(1, int(shown.sum() // w))
            x = replay.t[shown][::step] / self.duration_s * (w - 1)
            e = np.clip(replay.joints[joint].error[shown][::step] / scale, -1, 1)
            draw.line(list(zip(x.tolist(), (mid - half * e).tolist(), strict=True)), fill=colour, width=2)
        name = f"joint {joint + 1}: " if len(replay.joints) > 1 else ""
        draw.text((4, top + 2), f"{name}r − θ, ±{1e3 * scale:.3g} mrad", font=font, fill=(60, 60, 60))

    def close(self) -> None:
        """Free every panel's GL context."""
        for panel in self.panels:
            panel.close()
        self.panels = []


def error_scale(replays: Sequence[Replay], until_s: float, joint: int = 0) -> float:
    """The error strip's half-height [rad]: the largest finite |r - theta| of joint `joint` (0: the
    first) of any run up to `until_s`."""
    errors = np.concatenate([np.abs(r.joints[joint].error[r.t <= until_s]) for r in replays])
    finite = errors[np.isfinite(errors)]
    return float(finite.max()) if finite.size and finite.max() > 0 else 1e-3


def error_scales(replays: Sequence[Replay], until_s: float) -> list[float]:
    """Each joint's error-strip half-height [rad] (`error_scale`); the runs have as many joints."""
    return [error_scale(replays, until_s, j) for j in range(len(replays[0].joints))]


def _rgb(hex_colour: str) -> tuple[int, int, int]:
    value = hex_colour.lstrip("#")
    return tuple(int(value[i : i + 2], 16) for i in (0, 2, 4))
