#!/usr/bin/env python3
"""A parallel-parking planner as a separate program, speaking parksuite's line protocol
(version 1, docs/protocol.md) with the standard library alone: it imports nothing of the suite.

    parksuite plan --scenario examples/iso-slot.toml \
        --planner "exec:python3 examples/protocol_planner.py"

The method is the reversed trials of the classic multi-move parallel parking (as in Jiang,
Seneviratne et al., "A practical method for parallel parking", and the suite's own
``planner/search/reversed_trials.py``, written again here): from the goal the car leaves the slot
in reverse time, forward at near full left lock until it would touch an obstacle, then
backward at near full right lock, and so on, each move turning it further towards the lane,
(starting forward, and again starting backward: the fewer moves win) until a forward move can
leave: a left arc and a right arc bring it to the start's lateral
position at heading 0, and a straight reaches the start. The moves played backwards are the
parking manoeuvre. The car is an inflated rectangle; an obstacle lower than the overhangs'
clearance (a kerb) is checked against the tyres' band between the axles only. It plans a start
in the lane at heading 0; anything else is answered ``no_path`` with the reason.
"""

from __future__ import annotations

import json
import math
import sys

PROTOCOL = 1
MARGIN_M = 0.05  # kept from every obstacle, m
LOCK = 0.98  # of the car's curvature limit (the suite checks the limit itself)
DS_M = 0.01  # pose spacing, m
EXIT_EVERY = 5  # poses between two tries of leaving the slot
MAX_MOVES = 24
TYRE_REACH_M = 0.35  # how far the tyres' band reaches beyond each axle, m


def corners(pose, rect):
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    return [(x + c * px - s * py, y + s * px + c * py) for px, py in rect]


def separated(a, b) -> bool:
    """Whether convex polygons a and b are disjoint (separating axis)."""
    for poly in (a, b):
        for i, (x0, y0) in enumerate(poly):
            x1, y1 = poly[(i + 1) % len(poly)]
            nx, ny = y1 - y0, x0 - x1
            pa = [nx * x + ny * y for x, y in a]
            pb = [nx * x + ny * y for x, y in b]
            if max(pa) < min(pb) or max(pb) < min(pa):
                return True
    return False


class Scene:
    def __init__(self, scene: dict) -> None:
        v = scene["vehicle"]
        self.k = LOCK * v["kappa_max_1pm"]
        w = v["width_m"] / 2 + MARGIN_M
        body = [(-v["rear_overhang_m"] - MARGIN_M, -w),
                (v["wheelbase_m"] + v["front_overhang_m"] + MARGIN_M, -w),
                (v["wheelbase_m"] + v["front_overhang_m"] + MARGIN_M, w),
                (-v["rear_overhang_m"] - MARGIN_M, w)]
        tyres = [(-TYRE_REACH_M, -w), (v["wheelbase_m"] + TYRE_REACH_M, -w),
                 (v["wheelbase_m"] + TYRE_REACH_M, w), (-TYRE_REACH_M, w)]
        low = min(v["front_overhang_clearance_m"], v["rear_overhang_clearance_m"])
        self.checks = []
        for ob in scene["obstacles"]:
            h = ob["height_m"]
            self.checks.append((tyres if h is not None and h < low else body,
                                [tuple(p) for p in ob["polygon_m"]]))

    def clear(self, pose) -> bool:
        return all(separated(corners(pose, rect), poly) for rect, poly in self.checks)


def step(pose, direction: int, curvature: float, d: float = DS_M):
    """The pose after travelling d (m) in direction (+1, -1) with path curvature
    ``curvature`` (1/m, positive: wheels to the left)."""
    x, y, yaw = pose
    dyaw = direction * d * curvature
    if abs(dyaw) < 1e-12:
        return (x + direction * d * math.cos(yaw), y + direction * d * math.sin(yaw), yaw)
    r = 1.0 / curvature
    return (x + r * (math.sin(yaw + dyaw) - math.sin(yaw)),
            y - r * (math.cos(yaw + dyaw) - math.cos(yaw)), yaw + dyaw)


def drive(scene, pose, direction, curvature, length):
    """Poses from pose (excluded) over length m, or None where one collides."""
    out = []
    n = max(1, math.ceil(length / DS_M))
    for _ in range(n):
        pose = step(pose, direction, curvature, length / n)
        if not scene.clear(pose):
            return None
        out.append(pose)
    return out


def leave(scene, pose, start):
    """Forward poses from pose to the start: a left arc, a right arc to heading 0 at the
    start's y, a straight along x; None where that collides or cannot reach it."""
    x, y, yaw = pose
    r = 1.0 / scene.k
    c = (1.0 + math.cos(yaw) - (start[1] - y) / r) / 2.0
    if not -1.0 <= c <= 1.0:
        return None
    top = math.acos(c)
    if top < yaw:
        return None
    left = drive(scene, pose, 1, scene.k, r * (top - yaw)) if top > yaw else []
    if left is None:
        return None
    here = left[-1] if left else pose
    right = drive(scene, here, 1, -scene.k, r * top)
    if right is None:
        return None
    end = right[-1]
    gap = start[0] - end[0]
    if gap < -DS_M:
        return None  # the start is behind: this exit would need a gear change
    straight = drive(scene, (end[0], end[1], 0.0), 1, 0.0, gap) if gap > DS_M else []
    if straight is None:
        return None
    return left + right + straight + [tuple(start)]


def unpark(scene, goal, start, forward: bool):
    """The moves that take the car from the goal out to the start, in that order, the first
    one ``forward`` or not: a list of (direction, poses)."""
    pose, moves = tuple(goal), []
    for _ in range(MAX_MOVES):
        d, c = (1, scene.k) if forward else (-1, -scene.k)
        poses = []
        while True:
            if forward and len(poses) % EXIT_EVERY == 0:
                out = leave(scene, poses[-1] if poses else pose, start)
                if out is not None:
                    return [*moves, (1, [pose, *poses, *out])]
            nxt = step(poses[-1] if poses else pose, d, c)
            if not scene.clear(nxt) or (poses and abs(nxt[2]) > math.pi / 2):
                break
            poses.append(nxt)
        if poses:
            moves.append((d, [pose, *poses]))
            pose = poses[-1]
        elif moves or not forward:
            return None  # no room to turn further
        forward = not forward
    return None


def plan(msg: dict) -> dict:
    scene = msg["scene"]
    s, g = scene["start"], scene["goal"]
    if abs(s["yaw_rad"]) > 1e-9 or abs(g["yaw_rad"]) > 1e-9:
        return {"type": "no_path", "reason": "this example plans from and to heading 0 only"}
    sc, goal, start = Scene(scene), (g["x_m"], g["y_m"], 0.0), (s["x_m"], s["y_m"], 0.0)
    tries = [m for m in (unpark(sc, goal, start, first) for first in (True, False)) if m]
    moves = min(tries, key=len) if tries else None  # the fewer moves (gear changes)
    if moves is None:
        return {"type": "no_path", "reason": f"no way out of the slot in {MAX_MOVES} moves"}
    segments = [{"direction": -d, "poses": [list(p) for p in reversed(poses)]}
                for d, poses in reversed(moves)]
    return {"type": "plan", "segments": segments}


def main() -> int:
    for line in sys.stdin:
        msg = json.loads(line)
        if msg["type"] == "hello":
            answer = {"type": "hello", "protocol": PROTOCOL, "name": "reversed-trials-py",
                      "roles": ["planner"]}
        elif msg["type"] == "plan":
            answer = plan(msg)
        else:
            sys.stderr.write(f"protocol_planner: unknown message {msg['type']!r}\n")
            return 2
        sys.stdout.write(json.dumps(answer) + "\n")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
