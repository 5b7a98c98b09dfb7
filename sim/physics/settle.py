"""The car settled on its tyres at its start pose, once per process for each start.

A MuJoCo run begins with ``SETTLE_S`` of physics with the brakes on (the car dropped at its
wheel radius comes to rest on its tyres): 250 steps, about 3 ms, the same for every run that
starts the same car in the same scene at the same pose (a campaign's runs differ in what the
car senses and how it actuates, not where it stands). :func:`settled_data` keeps the settled
``MjData`` under a key that names everything it depends on (the scene, the vehicle's payload
and friction, the road's slope, the time step, the pose, the seed of the wheel-spin
perturbation) and hands out copies: a copy is the settled data field for field, so a run
from the cache steps exactly as one settled in place (tested bit for bit), and a changed
input is a new key, settled afresh.
"""

from __future__ import annotations

import copy
from collections import OrderedDict
from collections.abc import Callable, Hashable

from parksuite.sim.physics import gl

gl.check()  # before MuJoCo reads MUJOCO_GL at import

import mujoco  # noqa: E402

SETTLE_S = 0.5  # s of settling on the tyres before the run starts
CACHED_STARTS = 8  # settled states kept per process (a campaign's car and start: one or two)


class _Settled:
    """Settled ``MjData`` by key, the least recently used dropped past ``CACHED_STARTS``."""

    def __init__(self) -> None:
        self._data: OrderedDict[Hashable, mujoco.MjData] = OrderedDict()

    def get(self, m: mujoco.MjModel, key: Hashable | None,
            place: Callable[[mujoco.MjData], None]) -> mujoco.MjData:
        if key is None:  # nothing names the model (a caller's own): settle here
            d = mujoco.MjData(m)
            place(d)
            return d
        if key not in self._data:
            d = mujoco.MjData(m)
            place(d)
            self._data[key] = d
            while len(self._data) > CACHED_STARTS:
                self._data.popitem(last=False)
        self._data.move_to_end(key)
        return copy.copy(self._data[key])

    def clear(self) -> None:
        self._data.clear()


_SETTLED = _Settled()


def settled_data(m: mujoco.MjModel, key: Hashable | None,
                 place: Callable[[mujoco.MjData], None]) -> mujoco.MjData:
    """A fresh ``MjData`` of ``m`` settled by ``place`` (which resets it, sets the start and
    steps the settling): from this process's cache under ``key``, or settled now and kept
    there; ``key`` None settles without caching. ``key`` must name every input of ``m`` and
    ``place``."""
    return _SETTLED.get(m, key, place)


def clear_cache() -> None:
    """Forget every settled start (for tests)."""
    _SETTLED.clear()
