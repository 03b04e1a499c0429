"""Names of the hpis FMU's variables that the Python suites and benchmarks share (the FMU's
variable table, modelDescription/variables.toml, is their source; test_golden.py checks the
outputs against it)."""

# The six running-RMS outputs, in the order of the paper's indices.
RMS_NAMES = ["rms_body_acc", "rms_pitch_acc", "rms_sws_front", "rms_sws_rear",
             "rms_dtl_front", "rms_dtl_rear"]
