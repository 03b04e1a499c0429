"""Run one FMI 2.0 Co-Simulation FMU in three independent masters and get comparable results.

    from masters import run_fmpy, run_libcosim, run_ecospy, compare

    kw = dict(start_values={"c": 0.3, "forcing": "cosine"}, stop_time=2.0, step_size=0.01,
              outputs=["x", "v", "n_steps"], inputs=lambda t: {"F_in": 0.5 if t < 1 else 0.0})
    a = run_fmpy("osc.fmu", **kw)
    b = run_libcosim("osc.fmu", **kw)
    c = run_ecospy("osc.fmu", **kw)
    print(compare(a, b, rtol=1e-12, atol=1e-15))      # a readable report; .ok is the verdict
    a.final["x"], a.time, a["x"]                        # final value, time grid, series

Masters: fmpy 0.3.32 (`fmpy.simulate_fmu`, validate=True), libcosim through libcosimpy 0.0.6,
ecos through ecospy 0.7.2. MASTERS.md beside this file has their quirks and the calls they make.

Common semantics of all three runners
-------------------------------------
* Fixed communication step `step_size`; `stop_time - start_time` must be a whole number N of
  steps (else ValueError): the masters disagree on what to do with a partial last step.
* Results hold N + 1 points: the values after fmi2ExitInitializationMode at `start_time`, then the
  values after each fmi2DoStep. Each master's own time values are kept, and they are what it
  passed to fmi2DoStep: fmpy t_k = t0 + k*h with h_k = t_{k+1} - t_k (0.30000000000000004 -
  0.2 = 0.10000000000000003); libcosim integer nanoseconds, t_k = ns/1e9, h_k = t_{k+1} - t_k;
  ecos h_k = h exactly and t_{k+1} = t_k + h accumulated (10 steps of 0.01 end at
  0.09999999999999999, 2000 at 20.000000000000327). So a deterministic FMU gives results that
  differ between masters by rounding (~1e-14 relative over 200 steps, ~1e-12 against ecos over
  2000). `compare` aligns time points with a small tolerance.
* `inputs(t) -> {name: value}` is sampled by the harness at the communication points
  t_k = t0 + k*h, k = 0..N-1, and the value u(t_k) is set before fmi2DoStep(t_k, h) (zero-order
  hold: the FMU sees it for the whole step; nothing is interpolated). u(t0) is also the input's
  value during initialization (fmpy sets inputs in initialization mode; for libcosim and ecos it is
  passed as an initial value). Outputs recorded at t_{k+1} are read before u(t_{k+1}) is set.
  For fmpy the samples become its structured `input` array with one row per t_k; fmpy
  interpolates Real inputs *linearly* between rows and holds Integer/Boolean ones, at the start
  of each step, and holds the last row after t_{N-1}; with rows exactly at its own communication
  times (computed with the same t0 + k*h) the linear interpolation returns the row values exactly.
* Start values: names from the modelDescription; Real -> float, Integer -> int, Boolean -> bool,
  String -> str, Enumeration -> int or an item name (e.g. "cosine").
* libcosim 0.0.6 and ecos 0.7.2 ignore Enumeration variables (libcosim logs a warning and drops
  them; ecos exposes no property). When a run needs one (start value, input or output), the
  harness runs those two masters on a copy of the FMU whose modelDescription redeclares each
  Enumeration variable as an Integer (same value reference, same binary: FMI 2.0 accesses both
  through fmi2Get/SetInteger). `Result.notes` records it.
* Errors: any failure, and any message the FMU logs with status fmi2Error or fmi2Fatal (even if
  the master carries on, as ecos always does), raises `MasterError`, whose text includes the
  FMU's messages. Each master runs in a subprocess by default (`isolate=True`): libcosim aborts the
  whole process (std::terminate) when a start value is refused during initialization, and ecos
  segfaults on an FMU that lacks a function; the subprocess also keeps the masters' native
  libraries apart, and its TMPDIR (where all three unpack the FMU) is removed afterwards even
  after a crash.

Run `python masters.py --worker JOBDIR` only through this module (it is the subprocess side).
"""
from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import glob
import math
import os
import pickle
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from typing import Any, Callable, Mapping, Sequence

import numpy as np

__all__ = [
    "Result", "Comparison", "MasterError", "run_fmpy", "run_libcosim", "run_ecospy", "run_all",
    "MASTERS", "compare", "ensure_libtbb", "communication_grid",
]

LIBTBB_SONAME = "libtbb.so.12"
LIBTBB_DEB = "libtbb12"
_FMI2_STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}


# --------------------------------------------------------------------------------- results ----
class MasterError(RuntimeError):
    """A master failed, or the FMU logged an error or fatal message.

    `master` names the master, `fmu_messages` holds the FMU's error/fatal messages that were
    seen (text only), `log` everything the master and the FMU printed."""

    def __init__(self, master: str, message: str, fmu_messages: Sequence[str] = (), log: str = "",
                 master_messages: Sequence[str] = ()):
        self.master, self.fmu_messages, self.log = master, list(fmu_messages), log
        text = f"{master}: {message.strip()}"
        if master_messages:
            text += "\n  master messages:\n" + "\n".join(f"    {m}" for m in master_messages)
        if self.fmu_messages:
            shown: list[list] = []              # collapse repeats: "message (x8)"
            for m in self.fmu_messages:
                if shown and shown[-1][0] == m:
                    shown[-1][1] += 1
                else:
                    shown.append([m, 1])
            text += "\n  FMU error messages:\n" + "\n".join(
                f"    {m}" + (f" (x{k})" if k > 1 else "") for m, k in shown)
        super().__init__(text)


@dataclasses.dataclass
class Result:
    """Output time series of one run.

    time    float array of N + 1 communication points (the master's own values)
    values  name -> array of N + 1 values (float64, int64, bool or object for strings)
    final   name -> last value (Python scalar)
    log     text the master and the FMU printed (with isolate=True: everything the subprocess
            wrote to stdout and stderr)
    notes   workarounds the harness applied for this master
    """

    master: str
    version: str
    time: np.ndarray
    values: dict[str, np.ndarray]
    log: str = ""
    notes: list[str] = dataclasses.field(default_factory=list)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]

    @property
    def final(self) -> dict[str, Any]:
        return {k: v[-1].item() if hasattr(v[-1], "item") else v[-1] for k, v in self.values.items()}

    def at(self, t: float, tol: float = 1e-9) -> dict[str, Any]:
        """Values at the recorded time point nearest `t` (which must be within `tol`)."""
        i = int(np.argmin(np.abs(self.time - t)))
        if abs(self.time[i] - t) > tol * max(1.0, abs(t)):
            raise KeyError(f"{self.master}: no time point within {tol} of t={t}")
        return {k: v[i].item() if hasattr(v[i], "item") else v[i] for k, v in self.values.items()}


@dataclasses.dataclass
class Comparison:
    """Outcome of `compare`: `ok`, a human-readable `report`, and per name the worst point
    `worst[name] = (abs_diff, rel_diff, t, value1, value2)`. str() gives the report."""

    ok: bool
    report: str
    common_points: int
    worst: dict[str, tuple]

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        return self.report


def _align(t1: np.ndarray, t2: np.ndarray, time_tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i1, i2) of time points that agree within time_tol * max(1, |t|)."""
    if len(t1) == 0 or len(t2) == 0:
        return np.array([], int), np.array([], int)
    j = np.clip(np.searchsorted(t2, t1), 1, len(t2) - 1) if len(t2) > 1 else np.zeros(len(t1), int)
    if len(t2) > 1:
        left_closer = np.abs(t2[j - 1] - t1) <= np.abs(t2[j] - t1)
        j = np.where(left_closer, j - 1, j)
    keep = np.abs(t2[j] - t1) <= time_tol * np.maximum(1.0, np.abs(t1))
    return np.flatnonzero(keep), j[keep]


def compare(r1: Result, r2: Result, names: Sequence[str] | None = None, rtol: float = 1e-12,
            atol: float = 0.0, time_tol: float = 1e-9, series_scale: bool = False) -> Comparison:
    """Compare two results on their common time points (those within time_tol*max(1,|t|)).

    A value pair passes when |a - b| <= atol + rtol * scale, where scale is max(|a|, |b|) at that
    point, or with series_scale=True the largest |value| of that series in either result (better
    for signals that cross zero). Non-numeric values must be equal; NaN equals NaN. Returns a
    Comparison whose report lists, per name, the largest difference, where it occurs, the two
    values there and the relative difference (to the same scale), plus the final values."""
    names = list(names) if names is not None else [n for n in r1.values if n in r2.values]
    i1, i2 = _align(np.asarray(r1.time, float), np.asarray(r2.time, float), time_tol)
    lines = [f"{r1.master} vs {r2.master}: {len(i1)} common time points "
             f"(of {len(r1.time)} and {len(r2.time)}), rtol={rtol:g}"
             f"{' of each series max |value|' if series_scale else ''}, atol={atol:g}"]
    ok = len(i1) > 0
    if not ok:
        lines.append("  no common time points")
    worst: dict[str, tuple] = {}
    header = f"  {'name':<16} {'max |diff|':>11} {'rel':>10} {'at t':>12}  {r1.master + ' value':>24}  {r2.master + ' value':>24}  verdict"
    lines.append(header)
    for name in names:
        missing = [r.master for r in (r1, r2) if name not in r.values]
        if missing:
            ok = False
            lines.append(f"  {name:<16} missing in {', '.join(missing)}")
            continue
        a, b = np.asarray(r1.values[name])[i1], np.asarray(r2.values[name])[i2]
        if len(a) == 0:
            continue
        if a.dtype.kind in "fiub" and b.dtype.kind in "fiub":
            af, bf = a.astype(float), b.astype(float)
            both_nan = np.isnan(af) & np.isnan(bf)
            d = np.where(both_nan, 0.0, np.abs(af - bf))
            d = np.where(np.isnan(d), np.inf, d)
            scale = np.maximum(np.abs(af), np.abs(bf))
            if series_scale:
                finite = scale[np.isfinite(scale)]
                scale = np.full_like(scale, finite.max() if finite.size else 0.0)
            excess = d - (atol + rtol * np.where(np.isfinite(scale), scale, 0.0))
            k = int(np.argmax(excess)) if np.any(excess > 0) else int(np.argmax(d))
            rel = d[k] / scale[k] if scale[k] > 0 else (0.0 if d[k] == 0 else np.inf)
            good = not np.any(excess > 0)
            worst[name] = (float(d[k]), float(rel), float(r1.time[i1[k]]), a[k].item(), b[k].item())
            lines.append(f"  {name:<16} {d[k]:11.3e} {rel:10.2e} {r1.time[i1[k]]:12.6g}  "
                         f"{a[k].item()!r:>24}  {b[k].item()!r:>24}  {'ok' if good else 'DIFFERS'}")
        else:
            neq = np.flatnonzero(a != b)
            good = len(neq) == 0
            k = int(neq[0]) if len(neq) else len(a) - 1
            worst[name] = (0.0 if good else math.inf, 0.0 if good else math.inf,
                           float(r1.time[i1[k]]), a[k], b[k])
            lines.append(f"  {name:<16} {'equal' if good else f'{len(neq)} differ':>11} {'':>10} "
                         f"{r1.time[i1[k]]:12.6g}  {a[k]!r:>24}  {b[k]!r:>24}  {'ok' if good else 'DIFFERS'}")
        ok = ok and good
    f1, f2 = r1.final, r2.final
    lines.append("  final values: " + ", ".join(
        f"{n}={f1[n]!r}" + ("" if f1[n] == f2[n] else f" / {f2[n]!r}")
        for n in names if n in f1 and n in f2))
    lines.append("  verdict: " + ("ok" if ok else "DIFFERENT"))
    return Comparison(ok, "\n".join(lines), len(i1), worst)


# ------------------------------------------------------------------------- shared helpers ----
def communication_grid(start_time: float, stop_time: float, step_size: float) -> np.ndarray:
    """t_k = start_time + k * step_size, k = 0..N (N steps; the formula fmpy uses)."""
    if not (step_size > 0 and math.isfinite(step_size)):
        raise ValueError(f"step_size must be > 0, got {step_size!r}")
    n = round((stop_time - start_time) / step_size)
    if n < 1 or abs(n * step_size - (stop_time - start_time)) > 1e-9 * max(1.0, abs(stop_time)):
        raise ValueError(f"stop_time - start_time = {stop_time - start_time!r} is not a whole "
                         f"positive number of steps of {step_size!r}")
    return start_time + np.arange(n + 1) * step_size


def _variables(fmu_path: str) -> dict[str, dict]:
    """name -> {type, vr, causality, variability, items} from the modelDescription (fmpy's reader,
    not validated here: each master validates in its own way)."""
    from fmpy import read_model_description

    md = read_model_description(fmu_path, validate=False)
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise ValueError(f"{fmu_path}: not an FMI 2.0 Co-Simulation FMU")
    out = {}
    for v in md.modelVariables:
        items = {}
        if v.type == "Enumeration" and v.declaredType is not None:
            items = {it.name: int(it.value) for it in v.declaredType.items}
        out[v.name] = dict(type=v.type, vr=int(v.valueReference), causality=v.causality,
                           variability=v.variability, items=items)
    return out


def _convert(var: dict, name: str, value: Any) -> Any:
    t = var["type"]
    if t == "Real":
        return float(value)
    if t == "Integer":
        return int(value)
    if t == "Enumeration":
        if isinstance(value, str):
            if value not in var["items"]:
                raise ValueError(f"{name}: {value!r} is not an item of {sorted(var['items'])}")
            return var["items"][value]
        return int(value)
    if t == "Boolean":
        return bool(value)
    if t == "String":
        return str(value)
    raise ValueError(f"{name}: unsupported type {t}")


def _prepare(fmu_path, start_values, stop_time, step_size, outputs, inputs, start_time) -> dict:
    fmu_path = os.path.abspath(os.fspath(fmu_path))
    if not os.path.isfile(fmu_path):
        raise FileNotFoundError(fmu_path)
    variables = _variables(fmu_path)
    grid = communication_grid(float(start_time), float(stop_time), float(step_size))
    sv = {}
    for name, value in (start_values or {}).items():
        if name not in variables:
            raise ValueError(f"start value for unknown variable {name!r}")
        sv[name] = _convert(variables[name], name, value)
    for name in outputs:
        if name not in variables:
            raise ValueError(f"unknown output {name!r}")
    input_names: list[str] = []
    input_rows: list[list] = []
    if inputs is not None:
        first = dict(inputs(float(grid[0])))
        input_names = list(first)
        for name in input_names:
            var = variables.get(name)
            if var is None:
                raise ValueError(f"unknown input {name!r}")
            if var["causality"] != "input" and var["variability"] != "tunable":
                raise ValueError(f"{name!r} is neither an input nor a tunable parameter")
            if var["type"] == "String":
                raise ValueError(f"{name!r}: String inputs are not supported")
        for t in grid[:-1]:
            row = dict(inputs(float(t)))
            if set(row) != set(input_names):
                raise ValueError(f"inputs({t}) returned names {sorted(row)}, expected {sorted(input_names)}")
            input_rows.append([_convert(variables[n], n, row[n]) for n in input_names])
    return dict(fmu=fmu_path, variables=variables, start_values=sv, outputs=list(outputs),
                start_time=float(grid[0]), stop_time=float(grid[-1]), step_size=float(step_size),
                n_steps=len(grid) - 1, grid=grid, input_names=input_names, input_rows=input_rows)


def _enumerations_as_integers(fmu_path: str, dest_dir: str) -> str:
    """Copy of the FMU whose ScalarVariables of type Enumeration are declared as Integer."""
    with zipfile.ZipFile(fmu_path) as zin:
        root = ET.fromstring(zin.read("modelDescription.xml"))
        for sv in root.iter("ScalarVariable"):
            for el in sv:
                if el.tag == "Enumeration":
                    el.tag = "Integer"
                    el.attrib.pop("declaredType", None)
        xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
        out = os.path.join(dest_dir, "enum_as_integer_" + os.path.basename(fmu_path))
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
            for info in zin.infolist():
                data = xml if info.filename == "modelDescription.xml" else zin.read(info)
                zout.writestr(info, data)
    return out


# ---------------------------------------------------------------------------- libtbb12 -------
def _default_cache_dir() -> str:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "hpis-fmu-tests", LIBTBB_DEB)


def ensure_libtbb(dest_dir: str | os.PathLike | None = None) -> str:
    """Directory holding Debian's libtbb.so.12, which ecospy's libecosc.so needs at run time.

    Nothing is installed system-wide: the package is fetched with `apt-get download libtbb12`
    (works as any user, given apt's package lists) and unpacked with `dpkg-deb -x` into
    `dest_dir` (default ~/.cache/hpis-fmu-tests/libtbb12), which is reused afterwards. If apt's
    lists lack the package and we are root, `apt-get update` is run once and the download retried.
    Raises RuntimeError naming the library when it cannot be had."""
    dest = os.path.abspath(os.fspath(dest_dir) if dest_dir is not None else _default_cache_dir())
    found = glob.glob(os.path.join(dest, "root", "**", LIBTBB_SONAME), recursive=True)
    if found:
        return os.path.dirname(found[0])
    missing = [tool for tool in ("apt-get", "dpkg-deb") if shutil.which(tool) is None]
    if missing:
        raise RuntimeError(
            f"ecospy needs {LIBTBB_SONAME} (Debian package {LIBTBB_DEB}, Intel oneTBB) at run "
            f"time, and {' and '.join(missing)} is not available to fetch it; install {LIBTBB_DEB} "
            f"or put {LIBTBB_SONAME} under {dest}/root/")
    os.makedirs(dest, exist_ok=True)
    work = tempfile.mkdtemp(prefix="fetch-", dir=dest)
    try:
        def download():
            return subprocess.run(["apt-get", "download", LIBTBB_DEB], cwd=work,
                                  capture_output=True, text=True, timeout=300)

        p = download()
        if p.returncode != 0 and hasattr(os, "geteuid") and os.geteuid() == 0:
            subprocess.run(["apt-get", "update"], capture_output=True, text=True, timeout=600)
            p = download()
        debs = glob.glob(os.path.join(work, f"{LIBTBB_DEB}_*.deb"))
        if p.returncode != 0 or not debs:
            raise RuntimeError(
                f"ecospy needs {LIBTBB_SONAME} (Debian package {LIBTBB_DEB}); `apt-get download "
                f"{LIBTBB_DEB}` failed (exit {p.returncode}): {(p.stderr or p.stdout).strip()[-800:]}"
                " -- if apt has no package lists yet, run `apt-get update` as root first")
        root = os.path.join(work, "root")
        x = subprocess.run(["dpkg-deb", "-x", debs[0], root], capture_output=True, text=True)
        if x.returncode != 0:
            raise RuntimeError(f"dpkg-deb -x {debs[0]} failed: {x.stderr.strip()}")
        try:
            os.rename(root, os.path.join(dest, "root"))   # atomic; another process may have won
        except OSError:
            pass
    finally:
        shutil.rmtree(work, ignore_errors=True)
    found = glob.glob(os.path.join(dest, "root", "**", LIBTBB_SONAME), recursive=True)
    if not found:
        raise RuntimeError(f"{LIBTBB_DEB} was unpacked into {dest}/root but holds no {LIBTBB_SONAME}")
    return os.path.dirname(found[0])


# ---------------------------------------------------------------------- the three masters ----
def _normalized(a: np.ndarray) -> np.ndarray:
    """int64 for every integer kind, so that results of all masters have the same dtypes."""
    return a.astype(np.int64) if a.dtype.kind in "iu" else a


def _fmpy_job(job: dict) -> dict:
    import fmpy
    from fmpy import simulate_fmu

    messages: list[tuple[str, str, str]] = []

    def logger(_env, _instance, status, category, message):
        dec = (lambda b: b.decode("utf-8", "replace") if isinstance(b, bytes) else str(b))
        messages.append((_FMI2_STATUS.get(status, str(status)), dec(category), dec(message)))

    variables = job["variables"]
    signals = None
    if job["input_names"]:
        np_type = {"Real": np.float64, "Integer": np.int32, "Enumeration": np.int32, "Boolean": np.bool_}
        dtype = [("time", np.float64)] + [(n, np_type[variables[n]["type"]]) for n in job["input_names"]]
        rows = [(float(t), *row) for t, row in zip(job["grid"][:-1], job["input_rows"])]
        signals = np.array(rows, dtype=dtype)
    payload: dict[str, Any] = dict(version=fmpy.__version__, notes=[])
    try:
        res = simulate_fmu(
            job["fmu"], validate=True, start_time=job["start_time"], stop_time=job["stop_time"],
            output_interval=job["step_size"],      # the communication step; `step_size` is ME-only
            start_values=job["start_values"], input=signals, output=job["outputs"],
            debug_logging=job["debug_logging"], logger=logger, fmi_type="CoSimulation")
        if len(res) != job["n_steps"] + 1:
            raise RuntimeError(f"fmpy recorded {len(res)} points, expected {job['n_steps'] + 1}")
        payload.update(ok=True, time=np.asarray(res["time"], float),
                       values={n: _normalized(np.asarray(res[n])) for n in job["outputs"]})
    except Exception as e:  # noqa: BLE001 - reported to the caller as MasterError
        payload.update(ok=False, error=f"{type(e).__name__}: {e}")
    payload["fmu_log"] = [f"[status={s}, category={c}] {m}" for s, c, m in messages]
    payload["fmu_errors"] = [m for s, c, m in messages if s in ("error", "fatal")]
    return payload


def _libcosim_job(job: dict) -> dict:
    from libcosimpy import __about__ as about
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimEnums import CosimExecutionState, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    payload: dict[str, Any] = dict(version=about.__version__, notes=list(job["notes"]))
    log_output_level(CosimLogLevel.TRACE if job["debug_logging"] else CosimLogLevel.WARNING)
    variables, n = job["variables"], job["n_steps"]
    h_ns = round(job["step_size"] * 1e9)
    kinds = {"Real": "real", "Integer": "integer", "Enumeration": "integer", "Boolean": "boolean",
             "String": "string"}

    def fail(msg):
        raise RuntimeError(f"{msg}: {get_last_error_message()}")

    ex = CosimExecution.from_step_size(step_size=h_ns)
    slave = CosimLocalSlave(fmu_path=job["fmu"], instance_name=job["instance_name"])
    if not slave.ptr():
        fail("cosim_local_slave_create failed")
    idx = ex.add_local_slave(local_slave=slave)
    if idx < 0:
        fail("cosim_execution_add_slave failed")
    initial = dict(job["start_values"])
    if job["input_names"]:
        initial.update(zip(job["input_names"], job["input_rows"][0]))
    for name, value in initial.items():
        var = variables[name]
        setter = getattr(ex, kinds[var["type"]] + "_initial_value")
        if not setter(slave_index=idx, variable_reference=var["vr"], value=value):
            fail(f"{kinds[var['type']]}_initial_value({name}={value!r})")
    obs = CosimObserver.create_time_series(buffer_size=n + 1)   # the default keeps 10000 samples
    if not ex.add_observer(observer=obs):
        fail("add_observer")
    for name in job["outputs"]:
        var = variables[name]
        if kinds[var["type"]] not in ("real", "integer"):
            raise RuntimeError(f"output {name!r}: libcosim's time series observer records only "
                               f"Real and Integer variables, not {var['type']}")
        vt = CosimVariableType.REAL if kinds[var["type"]] == "real" else CosimVariableType.INTEGER
        if not obs.start_time_series(idx, value_reference=var["vr"], variable_type=vt):
            fail(f"start_time_series({name})")
    man = None
    if job["input_names"]:
        man = CosimManipulator.create_override()
        if not ex.add_manipulator(manipulator=man):
            fail("add_manipulator")
    by_kind: dict[str, list[tuple[int, int]]] = {}
    for j, name in enumerate(job["input_names"]):
        by_kind.setdefault(kinds[variables[name]["type"]], []).append((variables[name]["vr"], j))
    for k in range(n):
        if man is not None:
            for kind, pairs in by_kind.items():
                vals = [job["input_rows"][k][j] for _, j in pairs]
                if not getattr(man, f"slave_{kind}_values")(idx, [vr for vr, _ in pairs], vals):
                    fail(f"override of inputs at step {k}")
        ok = ex.step(step_count=1)
        if not ok or ex.status().state == CosimExecutionState.ERROR.value:
            fail(f"step {k} (t = {k * h_ns / 1e9:.9g} s) failed")
    times = None
    values = {}
    for name in job["outputs"]:
        var = variables[name]
        get = (obs.time_series_real_samples if kinds[var["type"]] == "real"
               else obs.time_series_integer_samples)
        # libcosimpy 0.0.6 trims the returned lists by counting step numbers equal to 0, which
        # also drops one real sample whenever step 0 is included: fetch step 0 apart from 1..N.
        t0, s0, v0 = get(idx, var["vr"], from_step=0, sample_count=2)
        t1, s1, v1 = get(idx, var["vr"], from_step=1, sample_count=n)
        steps = list(s0[:1]) + list(s1)
        if steps != list(range(n + 1)):
            raise RuntimeError(f"observer returned steps {steps[:3]}..{steps[-3:]} for {name}, "
                               f"expected 0..{n}")
        tt = np.array(list(t0[:1]) + list(t1), dtype=np.int64)
        if times is None:
            times = tt
        elif not np.array_equal(times, tt):
            raise RuntimeError(f"time points of {name} differ from those of {job['outputs'][0]}")
        values[name] = np.array(list(v0[:1]) + list(v1),
                                dtype=np.float64 if kinds[var["type"]] == "real" else np.int64)
    if times is None:
        times = np.arange(n + 1, dtype=np.int64) * h_ns
    # The FMU is terminated (fmi2Terminate, then fmi2FreeInstance) when the slave is destroyed.
    del man, obs, ex, slave
    import gc

    gc.collect()
    payload.update(ok=True, time=times / 1e9, values=values)
    return payload


def _ecospy_job(job: dict) -> dict:
    # Preloading the soname makes the dynamic loader reuse it for libecosc.so's DT_NEEDED entry
    # (LD_LIBRARY_PATH cannot be changed for the running process; the subprocess gets it too).
    ctypes.CDLL(os.path.join(job["tbb_dir"], LIBTBB_SONAME), mode=ctypes.RTLD_GLOBAL)
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    payload: dict[str, Any] = dict(version=str(EcosLib.version()).lstrip("v"), notes=list(job["notes"]))
    # ecos logs the FMU's messages (and nothing of their status) at its debug level only.
    EcosLib.set_log_level("debug")
    variables, n, inst = job["variables"], job["n_steps"], job["instance_name"]
    kinds = {"Real": "real", "Integer": "integer", "Enumeration": "integer", "Boolean": "bool",
             "String": "string"}
    ss = EcosSimulationStructure()
    ss.add_model(inst, job["fmu"])
    sim = EcosSimulation(structure=ss, step_size=job["step_size"])
    try:
        def put(name, value):
            getattr(sim, "set_" + kinds[variables[name]["type"]])(f"{inst}::{name}", value)

        for name, value in job["start_values"].items():   # applied in initialization mode
            put(name, value)
        for j, name in enumerate(job["input_names"]):
            put(name, job["input_rows"][0][j])
        if not sim.init(job["start_time"]):
            raise RuntimeError(f"init failed: {EcosLib.get_last_error()}")
        getters = [(name, getattr(sim, "get_" + kinds[variables[name]["type"]]), f"{inst}::{name}")
                   for name in job["outputs"]]
        times = [sim.get_time()]
        rows = [[get(ident) for _, get, ident in getters]]
        for k in range(n):
            for j, name in enumerate(job["input_names"]):
                put(name, job["input_rows"][k][j])
            times.append(sim.step(1))         # not step_until: the accumulated time may fall short
            rows.append([get(ident) for _, get, ident in getters])
        sim.terminate()
    finally:
        sim.free()
        ss.free()
    values = {}
    for i, (name, _, _) in enumerate(getters):
        col = [r[i] for r in rows]
        kind = kinds[variables[name]["type"]]
        values[name] = np.array(col, dtype={"real": np.float64, "integer": np.int64, "bool": np.bool_,
                                            "string": object}[kind])
    payload.update(ok=True, time=np.array(times, dtype=np.float64), values=values)
    return payload


_JOBS = {"fmpy": _fmpy_job, "libcosim": _libcosim_job, "ecospy": _ecospy_job}

# FMU messages with status error/fatal as each master prints them.
_LOG_ERROR_PATTERNS = {
    # boost.log: "[...] [error]   [FMI status=error, category=logStatusError] <message>"
    "libcosim": re.compile(r"\[FMI status=(?:error|fatal), category=[^\]]*\] (.*)$"),
    # spdlog:    "[...] [ecos] [debug] [<instance name = FMU path>] fmi2Error <message>"
    "ecospy": re.compile(r"\[ecos\] \[\w+\] \[.*?\] fmi2(?:Error|Fatal) (.*)$"),
}


def _fmu_errors_in_log(master: str, log: str) -> list[str]:
    pat = _LOG_ERROR_PATTERNS.get(master)
    return [m.group(1).strip() for m in map(pat.search, log.splitlines()) if m] if pat else []


_LIBCOSIM_ERROR = re.compile(r"\] \[(?:error|fatal)\]\s+(.*)$")


def _master_errors_in_log(master: str, log: str) -> list[str]:
    """The master's own error lines (libcosim: e.g. FMI Library's "Could not load the FMI function
    'fmi2DoStep'", which cosim_last_error_message() does not tell)."""
    if master != "libcosim":
        return []
    found = [m.group(1).strip() for m in map(_LIBCOSIM_ERROR.search, log.splitlines()) if m]
    return [f for f in found if not f.startswith("[FMI status=")]


@contextlib.contextmanager
def _captured_fds(path: str):
    """Send this process's file descriptors 1 and 2 to `path` (native code writes there)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    try:
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for f in saved + [fd]:
            os.close(f)


def _run(master: str, fmu_path, start_values, stop_time, step_size, outputs, inputs, *,
         start_time: float = 0.0, isolate: bool = True, timeout: float = 300.0,
         debug_logging: bool = False, instance_name: str = "fmu") -> Result:
    job = _prepare(fmu_path, start_values, stop_time, step_size, outputs, inputs, start_time)
    job.update(master=master, debug_logging=bool(debug_logging), instance_name=instance_name, notes=[])
    if master == "libcosim":
        h_ns = job["step_size"] * 1e9
        if abs(h_ns - round(h_ns)) > 1e-3 or round(h_ns) < 1:
            raise ValueError(f"libcosim steps in integer nanoseconds: {step_size!r} s is not one")
        if job["start_time"] != 0.0:
            raise ValueError("libcosimpy 0.0.6 (CosimExecution.from_step_size) always starts at t = 0")
    jobdir = tempfile.mkdtemp(prefix=f"masters-{master}-")
    try:
        if master in ("libcosim", "ecospy"):
            used = set(job["start_values"]) | set(job["outputs"]) | set(job["input_names"])
            if any(job["variables"][n]["type"] == "Enumeration" for n in used):
                job["fmu"] = _enumerations_as_integers(job["fmu"], jobdir)
                job["notes"].append(f"{master} ignores Enumeration variables: ran a copy of the FMU "
                                    "whose Enumeration variables are declared as Integer")
        env = dict(os.environ)
        if master == "ecospy":
            job["tbb_dir"] = ensure_libtbb()
            env["LD_LIBRARY_PATH"] = os.pathsep.join(
                p for p in (job["tbb_dir"], env.get("LD_LIBRARY_PATH")) if p)
        log_path = os.path.join(jobdir, "log.txt")
        if isolate:
            tmp = os.path.join(jobdir, "tmp")
            os.mkdir(tmp)
            env.update(TMPDIR=tmp, PYTHONUNBUFFERED="1")
            with open(os.path.join(jobdir, "job.pkl"), "wb") as f:
                pickle.dump(job, f)
            with open(log_path, "wb") as logf:
                try:
                    p = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", jobdir],
                                       stdin=subprocess.DEVNULL, stdout=logf,
                                       stderr=subprocess.STDOUT, env=env, cwd=jobdir,
                                       timeout=timeout)
                    rc = p.returncode
                except subprocess.TimeoutExpired:
                    rc = None
            log = open(log_path, encoding="utf-8", errors="replace").read()
            result_path = os.path.join(jobdir, "result.pkl")
            payload = None
            if os.path.exists(result_path):
                with open(result_path, "rb") as f:
                    payload = pickle.load(f)
            if payload is None:
                errors = _fmu_errors_in_log(master, log)
                what = [ln.strip() for ln in log.splitlines() if "what():" in ln]
                if rc is None:
                    why = f"timed out after {timeout} s"
                elif rc < 0:
                    try:
                        why = f"the worker process died of {signal.Signals(-rc).name}"
                    except ValueError:
                        why = f"the worker process died of signal {-rc}"
                else:
                    why = f"the worker process exited with status {rc}"
                last = [ln.strip() for ln in log.splitlines() if ln.strip()][-3:]
                raise MasterError(master, why + "; " + (" | ".join(what[-2:]) if what else
                                                        "last output: " + " | ".join(last)),
                                  errors, log, _master_errors_in_log(master, log))
        else:
            with _captured_fds(log_path):
                try:
                    payload = _JOBS[master](job)
                except Exception as e:  # noqa: BLE001
                    payload = dict(ok=False, error=f"{type(e).__name__}: {e}", version="", notes=job["notes"])
            log = open(log_path, encoding="utf-8", errors="replace").read()
    finally:
        shutil.rmtree(jobdir, ignore_errors=True)
    if payload.get("fmu_log"):
        log = "\n".join(payload["fmu_log"]) + ("\n" + log if log else "")
    errors = payload.get("fmu_errors") or _fmu_errors_in_log(master, log)
    if not payload.get("ok"):
        raise MasterError(master, payload.get("error", "failed"), errors, log,
                          _master_errors_in_log(master, log))
    if errors:
        raise MasterError(master, "the FMU logged errors (the master did not stop)", errors, log)
    return Result(master=master, version=payload["version"], time=payload["time"],
                  values=payload["values"], log=log, notes=payload.get("notes", []))


_DOC_COMMON = """
    fmu_path      the .fmu file
    start_values  {name: value}; see the module docstring for the types
    stop_time     end time; stop_time - start_time must be a whole number of steps
    step_size     communication step (s)
    outputs       names to record (any variable; libcosim: Real, Integer, Enumeration only)
    inputs        None, or a callable t -> {name: value} (inputs or tunable parameters),
                  sampled at t0 + k*h and held over each step
    start_time    (keyword) default 0 (libcosim: 0 only)
    isolate       (keyword) run the master in a subprocess (default True)
    timeout       (keyword) seconds for the subprocess
    debug_logging (keyword) fmpy: loggingOn=true; libcosim: log level TRACE (loggingOn is true
                  anyway); ecos: no effect (it always instantiates with loggingOn=false)
    instance_name (keyword) libcosim and ecos only (fmpy uses the modelIdentifier; ecos passes
                  the FMU path to fmi2Instantiate whatever the name)
    Returns a Result; raises MasterError (and ValueError for bad arguments).
"""


def run_fmpy(fmu_path, start_values: Mapping[str, Any], stop_time: float, step_size: float,
             outputs: Sequence[str], inputs: Callable[[float], Mapping[str, Any]] | None = None,
             **kw) -> Result:
    return _run("fmpy", fmu_path, start_values, stop_time, step_size, outputs, inputs, **kw)


def run_libcosim(fmu_path, start_values: Mapping[str, Any], stop_time: float, step_size: float,
                 outputs: Sequence[str], inputs: Callable[[float], Mapping[str, Any]] | None = None,
                 **kw) -> Result:
    return _run("libcosim", fmu_path, start_values, stop_time, step_size, outputs, inputs, **kw)


def run_ecospy(fmu_path, start_values: Mapping[str, Any], stop_time: float, step_size: float,
               outputs: Sequence[str], inputs: Callable[[float], Mapping[str, Any]] | None = None,
               **kw) -> Result:
    return _run("ecospy", fmu_path, start_values, stop_time, step_size, outputs, inputs, **kw)


run_fmpy.__doc__ = "Run the FMU with fmpy.simulate_fmu (validate=True).\n" + _DOC_COMMON
run_libcosim.__doc__ = ("Run the FMU with libcosim (libcosimpy: CosimExecution.from_step_size, "
                        "CosimLocalSlave, time-series CosimObserver, override CosimManipulator "
                        "for inputs).\n" + _DOC_COMMON)
run_ecospy.__doc__ = ("Run the FMU with ecos (ecospy: EcosSimulationStructure, EcosSimulation, "
                      "set_*/get_* between single steps); fetches libtbb12 via ensure_libtbb.\n"
                      + _DOC_COMMON)

MASTERS: dict[str, Callable[..., Result]] = {
    "fmpy": run_fmpy, "libcosim": run_libcosim, "ecospy": run_ecospy}


def run_all(fmu_path, start_values, stop_time, step_size, outputs, inputs=None, **kw) -> dict[str, Result]:
    """{master: Result} for all three masters (same arguments as the run_* functions)."""
    return {name: run(fmu_path, start_values, stop_time, step_size, outputs, inputs, **kw)
            for name, run in MASTERS.items()}


# ------------------------------------------------------------------------- worker side ------
def _worker_main(jobdir: str) -> int:
    with open(os.path.join(jobdir, "job.pkl"), "rb") as f:
        job = pickle.load(f)
    try:
        payload = _JOBS[job["master"]](job)
    except Exception as e:  # noqa: BLE001 - the parent turns it into MasterError
        payload = dict(ok=False, error=f"{type(e).__name__}: {e}", version="", notes=job["notes"])
    sys.stdout.flush()
    tmp = os.path.join(jobdir, "result.tmp")
    with open(tmp, "wb") as f:
        pickle.dump(payload, f)
    os.replace(tmp, os.path.join(jobdir, "result.pkl"))
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--worker":
        sys.exit(_worker_main(sys.argv[2]))
    sys.exit("usage: masters.py --worker JOBDIR   (internal; import this module instead)")
