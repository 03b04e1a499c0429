"""The Python half of `cargo xtask bench` (BENCHMARKS.md): the .fmu driven by fmpy, and the
independent SciPy model, timed in CPU seconds (time.process_time, best of several repetitions).

    python fmu-tests/bench/bench_python.py --fmu target/bench/hpis.fmu --out target/bench/python.json
        [--t 600] [--scipy-t 20] [--quick]

Writes one JSON document: every run with its configuration, CPU seconds (best and all), and
its six RMS values. `cargo xtask bench` puts them into BENCHMARKS.md next to the Rust figures.

- fmpy, low level (`FMU2Slave`): the loop a Python master writes: instantiate, set the
  parameters, setupExperiment, initialise, doStep at a fixed communication step, read the six
  RMS values, terminate, free. The library is loaded by each run's FMU2Slave, outside the
  timing (as the Rust importer's Fmu::open is), and unloaded by its freeInstance.
- fmpy, high level (`simulate_fmu`): the README's one-liner (records the outputs at every
  communication point, as it always does).
- Road mode: both give fmi2SetupExperiment the stop time, with which the FMU shares its road
  samples across the runs of a process; but fmpy unloads the library in freeInstance, which
  loses them. Each fmpy record says which it was, as measured after the run: "road_mode" is
  "shared" if the library was still mapped, "own" (every run generates its road) if not.
- fmpy, Model Exchange: `simulate_fmu` with CVode at fmpy's default tolerance (1e-5) and at
  1e-7 over ME_T simulated seconds (output every 10 ms, as CVode in fmpy needs), beside the same
  call on the Co-Simulation interface; the fmi2GetDerivatives calls and events are counted in a
  second, untimed run with fmpy's call logger.
- SciPy: `hpis_ref.simulate` (solve_ivp, DOP853, rtol 1e-8: the reference-quality run, used to
  cross-check the RMS values) and, as the cheaper run a Python user might settle for, RK45 at
  rtol 1e-5; `hpis_ref.simulate_rk4` (fixed-step RK4 in plain Python) at 5 ms.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # fmu-tests/, for `reference` and `hpis_names`

from hpis_names import RMS_NAMES  # noqa: E402
LAYOUT_VALUE = {"S0": 1, "S1": 2, "S2": 3}
ME_T = 60.0
DEFAULT_DT = 0.005


def kernel_road_params():
    """road_ds, m3, J of the C kernel's road and vehicle (hpis_ck.c)."""
    A1, P0, g, a, b = 5.8e-3, 9.04e6, 9.81, 1.8, 1.8
    m3 = A1 * P0 * (a + b) / (g * b)
    return 0.0025, m3, m3 * a * b


def road_params(road: str):
    if road == "kernel":
        return kernel_road_params()
    return 0.025, 10689.5, 34634.0


def best_of(reps, fn):
    """Runs fn() reps times; returns (cpu list, last result); results must agree exactly.
    fn returns either a result (timed whole) or a pair (cpu seconds, result) it timed itself."""
    cpus, result = [], None
    for _ in range(max(1, reps)):
        c0 = time.process_time()
        r = fn()
        c = time.process_time() - c0
        if isinstance(r, Timed):
            c, r = r.cpu, r.result
        cpus.append(c)
        if result is not None and list(r) != list(result):
            raise RuntimeError(f"repetitions disagree: {r} vs {result}")
        result = r
    return cpus, result


class Timed:
    def __init__(self, cpu, result):
        self.cpu, self.result = cpu, result


def record(section, kind, layout, road, dt, comm, t_end, cpus, rms, **extra):
    best = min(cpus)
    r = dict(section=section, kind=kind, layout=layout, road=road, dt=dt, comm=comm, t_end=t_end,
             cpu=best, cpu_all=cpus, rms=[float(x) for x in rms], rate=t_end / best if best > 0 else None)
    r.update(extra)
    print(f"  {section:<12} {kind:<14} {layout} {road:<7} dt={dt} comm={comm} T={t_end}: "
          f"{best:.4f} s CPU, {t_end / best:.0f} sim-s/CPU-s", file=sys.stderr, flush=True)
    return r


def failed(section, kind, layout, road, dt, comm, t_end, err):
    print(f"  {section} {kind} {layout} {road}: FAILED {err}", file=sys.stderr, flush=True)
    return dict(section=section, kind=kind, layout=layout, road=road, dt=dt, comm=comm,
                t_end=t_end, error=str(err))


# ------------------------------------------------------------------------------- fmpy --------
def library_mapped(unzipdir):
    """Whether a shared library from the extracted FMU is still mapped into this process (None:
    cannot tell)."""
    d = os.path.realpath(str(unzipdir))
    try:
        with open("/proc/self/maps") as f:
            return any(d in line for line in f)
    except OSError:
        return None


def road_mode(unzipdir):
    """The road mode of the fmpy run that just ended (see the module's docstring)."""
    mapped = library_mapped(unzipdir)
    return None if mapped is None else ("shared" if mapped else "own")


class FmpyLoop:
    """A hand-written fmpy master on the low-level FMU2Slave API."""

    def __init__(self, fmu_path):
        from fmpy import extract, read_model_description

        self.md = read_model_description(fmu_path)
        self.unzipdir = extract(fmu_path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.rms_vrs = [self.vr[n] for n in RMS_NAMES]

    def run(self, layout, road, dt, comm, t_end):
        """One run, timed from fmi2Instantiate to fmi2FreeInstance. fmpy loads the library in
        FMU2Slave() and unloads it in freeInstance(), so each run has its own FMU2Slave; the
        loading is left out of the timing, as Fmu::open is in the Rust importer's figures."""
        from fmpy.fmi2 import FMU2Slave

        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                      modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="bench")
        vr = self.vr
        road_ds, m3, J = road_params(road)
        n = max(0, math.ceil(t_end / comm - 1e-9))
        c0 = time.process_time()
        s.instantiate(loggingOn=False)
        s.setInteger([vr["layout"]], [LAYOUT_VALUE[layout]])
        s.setReal([vr["dt"], vr["road_ds"], vr["m3"], vr["J"]], [dt, road_ds, m3, J])
        s.setupExperiment(startTime=0.0, stopTime=t_end)
        s.enterInitializationMode()
        s.exitInitializationMode()
        t = 0.0
        do_step = s.doStep
        for k in range(n):
            nxt = t_end if k + 1 == n else (k + 1) * comm
            do_step(currentCommunicationPoint=t, communicationStepSize=nxt - t)
            t = nxt
        rms = s.getReal(self.rms_vrs)
        s.terminate()
        s.freeInstance()
        return Timed(time.process_time() - c0, tuple(rms))

    def close(self):
        import shutil
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def fmpy_simulate(unzipdir, layout, comm, t_end):
    from fmpy import simulate_fmu

    res = simulate_fmu(unzipdir, start_values={"layout": LAYOUT_VALUE[layout]}, stop_time=t_end,
                       step_size=comm, output_interval=comm, output=RMS_NAMES,
                       fmi_type="CoSimulation")
    last = res[-1]
    return tuple(float(last[n]) for n in RMS_NAMES)


def fmpy_interface(unzipdir, layout, t_end, fmi_type, rtol=None, logger=None):
    from fmpy import simulate_fmu

    res = simulate_fmu(unzipdir, start_values={"layout": LAYOUT_VALUE[layout]}, stop_time=t_end,
                       output_interval=0.01, output=RMS_NAMES, fmi_type=fmi_type,
                       relative_tolerance=rtol, fmi_call_logger=logger)
    last = res[-1]
    return tuple(float(last[n]) for n in RMS_NAMES)


def me_counts(unzipdir, layout, t_end, rtol):
    """fmi2GetDerivatives calls and event iterations (fmi2EnterEventMode calls) of one run."""
    counts = {"fmi2GetDerivatives": 0, "fmi2EnterEventMode": 0}

    def logger(line):
        for k in counts:
            if line.startswith(k + "("):
                counts[k] += 1
    fmpy_interface(unzipdir, layout, t_end, "ModelExchange", rtol, logger)
    return counts["fmi2GetDerivatives"], counts["fmi2EnterEventMode"]


# ------------------------------------------------------------------------------- SciPy -------
def scipy_run(layout, t_end, method, rtol):
    from reference import hpis_ref

    r = hpis_ref.simulate({"layout": layout}, t_end, method=method, rtol=rtol)
    return tuple(float(x) for x in r["rms_array"]), int(r["nfev"])


def rk4_run(layout, t_end, h):
    from reference import hpis_ref

    r = hpis_ref.simulate_rk4({"layout": layout}, t_end, h)
    return tuple(float(x) for x in r["rms_array"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--t", type=float, default=600.0)
    ap.add_argument("--scipy-t", type=float, default=20.0)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    T = a.t
    reps10 = 1 if a.quick else 3
    reps1 = 1 if a.quick else 2
    runs = []
    started = time.time()

    import fmpy
    import numpy
    import scipy

    loop = FmpyLoop(a.fmu)
    print("[py 1/3] fmpy FMU2Slave loop", file=sys.stderr, flush=True)
    cases = [(l, "default") for l in ("S0", "S1", "S2")] + [("S2", "kernel")]
    for layout, road in cases:
        for comm, reps in ((0.01, reps10), (0.001, reps1)):
            try:
                cpus, rms = best_of(reps, lambda: loop.run(layout, road, DEFAULT_DT, comm, T))
                runs.append(record("fmpy", "fmpy_loop", layout, road, DEFAULT_DT, comm, T, cpus, rms,
                                   road_mode=road_mode(loop.unzipdir)))
            except Exception as e:  # noqa: BLE001 - reported, not fatal
                runs.append(failed("fmpy", "fmpy_loop", layout, road, DEFAULT_DT, comm, T, e))

    print("[py 2/3] fmpy simulate_fmu", file=sys.stderr, flush=True)
    # simulate_fmu records every communication point: at 1 ms that is 600 000 rows for 600 s,
    # so the 1 ms run is shorter.
    for comm, t_end in ((0.01, T), (0.001, min(T, 60.0))):
        try:
            cpus, rms = best_of(reps1, lambda: fmpy_simulate(loop.unzipdir, "S2", comm, t_end))
            runs.append(record("fmpy", "fmpy_simulate", "S2", "default", DEFAULT_DT, comm, t_end, cpus, rms,
                               road_mode=road_mode(loop.unzipdir)))
        except Exception as e:  # noqa: BLE001
            runs.append(failed("fmpy", "fmpy_simulate", "S2", "default", DEFAULT_DT, comm, t_end, e))

    print(f"[py] fmpy Model Exchange under CVode ({ME_T} s simulated)", file=sys.stderr, flush=True)
    for layout in ("S0", "S1", "S2"):
        for kind, rtol in (("me_cvode_default", None), ("me_cvode_1e-7", 1e-7), ("cs", None)):
            fmi_type = "CoSimulation" if kind == "cs" else "ModelExchange"
            try:
                cpus, rms = best_of(reps1, lambda: fmpy_interface(loop.unzipdir, layout, ME_T, fmi_type, rtol))
                extra = {}
                if kind != "cs":
                    extra["nfev"], extra["events"] = me_counts(loop.unzipdir, layout, ME_T, rtol)
                runs.append(record("fmpy_me", kind, layout, "default", None, 0.01, ME_T, cpus, rms, **extra))
            except Exception as e:  # noqa: BLE001
                runs.append(failed("fmpy_me", kind, layout, "default", None, 0.01, ME_T, e))
    loop.close()

    print(f"[py 3/3] SciPy reference model ({a.scipy_t} s simulated)", file=sys.stderr, flush=True)
    ts = a.scipy_t
    for layout in ("S0", "S1", "S2"):
        try:
            nfev = {}

            def go(layout=layout):
                rms, nfev["n"] = scipy_run(layout, ts, "DOP853", 1e-8)
                return rms
            cpus, rms = best_of(1, go)
            runs.append(record("scipy", "solve_ivp_DOP853_1e-8", layout, "default", None, None, ts,
                               cpus, rms, nfev=nfev["n"]))
        except Exception as e:  # noqa: BLE001
            runs.append(failed("scipy", "solve_ivp_DOP853_1e-8", layout, "default", None, None, ts, e))
    for layout in ("S2",):
        try:
            nfev = {}

            def go(layout=layout):
                rms, nfev["n"] = scipy_run(layout, ts, "RK45", 1e-5)
                return rms
            cpus, rms = best_of(1, go)
            runs.append(record("scipy", "solve_ivp_RK45_1e-5", layout, "default", None, None, ts,
                               cpus, rms, nfev=nfev["n"]))
        except Exception as e:  # noqa: BLE001
            runs.append(failed("scipy", "solve_ivp_RK45_1e-5", layout, "default", None, None, ts, e))
        try:
            cpus, rms = best_of(1 if a.quick else 3, lambda: rk4_run(layout, ts, 0.005))
            runs.append(record("scipy", "python_rk4_5ms", layout, "default", 0.005, None, ts, cpus, rms))
        except Exception as e:  # noqa: BLE001
            runs.append(failed("scipy", "python_rk4_5ms", layout, "default", 0.005, None, ts, e))

    doc = dict(
        python=platform.python_version(), fmpy=fmpy.__version__, numpy=numpy.__version__,
        scipy=scipy.__version__, t_end=T, scipy_t=ts, quick=a.quick, runs=runs,
        wall_s=time.time() - started,
    )
    with open(a.out, "w") as f:
        json.dump(doc, f, indent=1)
    print(f"wrote {a.out} ({time.time() - started:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
