"""The condensed QP of the linear MPC (:mod:`parksuite.control.mpc`, paper Eqs. 21-36): its
settings, the linearisation about the reference, the horizon sums, the condensed cost, the
prediction matrices, and the constant maps from a step's few numbers to OSQP's data, built once per
process for each (settings, limits) (:func:`structure`). The module docstring of
:mod:`parksuite.control.mpc` gives the derivation and the chosen weights.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from parksuite.models.deferred import Deferred
from parksuite.models.paper_numbers import PAPER_NC, PAPER_NP

sp = Deferred("scipy.sparse")  # only an MPC's set-up needs it, not every command's start

OSQP_INF = 1e30  # OSQP_INFTY


def nc_for(np_: int) -> int:
    """The paper's control horizon for a prediction horizon: Nc = round(0.2 Np) (Eq. 38), at
    least 1."""
    return max(1, round(0.2 * np_))

@dataclass(frozen=True)
class MPCConfig:
    """MPC settings. Units: s, m, rad; weights as in the module docstring."""

    np_: int = PAPER_NP  # prediction horizon Np, steps
    nc: int = PAPER_NC  # control horizon Nc, steps
    dt: float = 0.05  # sample time T, s
    q: tuple[float, float, float] = (10.0, 10.0, 5.0)
    r: tuple[float, float] = (0.1, 0.5)
    rho: float = 1000.0
    slack_max: float = 1.0  # upper bound of the slack eps, in the units of the bound it relaxes
    v_max: float = 2.0  # |v| bound, m/s
    eps: float = 1e-9  # OSQP eps_abs = eps_rel
    check_termination: int = 5  # OSQP iterations between convergence checks
    alpha: float = 1.0  # OSQP's ADMM relaxation (its default 1.6 takes 3x the iterations here)
    scaling: int = 0  # OSQP's Ruiz scaling passes (0: off; see the module docstring)
    max_iter: int = 4000
    max_failures: int = 5  # consecutive solver failures before the run ends

    def __post_init__(self) -> None:
        if self.np_ < 1 or self.nc < 1 or self.nc > self.np_:
            raise ValueError(f"np/nc: need 1 <= Nc <= Np, got Np={self.np_}, Nc={self.nc}")
        if not self.dt > 0:
            raise ValueError(f"dt: must be positive seconds, got {self.dt}")

    @classmethod
    def from_np(cls, np_: int, **kw) -> MPCConfig:
        """Np with Nc = round(0.2 Np) (Eq. 38)."""
        return cls(np_=int(np_), nc=nc_for(int(np_)), **kw)


def jacobians(yaw: float, v: float, delta: float, wheelbase: float,
              dt: float) -> tuple[tuple[float, float, float], tuple[float, ...]]:
    """Continuous A's yaw column a = (a0, a1, a2) and the discrete B_k row by row
    (b00, b01, b10, b11, b20, b21), as floats, at the reference (yaw, v, delta)."""
    c = math.cos(delta)
    a = (-v * math.sin(yaw), v * math.cos(yaw), 0.0)
    b = (dt * math.cos(yaw), 0.0, dt * math.sin(yaw), 0.0, dt * math.tan(delta) / wheelbase,
         dt * v / (wheelbase * c * c))
    return a, b


def linearise(ref_state: np.ndarray, ref_u: np.ndarray, wheelbase: float,
              dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous A's non-zero column a (3,), and discrete A_k (3, 3), B_k (3, 2)."""
    a, b = jacobians(float(ref_state[2]), float(ref_u[0]), float(ref_u[1]), wheelbase, dt)
    a = np.array(a)
    ak = np.eye(3)
    ak[:, 2] += dt * a
    return a, ak, np.array(b).reshape(3, 2)


@functools.lru_cache(maxsize=64)
def _layout(np_: int, nc: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Cached index arrays of the condensed matrices for (Np, Nc)."""
    r = np.arange(1, np_ + 1, dtype=float)
    i = np.arange(np_, dtype=float)
    # Theta block (row r-1, column j) holds M[r - 1 - j], or zero (index np_) above the diagonal
    blk = np.arange(np_)[:, None] - np.arange(nc)[None, :]
    blk = np.where(blk >= 0, blk, np_)
    # element (3 row + a, 2 col + b) of Theta -> flat index into the padded (np_ + 1, 3, 2) stack
    rows = np.arange(3 * np_)
    cols = np.arange(2 * nc)
    flat = (blk[rows[:, None] // 3, cols[None, :] // 2] * 6 + (rows[:, None] % 3) * 2
            + (cols[None, :] % 2))
    return r, i, flat, np.zeros((np_ + 1, 3, 2))


@functools.lru_cache(maxsize=64)
def _sums(np_: int, nc: int, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Horizon sums that make the condensed cost independent of Np at run time.

    Theta's block (r, j) is alpha_i B_k + beta_i (A_c B_k) with i = r - 1 - j,
    alpha_i = i + 1, beta_i = T i (i + 1) / 2 (zero for i < 0), and A_c B_k = a b2' (b2 the
    yaw row of B_k). With the same Q at every step, Theta' Q Theta and Theta' Q E reduce to
    the (Nc, Nc) sums S below and the (3, Nc) sums T over the free response's coefficients
    (1, r, r (r - 1)).
    """
    r = np.arange(1, np_ + 1, dtype=float)
    i = r[:, None] - 1.0 - np.arange(nc, dtype=float)[None, :]
    alpha = np.where(i >= 0, i + 1.0, 0.0)
    beta = np.where(i >= 0, 0.5 * dt * i * (i + 1.0), 0.0)
    s = np.stack([alpha.T @ alpha, alpha.T @ beta, beta.T @ alpha, beta.T @ beta])
    coef = np.stack([np.ones_like(r), r, r * (r - 1.0)])  # (3, Np)
    return s, coef @ alpha, coef @ beta


def condensed_cost(a: np.ndarray, bk: np.ndarray, dt: float, np_: int, nc: int, q: np.ndarray,
                   phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Theta' Q Theta, Theta' Q Psi phi) without forming Theta or Psi (see :func:`_sums`).

    ``a`` and ``bk`` are the bicycle model's (see :func:`linearise`): the products skip
    their structural zeros (a[2], bk[0, 1], bk[1, 1]). ``q`` is the diagonal of Q (3,); the
    results are (2 Nc, 2 Nc) and (2 Nc,). The 2x2 and 3-vector pieces are formed in scalar
    arithmetic: at this size numpy's per-call cost dominates.
    """
    s_flat, t_alpha, t_beta = _sums_flat(np_, nc, dt)
    blocks, w = cost_pieces(tuple(a.tolist()), tuple(bk.ravel().tolist()), dt,
                             tuple(q.tolist()), tuple(phi.tolist()))
    blocks, w = np.array(blocks[:16]).reshape(4, 4), np.array(w).reshape(6, 2)
    h = (s_flat @ blocks).reshape(nc, nc, 2, 2).transpose(0, 2, 1, 3).reshape(2 * nc, 2 * nc)
    return h, (np.hstack([t_alpha, t_beta]) @ w).ravel()


def cost_pieces(a: tuple[float, float, float], b: tuple[float, ...], dt: float,
                 q: tuple[float, float, float], phi: tuple[float, ...]
                 ) -> tuple[list[float], list[float]]:
    """The per-step pieces of :func:`condensed_cost`, in scalar arithmetic (at this size
    numpy's per-call cost dominates).

    Returns ``blocks`` (the (4, 4) matrix row by row, then 1.0) and ``w`` (the (6, 2) matrix
    row by row), flat lists, with Theta' Q Theta = S @ blocks (block (j, k) in row j Nc + k,
    row by row) and Theta' Q Psi phi = [T_alpha | T_beta] @ w, S and T the horizon sums of
    :func:`_sums_flat`.
    """
    # B_k's speed column is (T cos yaw, T sin yaw, T tan(delta) / l) and its steer column
    # (0, 0, T v / (l cos^2 delta)); A's yaw column has no yaw entry (a2 = 0). The zeros are
    # dropped from the products below.
    b00, _, b10, _, b20, b21 = b
    a0, a1, _ = a
    q0, q1, q2 = q
    # B' Q B, B' Q a, a' Q a (B' Q a's steer entry is zero)
    bqb00 = q0 * b00 * b00 + q1 * b10 * b10 + q2 * b20 * b20
    bqb01 = q2 * b20 * b21
    bqb11 = q2 * b21 * b21
    bqa0 = q0 * b00 * a0 + q1 * b10 * a1
    aqa = q0 * a0 * a0 + q1 * a1 * a1
    blocks = [
        bqb00, bqb01, bqb01, bqb11,  # B' Q B
        bqa0 * b20, bqa0 * b21, 0.0, 0.0,  # (B' Q a) b2'
        bqa0 * b20, 0.0, bqa0 * b21, 0.0,  # b2 (a' Q B)
        aqa * b20 * b20, aqa * b20 * b21, aqa * b21 * b20, aqa * b21 * b21,  # b2 a'Qa b2'
        1.0,  # picks the constant part of P (see qp_maps)
    ]
    e0, e1, e2, u0, u1 = phi
    # free response coefficients (1, r, r (r - 1)) of the three state errors, each times
    # Q B (-> T_alpha) and times Q a, then b2' (-> T_beta)
    lin0 = dt * e2 * a0 + b00 * u0
    lin1 = dt * e2 * a1 + b10 * u0
    lin2 = b20 * u0 + b21 * u1
    k = 0.5 * dt * lin2
    qb20, qb21 = q2 * b20, q2 * b21  # (Q B)'s yaw row
    w = [q0 * e0 * b00 + q1 * e1 * b10 + qb20 * e2, qb21 * e2,
         q0 * lin0 * b00 + q1 * lin1 * b10 + qb20 * lin2, qb21 * lin2,
         k * (q0 * a0 * b00 + q1 * a1 * b10), 0.0]
    for fqa in (q0 * e0 * a0 + q1 * e1 * a1, q0 * lin0 * a0 + q1 * lin1 * a1,
                k * (q0 * a0 * a0 + q1 * a1 * a1)):
        w += (fqa * b20, fqa * b21)
    return blocks, w


@functools.lru_cache(maxsize=64)
def _sums_flat(np_: int, nc: int, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_sums` laid out for :func:`condensed_cost` and :func:`qp_maps`: S as (Nc^2, 4),
    T as (Nc, 3)."""
    s, t_alpha, t_beta = _sums(np_, nc, dt)
    return (np.ascontiguousarray(s.reshape(4, nc * nc).T), np.ascontiguousarray(t_alpha.T),
            np.ascontiguousarray(t_beta.T))


def _theta(a: np.ndarray, bk: np.ndarray, dt: float, np_: int, nc: int) -> np.ndarray:
    r, i, flat, pad = _layout(np_, nc)
    m = pad.copy()
    m[:np_] = (i + 1)[:, None, None] * bk + (0.5 * dt * i * (i + 1))[:, None, None] * np.outer(
        a, bk[2])
    return m.ravel()[flat]


def prediction_matrices(a: np.ndarray, bk: np.ndarray, dt: float, np_: int,
                        nc: int) -> tuple[np.ndarray, np.ndarray]:
    """Psi (3 Np, 5) and Theta (3 Np, 2 Nc) of Eq. (32) in closed form.

    ``a`` is the yaw column of the continuous A, ``bk`` the discrete B_k. With A_c = a e_3',
    A_k^r = I + r T A_c, so C A~^r = [A_k^r, S_r B_k] with S_r B_k = r B_k + r (r - 1) / 2 T
    A_c B_k, and C A~^i B~ = (i + 1) B_k + i (i + 1) / 2 T A_c B_k.
    """
    r = _layout(np_, nc)[0]
    psi = np.empty((np_, 3, 5))
    psi[:, :, :3] = np.eye(3)
    psi[:, :, 2] += (dt * r)[:, None] * a[None, :]
    psi[:, :, 3:] = r[:, None, None] * bk + (0.5 * dt * r * (r - 1))[:, None, None] * np.outer(
        a, bk[2])
    return psi.reshape(3 * np_, 5), _theta(a, bk, dt, np_, nc)


def qp_maps(cfg: MPCConfig, du_max: tuple[float, float], u_max: tuple[float, float],
            p_rows: np.ndarray, p_cols: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Constant matrices that turn a step's few numbers into OSQP's data with one product each.

    - ``kp`` (nnz(P), 17): P's upper triangle in CSC order (entry e at row ``p_rows[e]``,
      column ``p_cols[e]``) from the 16 entries of :func:`cost_pieces`' blocks and a 1 that
      picks the constant 2 R (diagonal) and 2 rho (slack). P's (2 Nc) square part is
      2 (Theta' Q Theta + R) with Theta' Q Theta's block (j, k) = sum_i S[j Nc + k, i] blocks_i.
    - ``kq`` (2 Nc + 1, 12): q = 2 Theta' Q Psi phi from :func:`cost_pieces`' w; the slack's
      entry is zero.
    - ``kb`` (2 (6 Nc + 1), 2 Nc + 5): the stacked (l, u) from (u_r(k-1), u_r(k + j) for
      j < Nc interleaved (v, delta), u~(k-1), 1): the increment boxes shifted by the
      reference's change, the absolute bounds less the applied control at zero increments
      (u_r(k + j) + u~(k-1)), OSQP's infinity where a side is open, and the slack's box.
    """
    nc, m = cfg.nc, 2 * cfg.nc
    s_flat, t_alpha, t_beta = _sums_flat(cfg.np_, nc, cfg.dt)
    rows, cols = np.asarray(p_rows), np.asarray(p_cols)
    kp = np.zeros((rows.size, 17))
    for e, (r, c) in enumerate(zip(rows, cols, strict=True)):
        if r < m and c < m:
            jk, ab = (r // 2) * nc + c // 2, 2 * (r % 2) + c % 2
            kp[e, ab:16:4] = 2.0 * s_flat[jk]
            if r == c:
                kp[e, 16] = 2.0 * cfg.r[r % 2]
        elif r == m and c == m:
            kp[e, 16] = 2.0 * cfg.rho
    kq = np.zeros((m + 1, 12))
    t = np.hstack([t_alpha, t_beta])  # (Nc, 6)
    for j in range(nc):
        for c in range(2):
            kq[2 * j + c, c::2] = 2.0 * t[j]
    n_rows = 3 * m + 1
    kb = np.zeros((2 * n_rows, m + 5))
    one = m + 4  # column of the constant 1
    du = np.tile(np.asarray(du_max, dtype=float), nc)
    um = np.tile(np.asarray(u_max, dtype=float), nc)
    lo, hi = kb[:n_rows], kb[n_rows:]
    for i in range(m):
        # dref_i = u_r,i - u_r,i-2 (u_r,-2.. -1 = u_r(k-1)): columns 0..1 hold u_r(k-1)
        for side, box in ((lo, -du[i]), (hi, du[i])):
            side[i, 2 + i] -= 1.0
            side[i, i] += 1.0
            side[i, one] = box
        # base_i = u_r,i + u~_(i % 2): hi = u_max - base, lo = -u_max - base
        for side, row, box in ((hi, m + i, um[i]), (lo, 2 * m + i, -um[i])):
            side[row, 2 + i] = -1.0
            side[row, m + 2 + i % 2] = -1.0
            side[row, one] = box
        lo[m + i, one] = -OSQP_INF
        hi[2 * m + i, one] = OSQP_INF
    lo[3 * m, one], hi[3 * m, one] = 0.0, cfg.slack_max
    return kp, kq, kb


@dataclass(frozen=True)
class QPStructure:
    """What an MPC's QP holds fixed for its settings and the car's limits: the constraint
    matrix, P's pattern and first values, and :func:`qp_maps`' matrices (read-only)."""

    amat: sp.csc_matrix
    p0: sp.csc_matrix
    p_rows: np.ndarray
    p_cols: np.ndarray
    p_indptr: np.ndarray
    p_indices: np.ndarray
    kp: np.ndarray
    kq: np.ndarray
    kb: np.ndarray


@functools.lru_cache(maxsize=64)
def structure(cfg: MPCConfig, du_max: tuple[float, float],
               u_max: tuple[float, float]) -> QPStructure:
    """The QP's fixed part, built once per process for each (settings, limits): every input
    is the key, so a changed weight or limit builds anew (a campaign builds 200 MPCs alike)."""
    nc, nz = cfg.nc, 2 * cfg.nc + 1
    # Constraint matrix (constant): [I 0; S -1; S 1; 0 1] with S the cumulative sum.
    eye = sp.eye(2 * nc, format="csc")
    cum = sp.csc_matrix(np.kron(np.tril(np.ones((nc, nc))), np.eye(2)))
    col = sp.csc_matrix(np.ones((2 * nc, 1)))
    zero = sp.csc_matrix((2 * nc, 1))
    amat = sp.vstack([sp.hstack([eye, zero]), sp.hstack([cum, -col]),
                      sp.hstack([cum, col]),
                      sp.hstack([sp.csc_matrix((1, 2 * nc)), sp.eye(1)])], format="csc")
    pat = sp.triu(np.ones((nz, nz)), format="csc")
    p_rows = pat.indices.copy()
    p_cols = np.repeat(np.arange(pat.shape[1]), np.diff(pat.indptr))
    kp, kq, kb = qp_maps(cfg, du_max, u_max, p_rows, p_cols)
    p0 = sp.csc_matrix((np.eye(nz)[p_rows, p_cols], pat.indices, pat.indptr), shape=(nz, nz))
    arrays = (p_rows, p_cols, pat.indptr, pat.indices, kp, kq, kb)
    for a in arrays:
        a.flags.writeable = False  # shared by every MPC of these settings
    return QPStructure(amat, p0, *arrays)
