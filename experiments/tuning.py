"""Simulated-annealing tuning of the trackers (paper sections 4.2-4.3).

- Np over the integers [25, 55] with Nc = round(0.2 Np), fitness J2 (Eq. 37), Table 1
  settings; each distinct Np is simulated once (memoised).
- Pure-pursuit preview distance ld over [-3.0, -0.05] m, fitness J3 (Eq. 40); a run that
  does not end ok (a short preview goes unstable and collides) scores +inf. Trial values are
  quantised to 1 cm so that repeats are memoised; the paper's own answer (-0.5 m) is on that
  grid.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from parksuite.models import Scenario
from parksuite.models.paper_numbers import PAPER
from parksuite.planner import AnnealResult, PlanResult, anneal, plan
from parksuite.sim import Status, track
from parksuite.sim.errors.profiles import ErrorProfile
from parksuite.sim.request import TrackRequest

NP_BOUNDS = (25, 55)
LD_BOUNDS = (-3.0, -0.05)  # m; at -0.05 m the paper car's loop is already unstable
LD_STEP = 0.01  # m
TABLE2_NP = tuple(PAPER["table2"])  # the horizons of the paper's Table 2, in its order


@dataclass(frozen=True)
class TuneResult:
    """Best value, its fitness and the annealer's record."""

    parameter: str
    best: float
    fitness: float
    best_iteration: int
    history: tuple[float, ...]
    n_simulations: int
    failed_runs: int
    sa: AnnealResult

    def to_dict(self) -> dict:
        return {"parameter": self.parameter, "best": self.best, "fitness": self.fitness,
                "best_iteration": self.best_iteration, "history": list(self.history),
                "n_simulations": self.n_simulations, "failed_runs": self.failed_runs,
                "n_evaluations": self.sa.n_evaluations}


class _Memo:
    """Memoised closed-loop fitness; a run that does not end ``ok`` scores +inf."""

    def __init__(self, run: Callable[[float], dict], key: str) -> None:
        self.run, self.key = run, key
        self.cache: dict[float, float] = {}
        self.failed = 0

    def __call__(self, value: float) -> float:
        if value not in self.cache:
            d = self.run(value)
            ok = d["status"] == Status.OK.value
            self.failed += not ok
            self.cache[value] = d[self.key] if ok else float("inf")
        return self.cache[value]


def tune_np(scenario: Scenario, *, seed: int = 0, plan_result: PlanResult | None = None,
            sim: str = "kinematic", errors: ErrorProfile | None = None,
            on_run: Callable[[], None] | None = None) -> TuneResult:
    """Np by SA on J2 (Table 1 settings); every evaluation under ``errors`` with ``seed``
    (``on_run`` is called after each closed-loop run, for progress)."""
    pr = plan_result or plan(scenario, seed=seed)

    def run(n: float) -> dict:
        d = track(TrackRequest(scenario, "mpc", sim=sim, np_=int(n), plan_result=pr, errors=errors,
                  seed=seed)).to_dict()
        if on_run:
            on_run()
        return d

    memo = _Memo(run, "J2")
    res = anneal(memo, NP_BOUNDS, seed=seed, integer=True)
    return TuneResult("Np", int(res.x), res.fun, res.best_iteration, res.history,
                      len(memo.cache), memo.failed, res)


def _on_grid(ld: float) -> float:
    """ld rounded to the LD_STEP grid (and to 1e-6 m, so equal grid points are equal keys)."""
    return round(round(ld / LD_STEP) * LD_STEP, 6)


def tune_ld(scenario: Scenario, *, seed: int = 0, plan_result: PlanResult | None = None,
            sim: str = "kinematic", errors: ErrorProfile | None = None,
            on_run: Callable[[], None] | None = None) -> TuneResult:
    """Preview distance by SA on J3 (Table 1 settings), on a 1 cm grid; every evaluation under
    ``errors`` with ``seed``."""
    pr = plan_result or plan(scenario, seed=seed)

    def run(ld: float) -> dict:
        d = track(TrackRequest(scenario, "pp", sim=sim, ld=ld, plan_result=pr, errors=errors,
                  seed=seed)).to_dict()
        if on_run:
            on_run()
        return d

    memo = _Memo(run, "J3")
    res = anneal(lambda ld: memo(_on_grid(ld)), LD_BOUNDS, seed=seed)
    best = _on_grid(res.x)
    return TuneResult("ld", best, res.fun, res.best_iteration, res.history, len(memo.cache),
                      memo.failed, res)


def table2(scenario: Scenario, *, plan_result: PlanResult | None = None, seed: int = 0,
           horizons: tuple[int, ...] = TABLE2_NP) -> list[dict]:
    """Paper Table 2: max and total lateral error for each (Np, Nc)."""
    pr = plan_result or plan(scenario, seed=seed)
    rows = []
    for n in horizons:
        d = track(TrackRequest(scenario, "mpc", np_=n, plan_result=pr)).to_dict()
        rows.append({"Np": d["Np"], "Nc": d["Nc"], "status": d["status"],
                     "max_lateral_error_m": d["max_lateral_error_m"],
                     "total_lateral_error_m": d["total_lateral_error_m"], "J2": d["J2"]})
    return rows
