"""Exit-first planning for a goal in a parallel slot: leave the slot by reversed trials, reach
the start from where they end, and drive the whole backwards.

The way out of a tight slot is where a Hybrid A* search spends its budget (its heuristics are
flat there: every small move looks alike), and it is the part that a geometric construction
solves directly: the "several reversed trials" of Vorobieva, Minoiu Enache, Glaser and Mammar
(IEEE T-ITS 16(1), 2015), full-lock moves forward towards the lane and backward away from it,
each as long as the space allows (:class:`planner.reversed_trials.Mover`). Before each forward
move this planner tries to reach the start from the car's pose: every Reeds-Shepp word to the
start (:func:`planner.reeds_shepp.words`, shortest first) that keeps the margin; the first pose
with one ends the way out. Where no word is free at any pose (a start far away among
obstacles, as in TPCAP's cases), the search (:func:`planner.search.search`) plans from the
start to the first pose from which the car can leave the slot, in the open space where it is
quick.

Leaving a slot and entering it are the same path for a car that can reverse, so the parking
manoeuvre is the result driven backwards (:func:`planner.arcs.reverse_arcs`). The lane side is
the start's side of the goal (in the goal's frame, which a scene is recentred and turned to).

Margins: every pose keeps ``margin_m`` from every obstacle under the 2.5-D rule: 0.02 m for the
paper car, scaled by L / 4.30 m, but at least ``MIN_MARGIN_M``. The rule (README, "Tight
slots"): at least twice the largest lateral tracking error that MPC makes in MuJoCo on the
in-slot moves of these plans (asserted in ``tests/sim/test_tight_slots.py``). Measured: the
paper car up to 0.0024 m (0.02 m is 8x that), the kit up to 0.0039 m, whose double (0.0078 m)
is above its scaled 0.0067 m: hence the floor of 0.010 m.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from models import Scenario
from models.criteria import gear_changes, length_scale
from planner.arcs import Arc, Pose, arc_poses, chain_end, cusp_runs, merge, reverse_arcs
from planner.footprint import overlaps
from planner.reeds_shepp import words
from planner.reversed_trials import MIN_GAIN_RAD, Mover
from planner.search import SearchConfig, SearchResult, SearchStop, search

MIN_MARGIN_M = 0.010  # the margin's floor, whatever the car's size, m


@dataclass(frozen=True)
class ExitConfig:
    """Settings of the exit-first planner; lengths for the paper car (4.30 m), scaled by the
    car's length (:meth:`for_vehicle`).

    Attributes
    ----------
    margin_m : float
        Clearance kept from every obstacle, m; scaled with the car, but never below
        ``MIN_MARGIN_M`` (see the module's note on margins).
    steer_fraction : float
        Curvature of the moves as a share of the car's limit: the rest is the tracker's.
    step_m : float
        Resolution of a move's length, m.
    sample_m : float
        Spacing of the poses checked along a Reeds-Shepp word, m.
    min_segment_m : float
        Shortest run between two cusps that a connecting word may create, m.
    max_moves : int
        Trial moves (forward and backward) tried before giving up.
    search_time_s : float
        Wall-time budget of the search from the start to the way out, s.
    """

    margin_m: float = 0.02
    steer_fraction: float = 0.9
    step_m: float = 0.01
    sample_m: float = 0.02
    min_segment_m: float = 0.10
    max_moves: int = 16
    search_time_s: float = 3.0

    def for_vehicle(self, car_length_m: float) -> ExitConfig:
        k = length_scale(car_length_m)
        return dataclasses.replace(self, margin_m=max(self.margin_m * k, MIN_MARGIN_M),
                                   step_m=self.step_m * k, sample_m=self.sample_m * k,
                                   min_segment_m=self.min_segment_m * k)


def exit_first(scenario: Scenario, start: Pose, goal: Pose,
               config: ExitConfig | None = None) -> SearchResult:
    """A manoeuvre from ``start`` to ``goal`` (rear-axle poses) found by leaving the slot at
    the goal: the arcs from the start, as :func:`planner.search.search` gives them."""
    cfg = config or ExitConfig().for_vehicle(scenario.vehicle.length)
    t0 = time.perf_counter()
    v = scenario.vehicle
    turn = 1 if (start[1] - goal[1]) * math.cos(goal[2]) - (start[0] - goal[0]) * math.sin(
        goal[2]) >= 0 else -1
    mover = Mover(scenario, cfg.margin_m, cfg.step_m, cfg.steer_fraction, turn)
    radius = 1.0 / mover.kappa
    # the search to the way out is in open space: every Reeds-Shepp word tried at a shot
    # (measured on TPCAP case 13: 49 expansions against 2038 with the shortest word alone)
    search_cfg = dataclasses.replace(SearchConfig().for_vehicle(v.length),
                                     margin_m=cfg.margin_m, max_time_s=cfg.search_time_s,
                                     shot_words=6, shot_every=6)

    def done(stop: SearchStop, why: str | None, arcs: tuple[Arc, ...] = (),
             expansions: int = 0) -> SearchResult:
        return SearchResult(stop, arcs, expansions, time.perf_counter() - t0, why, search_cfg,
                            sum(a.length for a in arcs) if arcs else math.inf,
                            "exit-first + hybrid-a*" if expansions else "exit-first")

    def clear(arcs: list[Arc], pose: Pose) -> bool:
        for a in arcs:
            n = max(2, int(math.ceil(a.length / cfg.sample_m)) + 1)
            x, y, yaw = arc_poses(pose, a, np.linspace(0.0, a.length, n))
            if overlaps(v, mover.prep, x, y, yaw, cfg.margin_m).any():
                return False
            pose = chain_end(pose, [a])
        return True

    def connect(pose: Pose, prev_direction: int) -> list[Arc] | None:
        for word in words(pose, start, radius):  # shortest first
            # the trial move before the word is as long as the space allowed: no minimum
            if any(r < cfg.min_segment_m for r in cusp_runs(word, prev_direction, math.inf)):
                continue
            if clear(word, pose):
                return word
        return None

    if not mover.free(*(np.array([c]) for c in goal)):
        return done(SearchStop.GOAL_BLOCKED, f"the car at the goal is within "
                    f"{cfg.margin_m:.3f} m of an obstacle")
    pose, moves, last_yaw = goal, [], goal[2]
    exit_pose: tuple[Pose, list[Arc]] | None = None  # where the car can leave the slot
    while len(moves) <= cfg.max_moves:
        way = connect(pose, moves[-1].direction if moves else 0)
        if way is not None:
            return done(SearchStop.FOUND, None, tuple(reverse_arcs(merge([*moves, *way]))))
        if exit_pose is None and mover.drive(pose, 1, turn * mover.kappa) >= min(
                math.radians(45.0) / mover.kappa, 2.0 * v.length) - cfg.step_m:
            exit_pose = (pose, list(moves))
        pair = mover.pair(pose)  # forward towards the lane, backward away from it
        if not pair or turn * (chain_end(pose, pair)[2] - last_yaw) < MIN_GAIN_RAD:
            break
        moves += pair
        pose = chain_end(pose, pair)
        last_yaw = pose[2]
    if exit_pose is None:
        return done(SearchStop.EXHAUSTED, f"exit first: no way out of the slot in "
                    f"{len(moves)} moves, and no Reeds-Shepp word to the start")
    # the search from the start to where the car can leave: open space
    where, before = exit_pose
    res = search(scenario, start, where, search_cfg)
    if not res.found:
        return done(res.stop, f"exit first: no Reeds-Shepp word to the start from any trial "
                    f"pose; the search to the way out: {res.reason}", (), res.expansions)
    return done(SearchStop.FOUND, None, tuple(merge([*res.arcs, *reverse_arcs(before)])),
                res.expansions)


def parking_gear_changes(arcs: tuple[Arc, ...]) -> int:
    """GB/T 41630-2022 gear changes of a manoeuvre's arcs."""
    return gear_changes([a.direction for a in arcs])


__all__ = ["ExitConfig", "exit_first", "parking_gear_changes"]
