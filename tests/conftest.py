"""Test configuration: choose the off-screen GL backend before anything imports mujoco."""

from sim import gl

gl.configure()


def park_all(sim: str) -> dict:
    """Both controllers on ``paper`` and ``apollo-kit`` in ``sim``: {(name, ctrl): (sc, run)}."""
    from models import get_scenario
    from planner import plan
    from sim import track

    out = {}
    for name in ("paper", "apollo-kit"):
        sc = get_scenario(name)
        pr = plan(sc)
        for ctrl in ("mpc", "pp"):
            out[name, ctrl] = (sc, track(sc, ctrl, sim=sim, plan_result=pr))
    return out


# the longest files first: with two pytest-xdist workers and a file per worker (`make test`),
# the file that holds the quick validation (about 2 min) starts at once instead of last, and
# the other worker takes the rest; the order of tests within a file is unchanged
LONGEST_FIRST = ("tests/experiments/test_validate.py", "tests/experiments/test_ray.py",
                 "tests/experiments/test_campaign.py")


def pytest_collection_modifyitems(config, items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}

    def key(item) -> int:
        path = item.nodeid.split("::", 1)[0]
        return rank.get(path, len(LONGEST_FIRST))

    items.sort(key=key)  # stable: the collection order within each rank
