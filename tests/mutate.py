"""``make mutate``: mutation testing of the numerical core, scored per module.

The phases in ``tests/mutation.toml`` each name the modules to mutate and the fast tests that
pin them. Each phase runs ``mutmut run`` in its own copy of the tree (``mutants/<phase>/``, with
the phase's ``[tool.mutmut]`` written into the copy's ``pyproject.toml``), so a module is tested
only against the tests meant for it. The results are read from mutmut's ``.meta`` files and
printed per module: the mutants made, those killed (a failing test or a timeout), those that
survived, those no test of the phase reaches, and those argued equivalent in
``tests/mutation_equivalent.toml`` (each with its reason; they are not re-reported). The score
is killed / (made - equivalent). Survivors not argued equivalent are listed by name; ``cd
mutants/<phase> && mutmut show parksuite.NAME`` prints a survivor's diff. The table also goes to
``mutants/scores.json``.

Usage: ``python tests/mutate.py [--no-run] [--phase NAME] [--max-children N]``. ``--no-run``
scores the results already in ``mutants/`` (mutmut resumes where it stopped, so a rerun of a
kept ``mutants/`` only tests what changed).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
import tomllib
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PHASES_FILE = ROOT / "tests" / "mutation.toml"
EQUIVALENT_FILE = ROOT / "tests" / "mutation_equivalent.toml"
LAYERS = ("models", "planner", "control", "sim", "experiments", "examples")
# the copy holds the layers as the package's folders, parksuite/<layer>, so that the tests'
# imports (parksuite.planner...) find mutmut's mutated copies under mutants/ first and mutmut
# names each mutant by the same module path; examples/ and tests/ also at the top, as the
# tests reach them by file path
COPIED = ("examples", "tests", "pyproject.toml")


def _toml_value(v) -> str:
    return json.dumps(v)  # strings, lists of strings and booleans read the same in TOML


def prepare(phase: dict, common: dict, work: Path) -> None:
    """The phase's copy of the tree, its ``[tool.mutmut]`` appended to ``pyproject.toml``."""
    work.mkdir(parents=True, exist_ok=True)
    for name in (*COPIED, *(f"parksuite/{layer}" for layer in LAYERS)):
        src, dst = ROOT / name.removeprefix("parksuite/"), work / name
        if dst.exists():
            shutil.rmtree(dst) if dst.is_dir() else dst.unlink()
        if src.is_dir():
            shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, dst)
    # experiments is mutated only where a phase names one of its modules (else only copied)
    sources = ["models", "planner", "control", "sim"]
    if any(m.startswith("experiments/") for m in phase["mutate"]):
        sources.append("experiments")
    cfg = {**common, "source_paths": [f"parksuite/{p}" for p in sources],
           "only_mutate": [f"parksuite/{m}" for m in phase["mutate"]],
           "pytest_add_cli_args_test_selection": phase["tests"],
           "also_copy": [f"parksuite/{p}" for p in ("experiments", "examples")
                         if p not in sources] + ["examples"]}
    text = "\n[tool.mutmut]\n" + "".join(f"{k} = {_toml_value(v)}\n" for k, v in cfg.items())
    with open(work / "pyproject.toml", "a", encoding="utf-8") as fh:
        fh.write(text)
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
            # named as the equivalents file names them, without the package's prefix
            out[name.removeprefix("parksuite.")] = status_by_exit_code[code]
    return out


def load_phases(path: Path = PHASES_FILE) -> tuple[dict, list[dict]]:
    data = tomllib.loads(path.read_text())
    return data.get("common", {}), data["phase"]


def module_of(name: str) -> str:
    """``planner.paper.curves.xǁSigmoidǁfit__mutmut_3`` -> ``planner/paper/curves.py``."""
    name = name.removeprefix("parksuite.")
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
    ap.add_argument("--phase", action="append", help="run only this phase (repeatable)")
    ap.add_argument("--max-children", type=int, default=None, help="mutmut's worker count")
    args = ap.parse_args(argv)
    os.chdir(ROOT)
    equivalent = load_equivalent()
    common, phases = load_phases()
    names = [p["name"] for p in phases]
    if args.phase and set(args.phase) - set(names):
        print(f"--phase: unknown {sorted(set(args.phase) - set(names))}; the phases are "
              f"{', '.join(names)}", file=sys.stderr)
        return 2
    walls = {}
    for phase in phases:
        work = ROOT / "mutants" / phase["name"]
        if args.no_run or (args.phase and phase["name"] not in args.phase):
            continue
        prepare(phase, common, work)
        cmd = [sys.executable, "-m", "mutmut", "run"]
        if args.max_children:
            cmd += ["--max-children", str(args.max_children)]
        env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        t0 = time.perf_counter()
        rc = subprocess.call(cmd, cwd=work, env=env)
        walls[phase["name"]] = time.perf_counter() - t0
        if rc not in (0, 1):  # mutmut exits 1 when some mutants survive
            print(f"mutmut run ({phase['name']}) failed with exit code {rc}", file=sys.stderr)
            return rc
    results: dict[str, str] = {}
    for phase in phases:
        results.update(read_results(ROOT / "mutants" / phase["name"] / "mutants"))
    if not results:
        print("no mutation results under mutants/: run without --no-run", file=sys.stderr)
        return 2
    out = score(results, equivalent)
    out["wall_s"] = walls
    print(table(out["modules"]))
    if walls:
        print("\nwall time: " + ", ".join(f"{k} {v / 60:.1f} min" for k, v in walls.items())
              + f", total {sum(walls.values()) / 60:.1f} min")
    for mod, names_ in out["survivors"].items():
        print(f"\n{mod}: {len(names_)} survivor(s) not argued equivalent")
        for n in names_:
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
