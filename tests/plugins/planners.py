"""Planner plugins for tests/sim/test_plugins.py and test_plugin_isolation.py (by file path)."""

import dataclasses
import sys

import numpy as np

from parksuite.planner import plan


class PaperSegments:
    """The paper's planner, handed back as plain segments."""

    def plan(self, scenario, *, seed=0):
        return list(plan(scenario, seed=seed).path_segments)


class Shifted(PaperSegments):
    """The paper's path moved 0.1 m along x: it misses the scenario's start."""

    def plan(self, scenario, *, seed=0):
        segs = super().plan(scenario, seed=seed)
        return [dataclasses.replace(s, path=dataclasses.replace(s.path, x=s.path.x + 0.1))
                for s in segs]


class Raises:
    def plan(self, scenario, *, seed=0):
        raise RuntimeError("no idea")


class ReturnsPath(PaperSegments):
    def plan(self, scenario, *, seed=0):
        return super().plan(scenario, seed=seed)[0].path


class OnlyTheEnds(PaperSegments):
    """The paper's path given by its two end poses only: each is clear of every obstacle, the
    straight line between them cuts through the car parked ahead of the slot."""

    def plan(self, scenario, *, seed=0):
        seg = super().plan(scenario, seed=seed)[0]
        p = seg.path
        ends = np.array([0, len(p.x) - 1])
        pick = {k: getattr(p, k)[ends] for k in ("x", "y", "yaw", "kappa", "s")}
        return [dataclasses.replace(seg, path=dataclasses.replace(p, **pick))]


class Exits:
    """Calls sys.exit(): the planner's failure, not the command's end."""

    def plan(self, scenario, *, seed=0):
        sys.exit(5)


class Interrupts:
    """Raises KeyboardInterrupt itself: the planner's failure, not the user's Ctrl-C."""

    def plan(self, scenario, *, seed=0):
        raise KeyboardInterrupt


class InterruptedByTheUser:
    """While it plans (in its own process), the suite's process gets a real SIGINT: the
    user's Ctrl-C, which ends the command."""

    def plan(self, scenario, *, seed=0):
        import os
        import signal
        import time
        # a user's Ctrl-C comes while it plans, not in the microseconds the suite's process
        # spends in os.fork's hooks after starting this one: a SIGINT there, under Python's own
        # handler (the test's), is printed as "Exception ignored in ... after_fork" and dropped
        # (seen on a loaded machine, where this process can run before its parent's hooks end)
        time.sleep(0.5)
        os.kill(os.getppid(), signal.SIGINT)
        time.sleep(5.0)  # the suite kills this process as its KeyboardInterrupt unwinds
        raise AssertionError("not interrupted")


class ExitsHard:
    """Calls os._exit(3): its process ends, the suite's does not."""

    def plan(self, scenario, *, seed=0):
        import os
        os._exit(3)


class Crashes:
    """A crash in native code (SIGSEGV)."""

    def plan(self, scenario, *, seed=0):
        import os
        import signal
        os.kill(os.getpid(), signal.SIGSEGV)


class Loops:
    """Never returns."""

    def plan(self, scenario, *, seed=0):
        while True:
            pass


class NaNPoses(PaperSegments):
    """The paper's path with one NaN heading."""

    def plan(self, scenario, *, seed=0):
        seg = super().plan(scenario, seed=seed)[0]
        yaw = seg.path.yaw.copy()
        yaw[len(yaw) // 2] = np.nan
        return [dataclasses.replace(seg, path=dataclasses.replace(seg.path, yaw=yaw))]


class MovesTheGoal:
    """Sets the scenario's goal to its start and returns a 5 mm path there: judged against
    the suite's own scenario, it ends far from the goal."""

    def plan(self, scenario, *, seed=0):
        from parksuite.planner.path import Path
        from parksuite.planner.segments import Segment
        x0, y0 = scenario.start
        object.__setattr__(scenario, "goal_xy", (x0 + 0.005, y0))
        s = np.array([0.0, 0.005])
        path = Path(x=x0 + s, y=np.full(2, y0), yaw=np.zeros(2), kappa=np.zeros(2), s=s)
        return [Segment(1, path)]
