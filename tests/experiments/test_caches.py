"""The per-process caches that let a campaign's runs share work (a compiled MuJoCo model, the
plan of an unchanged start, the replan from a believed start, the search's manoeuvre, the MPC's
fixed QP): the same inputs reuse one result, and each input changed alone gives a fresh one."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from parksuite.control.mpc_qp import MPCConfig
from parksuite.control.mpc_qp import structure as _structure
from parksuite.experiments.campaign.runner import cached_plan
from parksuite.models import get_scenario
from parksuite.planner.planners import cached_search
from parksuite.planner.search.search import SearchConfig
from parksuite.sim.physics.mujoco_plant import _compiled
from parksuite.sim.runner import _replan

KIT = get_scenario("apollo-kit")


def _slot(sc, **kw):
    return dataclasses.replace(sc, slot=dataclasses.replace(sc.slot, **kw))


def test_a_compiled_model_is_reused_and_rebuilt_for_a_changed_scene():
    a = _compiled(KIT)
    assert _compiled(dataclasses.replace(KIT)) is a  # equal scenario: the cached model
    deeper = _compiled(_slot(KIT, kerb_height=KIT.slot.kerb_height + 0.05))
    assert deeper is not a
    kerb = [m.geom_size[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "kerb"), 2]
            for m in (a, deeper)]
    assert kerb[1] == pytest.approx(kerb[0] + 0.025)  # the new kerb: half its height more


def test_a_plan_is_reused_for_its_start_and_made_anew_for_a_moved_one():
    a = cached_plan(KIT, 0)
    assert cached_plan(dataclasses.replace(KIT), 0) is a
    moved = KIT.with_start((KIT.start[0] + 0.02, KIT.start[1]))
    b = cached_plan(moved, 0)
    assert b is not a and b.start[0] == pytest.approx(a.start[0] + 0.02)
    assert cached_plan(KIT, 1) is not a  # another seed: another annealing


def test_a_replan_is_keyed_on_every_input():
    xy, yaw = (KIT.start[0] + 0.01, KIT.start[1]), 0.0
    a = _replan(KIT, xy, yaw, "paper", 0)
    assert _replan(KIT, xy, yaw, "paper", 0) is a
    for args in ((KIT, (xy[0] + 0.005, xy[1]), yaw, "paper", 0),
                 (KIT, xy, yaw, "paper", 1),
                 (_slot(KIT, length=KIT.slot.length + 0.1), xy, yaw, "paper", 0)):
        assert _replan(*args) is not a


def test_the_search_is_keyed_on_its_configuration():
    sc = get_scenario("paper")
    start, goal = (*sc.start, 0.0), (*sc.goal, 0.0)
    cfg = SearchConfig().for_scenario(sc)
    a = cached_search(sc, start, goal, cfg)
    assert cached_search(sc, start, goal, dataclasses.replace(cfg)) is a
    b = cached_search(sc, start, goal, dataclasses.replace(cfg, margin_m=cfg.margin_m + 0.01))
    assert b is not a
    c = cached_search(_slot(sc, length=sc.slot.length + 0.3), start, goal, cfg)
    assert c is not a and c is not b


def test_the_mpc_structure_is_shared_alike_and_rebuilt_for_a_changed_limit():
    cfg = MPCConfig()
    a = _structure(cfg, (0.1, 0.05), (2.0, 0.6))
    assert _structure(MPCConfig(), (0.1, 0.05), (2.0, 0.6)) is a
    b = _structure(cfg, (0.1, 0.04), (2.0, 0.6))  # a slower steering rate
    assert b is not a and not np.array_equal(a.kb, b.kb)
    c = _structure(dataclasses.replace(cfg, nc=cfg.nc + 1), (0.1, 0.05), (2.0, 0.6))
    assert c.kp.shape != a.kp.shape
    with pytest.raises(ValueError):  # shared, so read-only
        a.kb[0, 0] = 1.0
