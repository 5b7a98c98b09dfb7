"""A controller speaking the line protocol, or failing at it on purpose: ``--fault`` names how
(tests/sim/test_exec_plugins.py runs it as ``exec:python tests/plugins/protocol_faults.py``).
It imports nothing of the suite."""

import argparse
import json
import math
import os
import signal
import sys
import time

FAULTS = ("none", "version", "no-hello", "not-json", "no-steer", "exits", "hangs", "crashes",
          "role", "nan", "no-path")


def reply(obj) -> None:
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def misbehave(fault: str) -> None:
    """The faults of the process itself: exit, hang, crash (else nothing)."""
    if fault == "exits":
        os._exit(4)
    if fault == "hangs":
        time.sleep(3600)
    if fault == "crashes":
        os.kill(os.getpid(), signal.SIGSEGV)


def plan(msg, fault: str) -> None:
    """A planner's answer: a straight line from the start to the goal, or the fault."""
    s, g = msg["scene"]["start"], msg["scene"]["goal"]
    if fault == "not-json":
        sys.stdout.write("a path\n")
        sys.stdout.flush()
        return
    misbehave(fault)
    if fault == "no-path":
        reply({"type": "no_path", "reason": "the slot is too short for me"})
        return
    poses = [[s["x_m"], s["y_m"], 0.0], [g["x_m"], g["y_m"], 0.0]]
    if fault == "nan":
        poses.insert(1, [float("nan"), 0.0, 0.0])
    reply({"type": "plan", "segments": [{"direction": -1, "poses": poses}]})


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fault", choices=FAULTS, default="none")
    ap.add_argument("--after", type=int, default=5, help="steps before the fault")
    ap.add_argument("--role", choices=("controller", "planner"), default="controller")
    args = ap.parse_args()
    fault, after, role = args.fault, args.after, args.role
    steps = 0
    path = None
    for line in sys.stdin:
        msg = json.loads(line)
        kind = msg["type"]
        if kind == "hello":
            if fault == "no-hello":
                reply({"type": "greetings"})
            else:
                reply({"type": "hello", "protocol": 2 if fault == "version" else 1,
                       "name": "faults", "roles": [
                           ("controller" if role == "planner" else "planner")
                           if fault == "role" else role]})
        elif kind == "plan":
            plan(msg, fault)
        elif kind == "segment":
            path = msg["path"]
            reply({"type": "ready"})
        elif kind == "step":
            steps += 1
            if steps > after:
                if fault == "not-json":
                    sys.stdout.write("steer 0.1\n")
                    sys.stdout.flush()
                    continue
                if fault == "no-steer":
                    reply({"speed_mps": -0.5})
                    continue
                misbehave(fault)
            # follow the reference's heading (a crude tracker: enough to move)
            i = msg["nearest"]["index"]
            steer = 0.0 if path is None else math.atan(2.6 * path["kappa_1pm"][i])
            reply({"steer_rad": float("nan") if fault == "nan" and steps > after else steer,
                   "speed_mps": msg["speed_ref_mps"]})


if __name__ == "__main__":
    main()
