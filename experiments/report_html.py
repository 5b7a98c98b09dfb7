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
import subprocess
from pathlib import Path

import markdown

from experiments.report import PAPER
from planner.plugin_loader import short

MATCH_REL = 0.05  # a figure within 5 % of the paper's "matches" (the page states the rule)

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


def _rel(ours: float | None, paper: float) -> str:
    if ours is None:
        return "differs"
    return "matches" if abs(ours - paper) <= MATCH_REL * abs(paper) else "differs"


def claims(results: dict) -> list[tuple[str, str, str, str, str]]:
    """(claim, paper, ours, verdict, note) for the summary: each paper figure against ours
    (``matches`` within ``MATCH_REL``, else ``differs`` with the report's reason), and each
    pass/fail result of the standards' criteria."""
    out: list[tuple[str, str, str, str, str]] = []
    pl = results.get("planner", {}).get("plan")
    if pl:
        out.append(("SA blend weight w1 (Table 1)", f"{PAPER['w1']:.3f}", f"{pl['w1']:.3f}",
                    _rel(pl["w1"], PAPER["w1"]), "the vehicle table is inferred (SPEC.md)"))
    rng = results.get("planner", {}).get("start_range", {}).get("optimal_w1")
    if rng:
        lo, hi = PAPER["start_range"]
        ok = abs(rng["min"] - lo) <= 0.05 and abs(rng["max"] - hi) <= 0.05
        out.append(("feasible start x (Figs. 10-11), m", f"{lo:.2f}-{hi:.2f}",
                    f"{rng['min']:.3f}-{rng['max']:.3f}", "matches" if ok else "differs",
                    "within 0.05 m counts as matching; ends bound by curvature and the car ahead"))
    tr = results.get("tracking", {})
    for ctrl in ("mpc", "pp"):
        if ctrl in tr and "max_lateral_error_m" in tr[ctrl]:
            ours, paper = tr[ctrl]["max_lateral_error_m"], PAPER[ctrl]["max_lateral_error_m"]
            out.append((f"{ctrl.upper()} max lateral error, kinematic (Fig. 16a), m",
                        f"{paper:.4f}", f"{ours:.4f}", _rel(ours, paper),
                        "see the tracking section"))
    rc = results.get("real_car", {}).get("apollo_kit", {}).get("mpc")
    if rc and "measured_p50_m" in rc:
        out.append(("Apollo kit max tracking error, real car (sec. 5.2), m",
                    f"{PAPER['apollo_max_error_m']:.3f}",
                    f"measured p50 {rc['measured_p50_m']:.3f}, p95 {rc['measured_p95_m']:.3f}",
                    "matches" if rc["measured_p50_m"] <= PAPER["apollo_max_error_m"]
                    <= rc.get("measured_max_m", rc["measured_p95_m"]) else "differs",
                    "inside our measured distribution under apollo-kit-real counts as matching"))
    rows = results.get("verdicts", {}).get("rows", [])
    if rows:
        n_pass = sum(r["verdict"] == "pass" for r in rows)
        out.append(("built-in nominal runs against GB/T 41630-2022", "-",
                    f"{n_pass}/{len(rows)} pass", "pass" if n_pass == len(rows) else "fail",
                    "kerb gap shown, not required, for the paper's goal margins"))
    for name, camp in results.get("campaign", {}).items():
        for ctrl, d in camp.get("controllers", {}).items():
            lo, hi = d.get("ci95") or (float("nan"), float("nan"))
            label = short(ctrl) if ":" in ctrl else ctrl.upper()
            out.append((f"campaign {name}, {label} (MuJoCo, apollo-kit-real style)", "-",
                        f"{d['passed']}/{d['runs']} pass ({100 * d['success_rate']:.1f} %, "
                        f"95 % {d.get('ci95_method', 'interval')} {100 * lo:.1f}-"
                        f"{100 * hi:.1f} %)", "rate",
                        "a success rate under sampled errors, not a single verdict; the "
                        "failures are in the campaign section"))
    tt = results.get("third_tracker", {})
    for case in ("paper/mujoco", "apollo-kit/mujoco"):
        if case in tt:
            d = {k: tt[case][k] for k in ("mpc", "pp", "stanley")}
            out.append((f"Stanley plugin, {case} (max lateral error, m)", "-",
                        f"{d['stanley']['max_lateral_error_m']:.4f} (MPC "
                        f"{d['mpc']['max_lateral_error_m']:.4f}, PP "
                        f"{d['pp']['max_lateral_error_m']:.4f})", d["stanley"]["verdict"],
                        "a tracker loaded through the plugin interface, untuned"))
    st = results.get("stops")
    if st:
        for ctrl in ("mpc", "pp"):
            if ctrl in st:
                d = st[ctrl]
                out.append((f"parking from {d['stops']} stops, {ctrl.upper()} (MuJoCo)", "-",
                            f"{d['passed']}/{d['stops']} pass", "pass" if d["passed"]
                            == d["stops"] else "fail", "the paper parks from one window only"))
    mx = results.get("matrix")
    if mx:
        for key, d in mx["smallest_passing_d_m"].items():
            tested = ("3.0 m slot only (L + 1.57 m)" if key.startswith("apollo-kit")
                      else "7.0 m slot only (L + 2.7 m)")
            out.append((f"smallest slot L + d that parks: {key}", tested,
                        "none" if d is None else f"d = {d:.3f} m",
                        "pass" if d is not None else "fail",
                        "ISO 16787 depth, with the scenario's kerb (matrix section)"))
        for c in mx.get("iso_without_kerb", []):
            gears = c.get("gear_changes")
            out.append((f"ISO 16787 slot without a kerb: {c['vehicle']}, {c['planner']}", "-",
                        c["verdict"], c["verdict"],
                        f"{gears:.0f} gear changes" if gears is not None else "no path"))
    return out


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


def webm_copies(out: Path) -> list[Path]:
    """A WebM (VP8) beside every MP4 in ``out`` that has none or an older one."""
    import imageio_ffmpeg

    made = []
    for mp4 in sorted(out.glob("*.mp4")):
        webm = mp4.with_suffix(".webm")
        if webm.is_file() and webm.stat().st_mtime >= mp4.stat().st_mtime:
            continue
        tmp = webm.with_name(f".{webm.stem}.partial.webm")
        subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-i",
                        str(mp4), "-c:v", "libvpx", "-b:v", "1M", "-deadline", "realtime",
                        "-cpu-used", "8", "-an", str(tmp)], check=True)
        tmp.replace(webm)
        made.append(webm)
    return made
