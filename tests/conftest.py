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
