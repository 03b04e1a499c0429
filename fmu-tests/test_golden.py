"""The built .fmu against the golden result golden/hpis_ref.csv (see golden/README.md): its
default experiment in fmpy, every output at every 0.1 s row, within a stated tolerance."""

import csv
import pathlib

import numpy as np
import pytest

from conftest import simulate

GOLDEN = pathlib.Path(__file__).resolve().parent / "golden" / "hpis_ref.csv"

# Allowed difference of a Real: RTOL times the larger of |golden value| and the column's
# largest |value| (its scale, so values near a zero crossing are not held to a relative bound).
# The same binary reproduces the file bit for bit (in fmpy as in the Rust importer); this only
# covers another machine's libm (exp, ln) rounding differently. The damped 20 s run amplifies
# a 1-ulp change of an input some 60-fold (to <1e-14 of a column's scale), so 1e-9 leaves a
# margin of 1e5, while a physics change moves outputs by far more. Integer outputs (event
# counts) must match exactly. golden/README.md says more.
RTOL = 1e-9

SAMPLE = 0.1  # [s], as xtask/src/golden.rs writes the file


def read_golden():
    with open(GOLDEN, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return header, np.array([[float(x) for x in r] for r in body])


def outputs(md):
    return [v for v in md.modelVariables if v.causality == "output"]


@pytest.fixture(scope="module")
def golden():
    return read_golden()


@pytest.fixture(scope="module")
def run(fmu_path, model_description):
    """The default experiment, every output at every communication point."""
    de = model_description.defaultExperiment
    names = [v.name for v in outputs(model_description)]
    return simulate(
        fmu_path,
        model_description,
        start_time=float(de.startTime),
        stop=float(de.stopTime),
        step=float(de.stepSize),
        output=names,
    )


def test_golden_columns_are_exactly_the_fmus_outputs(golden, model_description):
    header, _ = golden
    want = ["time"] + [v.name for v in outputs(model_description)]
    assert header == want, (
        "golden/hpis_ref.csv is not the FMU's outputs in model-description order: "
        f"missing {sorted(set(want) - set(header))}, extra {sorted(set(header) - set(want))}; "
        "regenerate it with `cargo xtask golden`"
    )


def test_golden_covers_the_default_experiment(golden, model_description):
    _, data = golden
    de = model_description.defaultExperiment
    start, stop = float(de.startTime), float(de.stopTime)
    n = round((stop - start) / SAMPLE) + 1
    assert data.shape[0] == n, f"{data.shape[0]} rows, want {n} ({start} to {stop} s every {SAMPLE} s)"
    np.testing.assert_allclose(data[:, 0], start + SAMPLE * np.arange(n), rtol=0, atol=1e-9)


def test_the_fmu_reproduces_the_golden_result(golden, run, model_description):
    header, data = golden
    kinds = {v.name: v.type for v in outputs(model_description)}
    # The communication points that fall on the golden file's rows.
    rows = [int(np.argmin(np.abs(run["time"] - t))) for t in data[:, 0]]
    times = run["time"][rows]
    assert np.all(np.abs(times - data[:, 0]) < 1e-9), "the run's communication points miss the golden rows"
    failures = []
    for c, name in enumerate(header[1:], start=1):
        if name not in kinds:
            failures.append(f"{name}: a golden column that is not an output of the FMU")
            continue
        want = data[:, c]
        got = np.asarray(run[name][rows], dtype=float)
        if kinds[name] == "Real":
            scale = np.abs(want).max()
            bound = RTOL * np.maximum(np.abs(want), scale)
        else:
            bound = np.zeros_like(want)
        bad = np.flatnonzero(~(np.abs(got - want) <= bound))
        if bad.size:
            i = bad[0]
            failures.append(
                f"{name} at t = {data[i, 0]:g} s: FMU {float(got[i])!r}, golden {float(want[i])!r} "
                f"(allowed {bound[i]:.3g}; {bad.size} of {len(want)} rows differ)"
            )
    assert not failures, (
        "the FMU departs from golden/hpis_ref.csv (if the physics change is intended, "
        "regenerate it with `cargo xtask golden` and review the diff):\n" + "\n".join(failures)
    )
