"""HTML pieces shared by the comparison report and the trial report."""

from __future__ import annotations

import base64
import html
from pathlib import Path

#: Media type of each image suffix a page embeds.
_MEDIA_TYPES = {".png": "image/png", ".gif": "image/gif"}


def embed_png(path: Path, alt: str, *, style: str | None = None) -> str:
    """An ``<img>`` element carrying the image at ``path`` as base64 data (a self-contained
    page): a PNG figure, or a GIF animation (``.gif``).

    Parameters
    ----------
    path : the PNG (or GIF) file.
    alt : the image's alternative text (escaped here).
    style : an inline CSS style for the element, or None for none.
    """
    media = _MEDIA_TYPES.get(Path(path).suffix.lower(), "image/png")
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    styled = f' style="{html.escape(style)}"' if style else ""
    return f'<img alt="{html.escape(alt)}" src="data:{media};base64,{data}"{styled}>'


__all__ = ["embed_png"]
