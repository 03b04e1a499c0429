"""Tests of the independent Python reference itself (not of the FMU).

Run:  python -m pytest -q fmu-tests/reference   (from the repository root)
"""
from __future__ import annotations

import math
import os
import shutil
import subprocess
import warnings

import numpy as np
import pytest

from . import hpis_ref as H
from . import lyapunov as L
from . import road as R

# The C kernel lives outside the repository: $HPIS_CK_SRC, else ../shared/bench/hpis_ck.c beside
# the repository root. Without it the kernel checks are skipped with this reason (`pytest -ra`).
_REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
C_KERNEL = os.environ.get("HPIS_CK_SRC") or os.path.join(_REPO, "..", "shared", "bench", "hpis_ck.c")
LINEAR_S1 = dict(layout="S1", Cp=0.0, c1=8000.0, c2=8000.0, b1=300.0, b2=300.0, road_class="A",
                 rear_track="independent", speed=10.0)


# ----------------------------------------------------------------------------- C kernel -------
@pytest.fixture(scope="module")
def c_kernel(tmp_path_factory):
    """Compile hpis_ck.c and run it: T = 5 s, 1 rep, seed 1, variant 0, dt0 = 0.25 ms, h = dt0."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not found: cannot build the C kernel hpis_ck.c for the bit-for-bit road check")
    if not os.path.isfile(C_KERNEL):
        pytest.skip(f"no C kernel at {os.path.normpath(C_KERNEL)} (set HPIS_CK_SRC): "
                    "the bit-for-bit checks against it are left out")
    d = tmp_path_factory.mktemp("hpis_ck")
    exe, dump = str(d / "hpis_ck"), str(d / "xi.bin")
    subprocess.run(["gcc", "-O2", "-o", exe, C_KERNEL, "-lm"], check=True, capture_output=True)
    out = subprocess.run([exe, "5", "1", "1", "0", "0.25", "1", dump], check=True,
                         capture_output=True, text=True).stdout
    rms = [ln for ln in out.splitlines() if ln.startswith("RMS v0 h_ms=0.250")]
    assert rms, out
    return dict(xi=np.fromfile(dump, dtype=np.float64), rms=np.array([float(v) for v in rms[0].split()[3:]]),
                T=5.0, dt0=0.25e-3)


def _c_road_construction(xi, T, dt0):
    """hpis_ck.c main(): z (base grid), zf, zb, built with the C's own expressions."""
    Gd, u, n0, n00, a, b = 64e-6, 10.0, 0.1, 0.011, 1.8, 1.8
    al = 2.0 * math.pi * n00 * u
    be = math.sqrt(2.0) * math.pi * n0 * math.sqrt(Gd * u)
    nsteps0 = round(T / dt0)
    ndel = (a + b) / u / dt0
    nd0 = math.floor(ndel + 1e-9)
    fr = ndel - nd0
    if abs(fr) < 1e-9:
        fr = 0.0
    npre = nd0 + 2
    ntot = nsteps0 + npre + 1
    phi = math.exp(-al * dt0)
    sd = be * math.sqrt((1.0 - phi * phi) / (2.0 * al))
    assert len(xi) == ntot
    z = [xi[0] * be / math.sqrt(2.0 * al)]
    for i in range(1, ntot):
        z.append(phi * z[-1] + sd * xi[i])
    z = np.array(z)
    k = np.arange(nsteps0 + 1)
    zf = z[npre + k]
    zb = (1.0 - fr) * z[npre - nd0 + k] + fr * z[npre - nd0 - 1 + k]
    return z, zf, zb, nsteps0


def test_normals_bit_for_bit_with_c_kernel(c_kernel):
    xi_c = c_kernel["xi"]
    xi = R.standard_normals(1, len(xi_c))
    assert np.array_equal(xi.view(np.uint64), xi_c.view(np.uint64)), \
        f"first mismatch at {np.argmax(xi.view(np.uint64) != xi_c.view(np.uint64))}"


def test_road_matches_c_construction(c_kernel):
    T, dt0 = c_kernel["T"], c_kernel["dt0"]
    z_c, zf_c, zb_c, n = _c_road_construction(c_kernel["xi"], T, dt0)
    road = R.Road(road_class="B", ds=10.0 * dt0, speed=10.0, seed=1, rear_track="delayed",
                  wheelbase=3.6, t_end=T)
    t = np.arange(n + 1) * dt0
    z1, z2 = road(t)
    sig = road.sigma_z
    # the spatial form's sigma_z, phi, sd differ from the C's time-domain expressions by rounding
    # only, so the sequences agree to a few ulp of sigma_z (measured: ~1e-17 m)
    assert np.max(np.abs(road.zf[: len(z_c)] - z_c)) < 1e-13 * sig
    assert np.max(np.abs(z1 - zf_c)) < 1e-13 * sig
    assert np.max(np.abs(z2 - zb_c)) < 1e-13 * sig
    # at the grid times, the road values ARE the grid samples (bit-for-bit, no interpolation)
    k = np.arange(n + 1)
    assert np.array_equal(z1, road.zf[road.npre + k])
    assert np.array_equal(z2, road.zf[road.npre - road.nd + k])


def test_rk4_matches_c_kernel_rms(c_kernel):
    """Same model, same road, same RK4 (the C kernel: relative coordinates without gravity,
    start X = 0, two-sided tyres, no stops): the RMS values agree to rounding."""
    F0 = 5.8e-3 * 9.04e6
    m3 = F0 * 3.6 / (9.81 * 1.8)
    p = dict(m3=m3, J=m3 * 1.8 * 1.8, road_ds=2.5e-3, ic_road="zero", tyre_one_sided=False,
             x_jounce=10.0, x_rebound=-10.0)
    r = H.simulate_rk4(p, c_kernel["T"], c_kernel["dt0"])
    np.testing.assert_allclose(r["rms_array"], c_kernel["rms"], rtol=1e-10)


# ----------------------------------------------------------------------------- road -----------
def test_spatial_ou_equals_time_domain_form():
    for cls in "ABCH":
        Gd = R.iso_gd(cls)
        for u in (5.0, 10.0, 27.0):
            dt = 0.25e-3
            sigma, phi, sd = R.ou_params(Gd, 0.1, 0.011, u * dt)
            al, be = R.time_domain_filter(Gd, 0.1, 0.011, u)
            assert phi == pytest.approx(math.exp(-al * dt), rel=1e-14)
            assert sd == pytest.approx(be * math.sqrt((1 - math.exp(-2 * al * dt)) / (2 * al)), rel=1e-10)
            assert sigma == pytest.approx(be / math.sqrt(2 * al), rel=1e-14)


def test_ou_sequence_statistics():
    ds = 0.25
    sigma, phi, _ = R.ou_params(R.iso_gd("B"), 0.1, 0.011, ds)
    z = R.ou_sequence(3, 200_000, R.iso_gd("B"), ds=ds)
    # correlation length 1/(2 pi n00) = 14.5 m = 58 samples: ~3400 independent lengths -> ~3 % on var
    assert np.var(z) == pytest.approx(sigma ** 2, rel=0.1)
    rho1 = np.corrcoef(z[:-1], z[1:])[0, 1]
    assert rho1 == pytest.approx(phi, abs=2e-3)


def test_rear_tracks():
    T, ds, u = 3.0, 0.025, 10.0
    rd = R.Road(road_class="C", ds=ds, speed=u, rear_track="delayed", t_end=T)
    t = np.arange(0, 2.0, 1e-3)
    tau = 3.6 / u
    z1, _ = rd(t)
    _, z2 = rd(t + tau)
    np.testing.assert_allclose(z2, z1, rtol=0, atol=1e-15)
    same = R.Road(road_class="C", ds=ds, speed=u, rear_track="same", t_end=T)
    a, b = same(t)
    assert np.array_equal(a, b) and np.array_equal(a, rd(t)[0])
    ind = R.Road(road_class="C", ds=ds, speed=u, rear_track="independent", t_end=T)
    a, b = ind(t)
    assert np.array_equal(a, rd(t)[0])
    other = R.ou_sequence(1 ^ R.GOLDEN, len(ind.zr), R.iso_gd("C"), ds=ds)
    assert np.array_equal(ind.zr, other)
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.9
    # non-integer delay in samples: rear still equals the front delayed (linear interpolation)
    rd2 = R.Road(road_class="C", ds=0.07, speed=u, rear_track="delayed", t_end=T)
    assert rd2.fr != 0.0
    _, z2 = rd2(t + tau)
    # front at t vs rear at t + tau, both linear interpolation of the same sequence
    np.testing.assert_allclose(z2, rd2(t)[0], rtol=0, atol=1e-14)
    # breakpoints include both kink families
    bp = rd2.breakpoints(0.0, 0.1)
    assert len(bp) > 2 * int(0.1 / 0.007) - 2


def test_road_segments_are_the_linear_pieces():
    rd = R.Road(road_class="B", ds=0.07, speed=9.0, rear_track="delayed", t_end=2.0)
    bp = rd.breakpoints(0.0, 1.0)
    for s in range(0, len(bp) - 1, 7):
        ta, tb = bp[s], bp[s + 1]
        tf, z1, dz1, tr, z2, dz2 = rd.segment(ta, tb)
        tt = np.linspace(ta, tb, 5)
        a, b = rd(tt)
        np.testing.assert_allclose(a, z1 + dz1 * (tt - tf), atol=1e-15)
        np.testing.assert_allclose(b, z2 + dz2 * (tt - tr), atol=1e-15)


# ----------------------------------------------------------------------------- model ----------
def test_static_equilibrium():
    P = H.make_params({})
    eq = H.static_equilibrium(P, (0.013, -0.004))
    assert np.all(eq["residual"] < 1e-10)
    np.testing.assert_allclose(eq["Ft"], P.W, rtol=1e-12)
    # default m3 = 10689.5 ~ 2 A1 P0 / g: x_static ~ 0 and k(0) = 116 650 N/m (docs/MODEL.md §2.1)
    assert np.all(np.abs(eq["x"]) < 1e-6)
    np.testing.assert_allclose(eq["k"], 116650.0, rtol=1e-4)
    # x_static does not depend on the road heights (statically determinate)
    eq0 = H.static_equilibrium(P, (0.0, 0.0))
    np.testing.assert_allclose(eq["x"], eq0["x"], atol=1e-12)
    # heavier body: more compression, stiffer spring; gas law holds at x_static
    P2 = H.make_params(dict(m3=1.3 * 10689.5, J=1.3 * 34634.0))
    e2 = H.static_equilibrium(P2, (0.0, 0.0))
    assert np.all(e2["x"] > 0.01) and np.all(e2["k"] > eq["k"])
    Fs = P2.F0 * (1 - P2.kH * e2["x"]) ** (-P2.r)
    np.testing.assert_allclose(Fs, [P2.m3g / 2, P2.m3g / 2], rtol=1e-12)
    # front/rear asymmetric CG
    P3 = H.make_params(dict(a=1.5, b=2.1))
    e3 = H.static_equilibrium(P3, (0.0, 0.0))
    assert e3["x"][0] > e3["x"][1]
    np.testing.assert_allclose(e3["Ft"], P3.W, rtol=1e-12)


def test_gas_singularity_is_an_error():
    with pytest.raises(H.ModelError):
        H.static_equilibrium(H.make_params(dict(m3=50 * 10689.5)), (0.0, 0.0))


def test_stop_forces():
    P = H.make_params({})
    assert H._stop_s(P, 0.0, 5.0) == 0.0
    assert H._stop_s(P, 0.13, 0.0) == pytest.approx(5e6 * 0.01)
    assert H._stop_s(P, 0.13, -10.0) == 0.0           # cannot pull: max(0, 5e4 - 2e5)
    assert H._stop_s(P, -0.11, 0.0) == pytest.approx(-5e6 * 0.01)
    assert H._stop_s(P, -0.11, 10.0) == 0.0
    x = np.array([0.0, 0.13, 0.13, -0.11, -0.11])
    v = np.array([5.0, 0.0, -10.0, 0.0, 10.0])
    np.testing.assert_array_equal(H._stop_v(P, x, v), [H._stop_s(P, a, b) for a, b in zip(x, v)])


@pytest.mark.parametrize("layout", ["S0", "S1", "S2"])
def test_scalar_and_vector_rhs_agree(layout):
    P = H.make_params(dict(layout=layout, ct1=300.0, ct2=200.0))
    eq = H.static_equilibrium(P, (0.0, 0.0))
    rng = np.random.default_rng(0)
    N = 50
    y = eq["y0"][:, None] + rng.normal(size=(10, N)) * np.array([0.05, 0.03, 0.05, 0.05, 1, 1, 1, 1, 3e3, 3e3])[:, None]
    zr = rng.normal(size=(4, N)) * 0.05                # includes stops and lift-off
    dv = H.generalized_accelerations(P, y, *zr)
    ds = np.array([H.generalized_accelerations(P, y[:, j], *zr[:, j]) for j in range(N)]).T
    np.testing.assert_allclose(dv, ds, rtol=1e-13, atol=1e-12)


def test_layout_switches():
    base = dict(road_class="C")
    # c_replaces_orifice drops Cp in S1/S2, is ignored in S0
    a = H.simulate_rk4(dict(base, layout="S1", c_replaces_orifice=True), 2.5, 1e-3)["rms_array"]
    b = H.simulate_rk4(dict(base, layout="S1", Cp=0.0), 2.5, 1e-3)["rms_array"]
    np.testing.assert_array_equal(a, b)
    a = H.simulate_rk4(dict(base, layout="S0", c_replaces_orifice=True), 2.5, 1e-3)["rms_array"]
    b = H.simulate_rk4(dict(base, layout="S0"), 2.5, 1e-3)["rms_array"]
    np.testing.assert_array_equal(a, b)
    # S2 with b = 0 or c = 0 is exactly S0
    s0 = H.simulate_rk4(dict(base, layout="S0"), 2.5, 1e-3)["rms_array"]
    for kw in (dict(b1=0.0, b2=0.0), dict(c1=0.0, c2=0.0)):
        np.testing.assert_array_equal(H.simulate_rk4(dict(base, layout="S2", **kw), 2.5, 1e-3)["rms_array"], s0)


def test_s2_limits_nonlinear():
    """S2 -> S0 as b -> 0 and S2 -> S1(c = 0) as c -> inf, errors shrinking ~10x per decade."""
    kw = dict(t_settle=1.0)
    s0 = H.simulate_rk4(dict(kw, layout="S0"), 2.0, 1e-4)["rms_array"]
    e = [np.max(np.abs(H.simulate_rk4(dict(kw, layout="S2", b1=bb, b2=bb), 2.0, 1e-4)["rms_array"] / s0 - 1))
         for bb in (10.0, 1.0)]
    assert e[1] < 0.01 and e[1] < 0.2 * e[0]
    s1 = H.simulate_rk4(dict(kw, layout="S1", c1=0.0, c2=0.0, b1=300.0, b2=300.0), 2.0, 1e-4)["rms_array"]
    e = [np.max(np.abs(H.simulate_rk4(dict(kw, layout="S2", c1=cc, c2=cc, b1=300.0, b2=300.0), 2.0,
                                      1e-4)["rms_array"] / s1 - 1)) for cc in (1e5, 1e6)]
    assert e[1] < 0.03 and e[1] < 0.2 * e[0]


def test_solve_ivp_agrees_with_rk4():
    """DOP853 (segment by segment between road kinks) vs RK4 h = 0.5 ms, S2 defaults."""
    t_end, h = 4.0, 0.5e-3
    ra = H.simulate({}, t_end, sample_dt=h, rtol=1e-9)
    rb = H.simulate_rk4({}, t_end, h)
    np.testing.assert_allclose(ra["rms_array"], rb["rms_array"], rtol=1e-6)
    assert ra["n_rms_samples"] == rb["n_rms_samples"] == 4000
    np.testing.assert_allclose(ra["x_static"], rb["x_static"], atol=1e-14)


def test_solve_ivp_unsegmented_and_methods_agree():
    p = dict(t_settle=0.2)
    ref = H.simulate(p, 0.6, rtol=1e-10)["rms_array"]
    un = H.simulate(p, 0.6, rtol=1e-9, segmented=False)["rms_array"]
    rk = H.simulate(p, 0.6, method="RK45", rtol=1e-9)["rms_array"]
    np.testing.assert_allclose(un, ref, rtol=1e-5)
    np.testing.assert_allclose(rk, ref, rtol=1e-5)


def test_rms_left_point_and_series():
    r = H.simulate(dict(t_settle=2.0), 3.0, sample_dt=1e-3, return_series=True)
    assert r["n_rms_samples"] == 1000
    m = (r["t"] >= 2.0 - 1e-12) & (r["t"] < 3.0 - 1e-12)
    np.testing.assert_allclose(np.sqrt(np.mean(r["dtl_front"][m] ** 2)), r["rms"]["dtl_front"], rtol=1e-14)
    # starts at rest in static equilibrium on the actual road heights
    assert abs(r["body_acc"][0]) < 1e-9 and abs(r["dtl_front"][0]) < 1e-6 and abs(r["sws_rear"][0]) < 1e-12


def test_tyre_lift_off_is_one_sided():
    r = H.simulate_rk4(dict(layout="S0", road_class="F", speed=20.0, t_settle=0.5), 2.0, 2.5e-4,
                       return_series=True)
    assert r["lift_off"] and np.all(r["min_tyre_force"] == 0.0)
    W = H.make_params({}).W
    s = r["series"]
    assert np.max(s[4]) == pytest.approx(W[0], rel=1e-12) or np.max(s[5]) == pytest.approx(W[1], rel=1e-12)
    assert np.max(s[4]) <= W[0] * (1 + 1e-12) and np.max(s[5]) <= W[1] * (1 + 1e-12)


def test_rk4_series_is_zero_before_settle():
    # the series must not carry uninitialised memory before t_settle (it once did: np.empty)
    r = H.simulate_rk4(dict(t_settle=0.5), 1.0, 1e-3, return_series=True)
    k0 = int(round(0.5 / 1e-3))
    assert np.all(r["series"][:, :k0] == 0.0) and np.all(np.isfinite(r["series"]))
    assert np.all(r["series"][4:, k0:] != 0.0)


def test_linear_modes_match_the_specification():
    m = H.linear_modes(dict(layout="S0"))
    f = dict(zip(m["dominant"], m["freqs_hz"]))
    assert set(f) == {"heave", "pitch", "front wheel hop", "rear wheel hop"}
    assert f["heave"] == pytest.approx(0.71, abs=0.01)
    assert f["pitch"] == pytest.approx(0.71, abs=0.01)
    assert f["front wheel hop"] == pytest.approx(7.8, abs=0.05)
    assert f["rear wheel hop"] == pytest.approx(7.2, abs=0.05)
    # S1 inerters add mass: every mode slower; S2 undamped is S0
    m1 = H.linear_modes(dict(layout="S1", b1=300.0, b2=300.0))
    assert np.all(m1["freqs_hz"] < m["freqs_hz"])
    np.testing.assert_allclose(H.linear_modes({})["freqs_hz"], m["freqs_hz"])


# ----------------------------------------------------------------------------- Lyapunov -------
@pytest.mark.parametrize("layout", ["S0", "S1", "S2"])
@pytest.mark.parametrize("rear", ["same", "independent"])
def test_lyapunov_matrices_are_the_jacobian_of_the_rhs(layout, rear):
    """A, C of the linear model = finite-difference Jacobian of the nonlinear rhs at static."""
    p = dict(layout=layout, Cp=0.0, rear_track=rear, ct1=150.0, ct2=100.0)
    ss = L.linear_state_space(p)
    P = H.make_params(p)
    eq = H.static_equilibrium(P, (0.0, 0.0))
    A, C, D = ss["A"], ss["C"], ss["D"]
    nu = 2 if layout == "S2" else 0
    nr = A.shape[0] - 8 - nu
    Rsel = np.ones((2, 1)) if nr == 1 else np.eye(2)
    al, be = ss["alpha"], ss["beta"]
    x0 = np.concatenate([eq["y0"][: 8 + nu], np.zeros(nr)])

    def full(xa, w):
        y = np.zeros(10)
        y[: 8 + nu] = xa[: 8 + nu]
        r = xa[8 + nu:]
        zr = Rsel @ r
        zrd = Rsel @ (-al * r + be * w)
        d = H.generalized_accelerations(P, y, zr[0], zr[1], zrd[0], zrd[1])
        dx = np.concatenate([d[: 8 + nu], -al * r + be * w])
        out, _ = H.outputs(P, y[:, None], zr[:1], zr[1:], zrd[:1], zrd[1:], eq["x"])
        return dx, out[:, 0]

    f0, o0 = full(x0, np.zeros(nr))
    n = len(x0)
    scale = np.array([1e-4] * 4 + [1e-3] * 4 + [1.0] * nu + [1e-4] * nr)
    J = np.zeros((n, n))
    Jo = np.zeros((6, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = scale[j]
        fp, op = full(x0 + e, np.zeros(nr))
        fm, om = full(x0 - e, np.zeros(nr))
        J[:, j] = (fp - fm) / (2 * scale[j])
        Jo[:, j] = (op - om) / (2 * scale[j])
    np.testing.assert_allclose(A, J, rtol=1e-5, atol=1e-6 * np.max(np.abs(A)))
    for i in range(6):
        np.testing.assert_allclose(C[i], Jo[i], rtol=1e-5, atol=1e-6 * np.max(np.abs(C[i])))
    Jw = np.zeros((6, nr))
    for j in range(nr):
        w = np.zeros(nr)
        w[j] = 1e-3
        Jw[:, j] = (full(x0, w)[1] - full(x0, -w)[1]) / 2e-3
    np.testing.assert_allclose(D, Jw, rtol=1e-6, atol=1e-9 * np.max(np.abs(D)))


def test_lyapunov_errors_and_feedthrough():
    with pytest.raises(NotImplementedError, match="delayed"):
        L.stationary_rms(dict(LINEAR_S1, rear_track="delayed"))
    with pytest.raises(ValueError, match="Cp"):
        L.stationary_rms(dict(LINEAR_S1, Cp=5000.0))
    with pytest.raises(ValueError, match="stable"):
        L.stationary_rms(dict(layout="S0", Cp=0.0, rear_track="same"))
    # tyre damping passes white noise straight into DTL (and, in S1, into the accelerations)
    r = L.stationary_rms(dict(LINEAR_S1, ct1=100.0, ct2=100.0))
    assert np.isinf(r["dtl_front"]) and np.isinf(r["body_acc"]) and np.isfinite(r["sws_front"])
    r = L.stationary_rms(dict(layout="S2", Cp=0.0, rear_track="same", ct1=100.0, ct2=100.0))
    assert np.isinf(r["dtl_rear"]) and np.isfinite(r["body_acc"])
    # road state: stationary variance = sigma_z^2 of the spatial OU
    r = L.stationary_rms(LINEAR_S1)
    assert r["sigma_road"] == pytest.approx(R.ou_params(R.iso_gd("A"), 0.1, 0.011, 0.025)[0], rel=1e-12)
    assert r["lyapunov_residual"] < 1e-10


def test_lyapunov_layout_limits():
    """S2 with b -> inf is S1 with b = 0 (same c); errors ~ 1/b."""
    base = dict(Cp=0.0, rear_track="same", road_class="A")
    s1 = L.stationary_rms(dict(base, layout="S1", b1=0.0, b2=0.0))["rms_array"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        s2 = L.stationary_rms(dict(base, layout="S2", b1=1e6, b2=1e6))["rms_array"]
    np.testing.assert_allclose(s2, s1, rtol=2e-4)
    # rear 'same' on a front/rear symmetric car does not excite pitch at all
    s = L.stationary_rms(dict(base, layout="S1", m2=550.0, b1=300.0, b2=300.0, c1=3000.0, c2=3000.0))
    assert s["pitch_acc"] < 1e-8 * s["body_acc"]


def test_lyapunov_matches_long_rk4_run():
    """Linear S1 (Cp = 0, c = 8000, b = 300), class A, independent tracks, 10 m/s.

    12 seeds x 100 s (after 5 s settling) of RK4 with h = ds/u = 2.5 ms.  Tolerance:
    4 standard errors (estimated from the seed-to-seed spread, ~0.7-1.3 % here) plus 0.5 % for
    the sampled piecewise-linear road (a frequency-domain calculation gives -0.25 % on the
    accelerations, -0.4 % on DTL and 5e-5 on SWS for the time-averaged variance at ds = 25 mm;
    sampling at the road grid points partly offsets it) and RK4 (~1e-6 at this h)."""
    p = dict(LINEAR_S1, t_settle=5.0)
    ly = L.stationary_rms(p)["rms_array"]
    rs = np.array([H.simulate_rk4(dict(p, seed=s), 105.0, 2.5e-3)["rms_array"] for s in range(1, 13)])
    pooled = np.sqrt(np.mean(rs ** 2, axis=0))
    se = rs.std(axis=0, ddof=1) / np.sqrt(len(rs))
    rel = pooled / ly - 1
    tol = 4 * se / pooled + 0.005
    print("\nLyapunov RMS :", ly)
    print("RK4 pooled   :", pooled)
    print("rel diff     :", rel)
    print("rel std err  :", se / pooled)
    assert np.all(np.abs(rel) < tol), (rel, tol)
    assert np.all(np.abs(rel) < 0.05)
