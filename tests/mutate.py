"""``make mutate``: mutation testing of the numerical core, scored per module.

Runs ``mutmut run`` (configured under ``[tool.mutmut]`` in ``pyproject.toml``: the modules it
mutates and the fast test subset), then reads mutmut's results from ``mutants/**/*.meta`` and
prints, per module, the mutants made, those killed (a failing test or a timeout), those that
survived, those no test of the subset reaches, and those argued equivalent in
``tests/mutation_equivalent.toml`` (each with its reason; they are not re-reported). The score
is killed / (made - equivalent). Survivors not argued equivalent are listed by name; ``mutmut
show NAME`` prints a survivor's diff. The table also goes to ``mutants/scores.json``.

Usage: ``python tests/mutate.py [--no-run] [--max-children N]``. ``--no-run`` scores the
results already in ``mutants/`` (mutmut resumes where it stopped, so a rerun only tests what
changed).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tomllib
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EQUIVALENT_FILE = ROOT / "tests" / "mutation_equivalent.toml"
KILLED = {"killed", "timeout", "segfault", "caught by type check"}


def load_equivalent(path: Path = EQUIVALENT_FILE) -> dict[str, str]:
    """{mutant name: reason} from the file of equivalent survivors."""
    if not path.exists():
        return {}
    data = tomllib.loads(path.read_text())
    out = {}
    for i, entry in enumerate(data.get("equivalent", [])):
        name, reason = entry.get("mutant"), entry.get("reason", "").strip()
        if not name or not reason:
            raise SystemExit(f"{path.name}: equivalent[{i}] needs both 'mutant' and 'reason'")
        out[name] = reason
    return out


def read_results(mutants: Path) -> dict[str, str]:
    """{mutant name: status} from mutmut's ``.meta`` files."""
    from mutmut.stats import status_by_exit_code

    out = {}
    for meta in sorted(mutants.rglob("*.meta")):
        for name, code in json.loads(meta.read_text())["exit_code_by_key"].items():
            out[name] = status_by_exit_code[code]
    return out


def module_of(name: str) -> str:
    """``planner.curves.xǁSigmoidǁfit__mutmut_3`` -> ``planner/curves.py``."""
    dotted = name.split(".x", 1)[0] if ".x" in name else name.rsplit(".", 1)[0]
    return dotted.replace(".", "/") + ".py"


def score(results: dict[str, str], equivalent: dict[str, str]) -> dict:
    """Per-module counts and scores, the survivors to look at, and stale equivalents."""
    counts: dict[str, Counter] = defaultdict(Counter)
    survivors: dict[str, list[str]] = defaultdict(list)
    for name, status in results.items():
        mod = module_of(name)
        c = counts[mod]
        c["made"] += 1
        if status in KILLED:
            c["killed"] += 1
        elif name in equivalent:
            c["equivalent"] += 1
        elif status == "survived":
            c["survived"] += 1
            survivors[mod].append(name)
        elif status == "no tests":
            c["no_tests"] += 1
            survivors[mod].append(name)
        else:  # not checked, suspicious, skipped, interrupted
            c["other"] += 1
    rows = {}
    for mod in sorted(counts):
        c = counts[mod]
        denom = c["made"] - c["equivalent"]
        rows[mod] = {**{k: c[k] for k in ("made", "killed", "survived", "no_tests",
                                          "equivalent", "other")},
                     "score": c["killed"] / denom if denom else None}
    stale = sorted(n for n in equivalent
                   if n not in results or results[n] in KILLED)
    return {"modules": rows, "survivors": {m: sorted(v) for m, v in survivors.items()},
            "stale_equivalent": stale}


def table(rows: dict[str, dict]) -> str:
    head = "| module | made | killed | survived | no test reaches | equivalent | score |"
    lines = [head, "|" + " --- |" * 7]
    tot = Counter()
    for mod, r in rows.items():
        tot.update({k: r[k] for k in ("made", "killed", "survived", "no_tests", "equivalent")})
        lines.append(f"| `{mod}` | {r['made']} | {r['killed']} | {r['survived']} | "
                     f"{r['no_tests']} | {r['equivalent']} | "
                     + (f"{100 * r['score']:.1f} % |" if r["score"] is not None else "n/a |"))
    denom = tot["made"] - tot["equivalent"]
    lines.append(f"| all | {tot['made']} | {tot['killed']} | {tot['survived']} | "
                 f"{tot['no_tests']} | {tot['equivalent']} | "
                 f"{100 * tot['killed'] / denom:.1f} % |" if denom else "| all | 0 |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--no-run", action="store_true", help="score the results already there")
    ap.add_argument("--max-children", type=int, default=None, help="mutmut's worker count")
    args = ap.parse_args(argv)
    os.chdir(ROOT)
    equivalent = load_equivalent()
    if not args.no_run:
        cmd = [sys.executable, "-m", "mutmut", "run"]
        if args.max_children:
            cmd += ["--max-children", str(args.max_children)]
        env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        rc = subprocess.call(cmd, env=env)
        if rc not in (0, 1):  # mutmut exits 1 when some mutants survive
            print(f"mutmut run failed with exit code {rc}", file=sys.stderr)
            return rc
    results = read_results(ROOT / "mutants")
    if not results:
        print("no mutation results under mutants/: run without --no-run", file=sys.stderr)
        return 2
    out = score(results, equivalent)
    print(table(out["modules"]))
    for mod, names in out["survivors"].items():
        print(f"\n{mod}: {len(names)} survivor(s) not argued equivalent")
        for n in names:
            print(f"  {n}  ({results[n]})")
    if out["stale_equivalent"]:
        print("\nequivalent entries that are gone or now killed (remove them from "
              f"{EQUIVALENT_FILE.name}):")
        for n in out["stale_equivalent"]:
            print(f"  {n}")
    tmp = ROOT / "mutants" / ".scores.json.tmp"
    tmp.write_text(json.dumps(out, indent=2))
    tmp.replace(ROOT / "mutants" / "scores.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
