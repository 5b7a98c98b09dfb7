"""The MPC's use of OSQP's private solver path, its soft-bound and fallback records, and the
checks that tie its settings to the loop."""

from __future__ import annotations

import dataclasses

import pytest

from parksuite.control import MPCConfig
from parksuite.control.osqp_ext import OSQP_TESTED, ext_solver
from parksuite.models import get_scenario
from parksuite.planner import plan
from parksuite.sim.request import TrackRequest
from parksuite.sim.runner import make_controller, track


def test_osqp_private_path_is_there():
    """Fails with the reason if an osqp upgrade removes the ext solver the MPC drives."""
    import importlib.metadata as md

    version = md.version("osqp")
    assert version.startswith(OSQP_TESTED + "."), (
        f"osqp {version} installed; the MPC is tested against {OSQP_TESTED}.x (pyproject bound)")
    sc = get_scenario("paper")
    ctrl = make_controller("mpc", sc, plan(sc))
    for attr in ("update_data_vec", "update_data_mat", "solve", "info", "solution"):
        assert hasattr(ctrl._ext, attr), f"osqp {version}: OSQP()._solver.{attr} is gone"


def test_a_missing_private_path_is_a_clear_error():
    class NoExt:
        pass

    with pytest.raises(RuntimeError, match=r"osqp .*private ext solver.*osqp>=1\.1,<1\.2"):
        ext_solver(NoExt())


def test_nominal_run_uses_no_slack_no_clamp_no_fallback():
    res = track(TrackRequest(get_scenario("paper"), "mpc"))
    m = res.metrics
    assert m["mpc_clamps"] == 0 and m["mpc_fallbacks"] == 0
    assert m["mpc_slack_steps"] == 0 and m["mpc_slack_max"] == 0.0


def test_steering_bound_shows_as_slack_or_clamp():
    """A car whose steer limit (0.45 rad) is below what the paper's path needs (0.52 rad at its
    sharpest): the MPC's soft steering bound is used, and every excess is clamped."""
    sc = get_scenario("paper")
    pr = plan(sc)
    weak = dataclasses.replace(sc, vehicle=dataclasses.replace(sc.vehicle, max_steer=0.45))
    res = track(TrackRequest(weak, "mpc", plan_result=pr))
    m = res.metrics
    assert m["mpc_slack_steps"] > 0 and m["mpc_clamps"] > 0
    assert m["mpc_clamps"] <= m["mpc_slack_steps"]  # only a softened bound lets u past it
    assert res.series["steer_cmd"].max() <= 0.45 + 1e-12  # the clamp held the hard limit
    # the soft bound |delta| <= delta_max + eps: the largest excess clamped is the slack used
    assert m["mpc_clamp_max"] == pytest.approx(m["mpc_slack_max"], abs=1e-6)


def test_solver_fallbacks_are_counted():
    res = track(TrackRequest(get_scenario("paper"), "mpc", mpc_config=MPCConfig(max_iter=1)))
    assert res.metrics["mpc_fallbacks"] > 0
    assert res.metrics["mpc_fallbacks"] == float((~res.series["solver_ok"].astype(bool)).sum())


def test_mpc_settings_must_match_the_loop():
    sc = get_scenario("paper")
    pr = plan(sc)
    with pytest.raises(ValueError, match="mpc_config.dt"):
        make_controller("mpc", sc, pr, mpc_config=MPCConfig(dt=0.1))
    with pytest.raises(ValueError, match="np_"):
        make_controller("mpc", sc, pr, np_=30, mpc_config=MPCConfig(np_=46, nc=9))
    make_controller("mpc", sc, pr, np_=46, mpc_config=MPCConfig(np_=46, nc=9))  # agree: fine
