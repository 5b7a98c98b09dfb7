"""What every validation stage is handed: the output folder, the run's settings, the results of
the stages before it, and the paper scenario with its plan (made once per process)."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

from parksuite.models import Scenario, get_scenario
from parksuite.planner import PlanResult, plan

QUICK_VIDEO_FPS = 2.0  # frames/s of every video of a quick run (a smoke test of the videos)
VIDEO_FPS_LONG = 10.0  # frames/s of the videos of manoeuvres with cusps (18-25 s of simulated
#                        time; a frame costs ~40 ms to render on the CPU)


@dataclass
class StageContext:
    """A validation run's settings and results so far, as the stages see them."""

    out: Path
    seed: int = 0
    quick: bool = False
    video: bool = True
    results: dict = field(default_factory=dict)
    tpcap: Path | None = None  # a folder of TPCAP case files the user named (validate --tpcap)

    @property
    def fig_dir(self) -> Path:
        return self.out / "figures"

    def fig(self, name: str) -> Path:
        """The path of figure ``name`` (under ``figures/``)."""
        return self.fig_dir / name

    def fps(self, long: bool = False) -> float | None:
        """Frames per second of a video: ``QUICK_VIDEO_FPS`` in a quick run, else
        ``VIDEO_FPS_LONG`` for a manoeuvre with cusps and the default otherwise."""
        return QUICK_VIDEO_FPS if self.quick else (VIDEO_FPS_LONG if long else None)

    @functools.cached_property
    def paper(self) -> Scenario:
        """The paper scenario."""
        return get_scenario("paper")

    @functools.cached_property
    def paper_plan(self) -> PlanResult:
        """The paper scenario's plan with this run's seed."""
        return plan(self.paper, seed=self.seed)
