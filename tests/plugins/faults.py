"""Controller plugins that misbehave, for tests/sim/test_plugins.py and test_plugin_isolation.py
(loaded by file path)."""

import ctypes
import math
import os
import sys
import time

from parksuite.control import Command
from parksuite.control.plugin import PP


class RaiseAt10(PP):
    """Pure pursuit that raises on its step 10 (the 11th call)."""

    def reset(self):
        super().reset()
        self.n = 0

    def step(self, obs):
        if self.n == 10:
            raise RuntimeError("boom at ten")
        self.n += 1
        return super().step(obs)


class ReturnNaN(PP):
    def step(self, obs):
        return Command(steer=math.nan, speed=-0.5)


class ReturnInf(PP):
    def step(self, obs):
        cmd = super().step(obs)
        return Command(steer=cmd.steer, speed=math.inf)


class ReturnNone(PP):
    def step(self, obs):
        return None


class ReturnTuple(PP):
    def step(self, obs):
        cmd = super().step(obs)
        return (cmd.steer, cmd.speed)


class Sleepy(PP):
    """Sleeps 50 ms on its step 3."""

    def reset(self):
        super().reset()
        self.n = 0

    def step(self, obs):
        self.n += 1
        if self.n == 4:
            time.sleep(0.05)
        return super().step(obs)


class RaiseInInit:
    def __init__(self, reference, vehicle, *, dt):
        raise ValueError("cannot build")

    def reset(self):
        pass

    def step(self, obs):
        return Command(0.0, 0.0)


class NoStep:
    def __init__(self, reference, vehicle, *, dt):
        pass

    def reset(self):
        pass


class WrongInit:
    def __init__(self, path):
        pass

    def reset(self):
        pass

    def step(self, obs):
        return Command(0.0, 0.0)


def not_a_class(reference, vehicle, *, dt):
    return None


class ExitAt5(PP):
    """Calls sys.exit(3) on its step 5."""

    def reset(self):
        super().reset()
        self.n = 0

    def step(self, obs):
        self.n += 1
        if self.n == 6:
            sys.exit(3)
        return super().step(obs)


class HardExitAt5(ExitAt5):
    """os._exit(4) on its step 5: the process ends without cleanup."""

    def step(self, obs):
        if getattr(self, "n", 0) == 5:
            os._exit(4)
        return super().step(obs)


class SegfaultAt5(ExitAt5):
    """Dereferences a null pointer on its step 5."""

    def step(self, obs):
        if getattr(self, "n", 0) == 5:
            ctypes.string_at(0)
        return super().step(obs)


class InterruptAt5(ExitAt5):
    def step(self, obs):
        if getattr(self, "n", 0) == 5:
            raise KeyboardInterrupt
        return super().step(obs)


class BaseAt5(ExitAt5):
    def step(self, obs):
        if getattr(self, "n", 0) == 5:
            raise BaseException("not an Exception")
        return super().step(obs)


class LoopForever(ExitAt5):
    """Never returns from its step 5."""

    def step(self, obs):
        if getattr(self, "n", 0) == 5:
            while True:
                pass
        return super().step(obs)


class Chatty(PP):
    """Prints on stdout at every step (and through the C library once)."""

    def step(self, obs):
        print("chatty plugin says hello")  # noqa: T201 - the fault under test
        return super().step(obs)


class EditsItsReference(PP):
    """Shifts its reference path by 1 m sideways, then tracks it."""

    def __init__(self, reference, vehicle, *, dt):
        reference.path.y[:] += 1.0
        super().__init__(reference, vehicle, dt=dt)
