"""The .fmu's two binaries, each checked by running it.

- binaries/linux64/hpis.so: imports no glibc symbol newer than 2.17 (manylinux2014), exports
  exactly the standard's fmi2 functions, is stripped, and runs under the system's loader
  (the portable C master, harness/master.c, dlopen), here and in a Debian 11 tree (glibc 2.31,
  chroot), where the library as a plain `cargo build --release` links it on this machine does
  not load.
- binaries/win64/hpis.dll: imports only DLLs every Windows has (no mingw runtime), exports
  exactly the fmi2 functions, is stripped, and runs under Wine: the same C master compiled with
  mingw-w64, in Co-Simulation and in Model Exchange (its own RK4 over fmi2GetDerivatives), and
  hpis-anneal cross-compiled for Windows (its importer loads the DLL with LoadLibraryExW from
  binaries/win64), each agreeing with the linux64 run to 1e-12. Wine 8
  lacks bcryptprimitives.dll (ProcessPrng, which Rust's std imports and every Windows 10 has):
  the prefix gets a shim in its system32 (harness/bcryptprimitives_shim.c), for the tests only.

`cargo xtask test` builds the programs (xtask/src/platforms.rs) and names their folder in
HPIS_PLATFORM_TESTS; the measured agreement is written to agreement.json there.
"""

import json
import os
import pathlib
import re
import subprocess
import zipfile

import pytest

PROGRAMS = os.environ.get("HPIS_PLATFORM_TESTS")
pytestmark = pytest.mark.skipif(
    not PROGRAMS, reason="HPIS_PLATFORM_TESTS is unset: `cargo xtask test` builds the programs these tests run"
)

# FMI 2.0, sections 2.1 and 4.2: the common and the Co-Simulation functions.
FMI2_CS_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}
FMI2_ME_FUNCTIONS = {
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives",
    "fmi2GetEventIndicators", "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates",
}
# Both interfaces, and nothing else (the standard's 44 functions).
FMI2_FUNCTIONS = FMI2_CS_FUNCTIONS | FMI2_ME_FUNCTIONS

# What a Windows 10 machine has without any runtime installed.
WINDOWS_SYSTEM_DLLS = {
    "kernel32.dll", "ntdll.dll", "msvcrt.dll", "userenv.dll", "ws2_32.dll", "advapi32.dll",
    "bcrypt.dll", "bcryptprimitives.dll", "api-ms-win-core-synch-l1-2-0.dll",
}

GLIBC_FLOOR = (2, 17)


def run(cmd, **kw):
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    assert out.returncode == 0, f"{cmd[0]} exited with {out.returncode}:\n{out.stdout}\n{out.stderr}"
    return out.stdout


def windows_path(path) -> str:
    """Wine's drive Z: is the root of the Linux file system."""
    return "Z:" + str(pathlib.Path(path).resolve()).replace("/", "\\")


@pytest.fixture(scope="module")
def programs() -> pathlib.Path:
    return pathlib.Path(PROGRAMS)


@pytest.fixture(scope="module")
def wine(programs):
    """A Wine prefix with the bcryptprimitives.dll shim where Windows keeps the real one."""
    prefix = pathlib.Path(os.environ.get("WINEPREFIX", pathlib.Path.home() / ".wine"))
    system32 = prefix / "drive_c" / "windows" / "system32"
    if not system32.is_dir():
        run(["wineboot", "--init"])
    shim = system32 / "bcryptprimitives.dll"
    if not shim.exists() or shim.read_bytes() != (programs / "bcryptprimitives.dll").read_bytes():
        shim.write_bytes((programs / "bcryptprimitives.dll").read_bytes())
    return "wine"


@pytest.fixture(scope="module")
def unpacked(fmu_path, tmp_path_factory) -> pathlib.Path:
    d = tmp_path_factory.mktemp("unpacked")
    with zipfile.ZipFile(fmu_path) as z:
        z.extractall(d)
    return d


@pytest.fixture(scope="module")
def so(unpacked):
    return unpacked / "binaries" / "linux64" / "hpis.so"


@pytest.fixture(scope="module")
def dll(unpacked):
    return unpacked / "binaries" / "win64" / "hpis.dll"


def test_linux64_needs_glibc_2_17_at_most(so):
    versions = set(re.findall(r"\(?GLIBC_([0-9.]+)\)?", run(["objdump", "-T", str(so)])))
    assert versions, "no GLIBC symbol versions found: is this a glibc build?"
    newer = sorted(v for v in versions if tuple(map(int, v.split("."))) > GLIBC_FLOOR)
    assert not newer, f"hpis.so imports symbols of GLIBC {newer}, newer than 2.17"


def test_linux64_exports_exactly_the_fmi2_functions(so):
    exported = set()
    for line in run(["objdump", "-T", str(so)]).splitlines():
        f = line.split()
        if len(f) >= 6 and "*UND*" not in line and f[1] in ("g", "w") and f[-1] != f[-2]:
            exported.add(f[-1])
    assert exported == FMI2_FUNCTIONS


def test_win64_imports_only_system_dlls(dll):
    dump = run(["x86_64-w64-mingw32-objdump", "-p", str(dll)])
    imported = {m.lower() for m in re.findall(r"DLL Name: (\S+)", dump)}
    assert "kernel32.dll" in imported
    assert imported <= WINDOWS_SYSTEM_DLLS, f"hpis.dll imports {sorted(imported - WINDOWS_SYSTEM_DLLS)}"


def test_win64_exports_exactly_the_fmi2_functions(dll):
    dump = run(["x86_64-w64-mingw32-objdump", "-p", str(dll)])
    table = dump.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    exported = set(re.findall(r"\[\s*\d+\]\s+(\S+)", table))
    assert exported == FMI2_FUNCTIONS


@pytest.mark.parametrize("binary", ["linux64", "win64"])
def test_binaries_are_stripped(unpacked, binary):
    path = next((unpacked / "binaries" / binary).iterdir())
    objdump = "objdump" if binary == "linux64" else "x86_64-w64-mingw32-objdump"
    sections = run([objdump, "-h", str(path)])
    assert ".symtab" not in sections and ".debug" not in sections
    assert path.stat().st_size < 2_000_000


def master_run(programs, model_description, library, wine=None, root=None, me=False) -> dict:
    """The C master's run of `library` (under Wine with `wine`, in the chroot `root` with the
    glibc-2.17 build of the master; with `me`, in Model Exchange, RK4 at 1 ms)."""
    md = model_description
    b1 = next(v.valueReference for v in md.modelVariables if v.name == "b1")
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    ex = md.defaultExperiment
    if wine:
        cmd = [wine, str(programs / "master.exe"), windows_path(library), md.guid,
               "file:///" + windows_path(library.parent).replace("\\", "/")]
    elif root:
        inside = pathlib.Path("/") / library.relative_to(root)
        cmd = ["chroot", str(root), str(pathlib.Path("/") / (programs / "master-glibc-floor").relative_to(root)),
               str(inside), md.guid, inside.parent.as_uri()]
    else:
        cmd = [str(programs / "master"), str(library), md.guid, library.parent.as_uri()]
    if me:
        program = 2 if wine else 3 if root else 1
        cmd[program:program] = ["-me", str(len(md.derivatives)), str(md.numberOfEventIndicators)]
    cmd += [repr(float(ex.stopTime)), repr(1e-3 if me else float(ex.stepSize)), str(b1)]
    cmd += [str(v.valueReference) for v in outputs]
    values, refused = {}, None
    for line in run(cmd).splitlines():
        f = line.strip().split(" ", 2)
        if f[0] == "final":
            values[int(f[1])] = float(f[2])
        elif f[0] == "refused":
            refused = f[2] if len(f) > 2 else f[1]
    names = {v.valueReference: v.name for v in outputs}
    assert set(values) == set(names), "the master did not print every output"
    return dict(values={names[k]: v for k, v in values.items()}, refused=refused)


def relative_difference(a: dict, b: dict) -> tuple[float, int]:
    """The largest relative difference over shared keys, and how many values differ at all."""
    worst, differing = 0.0, 0
    for k in a:
        if a[k] != b[k]:
            differing += 1
            worst = max(worst, abs(a[k] - b[k]) / max(abs(a[k]), abs(b[k])))
    return worst, differing


def record(programs, key, value):
    path = programs / "agreement.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    data[key] = value
    path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")


def test_c_master_win64_under_wine_agrees_with_linux64(programs, model_description, so, dll, wine):
    linux = master_run(programs, model_description, so)
    windows = master_run(programs, model_description, dll, wine)
    for r in (linux, windows):
        assert r["refused"] and "b1" in r["refused"] and "NaN" in r["refused"]
    worst, differing = relative_difference(linux["values"], windows["values"])
    record(programs, "c_master_default_experiment",
           dict(outputs=len(linux["values"]), differing=differing, max_relative_difference=worst))
    assert worst <= 1e-12


def optimise(programs, fmu_path, out, wine=None) -> dict:
    windows = wine is not None
    args = ["optimize", "--fmu", windows_path(fmu_path) if windows else str(fmu_path),
            "--set", "layout=S2", "--param", "b1=0:500", "--param", "c1=500:20000",
            "--objective", "rms:rms_body_acc", "--objective", "rms:rms_dtl_front",
            "--stop", "5", "--settle", "1", "--budget", "30", "--threads", "2",
            "--out", windows_path(out) if windows else str(out)]
    exe = [wine, str(programs / "hpis-anneal.exe")] if windows else [str(programs / "hpis-anneal")]
    run(exe + args)
    journal = [json.loads(line) for line in (out / "journal.jsonl").read_text().splitlines()[1:]]
    return dict(result=json.loads((out / "result.json").read_text()),
                evaluations={tuple(e["x"]): e for e in journal})


def test_hpis_anneal_for_windows_under_wine_agrees_with_linux64(programs, fmu_path, tmp_path, wine):
    linux = optimise(programs, fmu_path, tmp_path / "linux")
    windows = optimise(programs, fmu_path, tmp_path / "windows", wine)
    # The same points, in the same search: the optimiser's decisions did not diverge.
    assert set(linux["evaluations"]) == set(windows["evaluations"])
    assert linux["result"]["best"]["x"] == windows["result"]["best"]["x"]
    worst, differing, count = 0.0, 0, 0
    for x, e in linux["evaluations"].items():
        w = windows["evaluations"][x]
        for a, b in zip([e["f"], *e["terms"]], [w["f"], *w["terms"]]):
            count += 1
            if a != b:
                differing += 1
                worst = max(worst, abs(a - b) / max(abs(a), abs(b)))
    record(programs, "hpis_anneal_optimisation",
           dict(values=count, differing=differing, max_relative_difference=worst,
                evaluations=len(linux["evaluations"])))
    assert worst <= 1e-12


def test_model_exchange_win64_under_wine_agrees_with_linux64(programs, model_description, so, dll, wine):
    """The C master's own RK4 over fmi2GetDerivatives, with the time event, the event iteration,
    an FMU state serialized mid-run and restored, and a NaN tunable refused in event mode."""
    linux = master_run(programs, model_description, so, me=True)
    windows = master_run(programs, model_description, dll, wine, me=True)
    for r in (linux, windows):
        assert r["refused"] and "b1" in r["refused"] and "NaN" in r["refused"]
    cs = master_run(programs, model_description, so)
    # Model Exchange (RK4 at 1 ms) and Co-Simulation (5 ms, exact road integrals) agree on the
    # 20 s RMS values to well within the fixed-step error (measured: 4.0e-4, rms_dtl_front).
    for n, v in cs["values"].items():
        if n.startswith("rms_"):
            assert abs(linux["values"][n] / v - 1) < 2e-3, (n, linux["values"][n], v)
    worst, differing = relative_difference(linux["values"], windows["values"])
    record(programs, "c_master_model_exchange",
           dict(outputs=len(linux["values"]), differing=differing, max_relative_difference=worst))
    assert worst <= 1e-12


@pytest.fixture(scope="module")
def debian(programs, so):
    """The Debian 11 tree, holding the programs folder's master and the .fmu's hpis.so."""
    root = programs / "bullseye"
    libc = next((root / "lib" / "x86_64-linux-gnu").glob("libc-2.*.so"))
    assert libc.name == "libc-2.31.so", libc
    opt = root / "opt" / "hpis-test"
    opt.mkdir(parents=True, exist_ok=True)
    for src, name in [(programs / "master-glibc-floor", "master-glibc-floor"), (so, "hpis.so"),
                      (programs / "hpis-native.so", "hpis-native.so")]:
        (opt / name).write_bytes(src.read_bytes())
        (opt / name).chmod(0o755)
    return root, opt


def test_linux64_runs_on_debian_11(programs, model_description, so, debian):
    root, opt = debian
    here = master_run(programs, model_description, so)
    there = master_run(opt, model_description, opt / "hpis.so", root=root)
    worst, differing = relative_difference(here["values"], there["values"])
    record(programs, "debian_11_glibc_2_31",
           dict(outputs=len(here["values"]), differing=differing, max_relative_difference=worst))
    assert worst <= 1e-12


def test_a_plain_release_build_does_not_load_on_debian_11(model_description, debian):
    """The check above can fail: the library linked the usual way here needs a newer glibc."""
    root, opt = debian
    out = subprocess.run(["chroot", str(root), "/opt/hpis-test/master-glibc-floor", "/opt/hpis-test/hpis-native.so",
                          model_description.guid, "file:///opt/hpis-test", "1", "0.01", "1", "110"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "GLIBC_2." in out.stderr and "not found" in out.stderr, out.stderr
