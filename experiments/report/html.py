"""``report.html``: the validation report as one page that opens from the file system (no server,
no network): the summary of claims and verdicts first, then every section of ``report.md`` with
its figures shown and its videos playable (WebM beside each MP4, which stays for download).

The body is ``report.md`` converted by the ``markdown`` package (tables extension); the CSS is
inline. Figures are ``figures/*.png`` beside the page; videos are ``*.webm`` (VP8) made from the
MP4s with the ffmpeg that ``imageio-ffmpeg`` ships.
"""

from __future__ import annotations

import html
import re

import markdown

from parksuite.experiments.report.claims import MATCH_REL, claims

CSS = """
body { font: 15px/1.5 system-ui, sans-serif; margin: 0 auto; max-width: 1100px; padding: 1em 2em;
       color: #1d1d1f; }
h1 { border-bottom: 3px solid #2b6cb0; padding-bottom: .3em; }
h2 { border-bottom: 1px solid #ccd; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: 13px; }
th, td { border: 1px solid #ccd; padding: .25em .6em; vertical-align: top; }
th { background: #eef2f8; }
img { max-width: 100%; border: 1px solid #dde; margin: .5em 0; }
video { max-width: 100%; display: block; margin: .5em 0; background: #000; }
code { background: #f2f2f5; padding: 0 .25em; border-radius: 3px; }
.matches, .pass { color: #1a7f37; font-weight: 600; }
.differs { color: #9a6700; font-weight: 600; }
.fail { color: #cf222e; font-weight: 600; }
.rate { color: #1d1d1f; font-weight: 600; }
.summary { background: #f7f9fc; border: 1px solid #ccd; padding: .5em 1.2em; }
"""


def _summary(results: dict) -> str:
    rows = "".join(
        f"<tr><td>{html.escape(c)}</td><td>{html.escape(p)}</td><td>{html.escape(o)}</td>"
        f"<td class=\"{v}\">{v}</td><td>{html.escape(n)}</td></tr>"
        for c, p, o, v, n in claims(results))
    wall = results.get("wall_s")
    return (f"<div class=\"summary\"><h2 id=\"summary\">Summary</h2>"
            f"<p>Total time: {wall if wall is not None else '(running)'} s. A paper figure "
            f"<span class=\"matches\">matches</span> within {MATCH_REL:.0%}, else it "
            f"<span class=\"differs\">differs</span> and the reason is in the note and its "
            f"section; <span class=\"pass\">pass</span> / <span class=\"fail\">fail</span> are "
            f"the parking standards' criteria; a <span class=\"rate\">rate</span> is a Monte "
            f"Carlo success rate with its interval.</p><table><tr><th>claim</th><th>paper</th>"
            f"<th>parksuite</th><th>verdict</th><th>note</th></tr>{rows}</table></div>")


_VIDEO = re.compile(r"\[`([\w.-]+)\.mp4`\]\(\1\.mp4\)|`([\w.-]+)\.mp4`")


def _video_tag(stem: str) -> str:
    return (f"<video controls preload=\"metadata\" width=\"640\">"
            f"<source src=\"{stem}.webm\" type=\"video/webm\">"
            f"<source src=\"{stem}.mp4\" type=\"video/mp4\"></video>"
            f"<a href=\"{stem}.mp4\">{stem}.mp4</a>")


def render_html(results: dict, report_md: str) -> str:
    """The page for ``results`` and its ``report.md`` text."""
    body_md = _VIDEO.sub(lambda m: "\n\n" + _video_tag(m.group(1) or m.group(2)) + "\n\n",
                         report_md)
    body = markdown.markdown(body_md, extensions=["tables"], output_format="html")
    head, sep, rest = body.partition("</h1>")  # the title first, then the summary
    if not sep:
        head, rest = "", body
    title = "parksuite validation report"
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{title}</title><style>{CSS}</style></head><body>\n"
            f"{head}{sep}\n{_summary(results)}\n{rest}\n</body></html>\n")
