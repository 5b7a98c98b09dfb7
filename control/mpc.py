"""Linear time-varying-reference MPC on the kinematic bicycle model (paper section 4.1),
solved with OSQP.

Model (Eq. 1) with state xi = (x, y, yaw) and control u = (v, delta), linearised about the reference
point (Eqs. 21-23). The paper's typos fixed (docs/method.md): B's steering column is v_r / (l cos^2
delta_r) and u is ordered (v, delta). Discretised with A_k = I + T A, B_k = T B (Eqs. 24-25),
augmented with the previous control error (Eqs. 26-29), condensed over Np steps with Nc increments
(Eqs. 30-32). Because A has a single non-zero column and a zero bottom row, A^2 = 0 and every power
has a closed form, (I + T A)^i = I + i T A: :func:`prediction_matrices` builds Psi and Theta from it
without matrix powers (tested against a brute-force rollout), and :func:`condensed_cost` goes one
step further, forming Theta' Q Theta and Theta' Q Psi phi from horizon sums precomputed once per
(Np, Nc), so a step costs the same for any Np (tested against the explicit products). The controller
goes further still: :func:`qp_maps` turns a step's few numbers into OSQP's P, q, l and u with one
matrix product each (tested against the dense QP of Eqs. 32-36).

Cost (Eq. 33): sum_i ||eta(k+i)||_Q^2 + sum_j ||du(k+j)||_R^2 + rho eps^2, with eta the state
error. Constraints: the applied control's increments lie within the steer-rate and
acceleration limits (Eq. 36); the absolute controls lie within |delta| <= delta_max and
|v| <= v_max (Eq. 35), softened by the slack eps >= 0 so the QP is never infeasible when the
reference itself approaches a bound.

Chosen weights (the paper gives none): Q = diag(10, 10, 5) (m^-2, m^-2, rad^-2),
R = diag(0.1, 0.5) ((m/s)^-2, rad^-2), rho = 1000.

Solver settings: a condensed MPC at OSQP's default eps = 1e-3 is not accurate; over the QPs
of the paper's closed loop its first move differed from a tight interior-point solve
(Clarabel, 1e-10) by 1e-3 to 4e-3 (rad or m/s). At eps_abs = eps_rel = 1e-9 (no polishing,
which would print to stdout) the difference is below 1e-9. With OSQP's default
over-relaxation alpha = 1.6 the warm-started solves took a median 45 iterations; with
alpha = 1 (plain ADMM) they take a median 5 (a step where the active set changes, as when
the car stops, up to a few hundred), at the same accuracy, and without Ruiz
scaling an update skips re-scaling the data (the QP is small and well scaled: 1e-9 either
way). Convergence is checked every 5 iterations. An update and solve costs about 15 us, most
of it the KKT refactorisation that a new P needs. benchmarks/bench_mpc.py repeats the accuracy
measurement.
"""

from __future__ import annotations

import math
import time

import numpy as np

from parksuite.control.base import Command, Observation
from parksuite.control.mpc_qp import (  # noqa: F401 - the QP's parts, re-exported for their callers
    OSQP_INF,
    MPCConfig,
    condensed_cost,
    cost_pieces,
    jacobians,
    linearise,
    nc_for,
    prediction_matrices,
    qp_maps,
    structure,
)
from parksuite.control.osqp_ext import OSQP_TESTED, ext_solver  # noqa: F401 - OSQP_TESTED re-exported
from parksuite.control.reference import Reference
from parksuite.control.solve_stats import SolveStats
from parksuite.models.deferred import Deferred

# osqp and scipy.sparse: only an MPC's set-up needs them, not every command's start
osqp = Deferred("osqp")
sp = Deferred("scipy.sparse")

_SOLVED = "solved"


class MPCController:
    """Condensed MPC with one OSQP object, set up once and ``update()``d every step.

    Parameters
    ----------
    reference : Reference
    wheelbase, max_steer, max_steer_rate, max_accel : float
        Vehicle values: m, rad, rad/s, m/s^2.
    config : MPCConfig
    """

    def __init__(self, reference: Reference, *, wheelbase: float, max_steer: float,
                 max_steer_rate: float, max_accel: float,
                 config: MPCConfig | None = None) -> None:
        self.ref = reference
        self.cfg = cfg = config or MPCConfig()
        self.l = wheelbase
        self.u_max = (cfg.v_max, max_steer)
        self.du_max = (max_accel * cfg.dt, max_steer_rate * cfg.dt)
        nc, nz = cfg.nc, 2 * cfg.nc + 1
        self._q = tuple(float(v) for v in cfg.q)
        qp = structure(cfg, self.du_max, self.u_max)
        amat, p0 = qp.amat, qp.p0
        self._p_rows, self._p_cols = qp.p_rows, qp.p_cols
        self._p_indptr, self._p_indices = qp.p_indptr, qp.p_indices
        self._nz = nz
        self._kp, self._kq, self._kb = qp.kp, qp.kq, qp.kb
        self._px = np.empty(self._kp.shape[0])
        self._g = np.empty(nz)
        self._bounds = np.empty(self._kb.shape[0])  # (l, u) of the QP, one buffer
        self._lo, self._hi = self._bounds[: 6 * nc + 1], self._bounds[6 * nc + 1:]
        np.matmul(self._kb, np.r_[np.zeros(self._kb.shape[1] - 1), 1.0], out=self._bounds)
        self._solver = osqp.OSQP()
        self._solver.setup(p0, np.zeros(nz), amat, self._lo, self._hi, verbose=False,
                           eps_abs=cfg.eps, eps_rel=cfg.eps, polishing=False, warm_starting=True,
                           max_iter=cfg.max_iter, check_termination=cfg.check_termination,
                           alpha=cfg.alpha, scaling=cfg.scaling)
        self._ext = ext_solver(self._solver)
        self.reset()

    def reset(self) -> None:
        self.ref.reset()
        self._u_prev: tuple[float, float] | None = None
        self._ur_prev = (0.0, 0.0)
        self._plan = np.zeros(2 * self.cfg.nc)
        self._failures = 0
        self.stats = SolveStats()

    @property
    def last_qp(self) -> dict[str, np.ndarray] | None:
        """The last step's QP as dense arrays: 1/2 z' H z + g' z, l <= A z <= u over
        z = (dU, eps), with OSQP's infinity as +/- inf; None before the first step."""
        if self._u_prev is None:  # no step since the reset
            return None
        nz = self._nz
        upper = sp.csc_matrix((self._px, self._p_indices, self._p_indptr),
                              shape=(nz, nz)).toarray()
        h = upper + np.triu(upper, 1).T
        lo, hi = self._lo.copy(), self._hi.copy()
        lo[lo <= -OSQP_INF], hi[hi >= OSQP_INF] = -np.inf, np.inf
        return {"H": h, "g": self._g.copy(), "l": lo, "u": hi}

    def build_qp(self, obs: Observation, u_prev: tuple[float, float],
                 ur_prev: tuple[float, float] | None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[float, float]]:
        """The QP at this observation in OSQP's form: (P's upper triangle in CSC order, q,
        l, u, the first reference control). The arrays are the controller's own buffers,
        valid until the next call; :attr:`last_qp` gives them densely.

        The cost is 1/2 z' P z + q' z over z = (dU, eps). The control error is taken against
        the moving reference, u~(k+j) = u(k+j) - u_r(k+j), so the applied control is
        u(k+j) = u_r(k+j) + u~(k-1) + sum of increments, and the rate bounds on the applied
        control shift each increment's box by the reference's own change.
        """
        cfg = self.cfg
        nc, dt = cfg.nc, cfg.dt
        _, s, _ = self.ref.nearest(obs.x, obs.y)
        # The reference runs Np samples ahead of the nearest point, but with the Jacobians
        # frozen there (Eq. 25) only its first state and its controls over the Nc moves enter
        # the QP: the predicted errors are relative to the moving reference by construction.
        (xr, yr, yawr), ur = self.ref.lookahead(s, nc, dt)
        ur0 = (ur[0], ur[1])
        if ur_prev is None:
            ur_prev = ur0
        a, b = jacobians(yawr, ur0[0], ur0[1], self.l, dt)
        e_v, e_d = u_prev[0] - ur_prev[0], u_prev[1] - ur_prev[1]
        phi = (obs.x - xr, obs.y - yr, (obs.yaw - yawr + math.pi) % (2 * math.pi) - math.pi,
               e_v, e_d)
        blocks, w = cost_pieces(a, b, dt, self._q, phi)
        np.matmul(self._kp, np.array(blocks), out=self._px)
        np.matmul(self._kq, np.array(w), out=self._g)
        # bounds from (u_r(k-1), u_r(k..k+Nc-1) interleaved, u~(k-1), 1)
        np.matmul(self._kb, np.array([*ur_prev, *ur, e_v, e_d, 1.0]), out=self._bounds)
        px, lo, hi = self._px, self._lo, self._hi
        return px, self._g, lo, hi, ur0

    def step(self, obs: Observation) -> Command:
        """One control step: linearise, build, update, solve; never returns NaN."""
        t0 = time.perf_counter()
        first = self._u_prev is None
        u_prev = (obs.v, obs.steer) if first else self._u_prev
        px, g, lo, hi, ur0 = self.build_qp(obs, u_prev, None if first else self._ur_prev)
        # OSQP's ext solver directly: the Python wrapper's per-call checks and caches cost
        # ~20 us a step, more than the solve itself; the data are already validated here.
        ext = self._ext
        ext.update_data_vec(q=g, l=lo, u=hi)
        ext.update_data_mat(P_x=px, P_i=None, A_x=None, A_i=None)
        ext.solve()
        info = ext.info
        status = info.status
        x = ext.solution.x
        ok = status == _SOLVED and math.isfinite(float(x.sum()))
        st = self.stats
        st.steps += 1
        if ok:
            self._plan = x[:-1].copy()
            self._failures = 0
            slack = float(x[-1])
            if slack > 1e-9:
                st.slack_steps += 1
                st.slack_max = max(st.slack_max, slack)
        else:  # the shifted previous plan: its next increment, then hold
            self._plan = np.concatenate([self._plan[2:], np.zeros(2)])
            self._failures += 1
            st.fallbacks += 1
        ur_prev = ur0 if first else self._ur_prev
        (v_max, steer_max), plan = self.u_max, self._plan
        v = ur0[0] + (u_prev[0] - ur_prev[0]) + float(plan[0])
        d = ur0[1] + (u_prev[1] - ur_prev[1]) + float(plan[1])
        u = (min(max(v, -v_max), v_max), min(max(d, -steer_max), steer_max))
        excess = float(max(abs(v) - v_max, abs(d) - steer_max))
        if excess > 0.0:  # the soft bounds let the output past a hard limit: clamped
            st.clamps += 1
            st.clamp_max = max(st.clamp_max, excess)
        self._u_prev, self._ur_prev = u, ur0
        ms = (time.perf_counter() - t0) * 1e3
        return Command(steer=u[1], speed=u[0], solver_status=status,
                       solver_code=int(info.status_val), solve_ms=ms, failed=not ok,
                       give_up=self._failures >= self.cfg.max_failures)
