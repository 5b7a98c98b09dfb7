"""Test configuration: choose the off-screen GL backend before anything imports mujoco, and
start the longest test files first."""

from parksuite.sim.physics import gl

gl.configure()

# The files that take longest (most of it in module fixtures: a Ray cluster, a quick
# validation; the docs' commands), first in the collection, longest first: `make test` hands
# whole files to two xdist workers in collection order (--no-loadscope-reorder), so each worker
# starts on one of them and the many short files fill in behind, instead of one long file
# starting last while the other worker idles.
LONGEST_FIRST = ("tests/experiments/test_ray.py", "tests/experiments/test_validate.py",
                 "tests/test_docs.py", "tests/experiments/test_campaign.py",
                 "tests/experiments/test_signals.py",
                 "tests/models/test_scenarios.py")


def pytest_collection_modifyitems(session, config, items) -> None:
    rank = {path: i for i, path in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid.partition("::")[0], len(rank)))


def park_all(sim: str) -> dict:
    """Both controllers on ``paper`` and ``apollo-kit`` in ``sim``: {(name, ctrl): (sc, run)}."""
    from parksuite.models import get_scenario
    from parksuite.planner import plan
    from parksuite.sim import track
    from parksuite.sim.request import TrackRequest

    out = {}
    for name in ("paper", "apollo-kit"):
        sc = get_scenario(name)
        pr = plan(sc)
        for ctrl in ("mpc", "pp"):
            out[name, ctrl] = (sc, track(TrackRequest(sc, ctrl, sim=sim, plan_result=pr)))
    return out
