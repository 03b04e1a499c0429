"""Independent Python reference of the HPIS half-car (docs/MODEL.md), for cross-checking the FMU.

Absolute coordinates with gravity, positive up:
    q = [z3, theta, zu1, zu2],  x = G q,  G = [[-1, a, 1, 0], [-1, -b, 0, 1]]  (compression > 0)
    M q'' = -G^T F + E^T Ft - [m3 g, 0, m1 g, m2 g],   E = [[0,0,1,0],[0,0,0,1]]
q = 0 is strut compression x = 0 with undeformed tyres on a zero road.

Strut force (compression positive), per corner:
    F = A1 P0 (1 - kappa x/H0)^-r + Cp v|v|^0.75 + F_stop(x, v) + F_isd
    S0: F_isd = 0;  S1: F_isd = c v + b x'' (b moved to the mass matrix M0 + G^T B G);
    S2: F_isd = u with u' = c x'' - (c/b) u  (series inerter b and damper c; u == 0 if b or c is 0).
Tyre: Ft = kt (zr - zu) + ct (zr' - zu'), clipped at 0 when one-sided.

State vector (always 10 components): [z3, th, zu1, zu2, z3', th', zu1', zu2', u1, u2]
(u1 = u2 = 0 and inactive outside S2).

Public functions: :func:`make_params`, :func:`static_equilibrium`, :func:`simulate` (scipy
``solve_ivp``, road kinks respected by integrating segment by segment), :func:`simulate_rk4`
(fixed-step classic RK4, optionally a batch of seeds), :func:`linear_modes`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import eigh
from scipy.optimize import fsolve

try:  # package import (pytest) or plain script import
    from .road import Road, iso_gd
except ImportError:  # pragma: no cover
    from road import Road, iso_gd

__all__ = [
    "INDEX_NAMES", "DEFAULTS", "ModelError", "Params", "make_params", "make_road",
    "static_equilibrium", "generalized_accelerations", "outputs", "simulate", "simulate_rk4",
    "linear_modes",
]

INDEX_NAMES = ("body_acc", "pitch_acc", "sws_front", "sws_rear", "dtl_front", "dtl_rear")

DEFAULTS = dict(
    # hydro-pneumatic strut (docs/MODEL.md §2)
    A1=5.8e-3, A2=13.2e-3, H0=0.237, P0=9.04e6, r=1.2, Cp=5000.0,
    # vehicle (docs/MODEL.md §5)
    m3=10689.5, J=34634.0, a=1.8, b=1.8, m1=550.0, m2=650.0,
    kt1=1.2e6, kt2=1.2e6, ct1=0.0, ct2=0.0, tyre_one_sided=True, g=9.81,
    # stroke limits (assumed)
    x_jounce=0.12, x_rebound=-0.10, k_stop=5e6, c_stop=2e4,
    # layout and ISD
    layout="S2", b1=2785.9, b2=2940.0, c1=2930.5, c2=2800.0, c_replaces_orifice=False,
    # road
    road_class="B", Gd=None, n0=0.1, n00=0.011, road_ds=0.025, speed=10.0, seed=1,
    rear_track="delayed",
    # evaluation
    t_settle=2.0,
    # initial condition: static equilibrium on the road heights at t = 0 ('actual') or on a zero
    # road ('zero', i.e. the C kernel's X = 0 start)
    ic_road="actual",
    # safety margin of the gas law: w = 1 - kappa x / H0 must stay above this
    gas_w_min=0.05,
)


class ModelError(RuntimeError):
    """Raised when the model leaves its domain (gas law near its singularity, no equilibrium)."""


@dataclass
class Params:
    """Validated parameters plus derived constants (build with :func:`make_params`)."""
    raw: dict
    layout: str
    F0: float
    kappa: float
    kH: float
    r: float
    cp: float            # orifice coefficient actually used (0 if c replaces it in S1/S2)
    a: float
    b: float
    m3g: float
    m1g: float
    m2g: float
    kt1: float
    kt2: float
    ct1: float
    ct2: float
    one_sided: bool
    xj: float
    xr: float
    ks: float
    cs: float
    cpar1: float         # S1 parallel damper
    cpar2: float
    c1: float            # S2 branch
    c2: float
    g1: float            # S2: c/b (0 if inactive)
    g2: float
    s2a1: bool           # S2 branch active
    s2a2: bool
    diag: bool           # mass matrix diagonal (S0, S2)
    im: tuple            # diagonal inverse masses
    Minv: tuple          # full inverse mass matrix (4x4 nested tuples)
    M: np.ndarray
    W: tuple             # static tyre loads
    w_min: float
    extra: dict = field(default_factory=dict)


def make_params(params: dict | None = None) -> Params:
    """Merge ``params`` over :data:`DEFAULTS`, validate, and derive constants."""
    p = dict(DEFAULTS)
    if params:
        unknown = set(params) - set(DEFAULTS)
        if unknown:
            raise KeyError(f"unknown parameter(s): {sorted(unknown)}")
        p.update(params)
    layout = str(p["layout"]).upper()
    if layout not in ("S0", "S1", "S2"):
        raise ValueError(f"layout must be S0, S1 or S2, not {p['layout']!r}")
    for k in ("A1", "A2", "H0", "P0", "r", "m3", "J", "m1", "m2", "a", "b", "speed", "road_ds"):
        if not p[k] > 0:
            raise ValueError(f"{k} must be > 0")
    for k in ("b1", "b2", "c1", "c2", "Cp", "kt1", "kt2", "ct1", "ct2", "k_stop", "c_stop"):
        if p[k] < 0:
            raise ValueError(f"{k} must be >= 0")
    if not p["x_rebound"] < p["x_jounce"]:
        raise ValueError("x_rebound must be < x_jounce")
    a, b, g = float(p["a"]), float(p["b"]), float(p["g"])
    kappa = p["A1"] / p["A2"]
    m3, J, m1, m2 = float(p["m3"]), float(p["J"]), float(p["m1"]), float(p["m2"])
    b1, b2, c1, c2 = float(p["b1"]), float(p["b2"]), float(p["c1"]), float(p["c2"])
    Gm = np.array([[-1.0, a, 1.0, 0.0], [-1.0, -b, 0.0, 1.0]])
    M = np.diag([m3, J, m1, m2])
    if layout == "S1":
        M = M + Gm.T @ np.diag([b1, b2]) @ Gm
    Minv = np.linalg.inv(M)
    cp = float(p["Cp"])
    if p["c_replaces_orifice"] and layout in ("S1", "S2"):
        cp = 0.0
    s2a1 = layout == "S2" and b1 > 0 and c1 > 0
    s2a2 = layout == "S2" and b2 > 0 and c2 > 0
    return Params(
        raw=p, layout=layout, F0=p["A1"] * p["P0"], kappa=kappa, kH=kappa / p["H0"], r=float(p["r"]),
        cp=cp, a=a, b=b, m3g=m3 * g, m1g=m1 * g, m2g=m2 * g,
        kt1=float(p["kt1"]), kt2=float(p["kt2"]), ct1=float(p["ct1"]), ct2=float(p["ct2"]),
        one_sided=bool(p["tyre_one_sided"]), xj=float(p["x_jounce"]), xr=float(p["x_rebound"]),
        ks=float(p["k_stop"]), cs=float(p["c_stop"]),
        cpar1=c1 if layout == "S1" else 0.0, cpar2=c2 if layout == "S1" else 0.0,
        c1=c1, c2=c2, g1=c1 / b1 if s2a1 else 0.0, g2=c2 / b2 if s2a2 else 0.0,
        s2a1=s2a1, s2a2=s2a2, diag=layout != "S1",
        im=(1.0 / m3, 1.0 / J, 1.0 / m1, 1.0 / m2), Minv=tuple(tuple(r) for r in Minv.tolist()), M=M,
        W=(m3 * g * b / (a + b) + m1 * g, m3 * g * a / (a + b) + m2 * g), w_min=float(p["gas_w_min"]),
    )


def make_road(P: Params, t_end: float = 0.0, seed: int | None = None) -> Road:
    """The road of parameter set ``P`` (optionally with another seed)."""
    p = P.raw
    return Road(road_class=p["road_class"], Gd=p["Gd"], n0=p["n0"], n00=p["n00"], ds=p["road_ds"],
                speed=p["speed"], seed=p["seed"] if seed is None else seed,
                rear_track=p["rear_track"], wheelbase=P.a + P.b, t_end=t_end)


# ------------------------------------------------------------------------------ forces -------
def _stop_s(P, x, v):
    if x > P.xj:
        f = P.ks * (x - P.xj) + P.cs * v
        return f if f > 0.0 else 0.0
    if x < P.xr:
        f = P.ks * (P.xr - x) - P.cs * v
        return -f if f > 0.0 else 0.0
    return 0.0


def _stop_v(P, x, v):
    fj = np.where(x > P.xj, np.maximum(0.0, P.ks * (x - P.xj) + P.cs * v), 0.0)
    fr = np.where(x < P.xr, -np.maximum(0.0, P.ks * (P.xr - x) - P.cs * v), 0.0)
    return fj + fr


def _core(P: Params, Y, zr1, zr2, zr1d, zr2d, vec: bool):
    """Derivative of the 10-state vector.  ``Y`` is a sequence of 10 components (floats, or
    arrays of equal shape when ``vec``).  Returns (dY list, (x1, x2, Ft1, Ft2))."""
    z3, th, zu1, zu2, z3d, thd, zu1d, zu2d, u1, u2 = Y
    a, b = P.a, P.b
    x1 = -z3 + a * th + zu1
    x2 = -z3 - b * th + zu2
    v1 = -z3d + a * thd + zu1d
    v2 = -z3d - b * thd + zu2d
    w1 = 1.0 - P.kH * x1
    w2 = 1.0 - P.kH * x2
    if vec:
        if min(np.min(w1), np.min(w2)) < P.w_min:
            raise ModelError("gas spring too close to its singularity (1 - kappa x/H0 below gas_w_min)")
    elif w1 < P.w_min or w2 < P.w_min:
        raise ModelError(f"gas spring too close to its singularity: w = {min(w1, w2):.4g} "
                         f"(x = {x1:.4g}, {x2:.4g})")
    F1 = P.F0 * w1 ** (-P.r)
    F2 = P.F0 * w2 ** (-P.r)
    if P.cp:
        F1 = F1 + P.cp * v1 * abs(v1) ** 0.75
        F2 = F2 + P.cp * v2 * abs(v2) ** 0.75
    if vec:
        F1 = F1 + _stop_v(P, x1, v1)
        F2 = F2 + _stop_v(P, x2, v2)
    else:
        F1 += _stop_s(P, x1, v1)
        F2 += _stop_s(P, x2, v2)
    if P.cpar1:
        F1 = F1 + P.cpar1 * v1
    if P.cpar2:
        F2 = F2 + P.cpar2 * v2
    if P.s2a1:
        F1 = F1 + u1
    if P.s2a2:
        F2 = F2 + u2
    Ft1 = P.kt1 * (zr1 - zu1)
    Ft2 = P.kt2 * (zr2 - zu2)
    if P.ct1:
        Ft1 = Ft1 + P.ct1 * (zr1d - zu1d)
    if P.ct2:
        Ft2 = Ft2 + P.ct2 * (zr2d - zu2d)
    if P.one_sided:
        if vec:
            Ft1 = np.maximum(Ft1, 0.0)
            Ft2 = np.maximum(Ft2, 0.0)
        else:
            Ft1 = Ft1 if Ft1 > 0.0 else 0.0
            Ft2 = Ft2 if Ft2 > 0.0 else 0.0
    Q0 = F1 + F2 - P.m3g
    Q1 = -a * F1 + b * F2
    Q2 = -F1 + Ft1 - P.m1g
    Q3 = -F2 + Ft2 - P.m2g
    if P.diag:
        i0, i1, i2, i3 = P.im
        A0, A1, A2, A3 = Q0 * i0, Q1 * i1, Q2 * i2, Q3 * i3
    else:
        (m00, m01, m02, m03), (m10, m11, m12, m13), (m20, m21, m22, m23), (m30, m31, m32, m33) = P.Minv
        A0 = m00 * Q0 + m01 * Q1 + m02 * Q2 + m03 * Q3
        A1 = m10 * Q0 + m11 * Q1 + m12 * Q2 + m13 * Q3
        A2 = m20 * Q0 + m21 * Q1 + m22 * Q2 + m23 * Q3
        A3 = m30 * Q0 + m31 * Q1 + m32 * Q2 + m33 * Q3
    du1 = P.c1 * (-A0 + a * A1 + A2) - P.g1 * u1 if P.s2a1 else 0.0 * u1
    du2 = P.c2 * (-A0 - b * A1 + A3) - P.g2 * u2 if P.s2a2 else 0.0 * u2
    return [z3d, thd, zu1d, zu2d, A0, A1, A2, A3, du1, du2], (x1, x2, Ft1, Ft2)


def generalized_accelerations(P: Params, y, zr1, zr2, zr1d=0.0, zr2d=0.0):
    """Vectorised state derivative: ``y`` of shape (10,) or (10, N); returns array of same shape."""
    y = np.asarray(y, dtype=float)
    vec = y.ndim > 1
    Y = list(y) if vec else y.tolist()
    d, _ = _core(P, Y, zr1, zr2, zr1d, zr2d, vec)
    if vec:
        return np.array([np.broadcast_to(c, y.shape[1:]) for c in d])
    return np.array(d)


# ------------------------------------------------------------------------- equilibrium -------
def static_equilibrium(P: Params, zr=(0.0, 0.0)) -> dict:
    """Static equilibrium on road heights ``zr`` (zero velocities, u = 0), by scipy fsolve.

    Returns dict(q, x, k, Ft, y0) with the gas stiffness k = dF_gas/dx at x_static."""
    zr1, zr2 = float(zr[0]), float(zr[1])
    a, b = P.a, P.b
    # closed-form guess (gas only, no stops): strut loads from statics, then invert the gas law
    F = np.array([P.m3g * b / (a + b), P.m3g * a / (a + b)])
    if np.any(F <= 0):
        raise ModelError("non-positive static strut load")
    xg = (1.0 - (F / P.F0) ** (-1.0 / P.r)) / P.kH
    zu = np.array([zr1 - P.W[0] / P.kt1, zr2 - P.W[1] / P.kt2])
    # x1 = -z3 + a th + zu1, x2 = -z3 - b th + zu2
    th = ((zu[0] - xg[0]) - (zu[1] - xg[1])) / (-(a + b))
    z3 = zu[0] - xg[0] + a * th
    q0 = np.array([z3, th, zu[0], zu[1]])

    def res(q):
        Y = [q[0], q[1], q[2], q[3], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        d, _ = _core(P, Y, zr1, zr2, 0.0, 0.0, False)
        return d[4:8]

    q, info, ier, msg = fsolve(res, q0, full_output=True, xtol=1e-14)
    r = np.abs(res(q))
    if ier != 1 and not np.all(r < 1e-9):
        raise ModelError(f"static equilibrium not found: {msg}")
    if not np.all(r < 1e-8):
        raise ModelError(f"static equilibrium residual too large: {r}")
    x = np.array([-q[0] + a * q[1] + q[2], -q[0] - b * q[1] + q[3]])
    w = 1.0 - P.kH * x
    k = P.F0 * P.kH * P.r * w ** (-P.r - 1.0)
    Ft = np.array([P.kt1 * (zr1 - q[2]), P.kt2 * (zr2 - q[3])])
    y0 = np.concatenate([q, np.zeros(6)])
    return dict(q=q, x=x, k=k, Ft=Ft, y0=y0, residual=r)


# ----------------------------------------------------------------------------- outputs -------
def outputs(P: Params, y, zr1, zr2, zr1d, zr2d, x_static):
    """The six indices at states ``y`` (10, N): array (6, N) in INDEX_NAMES order, and Ft (2, N)."""
    y = np.asarray(y, dtype=float)
    d, (x1, x2, Ft1, Ft2) = _core(P, list(y), zr1, zr2, zr1d, zr2d, True)
    out = np.array([d[4], d[5], x1 - x_static[0], x2 - x_static[1], P.W[0] - Ft1, P.W[1] - Ft2])
    return out, np.array([Ft1, Ft2])


def _rms(sig: np.ndarray, mask: np.ndarray) -> np.ndarray:
    s = sig[..., mask]
    if s.shape[-1] == 0:
        return np.full(sig.shape[:-1], np.nan)
    return np.sqrt(np.mean(s * s, axis=-1))


def _default_atol(rtol: float) -> np.ndarray:
    # typical scales: positions 1e-3 m, velocities 1e-2 m/s, S2 branch force 10 N
    return rtol * np.array([1e-3] * 4 + [1e-2] * 4 + [10.0] * 2)


# ---------------------------------------------------------------------------- simulate -------
def simulate(params: dict | None, t_end: float, method: str = "DOP853", rtol: float = 1e-8,
             atol=None, sample_dt: float = 1e-3, return_series: bool = False,
             segmented: bool = True) -> dict:
    """Integrate with scipy ``solve_ivp`` and return the six RMS values.

    Road kinks: with ``segmented=True`` (default) the run is split at every kink of the piecewise
    linear road (front and rear); each piece is one ``solve_ivp`` call whose right-hand side
    sees an exactly linear road, so the adaptive method never steps across a road kink.  With
    ``segmented=False`` a single call with ``max_step = ds/u`` is made and the error control has
    to cope with the kinks.  State-dependent kinks (stops, tyre lift-off) are left to the error
    control (no event location).

    Samples are taken on the uniform grid t_k = k*sample_dt (dense output); RMS about zero by the
    left-point rule over t_settle <= t_k < t_end.
    """
    P = make_params(params)
    t_settle = float(P.raw["t_settle"])
    road = make_road(P, t_end)
    zr0 = road(0.0) if P.raw["ic_road"] == "actual" else (0.0, 0.0)
    eq = static_equilibrium(P, zr0)
    if atol is None:
        atol = _default_atol(rtol)
    n = int(math.floor(t_end / sample_dt + 1e-9))
    ts = np.arange(n + 1) * sample_dt
    ys = np.empty((10, n + 1))
    zr = np.empty((4, n + 1))          # zr1, zr2, zr1', zr2' at the samples
    y = eq["y0"].copy()
    nfev = 0
    if segmented:
        tb = road.breakpoints(0.0, t_end)
        h_prev = None
        j = 0                          # next sample index
        for s in range(len(tb) - 1):
            ta, tbb = float(tb[s]), float(tb[s + 1])
            tf, z1, dz1, trr, z2, dz2 = road.segment(ta, tbb)

            def fun(t, yy, tf=tf, z1=z1, dz1=dz1, trr=trr, z2=z2, dz2=dz2):
                d, _ = _core(P, yy.tolist(), z1 + dz1 * (t - tf), z2 + dz2 * (t - trr), dz1, dz2, False)
                return d

            last = s == len(tb) - 2
            jend = j
            while jend <= n and (ts[jend] < tbb or (last and jend == n)):
                jend += 1
            first = None if h_prev is None else min(h_prev, tbb - ta)
            sol = solve_ivp(fun, (ta, tbb), y, method=method, rtol=rtol, atol=atol,
                            dense_output=jend > j, first_step=first)
            if sol.status != 0:
                raise ModelError(f"solve_ivp failed on [{ta}, {tbb}]: {sol.message}")
            nfev += sol.nfev
            if len(sol.t) > 2:
                h_prev = float(np.max(np.diff(sol.t[:-1])))
            else:
                h_prev = float(sol.t[-1] - sol.t[0]) if h_prev is None else max(h_prev, sol.t[-1] - sol.t[0])
            if jend > j:
                tt = ts[j:jend]
                ys[:, j:jend] = sol.sol(tt)
                if tt[0] == ta:
                    ys[:, j] = y
                zr[0, j:jend] = z1 + dz1 * (tt - tf)
                zr[1, j:jend] = z2 + dz2 * (tt - trr)
                zr[2, j:jend] = dz1
                zr[3, j:jend] = dz2
                j = jend
            y = sol.y[:, -1]
        assert j == n + 1
    else:
        dt_road = road.ds / road.speed

        def fun(t, yy):
            z1, z2 = road(t)
            d1, d2 = road.slopes(t)
            d, _ = _core(P, yy.tolist(), z1, z2, d1, d2, False)
            return d

        sol = solve_ivp(fun, (0.0, ts[-1]), y, method=method, rtol=rtol, atol=atol, t_eval=ts,
                        max_step=dt_road)
        if sol.status != 0:
            raise ModelError(f"solve_ivp failed: {sol.message}")
        nfev = sol.nfev
        ys[:] = sol.y
        zr[0], zr[1] = road(ts)
        zr[2], zr[3] = road.slopes(ts)
    out, Ft = outputs(P, ys, zr[0], zr[1], zr[2], zr[3], eq["x"])
    k0 = int(math.ceil(t_settle / sample_dt - 1e-9))
    mask = np.zeros(n + 1, dtype=bool)
    mask[k0:] = True
    mask &= ts < t_end - 1e-9 * sample_dt
    rms = _rms(out, mask)
    res = dict(
        rms=dict(zip(INDEX_NAMES, rms.tolist())), rms_array=rms, x_static=eq["x"], k_static=eq["k"],
        Ft_static=eq["Ft"], q_static=eq["q"], n_rms_samples=int(mask.sum()), nfev=nfev,
        min_tyre_force=Ft.min(axis=1), lift_off=bool(np.any(Ft <= 0.0)),
        max_abs_sws=np.max(np.abs(out[2:4]), axis=1),
        max_x=np.max(_x_of(P, ys), axis=1),
        min_x=np.min(_x_of(P, ys), axis=1),
    )
    if return_series:
        res.update(t=ts, y=ys, zr=zr[:2], Ft=Ft, **{k: out[i] for i, k in enumerate(INDEX_NAMES)})
    return res


def _x_of(P: Params, ys: np.ndarray) -> np.ndarray:
    return np.array([-ys[0] + P.a * ys[1] + ys[2], -ys[0] - P.b * ys[1] + ys[3]])


# ---------------------------------------------------------------------------- RK4 ------------
def simulate_rk4(params: dict | None, t_end: float, h: float, seeds=None,
                 return_series: bool = False) -> dict:
    """Fixed-step classic RK4 (pure Python floats, or numpy arrays over a batch of ``seeds``).

    Road values at the stage times t_k, t_k + h/2, t_k + h come from the same piecewise-linear
    road as :func:`simulate` (for ct != 0 the road slope is the right derivative at t_k, the slope
    at the midpoint, and the left derivative at t_k + h).  The S2 branch force u is integrated
    by RK4 too: its own rate is about c/b + c/m_wheel, so h*(c/b) must be small (RK4 is unstable
    beyond h*rate ~ 2.8 and inaccurate well before); b -> 0 is handled as u == 0.

    The indices are sampled at the start of every step (grid h), RMS over t_settle <= t_k < t_end.
    With ``seeds`` (a sequence) all seeds run at once as numpy arrays, each from its own static
    equilibrium, and the result's ``rms_array`` has shape (len(seeds), 6).  The scalar path runs
    at ~10 us per step (CPython 3.11); the numpy batch costs ~0.3 ms per step almost whatever
    its size, so it pays only for more than ~30 seeds.
    """
    P = make_params(params)
    t_settle = float(P.raw["t_settle"])
    n = int(round(t_end / h))
    if abs(n * h - t_end) > 1e-9 * max(1.0, t_end):
        raise ValueError("t_end must be a multiple of h")
    batch = seeds is not None
    seed_list = list(seeds) if batch else [P.raw["seed"]]
    nb = len(seed_list)
    t_full = np.arange(n + 1) * h
    t_half = t_full[:-1] + 0.5 * h
    R = np.empty((nb, 2, 2 * n + 1))          # road at t_0, t_0+h/2, t_1, ...
    Rd = np.zeros((nb, 2, 3 * n))             # slopes for stages k1, k2/k3, k4
    eqs = []
    need_slopes = bool(P.ct1 or P.ct2)
    for ib, sd in enumerate(seed_list):
        road = make_road(P, t_end, seed=sd)
        R[ib, :, 0::2] = np.array(road(t_full))
        R[ib, :, 1::2] = np.array(road(t_half))
        if need_slopes:
            Rd[ib, :, 0::3] = np.array(road.slopes(t_full[:-1]))
            Rd[ib, :, 1::3] = np.array(road.slopes(t_half))
            Rd[ib, :, 2::3] = np.array(_left_slopes(road, t_full[1:]))
        zr0 = (R[ib, 0, 0], R[ib, 1, 0]) if P.raw["ic_road"] == "actual" else (0.0, 0.0)
        eqs.append(static_equilibrium(P, zr0))
    xs = np.array([e["x"] for e in eqs])                  # (nb, 2)
    k0 = int(math.ceil(t_settle / h - 1e-9))
    hh, h6 = 0.5 * h, h / 6.0
    W1, W2 = P.W
    if batch:
        X = [np.array([e["y0"][i] for e in eqs]) for i in range(10)]
        Rl = [R[:, 0, :].T.copy(), R[:, 1, :].T.copy()]    # (2n+1, nb)
        Rdl = [Rd[:, 0, :].T.copy(), Rd[:, 1, :].T.copy()]
        vec = True
        acc = np.zeros((6, nb))
        xs0, xs1 = xs[:, 0], xs[:, 1]
    else:
        X = eqs[0]["y0"].tolist()
        Rl = [R[0, 0].tolist(), R[0, 1].tolist()]
        Rdl = [Rd[0, 0].tolist(), Rd[0, 1].tolist()]
        vec = False
        acc = [0.0] * 6
        xs0, xs1 = float(xs[0, 0]), float(xs[0, 1])
    series = np.zeros((6, n, nb)) if return_series else None
    minFt = np.full((2, nb), np.inf) if batch else [math.inf, math.inf]
    r1, r2 = Rl
    d1, d2 = Rdl
    core = _core
    rng10 = range(10)
    for k in range(n):
        z10, z20 = r1[2 * k], r2[2 * k]
        zh1, zh2 = r1[2 * k + 1], r2[2 * k + 1]
        z11, z21 = r1[2 * k + 2], r2[2 * k + 2]
        K1, (x1, x2, Ft1, Ft2) = core(P, X, z10, z20, d1[3 * k], d2[3 * k], vec)
        if k >= k0:
            o = (K1[4], K1[5], x1 - xs0, x2 - xs1, W1 - Ft1, W2 - Ft2)
            if return_series:
                for i in range(6):
                    series[i, k] = o[i]
            if vec:
                for i in range(6):
                    acc[i] += o[i] * o[i]
            else:
                acc = [s + v * v for s, v in zip(acc, o)]
        if vec:
            minFt[0] = np.minimum(minFt[0], Ft1)
            minFt[1] = np.minimum(minFt[1], Ft2)
        else:
            if Ft1 < minFt[0]:
                minFt[0] = Ft1
            if Ft2 < minFt[1]:
                minFt[1] = Ft2
        Xt = [X[i] + hh * K1[i] for i in rng10]
        K2, _ = core(P, Xt, zh1, zh2, d1[3 * k + 1], d2[3 * k + 1], vec)
        Xt = [X[i] + hh * K2[i] for i in rng10]
        K3, _ = core(P, Xt, zh1, zh2, d1[3 * k + 1], d2[3 * k + 1], vec)
        Xt = [X[i] + h * K3[i] for i in rng10]
        K4, _ = core(P, Xt, z11, z21, d1[3 * k + 2], d2[3 * k + 2], vec)
        X = [X[i] + h6 * (K1[i] + 2.0 * (K2[i] + K3[i]) + K4[i]) for i in rng10]
    nacc = n - k0
    if vec:
        rms = (np.sqrt(np.asarray(acc) / nacc)).T if nacc > 0 else np.full((nb, 6), np.nan)
    else:
        rms = np.sqrt(np.array(acc) / nacc) if nacc > 0 else np.full(6, np.nan)
    minFt = np.asarray(minFt)
    res = dict(
        rms_array=rms, n_rms_samples=nacc, x_static=xs if batch else xs[0],
        k_static=np.array([e["k"] for e in eqs]) if batch else eqs[0]["k"],
        Ft_static=np.array([e["Ft"] for e in eqs]) if batch else eqs[0]["Ft"],
        min_tyre_force=minFt.T if batch else minFt, lift_off=bool(np.any(minFt <= 0.0)),
        y_end=np.array(X) if not batch else np.array([np.asarray(c) for c in X]),
    )
    if batch:
        res["rms_mean"] = rms.mean(axis=0)
        res["rms"] = dict(zip(INDEX_NAMES, res["rms_mean"].tolist()))
    else:
        res["rms"] = dict(zip(INDEX_NAMES, rms.tolist()))
    if return_series:
        res["t"] = t_full[:-1]
        res["series"] = series[..., 0] if not batch else series   # (6, n[, nb]); zero before settle
    return res


def _left_slopes(road: Road, t: np.ndarray):
    """Left derivative of zr1, zr2 at times t (piece ending at t)."""
    i_f, f_f, i_r, f_r = road.indices(t)
    i_f = np.where(f_f == 0.0, i_f - 1, i_f)
    i_r = np.where(f_r == 0.0, i_r - 1, i_r)
    return ((road.zf[i_f + 1] - road.zf[i_f]) * road.rate, (road.zr[i_r + 1] - road.zr[i_r]) * road.rate)


# ------------------------------------------------------------------------ linear modes -------
def linear_modes(params: dict | None = None) -> dict:
    """Undamped eigenfrequencies of the model linearised about static equilibrium (zero road).

    Stiffness K = G^T diag(k_gas(x_static)) G + E^T diag(kt) E; mass M0 for S0 and S2 (the S2
    series branch carries no static force and, undamped (c = 0), no inertia: it drops out), and
    M0 + G^T B G for S1.  Returns dict(freqs_hz (ascending), modes (columns, mass-normalised),
    dominant (label per mode: the coordinate with the largest kinetic-energy share), k_static)."""
    P = make_params(params)
    eq = static_equilibrium(P, (0.0, 0.0))
    Gm = np.array([[-1.0, P.a, 1.0, 0.0], [-1.0, -P.b, 0.0, 1.0]])
    Em = np.array([[0.0, 0, 1, 0], [0, 0, 0, 1]])
    K = Gm.T @ np.diag(eq["k"]) @ Gm + Em.T @ np.diag([P.kt1, P.kt2]) @ Em
    w2, V = eigh(K, P.M)
    names = ("heave", "pitch", "front wheel hop", "rear wheel hop")
    dom = []
    for j in range(4):
        e = np.diag(P.M) * V[:, j] ** 2
        dom.append(names[int(np.argmax(e))])
    return dict(freqs_hz=np.sqrt(w2) / (2 * np.pi), modes=V, dominant=dom, k_static=eq["k"])
