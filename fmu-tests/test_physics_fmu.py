"""Physics of the built .fmu against independent physics: a second implementation (SciPy,
written without reading the FMU's code), the exact linear theory (Lyapunov), ISO 8608's PSD,
and the closed-form static equilibrium read through the calculated parameters."""

import numpy as np
import pytest
from fmpy import extract
from fmpy.fmi2 import FMU2Slave
from scipy import signal

from conftest import final_rms, simulate
from reference import hpis_ref
from reference import lyapunov

S1_TABLE2 = dict(b1=203.0, b2=212.4, c1=7687.7, c2=316.1)


def reference_rms(values, t_end, **kw):
    r = hpis_ref.simulate(values, t_end, **kw)["rms"]
    return np.array([r[k] for k in hpis_ref.INDEX_NAMES])


@pytest.mark.parametrize(
    "values, tol",
    [
        (dict(layout="S2"), 5e-4),
        (dict(layout="S0"), 5e-4),
        (dict(layout="S1", **S1_TABLE2), 2e-3),
        # Refined, the two implementations meet: what is left is their discretisation error.
        (dict(layout="S1", dt=0.0005, **S1_TABLE2), 2e-4),
    ],
)
def test_agrees_with_the_independent_scipy_model(fmu_path, model_description, values, tol):
    """Same road (bit-identical normals), same equations, integrated by DOP853 at rtol 1e-8 over
    the road's linear pieces: every RMS within `tol` (measured at the default dt: S2 2.8e-4,
    S0 1.5e-4, S1 1.1e-3; at dt = 0.5 ms, S1 5e-5)."""
    fmu = final_rms(simulate(fmu_path, model_description, values, stop=20.0, step=0.1))
    ref_values = {k: v for k, v in values.items() if k != "dt"}
    ref = reference_rms(ref_values, 20.0, sample_dt=0.25e-3)
    assert np.max(np.abs(fmu / ref - 1)) < tol, fmu / ref - 1


def test_stationary_rms_matches_the_exact_linear_theory(fmu_path, model_description):
    """A configuration linear enough: S1 with a linear damper and no orifice, a small road,
    independent tracks. The Lyapunov equation gives the exact stationary RMS of the linearised
    model; long runs over several seeds estimate it, with a standard error from the spread."""
    cfg = dict(layout="S1", Cp=0.0, c1=8000.0, c2=8000.0, b1=300.0, b2=300.0, road_class="A",
               rear_track="independent", speed=10.0)
    theory = lyapunov.stationary_rms(cfg)["rms_array"]
    seeds = range(1, 13)
    runs = np.array([
        final_rms(simulate(fmu_path, model_description,
                           dict(cfg, seed=s, road_ds=0.005, t_settle=20.0), stop=520.0, step=10.0))
        for s in seeds
    ])
    mean = np.sqrt(np.mean(runs**2, axis=0))
    se = np.std(runs, axis=0, ddof=1) / np.sqrt(len(seeds)) / mean
    rel = mean / theory - 1
    # 4 standard errors, plus 0.2 % for the sampled piecewise-linear road at 5 mm.
    assert np.all(np.abs(rel) < 4 * se + 0.002), (rel, se)
    assert np.max(se) < 0.01, "the estimate is tight enough to mean something"


def test_road_has_the_iso_8608_spectrum(fmu_path, model_description):
    """road_front over 600 s at 10 m/s (6 km of class-B road): its PSD in spatial frequency
    follows Gd(n0) * n0^2 / (n^2 + n00^2) (ISO's n^-2 above the cut-off n00) within 10 %."""
    u, fs = 10.0, 100.0
    r = simulate(fmu_path, model_description, {"speed": u}, stop=600.0, step=1 / fs, output=["road_front"])
    z = r["road_front"]
    f, p = signal.welch(z, fs=fs, nperseg=4096)
    n = f / u
    g_spatial = p * u  # one-sided PSD per unit spatial frequency
    gd, n0, n00 = 64e-6, 0.1, 0.011
    iso = gd * n0**2 / (n**2 + n00**2)
    band = (n > 0.05) & (n < 2.0)
    ratio = g_spatial[band] / iso[band]
    assert abs(np.median(ratio) - 1) < 0.10, np.median(ratio)
    # The slope: -2 decades per decade of n above the cut-off.
    slope = np.polyfit(np.log10(n[band]), np.log10(g_spatial[band]), 1)[0]
    assert abs(slope + 2) < 0.1, slope


def test_static_equilibrium_for_a_heavier_load_via_calculated_parameters(fmu_path, model_description):
    md = model_description
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu_path), modelIdentifier="hpis", instanceName="eq")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    m3 = 1.3 * 10689.5
    s.setReal([vr["m3"]], [m3])
    s.enterInitializationMode()
    x1, k1, ft1 = s.getReal([vr["x1_static"], vr["k1_static"], vr["Ft1_static"]])
    s.exitInitializationMode()
    s.freeInstance()
    A1, A2, H0, P0, r, g = 5.8e-3, 13.2e-3, 0.237, 9.04e6, 1.2, 9.81
    kappa = A1 / A2
    load = m3 * g / 2
    x = H0 / kappa * (1 - (A1 * P0 / load) ** (1 / r))
    k = A1 * P0 * kappa * r / H0 * (1 - kappa * x / H0) ** (-r - 1)
    assert x1 == pytest.approx(x, abs=1e-10)
    assert k1 == pytest.approx(k, rel=1e-9)
    assert ft1 == pytest.approx(load + 550 * g, rel=1e-12)
