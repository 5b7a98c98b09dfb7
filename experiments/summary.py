"""A campaign's summary: success rates with 95 % intervals, failed criteria and statuses, metric
percentiles, the counterexample table, success and margin against each parameter, the paired
comparison of the controllers; and its outputs (``summary.json``, ``junit.xml``, figures, the
worst runs as video).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from experiments.intervals import clopper_pearson, failure_upper_bound, paired_difference, wilson
from experiments.io import write_atomic, write_json
from experiments.spec import CampaignSpec
from planner.plugin_loader import short

MAIN_METRICS = ("max_lateral_error_m", "measured_max_lateral_error_m", "final_position_error_m",
                "final_yaw_rad", "min_clearance_swept_m", "duration_s")
COUNTEREXAMPLES = 10  # failures listed per controller
BINS = 5  # bins per parameter for success and margin against its value


def _pct(vals: list[float]) -> dict:
    a = np.array([v for v in vals if v is not None and math.isfinite(v)], dtype=float)
    if a.size == 0:
        return {"p50": None, "p95": None, "max": None}
    return {"p50": float(np.median(a)), "p95": float(np.percentile(a, 95)),
            "max": float(a.max())}


def _failed(r: dict) -> list[str]:
    return [c["name"] for c in r["criteria"] if c["required"] and not c["pass"]]


def _margin(r: dict) -> float:
    return r["margin"] if r["margin"] is not None else -math.inf


def _by_parameter(spec: CampaignSpec, recs: list[dict]) -> dict:
    """Per parameter: success rate and median margin in bins of its value (quantile bins; one
    bin per value for a parameter with few distinct values)."""
    out = {}
    for p in spec.params:
        vals = np.array([r["params"][p.name] for r in recs], dtype=float)
        ok = np.array([r["verdict"] == "pass" for r in recs])
        margin = np.array([_margin(r) for r in recs])
        distinct = np.unique(vals)
        if distinct.size <= BINS:
            groups = [(float(v), float(v), vals == v) for v in distinct]
        else:
            edges = np.quantile(vals, np.linspace(0, 1, BINS + 1))
            idx = np.clip(np.searchsorted(edges, vals, side="right") - 1, 0, BINS - 1)
            groups = [(float(edges[b]), float(edges[b + 1]), idx == b) for b in range(BINS)]
        rows = []
        for lo, hi, mask in groups:
            n = int(mask.sum())
            if n == 0:
                continue
            finite = margin[mask][np.isfinite(margin[mask])]
            rows.append({"low": lo, "high": hi, "runs": n, "passed": int(ok[mask].sum()),
                         "success_rate": float(ok[mask].mean()),
                         "margin_median": float(np.median(finite)) if finite.size else None})
        out[p.name] = rows
    return out


def _paired(records: list[dict], a: str, b: str) -> dict:
    """Controller ``a`` against ``b`` on the samples both ran: success difference and the
    difference of the max lateral errors."""
    pa = {r["index"]: r["verdict"] == "pass" for r in records if r["controller"] == a}
    pb = {r["index"]: r["verdict"] == "pass" for r in records if r["controller"] == b}
    both = sorted(set(pa) & set(pb))
    pd = paired_difference([pa[i] for i in both], [pb[i] for i in both])
    err = {r["index"]: r["metrics"].get("max_lateral_error_m") for r in records
           if r["controller"] == a}
    erb = {r["index"]: r["metrics"].get("max_lateral_error_m") for r in records
           if r["controller"] == b}
    dif = [err[i] - erb[i] for i in both if err.get(i) is not None and erb.get(i) is not None]
    return {"a": a, "b": b, **pd.to_dict(),
            "max_lateral_error_diff_m": _pct(dif) | {"mean": float(np.mean(dif)) if dif else None}}


def summarise(spec: CampaignSpec, records: list[dict], *, stopped: str | None = None) -> dict:
    """The summary of a campaign's records (``summary.json``)."""
    ctrls: dict[str, dict] = {}
    for c in spec.controllers:
        recs = sorted((r for r in records if r["controller"] == c), key=lambda r: r["index"])
        n = len(recs)
        k = sum(r["verdict"] == "pass" for r in recs)
        crit: dict[str, int] = {}
        status: dict[str, int] = {}
        for r in recs:
            status[r["status"]] = status.get(r["status"], 0) + 1
            for name in _failed(r):
                crit[name] = crit.get(name, 0) + 1
        fails = sorted((r for r in recs if r["verdict"] != "pass"),
                       key=lambda r: (_margin(r), r["index"]))
        d = {"runs": n, "passed": k, "success_rate": k / n if n else None,
             "ci95": list(wilson(k, n)), "ci95_method": "wilson",
             "ci95_exact": list(clopper_pearson(k, n)),
             "failed_criteria": crit, "statuses": status,
             "metrics": {m: _pct([r["metrics"].get(m) for r in recs]) for m in MAIN_METRICS},
             "counterexamples": [
                 {"index": r["index"], "seed": r["seed"], "params": r["params"],
                  "status": r["status"], "margin": r["margin"], "failed": _failed(r),
                  "reason": r["reason"]} for r in fails[:COUNTEREXAMPLES]],
             "by_parameter": _by_parameter(spec, recs)}
        if n and k == n:
            d["failure_rate_upper95"] = failure_upper_bound(n)
        ctrls[c] = d
    out = {"name": spec.name, "n": spec.runs, "done": len(records), "seed": spec.seed,
           "scenario": spec.scenario, "sim": spec.sim,
           "errors": spec.errors if isinstance(spec.errors, str) else
           spec.errors.get("name", "inline"),
           "sampler": spec.sampler, "stopped": stopped, "controllers": ctrls}
    pairs = [(a, b) for i, a in enumerate(spec.controllers) for b in spec.controllers[i + 1:]]
    if pairs:
        out["paired"] = _paired(records, *pairs[0])  # the first two: the campaign's question
    if len(pairs) > 1:
        out["paired_all"] = [_paired(records, a, b) for a, b in pairs]
    return out


# --------------------------------------------------------------------------- outputs

def junit_xml(spec: CampaignSpec, records: list[dict]) -> str:
    """One testsuite per controller, one testcase per run; a failed run's failure text lists
    each failed criterion with its actual value against its limit."""
    import xml.etree.ElementTree as ET

    root = ET.Element("testsuites", name=f"parksuite campaign {spec.name}")
    for c in spec.controllers:
        recs = sorted((r for r in records if r["controller"] == c), key=lambda r: r["index"])
        suite = ET.SubElement(root, "testsuite", name=f"{spec.name}.{c}", tests=str(len(recs)),
                              failures=str(sum(r["verdict"] != "pass" for r in recs)),
                              time=f"{sum(r['wall_s'] for r in recs):.3f}")
        for r in recs:
            case = ET.SubElement(suite, "testcase", classname=f"{spec.name}.{c}",
                                 name=f"run {r['index']} seed {r['seed']}",
                                 time=f"{r['wall_s']:.3f}")
            if r["verdict"] == "pass":
                continue
            lines = [f"status {r['status']}" + (f": {r['reason']}" if r["reason"] else "")]
            for cr in r["criteria"]:
                if cr["required"] and not cr["pass"]:
                    lim = cr["limit"]
                    lim_s = f"[{lim[0]:.4g}, {lim[1]:.4g}]" if isinstance(lim, list) \
                        else f"{lim:.4g}"
                    lines.append(f"{cr['name']}: {cr['actual']:.4g} against {lim_s} "
                                 f"{cr['unit']}")
            params = ", ".join(f"{k} = {v:.4g}" for k, v in r["params"].items())
            if params:
                lines.append(f"params: {params}")
            fail = ET.SubElement(case, "failure", message="; ".join(lines[1:3]) or lines[0],
                                 type=r["status"])
            fail.text = "\n".join(lines)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def write_outputs(spec: CampaignSpec, records: list[dict], summary: dict, out: Path, *,
                  videos: int = 0) -> None:
    """``summary.json``, ``junit.xml``, the figures and the worst ``videos`` runs as MP4."""
    from experiments import plots

    write_json(out / "summary.json", summary)
    write_atomic(out / "junit.xml", junit_xml(spec, records))
    fig = out / "figures"
    by_ctrl = {c: [r for r in records if r["controller"] == c] for c in spec.controllers}
    for metric in ("max_lateral_error_m", "final_position_error_m"):
        samples = {c: [r["metrics"][metric] for r in rs if r["metrics"].get(metric) is not None]
                   for c, rs in by_ctrl.items()}
        if any(samples.values()):
            plots.plot_histograms(samples, None, metric, f"{spec.name}: {metric}",
                                  fig / f"hist_{metric}.png")
    if spec.params:
        plots.plot_by_parameter({c: d["by_parameter"] for c, d in summary["controllers"].items()},
                                fig / "by_parameter.png")
    if videos:
        from experiments.campaign import replay

        worst = sorted(records, key=lambda r: (r["margin"] if r["margin"] is not None
                                               else -math.inf, r["index"]))[:videos]
        for r in worst:
            replay(out, r["index"], r["controller"],
                   video=str(out / "videos" / f"run{r['index']:05d}_{r['controller']}.mp4"))


def summary_text(summary: dict) -> str:
    """The summary as a few human lines."""
    lines = [f"campaign {summary['name']}: {summary['done']} runs of {summary['n']} samples x "
             f"{len(summary['controllers'])} controller(s), {summary['sim']}, errors "
             f"{summary['errors']}" + (f" (stopped: {summary['stopped']})"
                                       if summary["stopped"] else "")]
    for c, d in summary["controllers"].items():
        c = short(c)
        if not d["runs"]:
            lines.append(f"  {c}: no runs")
            continue
        lo, hi = d["ci95"]
        line = (f"  {c}: {d['passed']}/{d['runs']} pass, success {100 * d['success_rate']:.1f} % "
                f"(95 % CI {100 * lo:.1f}-{100 * hi:.1f} %)")
        if "failure_rate_upper95" in d:
            line += f"; failure rate < {100 * d['failure_rate_upper95']:.2f} % (95 %)"
        lines.append(line)
        if d["failed_criteria"]:
            lines.append("    failed: " + ", ".join(f"{k} {v}" for k, v in
                                                    d["failed_criteria"].items()))
        m = d["metrics"]["max_lateral_error_m"]
        if m["p50"] is not None:
            lines.append(f"    max lateral error p50 {m['p50']:.4f} m, p95 {m['p95']:.4f} m, "
                         f"max {m['max']:.4f} m")
        for ce in d["counterexamples"][:3]:
            params = ", ".join(f"{k} {v:.4g}" for k, v in ce["params"].items())
            lines.append(f"    worst: run {ce['index']} ({ce['status']}, "
                         f"{', '.join(ce['failed']) or '-'}) {params}")
    for p in summary.get("paired_all") or ([summary["paired"]] if "paired" in summary else []):
        a, b = short(p["a"]), short(p["b"])
        lines.append(f"  paired {a} - {b}: {100 * p['difference']:+.1f} points "
                     f"(95 % CI {100 * p['ci95'][0]:+.1f} to {100 * p['ci95'][1]:+.1f}); "
                     f"only {a} passed {p['only_a']}, only {b} {p['only_b']}, "
                     f"McNemar p = {p['mcnemar_p']:.3g}")
    return "\n".join(lines) + "\n"
