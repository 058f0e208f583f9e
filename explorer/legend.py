"""Legend images for the 3D view: the contact-force colour scale with ticks and units, and a scale bar.

They are drawn as images in the scene (unlit, so they show the exact colours the parts use, and
they are recorded into the HTML replay, which has no side panel).
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .track_marks import FULL_TINT_FACTOR, VOID_COLOR, factor_color
from .vehicle_geometry import FORCE_RATIO_STOPS, PULL_COLOR, force_ratio_colors

_BACKGROUND = (255, 255, 255, 235)
_INK = (20, 20, 20, 255)


def _font(size: int):
    """DejaVu Sans where installed (it has ×, ≥ and —), else Pillow's own font."""
    try:
        return ImageFont.truetype("DejaVuSans.ttf", size)
    except OSError:
        return ImageFont.load_default(size=size)


def force_legend_image(width_px: int = 720, height_px: int = 150) -> np.ndarray:
    """RGBA image: 'wheel and arrow colour = P / P_static' over a bar from pulling (red) to ≥ 2× static."""
    image = Image.new("RGBA", (width_px, height_px), _BACKGROUND)
    draw = ImageDraw.Draw(image)
    margin, bar_top, bar_h = 24, 52, 36
    draw.text((margin, 10), "Wheel & arrow colour: contact force P / static P", fill=_INK, font=_font(26))
    pull_w = 70
    draw.rectangle([margin, bar_top, margin + pull_w, bar_top + bar_h], fill=PULL_COLOR)
    x0, x1 = margin + pull_w + 8, width_px - margin
    ratios = np.linspace(0.0, FORCE_RATIO_STOPS[-1], x1 - x0)
    colors = force_ratio_colors(ratios, np.ones_like(ratios), step=1e-6)
    for i, c in enumerate(colors):
        draw.line([x0 + i, bar_top, x0 + i, bar_top + bar_h], fill=tuple(int(v) for v in c))
    tick_font = _font(22)
    draw.text((margin + 10, bar_top + 5), "pull", fill=(255, 255, 255, 255), font=_font(22))
    ticks = [(margin + pull_w / 2, "< 0")]
    top = FORCE_RATIO_STOPS[-1]
    ticks += [(x0 + (x1 - x0) * r / top, label) for r, label in ((0, "0"), (0.5, "0.5"), (1, "1 static"), (1.5, "1.5"))]
    ticks += [(x1, f"≥ {top:g} impact")]
    for x, label in ticks:
        draw.line([x, bar_top + bar_h, x, bar_top + bar_h + 8], fill=_INK, width=2)
        w = draw.textlength(label, font=tick_font)
        draw.text((min(max(x - w / 2, 2), width_px - w - 2), bar_top + bar_h + 10), label, fill=_INK, font=tick_font)
    return np.asarray(image)


def track_legend_image(width_px: int = 720, height_px: int = 190) -> np.ndarray:
    """RGBA image: the ballast tint (subgrade stiffness × in a zone, log scale) and the hanging sleeper's void."""
    image = Image.new("RGBA", (width_px, height_px), _BACKGROUND)
    draw = ImageDraw.Draw(image)
    margin, bar_top, bar_h = 24, 52, 30
    draw.text((margin, 10), "Track bed tint: subgrade stiffness × in a zone", fill=_INK, font=_font(26))
    x0, x1 = margin, width_px - margin
    top = np.log(FULL_TINT_FACTOR)
    for i in range(x1 - x0):
        factor = float(np.exp(-top + 2 * top * (i + 0.5) / (x1 - x0)))
        draw.line([x0 + i, bar_top, x0 + i, bar_top + bar_h], fill=factor_color(factor))
    tick_font = _font(22)
    f = FULL_TINT_FACTOR
    ticks = ((1 / f, f"≤ {1 / f:g} softer"), (1 / 2, "0.5"), (1.0, "1 package"), (2.0, "2"), (f, f"≥ {f:g} stiffer"))
    for factor, label in ticks:
        x = x0 + (x1 - x0) * (np.log(factor) + top) / (2 * top)
        draw.line([x, bar_top + bar_h, x, bar_top + bar_h + 8], fill=_INK, width=2)
        w = draw.textlength(label, font=tick_font)
        draw.text((min(max(x - w / 2, 2), width_px - w - 2), bar_top + bar_h + 10), label, fill=_INK, font=tick_font)
    row = bar_top + bar_h + 48
    draw.rectangle([margin, row, margin + 70, row + 30], fill=VOID_COLOR)
    draw.text((margin + 84, row + 2), "void under a hanging sleeper (× exaggeration)", fill=_INK, font=tick_font)
    return np.asarray(image)


def caption_image(lines: list[str], width_px: int = 900, line_px: int = 34) -> np.ndarray:
    """RGBA image of a few caption lines (the first bold-ish and larger), for the replay and screenshots."""
    height = 16 + line_px * len(lines) + 8
    image = Image.new("RGBA", (width_px, height), _BACKGROUND)
    draw = ImageDraw.Draw(image)
    for k, line in enumerate(lines):
        draw.text((16, 10 + k * line_px), line, fill=_INK, font=_font(28 if k == 0 else 24))
    return np.asarray(image)


def scale_bar_image(exaggeration: float, real_mm: float = 1.0, px_per_m: float = 200.0) -> tuple[np.ndarray, float]:
    """A vertical scale bar: 'real_mm' of real displacement drawn at the exaggeration, and its drawn height [m]."""
    drawn_m = exaggeration * real_mm / 1000.0
    height_px = max(int(drawn_m * px_per_m), 12)
    width_px = 260
    image = Image.new("RGBA", (width_px, height_px + 8), (255, 255, 255, 0))
    draw = ImageDraw.Draw(image)
    draw.rectangle([4, 4, 18, height_px + 4], fill=(20, 20, 20, 255))
    draw.text((26, max(height_px // 2 - 14, 0)), f"{real_mm:g} mm real", fill=_INK, font=_font(24))
    return np.asarray(image), drawn_m * (height_px + 8) / max(height_px, 1)
