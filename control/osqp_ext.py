"""OSQP's compiled solver behind its Python wrapper, which the MPC drives directly (the
wrapper's per-call checks cost more than the solve); pinned to the osqp series it was written
against, with a clear error if that path goes."""

from __future__ import annotations

import importlib.metadata as md

OSQP_TESTED = "1.1"  # the osqp series whose private ext-solver path is used (pyproject bound)


def ext_solver(solver):
    """OSQP's compiled solver behind the Python wrapper (``_solver``), whose
    ``update_data_vec``, ``update_data_mat`` and ``solve`` the MPC calls directly; a clear
    error if this osqp no longer has them."""
    ext = getattr(solver, "_solver", None)
    missing = [a for a in ("update_data_vec", "update_data_mat", "solve", "info", "solution")
               if ext is None or not hasattr(ext, a)]
    if missing:
        raise RuntimeError(
            f"osqp {md.version('osqp')}: its private ext solver (OSQP()._solver."
            f"{', '.join(missing)}) is gone; the MPC was written against osqp "
            f"{OSQP_TESTED}.x: install osqp>={OSQP_TESTED},<{_next_minor(OSQP_TESTED)} or port "
            "control/mpc.py to the public update()/solve()")
    return ext


def _next_minor(series: str) -> str:
    major, minor = series.split(".")
    return f"{major}.{int(minor) + 1}"
