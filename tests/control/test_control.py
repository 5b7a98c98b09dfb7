"""MPC matrices and QP, pure pursuit, PID, reference profile."""

import math

import numpy as np
import pytest
from scipy import optimize

from parksuite.control import PID, MPCConfig, MPCController, Observation, Reference, SpeedProfile
from parksuite.control.mpc import linearise, prediction_matrices
from parksuite.models import get_scenario
from parksuite.planner import Path, plan

SC = get_scenario("paper")
V = SC.vehicle


def bicycle(state, u, l, dt):
    x, y, th = state
    v, d = u
    return np.array([x + dt * v * math.cos(th), y + dt * v * math.sin(th),
                     th + dt * v * math.tan(d) / l])


@pytest.mark.parametrize("np_,nc", [(46, 9), (25, 5), (10, 10), (7, 1)])
def test_prediction_matrices_equal_bruteforce_rollout(np_, nc):
    rng = np.random.default_rng(np_)
    ref_state = np.array([1.0, 2.0, rng.uniform(-1, 1)])
    ref_u = np.array([-1.0, rng.uniform(-0.5, 0.5)])
    a, ak, bk = linearise(ref_state, ref_u, V.wheelbase, 0.05)
    psi, theta = prediction_matrices(a, bk, 0.05, np_, nc)
    # brute force: Eq. (28) rolled out step by step with the augmented matrices
    at = np.block([[ak, bk], [np.zeros((2, 3)), np.eye(2)]])
    bt = np.vstack([bk, np.eye(2)])
    phi0 = rng.normal(size=5)
    du = rng.normal(size=(nc, 2))
    phi, outs = phi0.copy(), []
    for k in range(np_):
        phi = at @ phi + bt @ (du[k] if k < nc else np.zeros(2))
        outs.append(phi[:3].copy())
    assert psi @ phi0 + theta @ du.ravel() == pytest.approx(np.concatenate(outs), abs=1e-10)
    # and the explicit matrix powers of Eq. (32)
    c = np.hstack([np.eye(3), np.zeros((3, 2))])
    psi_pow = np.vstack([c @ np.linalg.matrix_power(at, r) for r in range(1, np_ + 1)])
    assert psi == pytest.approx(psi_pow, abs=1e-10)
    # the structured cost equals the explicit products of Eq. (34)
    from parksuite.control.mpc import condensed_cost

    q = np.array([10.0, 10.0, 5.0])
    qbar = np.tile(q, np_)
    h, g = condensed_cost(a, bk, 0.05, np_, nc, q, phi0)
    assert h == pytest.approx(theta.T @ (qbar[:, None] * theta), rel=1e-12, abs=1e-12)
    assert g == pytest.approx(theta.T @ (qbar * (psi @ phi0)), rel=1e-12, abs=1e-12)


def test_linearised_step_matches_nonlinear_to_second_order():
    ref_state = np.array([3.0, 2.0, 0.3])
    ref_u = np.array([-1.0, 0.35])
    _, ak, bk = linearise(ref_state, ref_u, V.wheelbase, 0.05)
    direction = np.array([0.02, -0.01, 0.03, 0.1, -0.05])
    errs = []
    for h in (1.0, 0.5, 0.25):
        dx, du = h * direction[:3], h * direction[3:]
        exact = bicycle(ref_state + dx, ref_u + du, V.wheelbase, 0.05) - bicycle(
            ref_state, ref_u, V.wheelbase, 0.05)
        errs.append(np.abs(exact - (ak @ dx + bk @ du)).max())
    # remainder is O(h^2): halving the perturbation quarters it
    assert errs[1] / errs[0] == pytest.approx(0.25, abs=0.02)
    assert errs[2] / errs[1] == pytest.approx(0.25, abs=0.02)


def _controller(cfg=None):
    pr = plan(SC)
    ref = Reference(pr.path, SC.speed, 0.5, V.wheelbase)
    return pr, MPCController(ref, wheelbase=V.wheelbase, max_steer=V.max_steer,
                             max_steer_rate=V.max_steer_rate, max_accel=V.max_accel,
                             config=cfg)


def _constraint_matrix(nc):
    eye = np.eye(2 * nc)
    cum = np.kron(np.tril(np.ones((nc, nc))), np.eye(2))
    col = np.ones((2 * nc, 1))
    return np.block([[eye, np.zeros((2 * nc, 1))], [cum, -col], [cum, col],
                     [np.zeros((1, 2 * nc)), np.ones((1, 1))]])


@pytest.mark.parametrize("i,offset,steer", [(300, 0.01, 0.2), (150, -0.05, -0.4),
                                            (500, 0.1, 0.5)])
def test_qp_matches_independent_dense_solve(i, offset, steer):
    pr, mpc = _controller()
    obs = Observation(0.0, pr.path.x[i], pr.path.y[i] + offset, pr.path.yaw[i], -0.9, steer)
    mpc.ref._last = i
    mpc.step(obs)
    qp = mpc.last_qp
    h, g, lo, hi = qp["H"], qp["g"], qp["l"], qp["u"]
    amat = _constraint_matrix(mpc.cfg.nc)
    fl, fu = np.isfinite(lo), np.isfinite(hi)
    cons = [{"type": "ineq", "fun": lambda z: amat[fl] @ z - lo[fl], "jac": lambda z: amat[fl]},
            {"type": "ineq", "fun": lambda z: hi[fu] - amat[fu] @ z,
             "jac": lambda z: -amat[fu]}]
    ref = optimize.minimize(lambda z: 0.5 * z @ h @ z + g @ z, np.zeros(h.shape[0]),
                            jac=lambda z: h @ z + g, constraints=cons, method="SLSQP",
                            options={"ftol": 1e-13, "maxiter": 1000})
    assert ref.success
    assert mpc._plan[:2] == pytest.approx(ref.x[:2], abs=1e-6)


@pytest.mark.parametrize("i,offset,steer,np_,nc", [(300, 0.01, 0.2, 46, 9),
                                                  (150, -0.05, -0.4, 25, 5),
                                                  (600, 0.1, 0.5, 12, 12)])
def test_qp_data_equal_the_paper_form(i, offset, steer, np_, nc):
    """The QP the controller hands OSQP equals Eqs. (32)-(36) written out densely: H and g
    from Psi and Theta, the increment boxes and the softened absolute bounds."""
    cfg = MPCConfig(np_=np_, nc=nc)
    pr, mpc = _controller(cfg)
    obs = Observation(0.0, pr.path.x[i], pr.path.y[i] + offset, pr.path.yaw[i] + 0.02, -0.9,
                      steer)
    mpc.ref._last = i
    mpc.step(obs)  # the first step: u(k-1) is the measured (v, steer), u_r(k-1) = u_r(k)
    qp = mpc.last_qp
    # the same QP from the dense matrices, with the numpy reference horizon
    ref = Reference(pr.path, SC.speed, 0.5, V.wheelbase)
    ref._last = i
    _, s, _ = ref.nearest(obs.x, obs.y)
    xr, ur = ref.horizon(s, nc, cfg.dt)
    a, _, bk = linearise(xr[0], ur[0], V.wheelbase, cfg.dt)
    yaw_err = (obs.yaw - xr[0, 2] + math.pi) % (2 * math.pi) - math.pi
    u_err = np.array([obs.v, steer]) - ur[0]
    phi = np.array([obs.x - xr[0, 0], obs.y - xr[0, 1], yaw_err, *u_err])
    psi, theta = prediction_matrices(a, bk, cfg.dt, np_, nc)
    qbar = np.tile(cfg.q, np_)
    h = np.zeros((2 * nc + 1, 2 * nc + 1))
    h[:-1, :-1] = 2 * (theta.T @ (qbar[:, None] * theta) + np.diag(np.tile(cfg.r, nc)))
    h[-1, -1] = 2 * cfg.rho
    g = np.concatenate([2 * theta.T @ (qbar * (psi @ phi)), [0.0]])
    scale = np.abs(h).max()
    assert qp["H"] == pytest.approx(h, abs=1e-12 * scale)
    assert qp["g"] == pytest.approx(g, abs=1e-12 * max(np.abs(g).max(), 1.0))
    du_max = np.tile([V.max_accel * cfg.dt, V.max_steer_rate * cfg.dt], nc)
    u_max = np.tile([cfg.v_max, V.max_steer], nc)
    dref = (ur[:nc] - np.vstack([ur[:1], ur[: nc - 1]])).ravel()
    base = (ur[:nc] + u_err).ravel()
    m = 2 * nc
    assert qp["l"][:m] == pytest.approx(-du_max - dref, abs=1e-12)
    assert qp["u"][:m] == pytest.approx(du_max - dref, abs=1e-12)
    assert np.all(qp["l"][m: 2 * m] == -np.inf)
    assert qp["u"][m: 2 * m] == pytest.approx(u_max - base, abs=1e-12)
    assert qp["l"][2 * m: 3 * m] == pytest.approx(-u_max - base, abs=1e-12)
    assert np.all(qp["u"][2 * m: 3 * m] == np.inf)
    assert (qp["l"][-1], qp["u"][-1]) == (0.0, cfg.slack_max)


def _straight_path(length=8.0, y0=0.0, curvature=0.0):
    # reversing along -x from x = length; constant curvature of y(x) as an arc
    ds = 0.01
    s = np.arange(0.0, length + 1e-9, ds)
    if curvature == 0.0:
        x = length - s
        y = np.full_like(s, y0)
        yaw = np.zeros_like(s)
    else:
        r = 1.0 / curvature
        phi = s / r  # travelled angle; circle centred at (0, y0 + r) tangent to y = y0 at x=0
        x = length - r * np.sin(phi)
        y = y0 + r - r * np.cos(phi)
        yaw = -phi  # tangent of y(x) faces +x
    kappa = np.full_like(s, curvature)
    return Path(x=x, y=y, yaw=yaw, kappa=kappa, s=s)


@pytest.mark.parametrize("controller", ["mpc", "pp"])
@pytest.mark.parametrize("curvature", [0.0, 0.1])
def test_converges_from_offset_start(controller, curvature):
    from parksuite.control import PurePursuit
    from parksuite.sim.batch import run_closed_loop
    from parksuite.sim.kinematic import KinematicLoopPlant

    path = _straight_path(curvature=curvature)
    assert np.hypot(np.diff(path.x), np.diff(path.y)) == pytest.approx(0.01, rel=1e-6)
    if curvature:  # the arc's curvature as y(x) must be what the samples say
        dydx = np.gradient(path.y, path.x)
        k = np.gradient(dydx, path.x) / (1 + dydx**2) ** 1.5
        assert np.median(k[5:-5]) == pytest.approx(curvature, rel=1e-3)
    ref = Reference(path, -1.0, 0.5, V.wheelbase)
    if controller == "mpc":
        ctrl = MPCController(ref, wheelbase=V.wheelbase, max_steer=V.max_steer,
                             max_steer_rate=V.max_steer_rate, max_accel=V.max_accel)
    else:
        # -0.8 m: from a 0.2 m offset the paper's -0.5 m saturates the steering into a limit
        # cycle (0.25 m amplitude), and previews of 1.5 m or more converge too slowly for 8 m
        ctrl = PurePursuit(ref, wheelbase=V.wheelbase, max_steer=V.max_steer, preview=-0.8)
    # no obstacles: a scenario whose slot is far away
    import dataclasses

    from parksuite.models import Slot

    sc = dataclasses.replace(SC, slot=Slot(length=7.0, depth=2.5))
    plant = KinematicLoopPlant(sc, (path.x[0], path.y[0] + 0.2, 0.0))
    plant._obstacles = ()
    plant.clearance = lambda: (1.0, "none")
    res = run_closed_loop(plant, ctrl, Reference(path, -1.0, 0.5, V.wheelbase),
                          goal=(path.x[-1], path.y[-1]))
    lat = np.abs(res.series["lat_err"])
    assert lat[0] == pytest.approx(0.2, abs=1e-3)
    assert res.status.value == "ok"
    # converged to within 5 mm over the second half of the path (pure pursuit keeps a small
    # curvature-dependent offset on an arc, about kappa ld^2 / 2 ~ 1 cm here at most)
    late = res.series["s"] > 0.5 * path.length
    assert lat[late].max() < 0.005
    assert lat[late].max() < 0.05 * lat[0]


def test_speed_profile_is_consistent():
    prof = SpeedProfile(length=7.3, cruise=1.0, accel=0.5)
    t = np.linspace(0, prof.duration, 20001)
    s, v = prof.s_and_speed(t)
    assert s[-1] == pytest.approx(7.3, abs=1e-12)
    assert np.trapezoid(v, t) == pytest.approx(7.3, rel=1e-6)
    assert v.max() == pytest.approx(1.0)
    for si in (0.0, 0.3, 3.0, 7.0, 7.3):
        assert prof.s_at(prof.t_at(si)) == pytest.approx(si, abs=1e-9)
    short = SpeedProfile(length=0.5, cruise=1.0, accel=0.5)  # triangular
    assert short.s_at(short.duration) == pytest.approx(0.5)


def test_lateral_error_sign():
    path = _straight_path()
    ref = Reference(path, -1.0, 0.5, V.wheelbase)
    # the car faces +x, its left is +y
    assert ref.nearest(4.0, 0.3)[2] == pytest.approx(0.3)
    ref.reset()
    assert ref.nearest(4.0, -0.2)[2] == pytest.approx(-0.2)


def test_pid_tracks_and_does_not_wind_up():
    pid = PID(kp=2.0, ki=1.0)
    v, dt = 0.0, 0.05
    for _ in range(400):
        u = pid.step(-1.0, v, dt)
        v += dt * (3.0 * u - 0.3 * v)
    assert v == pytest.approx(-1.0, abs=0.02 * 1.0)
    # saturate for a long time, then the error flips: the output must follow within a step
    pid.reset()
    for _ in range(200):
        u = pid.step(100.0, 0.0, dt)
    assert u == 1.0
    assert pid.step(-0.5, 0.0, dt) < 0.0


def test_mpc_config_rejects_bad_horizons():
    with pytest.raises(ValueError, match="Nc"):
        MPCConfig(np_=5, nc=9)
    assert MPCConfig.from_np(46).nc == 9
    assert MPCConfig.from_np(25).nc == 5


def test_pure_pursuit_refuses_a_zero_or_non_finite_preview_and_takes_either_sign():
    from parksuite.control.plugin import PP as PPPlugin
    from parksuite.control.pure_pursuit import PurePursuit

    sc = get_scenario("paper")
    from parksuite.sim.runner import make_reference

    ref = make_reference(sc, plan(sc))
    for bad in (0.0, math.inf, -math.inf, math.nan):
        with pytest.raises(ValueError, match="preview"):
            PurePursuit(ref, wheelbase=2.6, max_steer=0.5, preview=bad)
    for ok in (1.0, -0.5):
        assert PurePursuit(ref, wheelbase=2.6, max_steer=0.5, preview=ok).preview == ok
    assert PPPlugin(ref, sc.vehicle, dt=0.05, ld=0.7).preview == -0.7  # the segment reverses


def test_pure_pursuits_preview_beyond_the_end_extends_the_last_tangent():
    """Past the path's end the preview point runs on along the final tangent, here a line at
    0.3 rad: end + over (cos, sin) of the travel direction."""
    from parksuite.control.pure_pursuit import PurePursuit

    th = 0.3
    s = np.linspace(0.0, 2.0, 201)
    path = Path(x=5.0 - s * math.cos(th), y=-s * math.sin(th), yaw=np.full(s.size, th),
                kappa=np.zeros(s.size), s=s)
    pp = PurePursuit(Reference(path, -0.5, 0.5, 2.6), wheelbase=2.6, max_steer=0.5)
    end = (path.x[-1], path.y[-1])
    for over in (0.0, 0.4):
        px, py = pp._preview_point(2.0 + over)
        assert (px, py) == pytest.approx((end[0] - over * math.cos(th),
                                          end[1] - over * math.sin(th)), abs=1e-9)
