"""The built .fmu in three independent masters (fmpy, libcosim, ecos): the default experiment
and an external-road run give the same results in all of them."""

import math

import pytest

from masters import MasterError, compare, run_ecospy, run_fmpy, run_libcosim

OUTPUTS = ["body_acc", "pitch_acc", "sws_front", "dtl_rear", "road_front", "road_rear",
           "rms_body_acc", "rms_sws_rear", "rms_dtl_front", "stop_engagements"]


def bumps(t):
    """A road for the external ports: a 2 cm cosine bump under the front wheel at 1 s, and under
    the rear 0.36 s later, over a 0.5 Hz swell."""
    def bump(t0):
        return 0.01 * (1 - math.cos(2 * math.pi * (t - t0) / 0.2)) if t0 <= t <= t0 + 0.2 else 0.0
    swell = 0.005 * math.sin(math.pi * t)
    return {"zr_front": bump(1.0) + swell, "zr_rear": bump(1.36) + swell}


@pytest.fixture(scope="module")
def default_runs(fmu_path):
    kw = dict(start_values={}, stop_time=20.0, step_size=0.01, outputs=OUTPUTS)
    return {name: run(fmu_path, **kw) for name, run in
            [("fmpy", run_fmpy), ("libcosim", run_libcosim), ("ecospy", run_ecospy)]}


@pytest.mark.parametrize("other", ["libcosim", "ecospy"])
def test_default_experiment_agrees_across_masters(default_runs, other):
    # Every master passes its own rounding of t and h (fmpy t0 + k h, libcosim integer ns, ecos
    # an accumulated sum); the FMU's internal grid absorbs it, so agreement is to round-off.
    c = compare(default_runs["fmpy"], default_runs[other], rtol=1e-9, atol=1e-12, series_scale=True)
    assert c.ok, c.report
    assert default_runs[other].final["rms_body_acc"] > 0.05


def test_external_road_agrees_across_masters(fmu_path):
    kw = dict(start_values={"road_source": "external", "layout": "S1"}, stop_time=4.0, step_size=0.005,
              outputs=OUTPUTS, inputs=bumps)
    ref = run_fmpy(fmu_path, **kw)
    assert max(abs(x) for x in ref["body_acc"]) > 0.1, "the bumps move the car"
    for run in (run_libcosim, run_ecospy):
        c = compare(ref, run(fmu_path, **kw), rtol=1e-9, atol=1e-12, series_scale=True)
        assert c.ok, c.report


@pytest.mark.parametrize("run", [run_fmpy, run_libcosim, run_ecospy])
def test_a_bad_start_value_surfaces_with_the_fmus_reason_in_every_master(fmu_path, run):
    with pytest.raises(MasterError) as e:
        run(fmu_path, start_values={"kt1": -1.0}, stop_time=0.1, step_size=0.01, outputs=["body_acc"])
    assert "kt1" in str(e.value) and "> 0" in str(e.value)
