"""Tests of masters.py (the fmpy / libcosim / ecospy harness) against the C oscillator fixture.

The fixture (fixtures/oscillator: a forced mass-spring-damper integrated by fixed-step RK4) is
built here with gcc into a temporary directory and zipped with Python's zipfile. Each master must
reproduce, bit for bit, a Python transcription of the fixture's RK4 fed that master's own
rounding of t and h (see MASTERS.md): this shows that the start values (including an Enumeration
given by item name) and the inputs reach the FMU in every master. The masters then agree with
each other to rounding (~1e-14 relative here).

Run:  python -m pytest -q fmu-tests/test_masters_fixture.py   (from the repository root; about 7 s)
"""
from __future__ import annotations

import itertools
import math
import platform
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import masters as M

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / "fixtures" / "oscillator"
GUID = "{5f1c7b2e-8a4d-4c3b-9e6f-0a1b2c3d4e5f}"
PI = 3.14159265358979323846   # as oscillator.c (== math.pi)
MASTER_NAMES = list(M.MASTERS)

START = {"k": 30.0, "c": 0.3, "A": 2.0, "f": 0.7, "x0": 0.05, "v0": -0.1,
         "forcing": "cosine", "include_input": True, "label": "harness 100% %s %n"}
OUTPUTS = ["x", "v", "a", "rms_x", "n_steps"]
STOP, STEP = 2.0, 0.01
# Agreement between masters: the FMU is deterministic, but each master passes its own rounding of
# t_k and h (fmpy: t0 + k*h and differences of those; libcosim: integer ns converted; ecos: t += h).
# Observed: relative differences up to ~1e-14 over 200 steps.
RTOL, ATOL = 1e-12, 1e-13


def constant_input(t):
    return {"F_in": 0.5}


def varying_input(t):
    return {"F_in": (0.5 if t < 1.0 else -0.25) + 0.1 * math.sin(5.0 * t)}


# ------------------------------------------------------------------------------ fixtures ----
def build_fixture(out: Path, guid: str = GUID, cflags: tuple[str, ...] = ()) -> Path:
    """oscillator.c -> out/oscillator.fmu (modelDescription with the given GUID)."""
    so = out / "oscillator.so"
    out.mkdir(parents=True, exist_ok=True)
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-fPIC", "-shared",
                    "-fvisibility=hidden", *cflags, "-o", str(so), str(FIXTURE / "oscillator.c"),
                    "-lm"], check=True, capture_output=True)
    xml = (FIXTURE / "modelDescription.xml").read_text(encoding="utf-8")
    assert GUID in xml
    fmu = out / "oscillator.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml.replace(GUID, guid))
        z.write(so, "binaries/linux64/oscillator.so")
    return fmu


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc not found: cannot build the oscillator fixture FMU")
    if sys.platform != "linux" or platform.machine() not in ("x86_64", "AMD64"):
        pytest.skip("the fixture is packaged for linux64 only")
    d = tmp_path_factory.mktemp("oscillator")
    return {"good": build_fixture(d / "good"),
            "bad_guid": build_fixture(d / "bad_guid", guid="{00000000-0000-0000-0000-000000000000}"),
            "no_dostep": build_fixture(d / "no_dostep", cflags=("-DOMIT_DOSTEP",))}


_runs: dict = {}


def run(fmus, master, inputs, **kw):
    """Cached run of the standard scenario."""
    key = (master, inputs.__name__ if inputs else None, tuple(sorted(kw.items())))
    if key not in _runs:
        _runs[key] = M.MASTERS[master](fmus["good"], START, STOP, STEP, OUTPUTS, inputs, **kw)
    return _runs[key]


# ------------------------------------------------------- a Python transcription of the FMU ----
def master_times(master, n, h, start=0.0):
    """The (t_k, h_k) each master passes to fmi2DoStep (observed; see MASTERS.md)."""
    if master == "libcosim":            # integer nanoseconds, converted; h_k = t_{k+1} - t_k
        h_ns = round(h * 1e9)
        t = [k * h_ns / 1e9 for k in range(n + 1)]
        return t[:-1], [t[k + 1] - t[k] for k in range(n)]
    if master == "ecospy":              # t_{k+1} = t_k + h accumulated, h exact
        t = [start]
        for _ in range(n - 1):
            t.append(t[-1] + h)
        return t, [h] * n
    t = [start + k * h for k in range(n + 1)]          # fmpy (and the harness's input grid)
    return t[:-1], [t[k + 1] - t[k] for k in range(n)]


def reference(start, stop, h, inputs, master="fmpy"):
    """oscillator.c's model and RK4 in Python floats, fed the (t_k, h_k) that `master` passes and
    the inputs the harness samples at t0 + k*h. Same libm, same operation order: it reproduces
    the FMU bit for bit."""
    p = dict(m=1.0, k=39.47841760435743, c=0.4, A=1.0, f=0.8, step=1e-3, x0=0.0, v0=0.0,
             forcing=2, include_input=True)
    p.update({k: v for k, v in start.items() if k in p})
    if isinstance(p["forcing"], str):
        p["forcing"] = {"off": 1, "sine": 2, "cosine": 3}[p["forcing"]]
    w = 2.0 * PI * p["f"]

    def acc(t, x, v, fin):
        g = {1: 0.0, 2: p["A"] * math.sin(w * t), 3: p["A"] * math.cos(w * t)}[p["forcing"]]
        return (g + (fin if p["include_input"] else 0.0) - p["c"] * v - p["k"] * x) / p["m"]

    n = round(stop / h)
    ts, hs = master_times(master, n, h)
    u = [inputs(k * h)["F_in"] if inputs else 0.0 for k in range(n)]
    x, v, sx2, ns, time = p["x0"], p["v0"], 0.0, 0, 0.0
    rows = [(0.0, x, v, acc(0.0, x, v, u[0]), abs(x), 0)]
    for t0, hk, fin in zip(ts, hs, u):
        nsub = max(1, math.ceil(hk / p["step"] - 1e-9))
        dt = hk / nsub
        for i in range(nsub):
            t = t0 + i * dt
            k1x, k1v = v, acc(t, x, v, fin)
            k2x, k2v = v + 0.5 * dt * k1v, acc(t + 0.5 * dt, x + 0.5 * dt * k1x, v + 0.5 * dt * k1v, fin)
            k3x, k3v = v + 0.5 * dt * k2v, acc(t + 0.5 * dt, x + 0.5 * dt * k2x, v + 0.5 * dt * k2v, fin)
            k4x, k4v = v + dt * k3v, acc(t + dt, x + dt * k3x, v + dt * k3v, fin)
            x = x + dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
            v = v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
            sx2 += x * x
            ns += 1
        time = t0 + hk
        rows.append((time, x, v, acc(time, x, v, fin), math.sqrt(sx2 / ns), ns))
    cols = list(zip(*rows))
    return M.Result(f"reference({master})", "", np.array(cols[0]),
                    {name: np.array(c) for name, c in zip(OUTPUTS, cols[1:])})


# --------------------------------------------------------------------------------- tests ----
@pytest.mark.parametrize("inputs", [constant_input, varying_input], ids=["constant", "varying"])
def test_masters_agree_with_each_other_and_the_reference(fmus, inputs):
    results = {m: run(fmus, m, inputs) for m in MASTER_NAMES}
    for name, r in results.items():
        assert len(r.time) == round(STOP / STEP) + 1, name
        assert r.time[0] == 0.0 and abs(r.time[-1] - STOP) < 1e-12, name
        assert r.final["n_steps"] == 2000 and r["n_steps"][0] == 0, name   # 10 RK4 sub-steps/step
        assert r["x"][0] == START["x0"] and r["v"][0] == START["v0"], name
        # bit for bit, given the master's own rounding of t and h
        c = M.compare(reference(START, STOP, STEP, inputs, name), r, OUTPUTS, rtol=0.0, atol=0.0)
        assert c.ok, c.report
    for a, b in itertools.combinations(MASTER_NAMES, 2):
        c = M.compare(results[a], results[b], OUTPUTS, rtol=RTOL, atol=ATOL)
        assert c.ok and c.common_points == 201, c.report
        for name in OUTPUTS:
            assert math.isclose(results[a].final[name], results[b].final[name], rel_tol=RTOL,
                                abs_tol=ATOL), (name, c.report)


def test_inputs_change_the_result(fmus):
    """The time-varying input is seen (guards against an input that silently stays constant)."""
    for m in MASTER_NAMES:
        a, b = run(fmus, m, constant_input), run(fmus, m, varying_input)
        assert a["x"][1] == b["x"][1], m            # same u(t0) = 0.5 during the first step
        assert a["x"][2] != b["x"][2], m            # u(0.01) differs
        assert abs(a.final["x"] - b.final["x"]) > 1e-3, m


def test_boolean_and_string_start_values_reach_the_fmu(fmus):
    """include_input=false makes F_in irrelevant; the label is echoed in the FMU's debug log
    (fmpy with loggingOn, libcosim at TRACE; ecos never sets loggingOn)."""
    start = dict(START, include_input=False)
    for m in MASTER_NAMES:
        r = M.MASTERS[m](fmus["good"], start, 0.5, STEP, OUTPUTS, varying_input,
                         debug_logging=True)
        c = M.compare(reference(start, 0.5, STEP, varying_input, m), r, rtol=0.0, atol=0.0)
        assert c.ok, c.report
        if m != "ecospy":
            assert "label=harness 100% %s %n" in r.log, r.log[-2000:]


def test_enumeration_workaround_is_recorded(fmus):
    for m in ("libcosim", "ecospy"):
        assert any("Enumeration" in n for n in run(fmus, m, constant_input).notes), m
    assert run(fmus, "fmpy", constant_input).notes == []


def test_no_inputs_default_parameters(fmus):
    """Defaults, no inputs, another step size (25 sub-steps) and the runs' own versions."""
    res = {m: M.MASTERS[m](fmus["good"], {}, 1.0, 0.025, ["x", "rms_x", "n_steps"]) for m in MASTER_NAMES}
    for m, r in res.items():
        assert r.final["n_steps"] == 1000, m
        c = M.compare(reference({}, 1.0, 0.025, None, m), r, ["x", "rms_x", "n_steps"], rtol=0, atol=0)
        assert c.ok, c.report
        assert r.notes == []            # no Enumeration involved: the FMU is run unmodified
    assert res["fmpy"].version == "0.3.32" and res["libcosim"].version == "0.0.6"
    assert res["ecospy"].version.count(".") == 2
    for a, b in itertools.combinations(MASTER_NAMES, 2):
        c = M.compare(res[a], res[b], rtol=RTOL, atol=ATOL)
        assert c.ok, c.report


def test_default_experiment_length(fmus):
    """20 s in 2000 steps, as the DefaultExperiment: ecos's accumulated time has drifted by
    ~3e-13 s at the end, and its results differ from fmpy's and libcosim's by ~1e-12 of each
    signal's amplitude (fmpy vs libcosim: ~1e-14); each is still the FMU's exact answer for the
    (t, h) that master passed."""
    res = {m: M.MASTERS[m](fmus["good"], START, 20.0, STEP, OUTPUTS, varying_input) for m in MASTER_NAMES}
    for m, r in res.items():
        c = M.compare(reference(START, 20.0, STEP, varying_input, m), r, rtol=0.0, atol=0.0)
        assert c.ok, c.report
    drift = res["ecospy"].time[-1] - 20.0
    assert 0 < abs(drift) < 1e-11 and res["fmpy"].time[-1] == res["libcosim"].time[-1] == 20.0
    assert M.compare(res["fmpy"], res["libcosim"], rtol=1e-13, series_scale=True).ok
    for other in ("fmpy", "libcosim"):
        c = M.compare(res[other], res["ecospy"], rtol=1e-10, series_scale=True)
        assert c.ok, c.report


@pytest.mark.parametrize("master", MASTER_NAMES)
def test_in_process_run_matches_isolated_run(fmus, master):
    a = run(fmus, master, varying_input)
    b = run(fmus, master, varying_input, isolate=False)
    c = M.compare(a, b, rtol=0.0, atol=0.0, time_tol=0.0)
    assert c.ok, c.report


ERROR_CASES = {
    # an invalid start value, refused by fmi2SetReal (libcosim aborts its process on it)
    "bad_start_value": ("good", {"c": -1.0}, "c must be >= 0, got -1"),
    # an invalid Enumeration value, refused by fmi2SetInteger
    "bad_enumeration": ("good", {"forcing": 7}, "forcing must be 1 (off), 2 (sine) or 3 (cosine), got 7"),
    # a modelDescription whose GUID is not the binary's: fmi2Instantiate returns NULL
    "wrong_guid": ("bad_guid", {}, "wrong GUID {00000000-0000-0000-0000-000000000000}"),
    # fmi2DoStep returns fmi2Error (m tiny: RK4 diverges in the second step)
    "dostep_error": ("good", {"m": 1e-9}, "fmi2DoStep: solution diverged at t=0.02"),
    # the library lacks fmi2DoStep (ecos segfaults after 'Failed to load function')
    "missing_symbol": ("no_dostep", {}, "fmi2DoStep"),
}


@pytest.mark.parametrize("case", list(ERROR_CASES))
@pytest.mark.parametrize("master", MASTER_NAMES)
def test_fmu_errors_surface_as_master_error(fmus, master, case):
    which, start, expected = ERROR_CASES[case]
    with pytest.raises(M.MasterError) as info:
        M.MASTERS[master](fmus[which], start, 0.1, 0.01, ["x", "n_steps"])
    assert info.value.master == master
    assert expected in str(info.value), str(info.value)
    if case != "missing_symbol":        # the FMU itself said it
        assert any(expected in m for m in info.value.fmu_messages), str(info.value)


def test_argument_checks(fmus):
    with pytest.raises(ValueError, match="whole positive number of steps"):
        M.run_fmpy(fmus["good"], {}, 1.0, 0.3, ["x"])
    with pytest.raises(ValueError, match="integer nanoseconds"):
        M.run_libcosim(fmus["good"], {}, 1.0, 1.0 / 3.0, ["x"])
    with pytest.raises(ValueError, match="unknown variable"):
        M.run_ecospy(fmus["good"], {"nope": 1.0}, 1.0, 0.1, ["x"])
    with pytest.raises(ValueError, match="not an item"):
        M.run_fmpy(fmus["good"], {"forcing": "square"}, 1.0, 0.1, ["x"])
    with pytest.raises(ValueError, match="neither an input nor a tunable"):
        M.run_fmpy(fmus["good"], {}, 1.0, 0.1, ["x"], lambda t: {"m": 2.0})


def test_compare_reports_the_largest_difference():
    t = np.linspace(0.0, 1.0, 11)
    a = M.Result("one", "", t, {"y": np.sin(t), "n": np.arange(11), "s": np.array(["a"] * 11, object)})
    b = M.Result("two", "", t + 1e-13, {"y": np.sin(t).copy(), "n": np.arange(11),
                                        "s": np.array(["a"] * 11, object)})
    assert M.compare(a, b).ok
    b.values["y"][7] += 1e-6
    c = M.compare(a, b, rtol=1e-9)
    assert not c.ok and not c
    line = next(ln for ln in c.report.splitlines() if ln.strip().startswith("y "))
    assert "DIFFERS" in line and "0.7" in line and "1.000e-06" in line, c.report
    assert c.worst["y"][2] == pytest.approx(0.7)
    assert "n_" not in c.report and c.common_points == 11
    half = M.Result("half", "", t[::2], {"y": np.sin(t[::2])})
    c = M.compare(a, half, ["y"])
    assert c.ok and c.common_points == 6, c.report
    assert not M.compare(a, M.Result("none", "", t + 0.05, {"y": np.sin(t)})).ok
    assert a.final == {"y": math.sin(1.0), "n": 10, "s": "a"}
    assert a.at(0.3)["n"] == 3


def test_ensure_libtbb_fetches_into_a_cache(tmp_path):
    if shutil.which("apt-get") is None:
        with pytest.raises(RuntimeError, match="libtbb.so.12"):
            M.ensure_libtbb(tmp_path)
        return
    d = M.ensure_libtbb(tmp_path)
    assert (Path(d) / "libtbb.so.12").exists() and d.startswith(str(tmp_path))
    assert M.ensure_libtbb(tmp_path) == d
