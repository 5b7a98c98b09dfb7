"""The closed loop over a batch of cars: every car's control period, then every car's physics,
period after period, cars leaving as their runs end and joining as the caller adds them.

A single run is a batch of one (:func:`run_closed_loop`); a campaign's worker keeps a batch of
K cars full from its queue (:func:`parksuite.sim.runner.track_many`). Each car is a
:class:`parksuite.sim.loop.CarLoop` with its own plant, controller, references, sensing and
records, so a car's numbers are the same whichever cars share its batch and in whatever order
they run. The physics of a period (each car's :meth:`CarLoop.apply`: its actuators and its
plant's integration) runs on ``threads`` threads: MuJoCo's ``mj_step`` releases the GIL.

A car whose period raises ends alone: its run ends with the exception, which the batch hands
back beside the car, and the others go on.
"""

from __future__ import annotations

from collections.abc import Hashable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from parksuite.sim.loop import CarLoop, RunResult

# Cars a campaign's worker steps together by default: 1, since every car's Python runs on its
# own and a batch saves no work; on the 2-core machine this suite is built on no K above 1 ran
# faster (bench_campaign.py's batched rows, docs/benchmarks.md).
BATCH_CARS = 1


@dataclass(frozen=True)
class Ended:
    """A car whose run ended in the last period: its key, and the exception its period raised
    (None where the run ended as runs end, its status in the car)."""

    key: Hashable
    car: CarLoop
    error: BaseException | None = None


class Batch:
    """Cars stepped together, one control period per :meth:`step`.

    Parameters
    ----------
    threads : int
        Threads the period's physics runs on (1: in the caller's thread).
    """

    def __init__(self, threads: int = 1) -> None:
        if threads < 1:
            raise ValueError(f"threads: {threads} is not a count; give 1 or more")
        self.threads = threads
        self._cars: dict[Hashable, CarLoop] = {}
        self._pool = ThreadPoolExecutor(threads) if threads > 1 else None

    def __len__(self) -> int:
        return len(self._cars)

    def add(self, key: Hashable, car: CarLoop) -> None:
        """A car to step from the next period on, under ``key`` (unique in the batch)."""
        if key in self._cars:
            raise ValueError(f"batch: a car with key {key!r} is stepping already")
        self._cars[key] = car

    def step(self) -> list[Ended]:
        """One control period of every car: the cars whose runs ended, in the order they were
        added (each leaves the batch)."""
        ended: list[Ended] = []
        live: list[tuple[Hashable, CarLoop]] = []
        for key, car in self._cars.items():
            try:
                running = car.control()
            except Exception as exc:  # noqa: BLE001 - one car's failure ends its run alone
                ended.append(Ended(key, car, exc))
                continue
            if running:
                live.append((key, car))
            else:
                ended.append(Ended(key, car))
        for key, exc in self._physics(live):
            ended.append(Ended(key, self._cars[key], exc))
        gone = {e.key for e in ended}
        order = {k: i for i, k in enumerate(self._cars)}
        self._cars = {k: c for k, c in self._cars.items() if k not in gone}
        return sorted(ended, key=lambda e: order[e.key])

    def _physics(self, live: list[tuple[Hashable, CarLoop]]) -> list[tuple[Hashable, Exception]]:
        """Every live car's :meth:`CarLoop.apply`; (key, exception) of those that raised."""
        if self._pool is None or len(live) < 2:
            outcomes = [_apply(car) for _, car in live]
        else:
            outcomes = list(self._pool.map(_apply, [car for _, car in live]))
        return [(key, exc) for (key, _), exc in zip(live, outcomes, strict=True)
                if exc is not None]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def __enter__(self) -> Batch:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _apply(car: CarLoop) -> Exception | None:
    try:
        car.apply()
    except Exception as exc:  # noqa: BLE001 - returned to the batch, which ends the car
        return exc
    return None


def drive(cars: list[CarLoop], *, threads: int = 1) -> list[Ended]:
    """Step ``cars`` together until every run has ended: each one's :class:`Ended`, in the
    given order."""
    out: dict[int, Ended] = {}
    with Batch(threads) as batch:
        for i, car in enumerate(cars):
            batch.add(i, car)
        while len(batch):
            for e in batch.step():
                out[e.key] = e
    return [out[i] for i in range(len(cars))]


def run_closed_loop(plant, controller, reference, **kwargs) -> RunResult:
    """Drive ``plant`` with ``controller`` until the goal, a fault or the time limit: a batch
    of one :class:`parksuite.sim.loop.CarLoop` (its keyword arguments). An exception of the
    plant's is raised here, as the car's period raised it."""
    car = CarLoop(plant, controller, reference, **kwargs)
    (ended,) = drive([car])
    if ended.error is not None:
        raise ended.error
    return car.result()
