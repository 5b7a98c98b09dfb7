"""Benchmark: one MPC step (Np = 46, Nc = 9: linearise, build, update, solve).

Replays the observations of the paper's kinematic closed loop through
- parksuite's controller (one OSQP object, ``update()`` every step), and
- the same QP through cvxpy built the usual way (a new Problem every step, solved by OSQP),
and prints medians, their ratio, the build / OSQP share, and the first-move accuracy at OSQP's
default tolerance and at the chosen one against a tight interior-point (Clarabel) solve.
Needs the ``bench`` extra (cvxpy).
"""

from __future__ import annotations

import statistics
import time

import cvxpy as cp
import numpy as np

from parksuite.control import MPCConfig, Observation
from parksuite.models import get_scenario
from parksuite.planner import plan
from parksuite.sim import make_controller, track
from parksuite.sim.request import TrackRequest


def _observations() -> tuple[list[Observation], object]:
    sc = get_scenario("paper")
    pr = plan(sc)
    s = track(TrackRequest(sc, "mpc", plan_result=pr)).series
    obs = [Observation(t, x, y, th, v, d) for t, x, y, th, v, d in
           zip(s["t"], s["x"], s["y"], s["yaw"], s["v"], s["steer"], strict=True)]
    return obs, (sc, pr)


def _constraint_matrix(nc: int) -> np.ndarray:
    cum = np.kron(np.tril(np.ones((nc, nc))), np.eye(2))
    col = np.ones((2 * nc, 1))
    return np.block([[np.eye(2 * nc), np.zeros((2 * nc, 1))], [cum, -col], [cum, col],
                     [np.zeros((1, 2 * nc)), np.ones((1, 1))]])


def _cvxpy_solve(qp: dict, amat: np.ndarray, solver: str, **opts) -> np.ndarray:
    h, g, lo, hi = qp["H"], qp["g"], qp["l"], qp["u"]
    z = cp.Variable(h.shape[0])
    fl, fu = np.isfinite(lo), np.isfinite(hi)
    prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(h)) + g @ z),
                      [amat[fl] @ z >= lo[fl], amat[fu] @ z <= hi[fu]])
    prob.solve(solver=solver, **opts)
    return z.value


def main() -> None:
    observations, (sc, pr) = _observations()
    cfg = MPCConfig()
    amat = _constraint_matrix(cfg.nc)

    # --- parksuite step, replayed (warm-started, as in the loop)
    ctrl = make_controller("mpc", sc, pr)
    step_times, build_times, qps, iters = [], [], [], []
    for _ in range(3):
        ctrl.reset()
        for ob in observations:
            t0 = time.perf_counter()
            ctrl.step(ob)
            step_times.append(time.perf_counter() - t0)
            iters.append(ctrl._ext.info.iter)
            qps.append({k: v.copy() for k, v in ctrl.last_qp.items()})
    ctrl.reset()
    u_prev = None
    for ob in observations:
        up = np.array([ob.v, ob.steer]) if u_prev is None else u_prev
        t0 = time.perf_counter()
        ctrl.build_qp(ob, (float(up[0]), float(up[1])), None)
        build_times.append(time.perf_counter() - t0)
        u_prev = up
    qps = qps[: len(observations)]
    med_step = statistics.median(step_times)
    med_build = statistics.median(build_times)

    # --- cvxpy, built the usual way every step
    cvx_times = []
    for qp in qps[::4]:
        t0 = time.perf_counter()
        _cvxpy_solve(qp, amat, "OSQP", eps_abs=cfg.eps, eps_rel=cfg.eps, max_iter=cfg.max_iter)
        cvx_times.append(time.perf_counter() - t0)
    med_cvx = statistics.median(cvx_times)

    # --- first-move accuracy against a tight interior-point solve
    refs = [_cvxpy_solve(qp, amat, "CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10,
                         tol_feas=1e-10) for qp in qps[::2]]
    errors = {}
    for eps in (1e-3, cfg.eps):
        c = make_controller("mpc", sc, pr, mpc_config=MPCConfig(eps=eps))
        worst = 0.0
        for qp, ref in zip(qps[::2], refs, strict=True):
            c._solver.update(Px=qp["H"][c._p_rows, c._p_cols], q=qp["g"], l=qp["l"], u=qp["u"])
            x = c._solver.solve(raise_error=False).x
            worst = max(worst, float(np.abs(x[:2] - ref[:2]).max()))
        errors[eps] = worst

    print(f"MPC step, Np = {cfg.np_}, Nc = {cfg.nc}, {len(observations)} closed-loop states")
    print(f"  parksuite step (linearise, build, update, solve): median {med_step * 1e3:.3f} ms"
          "   (target <= 0.25 ms)")
    print(f"    of which building matrices: {med_build * 1e3:.3f} ms "
          f"({100 * med_build / med_step:.0f} %), OSQP update + solve: "
          f"{(med_step - med_build) * 1e3:.3f} ms ({100 * (1 - med_build / med_step):.0f} %)")
    print(f"    OSQP iterations per step: median {statistics.median(iters):.0f}, "
          f"max {max(iters)}")
    print(f"  cvxpy, Problem rebuilt each step: median {med_cvx * 1e3:.3f} ms")
    print(f"  ratio cvxpy / parksuite: {med_cvx / med_step:.1f} x   (target >= 20 x)")
    for eps, err in errors.items():
        print(f"  first-move error vs Clarabel 1e-10 at OSQP eps {eps:.0e}: {err:.2e}")


if __name__ == "__main__":
    main()
