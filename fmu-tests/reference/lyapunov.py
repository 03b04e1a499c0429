"""Exact stationary RMS of the HPIS half-car linearised about static equilibrium.

Valid for configurations that are (or are meant to be) linear: Cp = 0 (or ``c_replaces_orifice``
in S1/S2), stops never reached, tyre contact never lost, so only small roads.  The gas springs are
replaced by their tangent stiffness k_i = dF_gas/dx at x_static.

The vehicle's state space is augmented with the time-domain ISO-exact road shaping filter(s) at
speed u:  zr' = -alpha zr + beta w,  alpha = 2 pi n00 u,  beta = sqrt(2) pi n0 sqrt(Gd u),
E[w(t) w(t')] = delta(t - t').  ``rear_track='same'`` uses one filter for both wheels,
``'independent'`` two independent ones; ``'delayed'`` (a pure delay) is infinite-dimensional and
is not supported.

Augmented state: [q (4), q' (4), u1, u2 (S2 only), road state(s)].  The continuous Lyapunov
equation A P + P A^T + B B^T = 0 gives the stationary covariance P, and each index (body and
pitch acceleration, strut working space, dynamic tyre load) is a linear function C x (+ D w) of
the state, so RMS = sqrt(C P C^T).  A non-zero white-noise feedthrough D (only with tyre damping
ct != 0) makes that index's RMS infinite; it is returned as inf.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_lyapunov

try:
    from .hpis_ref import INDEX_NAMES, make_params, static_equilibrium
    from .road import time_domain_filter, iso_gd
except ImportError:  # pragma: no cover
    from hpis_ref import INDEX_NAMES, make_params, static_equilibrium
    from road import time_domain_filter, iso_gd

__all__ = ["linear_state_space", "stationary_rms", "damped_modes"]


def linear_state_space(params: dict | None = None, require_linear: bool = True) -> dict:
    """Linearised, road-augmented model: dict(A, B, C, D, state_names, k_static, x_static,
    alpha, beta).  ``C``/``D`` rows are the six indices in INDEX_NAMES order.

    With ``require_linear`` (default) a non-zero orifice coefficient raises ValueError (the
    orifice law v|v|^0.75 has zero slope at v = 0 and cannot be linearised meaningfully)."""
    P = make_params(params)
    p = P.raw
    rear = p["rear_track"]
    if rear == "delayed":
        raise NotImplementedError(
            "rear_track='delayed' is a pure time delay (infinite-dimensional); the Lyapunov "
            "reference supports only 'same' and 'independent'")
    if rear not in ("same", "independent"):
        raise ValueError(f"unknown rear_track {rear!r}")
    if require_linear and P.cp != 0.0:
        raise ValueError("Lyapunov reference needs a linear strut: set Cp = 0 "
                         "(or c_replaces_orifice=True in S1/S2)")
    eq = static_equilibrium(P, (0.0, 0.0))
    xs = eq["x"]
    if np.any(xs >= P.xj) or np.any(xs <= P.xr):
        raise ValueError("static position is on a stop: not linear")
    k = eq["k"]
    a, b = P.a, P.b
    G = np.array([[-1.0, a, 1.0, 0.0], [-1.0, -b, 0.0, 1.0]])
    E = np.array([[0.0, 0, 1, 0], [0, 0, 0, 1]])
    M = P.M                                  # includes G^T B G in S1
    Minv = np.linalg.inv(M)
    Kg = np.diag(k)
    Cd = np.diag([P.cpar1, P.cpar2])         # S1 parallel dampers (0 otherwise)
    Kt = np.diag([P.kt1, P.kt2])
    Ct = np.diag([P.ct1, P.ct2])
    Gd = iso_gd(p["road_class"]) if p["Gd"] is None else float(p["Gd"])
    alpha, beta = time_domain_filter(Gd, p["n0"], p["n00"], p["speed"])

    nr = 1 if rear == "same" else 2
    Rsel = np.ones((2, 1)) if nr == 1 else np.eye(2)     # zr = Rsel r
    s2 = P.layout == "S2"
    nu = 2 if s2 else 0
    n = 8 + nu + nr
    iq, iv, iu, ir = slice(0, 4), slice(4, 8), slice(8, 8 + nu), slice(8 + nu, n)
    # road filter: r' = -alpha r + beta w, w has nr components
    Ar = -alpha * np.eye(nr)
    Br = beta * np.eye(nr)
    # generalized force, linear part:  Q = Qx x_aug + Qw w
    Qx = np.zeros((4, n))
    Qx[:, iq] = -G.T @ Kg @ G - E.T @ Kt @ E
    Qx[:, iv] = -G.T @ Cd @ G - E.T @ Ct @ E
    if s2:
        act = np.diag([1.0 if P.s2a1 else 0.0, 1.0 if P.s2a2 else 0.0])
        Qx[:, iu] = -G.T @ act
    Qx[:, ir] = E.T @ Kt @ Rsel + E.T @ Ct @ Rsel @ Ar
    Qw = E.T @ Ct @ Rsel @ Br
    Aqdd = Minv @ Qx                         # q'' = Aqdd x + Bqdd w
    Bqdd = Minv @ Qw
    A = np.zeros((n, n))
    B = np.zeros((n, nr))
    A[iq, iv] = np.eye(4)
    A[iv, :] = Aqdd
    B[iv, :] = Bqdd
    if s2:
        cdiag = np.diag([P.c1 if P.s2a1 else 0.0, P.c2 if P.s2a2 else 0.0])
        gdiag = np.array([P.g1 if P.s2a1 else 1.0, P.g2 if P.s2a2 else 1.0])  # inactive: u' = -u
        A[iu, :] = cdiag @ G @ Aqdd
        A[iu, iu] -= np.diag(gdiag)
        B[iu, :] = cdiag @ G @ Bqdd
    A[ir, ir] = Ar
    B[ir, :] = Br
    # outputs
    C = np.zeros((6, n))
    D = np.zeros((6, nr))
    C[0], D[0] = Aqdd[0], Bqdd[0]
    C[1], D[1] = Aqdd[1], Bqdd[1]
    C[2:4, iq] = G
    # dtl = W - Ft = -(Kt (zr - zu) + Ct (zr' - zu')) about static
    C[4:6, iq] = Kt @ E
    C[4:6, iv] = Ct @ E
    C[4:6, ir] = -Kt @ Rsel - Ct @ Rsel @ Ar
    D[4:6] = -Ct @ Rsel @ Br
    names = ["z3", "theta", "zu1", "zu2", "z3'", "theta'", "zu1'", "zu2'"]
    names += ["u1", "u2"] if s2 else []
    names += ["zr"] if nr == 1 else ["zr1", "zr2"]
    return dict(A=A, B=B, C=C, D=D, state_names=names, k_static=k, x_static=xs,
                alpha=alpha, beta=beta)


def stationary_rms(params: dict | None = None, require_linear: bool = True) -> dict:
    """Stationary RMS of the six indices (dict keyed by INDEX_NAMES, plus 'rms_array',
    'P' (state covariance), 'sigma_road' (= beta/sqrt(2 alpha)), 'eig' (eigenvalues of A))."""
    ss = linear_state_space(params, require_linear)
    A, B, C, D = ss["A"], ss["B"], ss["C"], ss["D"]
    eig = np.linalg.eigvals(A)
    if not np.all(eig.real < 0):
        raise ValueError(f"linearised model is not asymptotically stable (max Re = {eig.real.max():.3g}); "
                         "e.g. S0 with Cp = 0 is undamped")
    Q = B @ B.T
    Pm = solve_continuous_lyapunov(A, -Q)
    # the states have very different scales (u ~ 1e3 N, q ~ 1e-3 m): re-solve once in states
    # scaled by their standard deviations, which makes the solve well conditioned
    sc = np.sqrt(np.abs(np.diag(Pm)))
    sc[sc == 0] = 1.0
    As = A * (1.0 / sc)[:, None] * sc[None, :]
    Bs = B / sc[:, None]
    Ps = solve_continuous_lyapunov(As, -(Bs @ Bs.T))
    Pm = Ps * sc[:, None] * sc[None, :]
    Pm = 0.5 * (Pm + Pm.T)
    var = np.einsum("ij,jk,ik->i", C, Pm, C)
    rms = np.sqrt(np.maximum(var, 0.0))
    white = np.any(D != 0.0, axis=1)
    rms[white] = np.inf
    resid = np.linalg.norm(A @ Pm + Pm @ A.T + Q) / max(np.linalg.norm(Q), 1e-300)
    out = dict(zip(INDEX_NAMES, rms.tolist()))
    out.update(rms_array=rms, P=Pm, sigma_road=ss["beta"] / np.sqrt(2 * ss["alpha"]), eig=eig,
               lyapunov_residual=resid, state_space=ss)
    return out


def damped_modes(params: dict | None = None) -> dict:
    """Oscillatory eigenvalues of the linearised vehicle (road states excluded):
    dict(freqs_hz, zeta) for each complex pair, ascending frequency."""
    pr = dict(params or {})
    pr.setdefault("rear_track", "independent")
    if pr["rear_track"] == "delayed":
        pr["rear_track"] = "independent"
    ss = linear_state_space(pr, require_linear=False)
    nv = ss["A"].shape[0] - (1 if pr["rear_track"] == "same" else 2)
    lam = np.linalg.eigvals(ss["A"][:nv, :nv])
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    wn = np.abs(lam)
    return dict(freqs_hz=wn / (2 * np.pi), zeta=-lam.real / wn, eig=lam)
