"""Previews of a mission file: a PNG picture (:mod:`.png`) and an HTML map (:mod:`.html`).

Before a drone takes off over a city the surveyor wants to see the plan over the buildings; both
renderers draw the same layers (:mod:`.layers`), read back from the mission file itself.
"""

from __future__ import annotations

import os
from pathlib import Path

from mavplan.errors import InputError

PREVIEW_SUFFIXES = (".png", ".html")


def preview_kind(path: str | os.PathLike[str]) -> str:
    """The preview format ``path`` names (".png" or ".html"), or a one-line InputError."""
    suffix = Path(path).suffix.lower()
    if suffix == ".htm":
        suffix = ".html"
    if suffix not in PREVIEW_SUFFIXES:
        shown = f"'{suffix}'" if suffix else "(none)"
        raise InputError(
            f"cannot write preview '{path}': unknown type {shown}; use PREVIEW.png (picture) or "
            "MAP.html (interactive map)"
        )
    parent = Path(path).resolve().parent
    if not parent.is_dir():
        raise InputError(f"cannot write '{path}': directory {parent} does not exist")
    return suffix


def write_preview(path: str | os.PathLike[str], layers) -> None:
    """Render ``layers`` (:class:`.layers.PreviewLayers`) as the format ``path``'s suffix names."""
    if preview_kind(path) == ".png":
        from mavplan.preview.png import write_png

        write_png(path, layers)
    else:
        from mavplan.preview.html import write_html

        write_html(path, layers)


__all__ = ["PREVIEW_SUFFIXES", "preview_kind", "write_preview"]
