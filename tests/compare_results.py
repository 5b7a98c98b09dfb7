"""Compare two ``results.json`` of ``parksuite validate`` (for example before and after a
refactor, same seed): every value must be equal, timings aside. Prints each difference with its
key path; exit 1 if any.

    python tests/compare_results.py OLD/results.json NEW/results.json
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

# keys that time the machine, not the run (their values differ between any two runs)
TIMING = {"wall_s", "stages", "mpc_step_ms_median", "mpc_step_ms_p99", "real_time_factor",
          "frames_per_s", "time_s", "plan_time_s", "wall_time_s", "mpc_solve_ms_median",
          "provenance"}


def _local(value):
    """A path into a checkout's ``examples/`` (the plugin spec of the bundled Stanley tracker)
    without the checkout's own folder, which differs between two clones."""
    return re.sub(r"\S*/examples/", "examples/", value) if isinstance(value, str) else value


def diff(a, b, path: str = "") -> list[str]:
    """Key paths where ``a`` and ``b`` differ (timing keys skipped, checkout folders dropped)."""
    if isinstance(a, dict) and isinstance(b, dict):
        a = {_local(k): v for k, v in a.items()}
        b = {_local(k): v for k, v in b.items()}
        out = []
        for k in sorted(set(a) | set(b)):
            if k in TIMING:
                continue
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'new' if k in b else 'old'}")
            else:
                out += diff(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items against {len(b)}"]
        return [d for k, (x, y) in enumerate(zip(a, b, strict=True))
                for d in diff(x, y, f"{path}[{k}]")]
    return [] if _local(a) == _local(b) else [f"{path}: {a!r} against {b!r}"]


def main(argv: list[str]) -> int:
    old, new = (json.loads(Path(p).read_text(encoding="utf-8")) for p in argv[1:3])
    found = diff(old, new)
    sys.stdout.write("\n".join(found) + ("\n" if found else "")
                     + f"{len(found)} differences (timings aside)\n")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
