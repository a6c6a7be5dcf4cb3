"""Writing rendered episodes as an animated GIF and a PNG filmstrip (Pillow)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from reachbench.render.frames import EpisodeFrames

# FetchReach steps at 25 Hz (40 ms); a frame every `stride` steps plays in real time.
STEP_MS = 40
# The last frame of each episode is held, so the eye sees where the grip ended.
HOLD_MS = 600
LABEL_COLOR = (255, 255, 255)
LABEL_SHADOW = (0, 0, 0)
GAP = 2  # pixels between filmstrip tiles
GAP_COLOR = (255, 255, 255)
PALETTE_COLORS = 128
PALETTE_SAMPLES = 12  # frames the shared palette is drawn from
# The goal marker's red (both simulators draw a pure red ball), lit to shaded.
RESERVED_COLORS = [(255, 30, 30), (200, 10, 10), (140, 5, 5), (90, 0, 0)]


def _labelled(frame: np.ndarray, text: str) -> Image.Image:
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    draw.text((3, 2), text, fill=LABEL_SHADOW)
    draw.text((2, 1), text, fill=LABEL_COLOR)
    return image


def _label(episode: EpisodeFrames, step: int) -> str:
    outcome = "reached" if episode.reached else "missed"
    return f"goal {episode.goal_index} t={step}" + (f" {outcome}" if step == episode.horizon else "")


def _shared_palette(images: list[Image.Image]) -> Image.Image:
    """One palette for every frame, from a sample of them. Undithered pixels that do not
    change keep their index, so the GIF stores only what moved: a fifth of the size of
    Pillow's per-frame dithered palettes for a MuJoCo animation."""
    sample = images[:: max(1, len(images) // PALETTE_SAMPLES)]
    width, height = sample[0].size
    mosaic = Image.new("RGB", (width * len(sample), height))
    for i, image in enumerate(sample):
        mosaic.paste(image, (i * width, 0))
    palette = mosaic.quantize(
        colors=PALETTE_COLORS - len(RESERVED_COLORS), method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
    )
    # The goal marker covers a few pixels only: without colours of its own, median cut
    # would merge its red into the arm's shades and the goal would vanish.
    used = palette.getpalette()[: 3 * (PALETTE_COLORS - len(RESERVED_COLORS))]
    palette.putpalette(used + [channel for color in RESERVED_COLORS for channel in color])
    return palette


def write_animation(episodes: list[EpisodeFrames], path: Path, stride: int) -> int:
    """Every episode's frames one after the other, looping; returns the number of frames."""
    images, durations = [], []
    for episode in episodes:
        for step in episode.animation_steps:
            images.append(_labelled(episode.frames[step], _label(episode, step)))
            durations.append(HOLD_MS if step == episode.horizon else STEP_MS * stride)
    palette = _shared_palette(images)
    indexed = [image.quantize(palette=palette, dither=Image.Dither.NONE) for image in images]
    indexed[0].save(path, save_all=True, append_images=indexed[1:], duration=durations, loop=0)
    return len(indexed)


def write_filmstrip(episodes: list[EpisodeFrames], path: Path) -> tuple[int, int]:
    """One row per episode, its filmstrip steps across it; returns the image's (width, height)."""
    height, width = next(iter(episodes[0].frames.values())).shape[:2]
    across = max(len(e.filmstrip_steps) for e in episodes)
    sheet = Image.new("RGB", (across * (width + GAP) - GAP, len(episodes) * (height + GAP) - GAP), GAP_COLOR)
    for row, episode in enumerate(episodes):
        for column, step in enumerate(episode.filmstrip_steps):
            tile = _labelled(episode.frames[step], _label(episode, step))
            sheet.paste(tile, (column * (width + GAP), row * (height + GAP)))
    sheet.save(path)
    return sheet.size
