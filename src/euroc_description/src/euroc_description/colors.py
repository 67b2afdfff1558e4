"""The six object colours of the challenge and hex colour parsing."""

from __future__ import annotations

import math

NAMED_COLORS: dict[str, str] = {
    "red": "ff0000",
    "green": "00ff00",
    "blue": "0000ff",
    "cyan": "00ffff",
    "magenta": "ff00ff",
    "yellow": "ffff00",
}
COLOR_NAMES: tuple[str, ...] = tuple(NAMED_COLORS)


def normalize_hex(value) -> str:
    """Return ``value`` ("ff0000", "#FF0000", "0xff0000") as six lower-case hex digits.

    Raises ValueError for anything else (numbers included: YAML turns an unquoted
    ``000000`` into an int, so colours must be quoted when they hold digits only).
    """
    if not isinstance(value, str):
        raise ValueError(
            f"colour must be a hex string like 'ff0000', got {type(value).__name__} "
            f"{value!r} (quote colours that consist of digits only)"
        )
    text = value.strip().lower()
    if text.startswith("#"):
        text = text[1:]
    elif text.startswith("0x"):
        text = text[2:]
    if len(text) != 6 or any(c not in "0123456789abcdef" for c in text):
        raise ValueError(f"colour must be six hex digits like 'ff0000', got {value!r}")
    return text


def hex_to_rgb(value) -> tuple[float, float, float]:
    """Hex colour → (r, g, b) floats in [0, 1]."""
    text = normalize_hex(value)
    return tuple(int(text[i : i + 2], 16) / 255.0 for i in (0, 2, 4))


def rgb_to_hex(rgb) -> str:
    """(r, g, b) floats in [0, 1] → six hex digits."""
    if len(rgb) != 3:
        raise ValueError(f"rgb needs 3 components, got {len(rgb)}")
    out = []
    for c in rgb:
        c = float(c)
        if not 0.0 <= c <= 1.0:
            raise ValueError(f"rgb components must be in [0, 1], got {c}")
        out.append(f"{round(c * 255):02x}")
    return "".join(out)


def nearest_color_name(rgb_or_hex) -> str:
    """Name of the named colour nearest (Euclidean, in RGB) to an rgb triple or hex."""
    rgb = hex_to_rgb(rgb_or_hex) if isinstance(rgb_or_hex, str) else tuple(rgb_or_hex)
    if len(rgb) != 3:
        raise ValueError(f"rgb needs 3 components, got {len(rgb)}")
    return min(
        COLOR_NAMES,
        key=lambda name: math.dist(rgb, hex_to_rgb(NAMED_COLORS[name])),
    )


def color_name_of(value) -> str | None:
    """The name of a hex colour if it is exactly one of the six, else None."""
    text = normalize_hex(value)
    for name, hx in NAMED_COLORS.items():
        if hx == text:
            return name
    return None
