"""Annotated video frames: a map panel (numpy), a time stamp, a colour bar with its unit, markers, a legend.

The map panel is rendered by the caller (colormap lookup in numpy); the colour bar is drawn once with
matplotlib and pasted into every frame; text and markers are drawn with PIL. Videos are written with a real
frame duration (GIF, milliseconds per frame) or frame rate (MP4).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

BG = (255, 255, 255)
TEXT = (20, 20, 20)
START_RGB = (214, 39, 40)      # tab:red square, as on the figures
GOAL_RGB = (255, 127, 14)      # tab:orange circles
CUT_RGB = np.array([176, 176, 176], dtype=np.uint8)    # cut-off cells (rising states): grey ...
CUT_STRIPE = np.array([110, 110, 110], dtype=np.uint8)  # ... with dark diagonal stripes
INF_RGB = np.array([244, 228, 193], dtype=np.uint8)    # free cells with no value yet (x = inf)
HEADER_H = 30
LEGEND_H = 26
MIN_PANEL_H = 220


def font(size: int = 14) -> Any:
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: a fixed bitmap font
        return ImageFont.load_default()


def length_unit(grid: Any) -> str:
    """The unit of the map's lengths: ``grid.unit`` if the model names one, else m for a map whose
    resolution was given (not 1), cells otherwise."""
    unit = getattr(grid, "unit", None)
    if isinstance(unit, str) and unit:
        return unit
    return "m" if float(getattr(grid, "resolution", 1.0)) != 1.0 else "cells"


def cell_note(grid: Any) -> str:
    """``"1 cell = 0.05 m"`` for a map in metres, ``"cells"`` otherwise."""
    return f"1 cell = {grid.resolution:g} m" if length_unit(grid) == "m" else "cells"


def stripes(img: np.ndarray, mask: np.ndarray, scale: int) -> None:
    """Paint the cut-off cells of ``mask`` (cell grid) grey with diagonal stripes, in place (pixels)."""
    if not mask.any():
        return
    big = mask.repeat(scale, axis=0).repeat(scale, axis=1)
    h, w = big.shape
    yy, xx = np.mgrid[:h, :w]
    stripe = ((xx + yy) % 6) < 2
    sub = img[:h, :w]
    sub[big & stripe] = CUT_STRIPE
    sub[big & ~stripe] = CUT_RGB


def colourbar_image(cmap: str, vmax: float, label: str, height: int, width: int = 96) -> np.ndarray:
    """An RGB image (height, width, 3) of a vertical colour bar from 0 to ``vmax`` labelled ``label``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dpi = 100
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    cax = fig.add_axes((0.08, 0.04, 0.18, 0.92))
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, vmax))
    cb = fig.colorbar(sm, cax=cax)
    cb.set_label(label, fontsize=8)
    cb.ax.tick_params(labelsize=7)
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return img


def draw_markers(img: np.ndarray, start: Any, goals: Sequence[Any], scale: int, top: int, left: int) -> None:
    """Destinations as orange circles, the start as a red square (in place; ``top``/``left``: panel offset)."""
    from PIL import Image, ImageDraw

    pil = Image.fromarray(img)
    d = ImageDraw.Draw(pil)
    r = max(6.0, 0.6 * scale)
    for g in goals or ():
        y, x = top + (g[0] + 0.5) * scale, left + (g[1] + 0.5) * scale
        d.ellipse((x - r, y - r, x + r, y + r), fill=GOAL_RGB, outline=(0, 0, 0), width=1)
    if start is not None:
        y, x = top + (start[0] + 0.5) * scale, left + (start[1] + 0.5) * scale
        d.rectangle((x - r, y - r, x + r, y + r), fill=START_RGB, outline=(255, 255, 255), width=2)
    img[:] = np.asarray(pil)


def _legend_items(img: np.ndarray, items: Sequence[tuple[str, Any, str]], y: int, x0: int) -> None:
    """Legend entries ``(kind, rgb, label)``; kind: ``"box"``, ``"stripes"``, ``"circle"``, ``"square"``, ``"text"``."""
    from PIL import Image, ImageDraw

    pil = Image.fromarray(img)
    d = ImageDraw.Draw(pil)
    f = font(12)
    x = x0
    for kind, rgb, label in items:
        box = (x, y + 4, x + 14, y + 18)
        if kind == "text":
            d.text((x, y + 4), label, fill=TEXT, font=f)
            x += 12 + int(d.textlength(label, font=f))
            continue
        if kind == "circle":
            d.ellipse(box, fill=tuple(int(v) for v in rgb), outline=(0, 0, 0))
        elif kind == "square":
            d.rectangle(box, fill=tuple(int(v) for v in rgb), outline=(0, 0, 0))
        else:
            d.rectangle(box, fill=tuple(int(v) for v in rgb), outline=(0, 0, 0))
            if kind == "stripes":
                for k in range(-14, 15, 5):
                    d.line((x + max(k, 0), y + 4 + max(-k, 0), x + min(14, 14 + k), y + 18 - max(k, 0)),
                           fill=tuple(int(v) for v in CUT_STRIPE), width=1)
        d.text((x + 18, y + 4), label, fill=TEXT, font=f)
        x += 26 + int(d.textlength(label, font=f))
    img[:] = np.asarray(pil)


def _legend_width(items: Sequence[tuple[str, Any, str]]) -> int:
    from PIL import Image, ImageDraw

    d = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    f = font(12)
    return sum((12 if kind == "text" else 26) + int(d.textlength(label, font=f)) for kind, _, label in items)


def frame_size(panel_shape: tuple[int, int], cbar_width: int = 96, block: int = 16) -> tuple[int, int]:
    """Upper bound of a :class:`Canvas` frame's (height, width) in pixels, known before anything is drawn.

    Used to check a video's memory before its frames exist (the legend's width is bounded by 320 px plus
    a long label; a wider legend only occurs on tiny maps, where memory is no concern).
    """
    ph, pw = panel_shape
    h = HEADER_H + max(ph, MIN_PANEL_H) + LEGEND_H
    w = max(8 + pw + cbar_width + 16, 320)
    return -(-h // block) * block, -(-w // block) * block


class Canvas:
    """The fixed layout of a video: header (time stamp), map panel, colour bar or nothing, legend strip.

    Sides are padded to a multiple of ``block`` pixels (what H.264 encoders want).
    """

    def __init__(self, panel_shape: tuple[int, int], cbar: np.ndarray | None, legend: Sequence[tuple[str, Any, str]],
                 block: int = 16) -> None:
        ph, pw = panel_shape
        self.panel_h = max(ph, MIN_PANEL_H if cbar is not None else ph)
        self.top = HEADER_H + (self.panel_h - ph) // 2
        self.left = 8
        cw = 0 if cbar is None else cbar.shape[1] + 8
        h = HEADER_H + self.panel_h + LEGEND_H
        w = max(self.left + pw + cw + 8, 320, self.left + _legend_width(legend) + 8)
        h, w = -(-h // block) * block, -(-w // block) * block
        base = np.empty((h, w, 3), dtype=np.uint8)
        base[:] = BG
        if cbar is not None:
            y0 = HEADER_H + max(0, (self.panel_h - cbar.shape[0]) // 2)
            ch = min(cbar.shape[0], h - y0)
            base[y0 : y0 + ch, self.left + pw + 8 : self.left + pw + 8 + cbar.shape[1]] = cbar[:ch]
        if legend:
            _legend_items(base, legend, HEADER_H + self.panel_h + 2, self.left)
        self.base = base
        self.panel_shape = (ph, pw)

    def frame(self, panel: np.ndarray, stamp: str, start: Any = None, goals: Sequence[Any] = (),
              scale: int = 1) -> np.ndarray:
        """One frame: ``panel`` (RGB pixels of the map) pasted, markers drawn, ``stamp`` written in the header."""
        from PIL import Image, ImageDraw

        img = self.base.copy()
        ph, pw = self.panel_shape
        img[self.top : self.top + ph, self.left : self.left + pw] = panel[:ph, :pw]
        if start is not None or goals:
            draw_markers(img, start, goals, scale, self.top, self.left)
        pil = Image.fromarray(img)
        ImageDraw.Draw(pil).text((self.left, 7), stamp, fill=TEXT, font=font(15))
        return np.asarray(pil)


def write_video(frames: Iterable[np.ndarray], out: str | Path, fps: float) -> Path:
    """Write RGB frames as a GIF (every frame ``1000 / fps`` ms, looping) or an MP4 at ``fps`` (by suffix)."""
    from .._output import atomic_output

    out = Path(out)
    with atomic_output(out) as tmp:
        if out.suffix.lower() == ".gif":
            from PIL import Image

            ims = [Image.fromarray(f).convert("P", palette=Image.Palette.ADAPTIVE, colors=255) for f in frames]
            # GIF delays are whole centiseconds; browsers play a delay below 20 ms as 100 ms
            ms = max(20, 10 * int(round(100.0 / fps)))
            ims[0].save(tmp, format="GIF", save_all=True, append_images=ims[1:], duration=ms, loop=0)
        else:
            import imageio.v2 as imageio

            with imageio.get_writer(tmp, format="FFMPEG", fps=fps, codec="libx264", quality=7, macro_block_size=16,
                                    ffmpeg_log_level="error") as wr:
                for f in frames:
                    wr.append_data(f)
    return out
