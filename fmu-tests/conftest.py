"""Shared fixtures: the built .fmu (from $HPIS_FMU, as `cargo xtask test` sets it, or built
here with `cargo xtask fmu`), its model description, and helpers to run it in fmpy."""

import os
import pathlib
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from hpis_names import RMS_NAMES  # noqa: E402  (re-exported for the test files)


def _keep_fmpy_loggers_alive():
    """fmpy's native logger proxy keeps one process-wide pointer to the last Python logger it
    was given (`s_logger` in fmpy/logging), and every FMU on fmpy's default callbacks logs
    through it. Once a `simulate_fmu(logger=...)` returns, that logger's ctypes thunk is freed,
    and the next FMU that logs on the default callbacks jumps into freed memory (seen here as
    a segfault in a later test). Keeping every instance's callbacks alive keeps the thunk valid."""
    import fmpy.simulation as simulation

    if getattr(simulation.instantiate_fmu, "_keeps_callbacks", False):
        return
    original, kept = simulation.instantiate_fmu, []

    def instantiate_fmu(*args, **kwargs):
        fmu = original(*args, **kwargs)
        kept.append(getattr(fmu, "callbacks", None))
        return fmu

    instantiate_fmu._keeps_callbacks = True
    simulation.instantiate_fmu = instantiate_fmu


_keep_fmpy_loggers_alive()


@pytest.fixture(scope="session")
def fmu_path() -> str:
    path = os.environ.get("HPIS_FMU")
    if not path:
        out = subprocess.run(["cargo", "xtask", "fmu"], cwd=ROOT, check=True, capture_output=True, text=True)
        path = out.stdout.strip().splitlines()[-1]
    assert pathlib.Path(path).is_file(), f"no FMU at {path}"
    return path


@pytest.fixture(scope="session")
def model_description(fmu_path):
    from fmpy import read_model_description

    return read_model_description(fmu_path)


def enum_values(md) -> dict:
    """name -> {item -> value} for every Enumeration variable."""
    out = {}
    for v in md.modelVariables:
        if v.type == "Enumeration":
            out[v.name] = {item.name: int(item.value) for item in v.declaredType.items}
    return out


def start_values(md, values: dict) -> dict:
    """Turns enumeration item names into their values, for fmpy's start_values."""
    enums = enum_values(md)
    return {k: (enums[k][v] if k in enums and isinstance(v, str) else v) for k, v in values.items()}


def simulate(fmu_path, md, values=None, stop=20.0, step=0.01, output=None, **kw):
    from fmpy import simulate_fmu

    return simulate_fmu(
        fmu_path,
        start_values=start_values(md, values or {}),
        stop_time=stop,
        output_interval=step,
        output=output or RMS_NAMES,
        **kw,
    )


def final_rms(result):
    import numpy as np

    return np.array([result[n][-1] for n in RMS_NAMES])
