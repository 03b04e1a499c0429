"""The built .fmu in fmpy: validation, the CLI and the API, external road, tunables, FMU state,
and refusals (wrong GUID, illegal call sequences)."""

import pathlib
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import RMS_NAMES, final_rms, simulate, start_values


def slave(fmu_path, md, name="t", guid=None):
    unzipped = extract(fmu_path)
    s = FMU2Slave(
        guid=guid or md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    return s


def vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def test_validates_without_a_single_message(fmu_path):
    assert validate_fmu(fmu_path) == []


def test_contents_and_capabilities(fmu_path, model_description):
    with zipfile.ZipFile(fmu_path) as z:
        names = set(z.namelist())
        icon = z.read("model.png")
        html = z.read("documentation/index.html").decode()
    assert names == {"modelDescription.xml", "model.png", "binaries/linux64/hpis.so",
                     "binaries/win64/hpis.dll", "documentation/index.html"}
    # model.png: a PNG (signature, then the IHDR chunk with width and height), shown in the docs.
    assert icon[:8] == b"\x89PNG\r\n\x1a\n" and icon[12:16] == b"IHDR"
    assert int.from_bytes(icon[16:20], "big") >= 256 and int.from_bytes(icon[20:24], "big") >= 128
    assert '<img src="../model.png"' in html
    cs = model_description.coSimulation
    assert cs.modelIdentifier == "hpis"
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canHandleVariableCommunicationStepSize
    assert not cs.providesDirectionalDerivative
    names = {v.name for v in model_description.modelVariables}
    assert {"b1", "b2", "c1", "c2", "zr_front", "zr_rear", "layout", "road_source"} <= names
    tunable = {v.name for v in model_description.modelVariables if v.variability == "tunable"}
    assert tunable == {"b1", "b2", "c1", "c2"}


def test_fmpy_cli_simulates_the_default_experiment(fmu_path, tmp_path):
    out = tmp_path / "result.csv"
    subprocess.run(
        [sys.executable, "-m", "fmpy", "simulate", fmu_path, "--output-file", str(out)],
        check=True,
        capture_output=True,
    )
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data["time"][-1] == pytest.approx(20.0)
    assert np.all(np.isfinite(data["body_acc"]))
    assert np.std(data["body_acc"]) > 0.01, "the car moves on its default road"
    assert np.std(data["road_front"]) > 1e-3


def test_api_default_experiment(fmu_path, model_description):
    r = simulate(fmu_path, model_description, output=RMS_NAMES + ["body_acc", "road_front", "road_rear"])
    assert r["time"][-1] == pytest.approx(20.0)
    rms = final_rms(r)
    assert np.all(np.isfinite(rms)) and np.all(rms > 0)
    # The rear wheel follows the front track, (a + b)/speed = 0.36 s later.
    t = r["time"]
    lag = int(round(0.36 / (t[1] - t[0])))
    np.testing.assert_allclose(r["road_rear"][lag:], r["road_front"][:-lag], atol=1e-12)


def test_external_road_through_the_input_ports(fmu_path, model_description):
    """The internal road recorded, then fed back through the inputs: the same response."""
    md = model_description
    internal = simulate(fmu_path, md, stop=20.0, step=0.001, output=RMS_NAMES + ["road_front", "road_rear"])
    signal = np.zeros(len(internal), dtype=[("time", float), ("zr_front", float), ("zr_rear", float)])
    signal["time"] = internal["time"]
    signal["zr_front"] = internal["road_front"]
    signal["zr_rear"] = internal["road_rear"]
    external = simulate(
        fmu_path, md, {"road_source": "external"}, stop=20.0, step=0.001, input=signal,
        output=RMS_NAMES + ["road_front", "road_rear"],
    )
    # The inputs are echoed. fmpy sets an input at a communication point and records the
    # outputs at the next one, before it sets the next input: the held value, one step late.
    np.testing.assert_allclose(external["road_front"][1:], internal["road_front"][:-1], atol=1e-12)
    np.testing.assert_allclose(external["road_rear"][1:], internal["road_rear"][:-1], atol=1e-12)
    # Held over 1 ms steps (the internal road is linear between its 2.5 ms samples) and a step
    # late, the same road gives the same response to a few 1e-4 (measured: 2.4e-4 at most).
    np.testing.assert_allclose(final_rms(external), final_rms(internal), rtol=1e-3)


def test_a_tunable_change_mid_run_takes_effect_from_that_step(fmu_path, model_description):
    md = model_description
    probe = [vr(md, n) for n in ("body_acc", "sws_front", "isd_force_front")]
    c1 = vr(md, "c1")
    runs = []
    for change in (False, True):
        s = slave(fmu_path, md, name=f"tune{change}")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        trace = []
        t = 0.0
        for k in range(400):
            if change and k == 200:
                s.setReal([c1], [8000.0])
                assert s.getReal([c1]) == [8000.0]
            s.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
            t += 0.01
            trace.append(s.getReal(probe))
        s.terminate()
        s.freeInstance()
        runs.append(np.array(trace))
    same, changed = runs
    np.testing.assert_array_equal(same[:200], changed[:200])
    assert np.max(np.abs(same[200:] - changed[200:])) > 0


def test_fmu_state_get_set_and_serialize_round_trip(fmu_path, model_description):
    md = model_description
    outs = [vr(md, n) for n in RMS_NAMES + ["body_acc"]]
    s = slave(fmu_path, md, name="state")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    for k in range(300):
        s.doStep(k * 0.01, 0.01)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    assert len(blob) > 100

    def continue_from(t0):
        for k in range(300):
            s.doStep(t0 + k * 0.01, 0.01)
        return s.getReal(outs)

    first = continue_from(3.0)
    s.setFMUstate(state)
    again = continue_from(3.0)
    assert again == first
    restored = s.deSerializeFMUstate(blob)
    s.setFMUstate(restored)
    assert continue_from(3.0) == first
    s.freeFMUstate(state)
    s.freeFMUstate(restored)
    # A damaged byte string is refused.
    bad = bytearray(blob)
    bad[len(bad) // 2] ^= 0xFF
    with pytest.raises(Exception):
        s.deSerializeFMUstate(bytes(bad))
    s.freeInstance()


def test_wrong_guid_is_refused(fmu_path, model_description, tmp_path, capsys):
    # A stale modelDescription.xml: same binary, another GUID.
    stale = tmp_path / "stale.fmu"
    with zipfile.ZipFile(fmu_path) as src, zipfile.ZipFile(stale, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(model_description.guid.encode(), b"{11111111-2222-3333-4444-555555555555}")
            dst.writestr(item, data)
    md = read_model_description(stale)
    s = slave(stale, md, name="stale")
    with pytest.raises(Exception, match="instantiate"):
        s.instantiate()
    out = capsys.readouterr().out
    assert "GUID" in out and model_description.guid in out


def test_illegal_call_sequence_is_refused_with_a_log_line(fmu_path, model_description, capsys):
    s = slave(fmu_path, model_description, name="seq")
    s.instantiate()
    with pytest.raises(Exception):
        s.doStep(0.0, 0.01)
    out = capsys.readouterr().out
    assert "fmi2DoStep" in out and "Instantiated" in out
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 0.01)
    s.freeInstance()


def test_bad_start_value_is_refused_naming_the_variable(fmu_path, model_description, capsys):
    with pytest.raises(Exception):
        simulate(fmu_path, model_description, {"m3": -5.0})
    out = capsys.readouterr().out
    assert "m3" in out and "-5" in out


def test_rms_does_not_depend_on_the_communication_step(fmu_path, model_description):
    """The issue's promise, through fmpy: 60 s class B, 1 ms vs 100 ms: < 0.5 %."""
    fine = final_rms(simulate(fmu_path, model_description, stop=60.0, step=0.001))
    coarse = final_rms(simulate(fmu_path, model_description, stop=60.0, step=0.1))
    assert np.max(np.abs(fine / coarse - 1)) < 0.005


def test_internal_step_refinement(fmu_path, model_description):
    """60 s class B, dt 5 ms vs 0.5 ms: every RMS within 0.5 %."""
    coarse = final_rms(simulate(fmu_path, model_description, stop=60.0, step=0.1))
    fine = final_rms(simulate(fmu_path, model_description, {"dt": 0.0005}, stop=60.0, step=0.1))
    assert np.max(np.abs(coarse / fine - 1)) < 0.005


def test_documentation_covers_every_variable_and_the_assumptions(fmu_path, model_description):
    with zipfile.ZipFile(fmu_path) as z:
        html = z.read("documentation/index.html").decode()
    for v in model_description.modelVariables:
        assert f"<code>{v.name}</code>" in html, v.name
    assert model_description.guid in html
    for phrase in ("Coordinates and signs", "assumed", "ISO-exact", "Cp_from_orifice", "static equilibrium"):
        assert phrase in html, phrase
