"""hpis.fmu in a wider co-simulation: the FMU Manipulation Toolbox's `fmucontainer` builds one
container FMU from hpis.fmu and a second FMU, bump_road.fmu (crates/bump-road: a raised-cosine
bump under the front wheel, then under the rear), whose outputs feed hpis's road inputs; fmpy
simulates the container. Its running RMS values must equal a direct run of hpis.fmu that is
given the same road heights at the same communication points, to 1e-9.

The container runs its FMUs in parallel (Jacobi) mode at 5 ms: over the step from t_k, hpis
holds the road FMU's outputs at t_k, as the direct run does.
"""

import math
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from conftest import RMS_NAMES

BUMP_ROAD = os.environ.get("HPIS_BUMP_ROAD_FMU")
pytestmark = pytest.mark.skipif(
    not BUMP_ROAD, reason="HPIS_BUMP_ROAD_FMU is unset: `cargo xtask test` builds bump_road.fmu"
)

FMUCONTAINER = pathlib.Path(sys.executable).with_name("fmucontainer")
STEP = 0.005
STOP = 5.0
# bump_road.fmu's defaults (its modelDescription.xml)
HEIGHT, LENGTH, POSITION, SPEED, WHEELBASE = 0.05, 2.0, 20.0, 10.0, 3.6
T_SETTLE = 0.5

WIRING = """rule;from_fmu;from_port;to_fmu;to_port
FMU;bump_road.fmu;;;
FMU;hpis.fmu;;;
LINK;bump_road.fmu;zr_front;hpis.fmu;zr_front
LINK;bump_road.fmu;zr_rear;hpis.fmu;zr_rear
START;hpis.fmu;road_source;2;
START;hpis.fmu;t_settle;{t_settle};
{outputs}
OUTPUT;bump_road.fmu;zr_front;;bump_front
OUTPUT;bump_road.fmu;zr_rear;;bump_rear
"""


def bump(s: float) -> float:
    u = (s - POSITION) / LENGTH
    return 0.5 * HEIGHT * (1.0 - math.cos(2.0 * math.pi * u)) if 0.0 <= u <= 1.0 else 0.0


@pytest.fixture(scope="module")
def container(fmu_path, tmp_path_factory) -> pathlib.Path:
    d = tmp_path_factory.mktemp("container")
    shutil.copy(fmu_path, d / "hpis.fmu")
    shutil.copy(BUMP_ROAD, d / "bump_road.fmu")
    outputs = "\n".join(f"OUTPUT;hpis.fmu;{n};;{n}" for n in RMS_NAMES)
    (d / "bump_car.csv").write_text(WIRING.format(t_settle=T_SETTLE, outputs=outputs))
    out = subprocess.run([str(FMUCONTAINER), "-container", f"bump_car.csv:{STEP}", "-fmu-directory", str(d),
                          "-no-auto-output"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and (d / "bump_car.fmu").is_file(), out.stdout + out.stderr
    return d / "bump_car.fmu"


def direct_run(fmu_path, model_description) -> dict:
    """hpis.fmu alone, its road inputs set to the bump's heights at every communication point."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = model_description
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = extract(fmu_path)
    f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="hpis", instanceName="direct")
    try:
        f.instantiate()
        f.setupExperiment(startTime=0.0, stopTime=STOP)
        f.setInteger([vr["road_source"]], [2])
        f.setReal([vr["t_settle"]], [T_SETTLE])
        f.enterInitializationMode()
        road = [vr["zr_front"], vr["zr_rear"]]
        f.setReal(road, [bump(0.0), bump(-WHEELBASE)])
        f.exitInitializationMode()
        for k in range(round(STOP / STEP)):
            t = k * STEP
            f.setReal(road, [bump(SPEED * t), bump(SPEED * t - WHEELBASE)])
            f.doStep(t, STEP)
        values = dict(zip(RMS_NAMES, f.getReal([vr[n] for n in RMS_NAMES])))
        f.terminate()
        f.freeInstance()
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return values


def test_container_of_hpis_and_a_road_fmu_equals_a_direct_run(container, fmu_path, model_description):
    from fmpy import simulate_fmu

    r = simulate_fmu(str(container), stop_time=STOP, output_interval=STEP,
                     output=RMS_NAMES + ["bump_front", "bump_rear"])
    # The road FMU's bump reached both wheels, the rear one a wheelbase later.
    t = r["time"]
    assert max(r["bump_front"]) == pytest.approx(HEIGHT) and max(r["bump_rear"]) == pytest.approx(HEIGHT)
    lag = t[r["bump_rear"].argmax()] - t[r["bump_front"].argmax()]
    assert lag == pytest.approx(WHEELBASE / SPEED, abs=STEP)
    direct = direct_run(fmu_path, model_description)
    for name in RMS_NAMES:
        assert direct[name] > 0.0
        assert float(r[name][-1]) == pytest.approx(direct[name], rel=1e-9), name
