"""Two ``validate`` outputs compared claim by claim: every claim of the report's summary
(:func:`parksuite.experiments.report.claims.claims`) whose status changed, and every claim
whose own figure moved by more than the summary's tolerance (``MATCH_REL``, 5 %, the rule by
which a figure matches the paper's). A regression is a claim that went from ``matches`` to
``differs`` or from ``pass`` to ``fail``."""

from __future__ import annotations

import json
import re
from pathlib import Path

from parksuite.experiments.compare.campaigns import CompareError
from parksuite.experiments.report.claims import MATCH_REL, claims

RESULTS_FILE = "results.json"
WORSE = {("matches", "differs"), ("pass", "fail")}
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def results_path(path: str | Path) -> Path | None:
    """The ``results.json`` that ``path`` is or holds, else None."""
    path = Path(path)
    if path.is_file() and path.name.endswith(".json") and not (path.parent / "runs.jsonl"
                                                               ).exists():
        return path
    if path.is_dir() and (path / RESULTS_FILE).is_file():
        return path / RESULTS_FILE
    return None


def _claims(path: Path, which: str) -> dict[str, tuple[str, str]]:
    try:
        results = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise CompareError(f"{which}: {path} cannot be read ({exc})") from None
    if not isinstance(results, dict) or "stages" not in results:
        raise CompareError(f"{which}: {path} is not a validate results.json (no stages)")
    return {name: (ours, status) for name, _, ours, status, _ in claims(results)}


def _first_number(text: str) -> float | None:
    m = NUMBER.search(text)
    return float(m.group()) if m else None


def compare_validate(base_path, new_path) -> dict:
    base, new = _claims(Path(base_path), "base"), _claims(Path(new_path), "new")
    changed, moved = [], []
    for name in sorted(set(base) & set(new)):
        (bo, bs), (no, ns) = base[name], new[name]
        if bs != ns:
            changed.append({"claim": name, "base": bs, "new": ns, "worse": (bs, ns) in WORSE})
        x, y = _first_number(bo), _first_number(no)
        if x is not None and y is not None and abs(y - x) > MATCH_REL * max(abs(x), 1e-12):
            moved.append({"claim": name, "base": bo, "new": no})
    return {"kind": "validate", "base": str(base_path), "new": str(new_path),
            "claims": len(set(base) & set(new)), "only_base": sorted(set(base) - set(new)),
            "only_new": sorted(set(new) - set(base)), "changed": changed, "moved": moved,
            "tolerance_rel": MATCH_REL, "regression": any(c["worse"] for c in changed)}


def text(r: dict) -> str:
    lines = [f"compare (validate): {r['claims']} claims in both"]
    lines += [f"  {'WORSE' if c['worse'] else 'changed'}: {c['claim']}: {c['base']} -> "
              f"{c['new']}" for c in r["changed"]]
    lines += [f"  moved over {100 * r['tolerance_rel']:.0f} %: {m['claim']}: {m['base']} -> "
              f"{m['new']}" for m in r["moved"]]
    lines += [f"  only in base: {n}" for n in r["only_base"]]
    lines += [f"  only in new: {n}" for n in r["only_new"]]
    lines.append("REGRESSION: a claim got worse" if r["regression"] else
                 "no claim got worse")
    return "\n".join(lines) + "\n"
