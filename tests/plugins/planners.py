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
    """Sends the process a real SIGINT while it plans: the user's Ctrl-C, which ends the
    command."""

    def plan(self, scenario, *, seed=0):
        import os
        import signal
        import time
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)  # the handler raises KeyboardInterrupt here
        raise AssertionError("not interrupted")
