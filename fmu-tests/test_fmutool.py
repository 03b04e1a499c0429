"""The .fmu in the FMU Manipulation Toolbox's checker (`fmutool -input hpis.fmu -check`): the
schema and the standard's semantic rules. A copy with one broken variable shows that the check
can fail."""

import pathlib
import subprocess
import sys
import zipfile

FMUTOOL = pathlib.Path(sys.executable).with_name("fmutool")


def check(path) -> tuple[int, list[str]]:
    """fmutool's exit status (non-zero when it found errors) and its lines."""
    out = subprocess.run([str(FMUTOOL), "-input", str(path), "-check"], capture_output=True, text=True,
                         timeout=300)
    return out.returncode, (out.stdout + out.stderr).splitlines()


def test_fmutool_finds_no_error(fmu_path):
    status, lines = check(fmu_path)
    errors = [line for line in lines if line.startswith("ERROR")]
    assert status == 0 and not errors, "\n".join(lines)
    assert any("No semantic error against the FMI-2 standard" in line for line in lines), "\n".join(lines)


def test_fmutool_reports_a_broken_variable(fmu_path, tmp_path):
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(fmu_path) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'causality="output"', b'causality="sideways"', 1)
            dst.writestr(item, data)
    status, lines = check(broken)
    assert status != 0
    assert any(line.startswith("ERROR") and "unknown causality 'sideways'" in line for line in lines), \
        "\n".join(lines)
