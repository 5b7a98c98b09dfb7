"""Markdown helpers of the report: numbers formatted alike, tables, and figures and videos named
by path turned into images and links."""

from __future__ import annotations

import re


def fmt(v, digits: int = 4) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) < 1e-3 and v != 0 else f"{v:.{digits}f}"
    return str(v)


def table(header: list[str], rows: list[list]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    out += ["| " + " | ".join(fmt(c) if not isinstance(c, str) else c for c in r) + " |"
            for r in rows]
    return out + [""]


def range_text(d: dict) -> str:
    return f"{d['min']:.3f} ({d['binds_min']}) to {d['max']:.3f} m ({d['binds_max']})"


_FIG = re.compile(r"`(figures/([\w.-]+)\.(?:png|svg))`")
# a run of figures named in prose ("`a.png`, `b.png` and `c.png`."): the separators and the
# full stop go with the names, so the images stand alone
_FIG_RUN = re.compile(r"`figures/[\w.-]+\.(?:png|svg)`"
                      r"(?:(?:\s*,\s*(?:and\s+)?|\s+and\s+)`figures/[\w.-]+\.(?:png|svg)`)*\.?")


_MP4 = re.compile(r"(?<!\[)`([\w.-]+\.mp4)`")


def inline_media(text: str) -> str:
    """Figures named by path become Markdown images, videos links: the report reads with its
    figures on a code host (and ``report_html`` turns the links into players)."""
    text = _FIG_RUN.sub(lambda run: "".join(
        f"\n\n![{m.group(2)}]({m.group(1)})\n\n" for m in _FIG.finditer(run.group(0))), text)
    return _MP4.sub(lambda m: f"[`{m.group(1)}`]({m.group(1)})", text)
