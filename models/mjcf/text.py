"""Text of MJCF documents: attribute values escaped, numbers formatted alike."""

from __future__ import annotations

import html


def xml_text(value: str) -> str:
    """``value`` safe inside an MJCF attribute or comment: markup characters escaped and
    ``--`` (which would end a comment) broken up."""
    return html.escape(value, quote=True).replace("--", "-&#45;")


def numbers(*vals: float) -> str:
    """Numbers for an MJCF attribute, space-separated, 6 significant digits."""
    return " ".join(f"{v:.6g}" for v in vals)
