"""Two rare-event estimates of one spec (``parksuite rare --out`` folders), compared as the ratio
of their failure probabilities.

The ratio p_new / p_base has the interval of the two estimates' own 95 % intervals combined on
the log scale: each interval gives s_i = ln(hi_i / lo_i) / (2 z), and the ratio's interval is
(p_new / p_base) exp(+-z sqrt(s_base^2 + s_new^2)), z the normal 97.5 % quantile (the
intervals taken as lognormal and the estimates independent: they are, each from its own
runs). It is worse where the interval's lower end is above 1. An estimate flagged unreliable,
or one that saw no failure (an upper bound only), is said beside the ratio: the decision then
rests on an interval that may not hold, and the output says so instead of deciding.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from parksuite.experiments.compare.campaigns import CompareError, check_same_inputs
from parksuite.experiments.rare.estimate import Z95

ESTIMATE_FILE, SETTINGS_FILE = "estimate.json", "rare.json"


def is_rare_folder(folder: str | Path) -> bool:
    folder = Path(folder)
    return (folder / ESTIMATE_FILE).is_file() and (folder / SETTINGS_FILE).is_file()


def _load(folder: Path, which: str) -> tuple[dict, dict]:
    try:
        est = json.loads((folder / ESTIMATE_FILE).read_text(encoding="utf-8"))
        spec = json.loads((folder / "spec.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise CompareError(f"{which}: {folder} cannot be read as a rare-event folder "
                           f"({exc})") from None
    if est.get("method") == "falsify":
        raise CompareError(f"{which}: {folder} holds a falsification, not an estimate; "
                           "compare two estimates (rare --method auto, mc, subset or ce)")
    return est, spec


def _log_sd(est: dict) -> float | None:
    lo, hi = est["ci95"]
    if not (est["p"] > 0 and lo > 0 and hi > lo):
        return None
    return math.log(hi / lo) / (2 * Z95)


def compare_rare(base_dir, new_dir) -> dict:
    """The ratio of the two folders' failure probabilities, its interval and the verdict."""
    base, new = Path(base_dir), Path(new_dir)
    eb, sb = _load(base, "base")
    en, sn = _load(new, "new")
    check_same_inputs(sb, sn)
    out = {"kind": "rare", "base": {"folder": str(base), "controller": eb.get("controller"),
                                    "p": eb["p"], "ci95": eb["ci95"], "method": eb["method"],
                                    "reliable": eb.get("reliable", True)},
           "new": {"folder": str(new), "controller": en.get("controller"), "p": en["p"],
                   "ci95": en["ci95"], "method": en["method"],
                   "reliable": en.get("reliable", True)}}
    s1, s2 = _log_sd(eb), _log_sd(en)
    caveats = [f"{w} is flagged unreliable" for w, e in (("base", eb), ("new", en))
               if not e.get("reliable", True)]
    if s1 is None or s2 is None:
        out.update(ratio=None, ratio_ci95=None, regression=None,
                   caveats=caveats + ["an estimate saw no failure (an upper bound only): no "
                                      "ratio; compare the bounds, or estimate with a larger "
                                      "budget"])
        return out
    ratio = en["p"] / eb["p"]
    half = Z95 * math.hypot(s1, s2)
    lo, hi = ratio * math.exp(-half), ratio * math.exp(half)
    out.update(ratio=ratio, ratio_ci95=[lo, hi], caveats=caveats,
               regression=None if caveats else lo > 1.0)
    return out


def text(r: dict) -> str:
    b, n = r["base"], r["new"]
    lines = [f"compare (rare): base {b['controller']} p = {b['p']:.3g} [{b['ci95'][0]:.3g}, "
             f"{b['ci95'][1]:.3g}] ({b['method']}), new {n['controller']} p = {n['p']:.3g} "
             f"[{n['ci95'][0]:.3g}, {n['ci95'][1]:.3g}] ({n['method']})"]
    if r["ratio"] is not None:
        lo, hi = r["ratio_ci95"]
        lines.append(f"ratio new / base {r['ratio']:.3g}, 95 % [{lo:.3g}, {hi:.3g}]")
    lines += [f"caveat: {c}" for c in r["caveats"]]
    lines.append({True: "REGRESSION: the new failure probability is higher (the ratio's "
                        "interval lies above 1)",
                  False: "no regression at 95 %",
                  None: "no decision: see the caveats"}[r["regression"]])
    return "\n".join(lines) + "\n"
