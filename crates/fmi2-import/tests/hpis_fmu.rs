//! The importer against the real, built `hpis.fmu`: it loads
//! (variables, enumerations, capability flags), simulates, sets an
//! enumeration by item name, refuses a GUID mismatch with the FMU's own log
//! line, refuses an `.fmu` whose modelIdentifier names a missing binary, and
//! names the missing symbol of a library that lacks an FMI function.
//!
//! The FMU is `$HPIS_FMU` (`cargo xtask test` sets it). Without it the test
//! runs `cargo xtask fmu` from the workspace root once and takes the last
//! line of its stdout as the path.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, OnceLock};

use fmi2_import::raw::sys::CO_SIMULATION_FUNCTIONS;
use fmi2_import::{
    Causality, Error, Fmu, SimSpec, Status, Value, Variability, VariableType, simulate,
};

const RMS: [&str; 6] = [
    "rms_body_acc",
    "rms_pitch_acc",
    "rms_sws_front",
    "rms_sws_rear",
    "rms_dtl_front",
    "rms_dtl_rear",
];

/// The built hpis.fmu: `$HPIS_FMU`, else built once by `cargo xtask fmu`.
fn hpis_fmu() -> PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        if let Some(p) = std::env::var_os("HPIS_FMU").filter(|p| !p.is_empty()) {
            let p = PathBuf::from(p);
            assert!(p.is_file(), "HPIS_FMU={} is not a file", p.display());
            return p;
        }
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        eprintln!("HPIS_FMU is unset: building the FMU with `cargo xtask fmu`");
        // `cargo xtask fmu` writes the .fmu into the workspace's target/fmu/
        // and builds the library in the workspace's target/ (where HPIS_FMU
        // points in `cargo xtask test`), whatever target dir this test uses.
        let out = Command::new(cargo)
            .current_dir(root)
            .args(["xtask", "fmu"])
            .env_remove("CARGO_TARGET_DIR")
            .output()
            .expect("run cargo xtask fmu");
        assert!(
            out.status.success(),
            "cargo xtask fmu failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        let last = stdout
            .lines()
            .rfind(|l| !l.trim().is_empty())
            .expect("cargo xtask fmu printed no path");
        let p = PathBuf::from(last.trim());
        assert!(p.is_file(), "cargo xtask fmu printed {last:?}, not a file");
        p
    })
    .clone()
}

fn open() -> Arc<Fmu> {
    Fmu::open(hpis_fmu()).expect("open hpis.fmu")
}

/// A scratch folder for this test binary.
fn work_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("hpis_fmu");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every entry of a zip archive, in order.
fn read_entries(path: &Path) -> Vec<(String, Vec<u8>)> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
    (0..zip.len())
        .map(|i| {
            let mut f = zip.by_index(i).unwrap();
            let mut bytes = Vec::new();
            f.read_to_end(&mut bytes).unwrap();
            (f.name().unwrap().into_owned(), bytes)
        })
        .filter(|(name, _)| !name.ends_with('/'))
        .collect()
}

/// A copy of hpis.fmu as `<work>/<name>.fmu`, every entry passed through
/// `edit` (which may change its bytes).
fn edited_copy(name: &str, edit: impl Fn(&str, Vec<u8>) -> Vec<u8>) -> PathBuf {
    let path = work_dir().join(format!("{name}.fmu"));
    let file = std::fs::File::create(&path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o755);
    for (entry, bytes) in read_entries(&hpis_fmu()) {
        let bytes = edit(&entry, bytes);
        zip.start_file(entry.as_str(), opts).unwrap();
        zip.write_all(&bytes).unwrap();
    }
    zip.finish().unwrap();
    path
}

/// A copy whose modelDescription.xml has `from` replaced by `to` (once).
fn xml_edited_copy(name: &str, from: &str, to: &str) -> PathBuf {
    edited_copy(name, |entry, bytes| {
        if entry != "modelDescription.xml" {
            return bytes;
        }
        let xml = String::from_utf8(bytes).unwrap();
        assert_eq!(
            xml.matches(from).count(),
            1,
            "{from:?} in modelDescription.xml"
        );
        xml.replacen(from, to, 1).into_bytes()
    })
}

fn open_err(path: &Path) -> Error {
    match Fmu::open(path) {
        Ok(_) => panic!("{} opened", path.display()),
        Err(e) => e,
    }
}

#[test]
fn loads_variables_enumerations_and_capabilities() {
    let fmu = open();
    assert_eq!(fmu.version(), "2.0");
    assert_eq!(fmu.types_platform(), "default");
    let md = fmu.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "hpis");
    assert!(
        md.guid.starts_with('{') && md.guid.ends_with('}'),
        "{}",
        md.guid
    );

    let cs = &md.co_simulation;
    assert_eq!(cs.model_identifier, "hpis");
    assert!(!cs.needs_execution_tool);
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(cs.can_interpolate_inputs);
    assert!(!cs.can_be_instantiated_only_once_per_process);
    assert!(!cs.can_not_use_memory_management_functions);
    assert!(cs.can_get_and_set_fmu_state);
    assert!(cs.can_serialize_fmu_state);
    assert!(!cs.provides_directional_derivative);
    assert!(md.has_model_exchange);
    let de = md.default_experiment;
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size),
        (Some(0.0), Some(20.0), Some(0.01))
    );
    let cats: Vec<&str> = md.log_categories.iter().map(|c| c.name.as_str()).collect();
    for c in ["logCalls", "logEvents", "logStatusError", "logStatusFatal"] {
        assert!(cats.contains(&c), "{c} not in {cats:?}");
    }

    // The tuned parameters of the study: tunable Real parameters.
    for name in ["b1", "b2", "c1", "c2"] {
        let v = fmu.variable(name).unwrap();
        assert_eq!(v.var_type, VariableType::Real, "{name}");
        assert_eq!(v.causality, Causality::Parameter, "{name}");
        assert_eq!(v.variability, Variability::Tunable, "{name}");
        assert!(
            matches!(v.start, Some(Value::Real(x)) if x >= 0.0),
            "{name}: {:?}",
            v.start
        );
        assert_eq!(v.min, Some(0.0), "{name}");
    }
    for name in RMS {
        let v = fmu.variable(name).unwrap();
        assert_eq!(
            (v.var_type, v.causality),
            (VariableType::Real, Causality::Output),
            "{name}"
        );
    }
    for name in ["zr_front", "zr_rear"] {
        assert_eq!(fmu.variable(name).unwrap().causality, Causality::Input);
    }
    assert_eq!(
        fmu.variable("seed").unwrap().var_type,
        VariableType::Integer
    );

    // Enumerations: the variable carries its declared type's items.
    let layout = fmu.variable("layout").unwrap();
    assert_eq!(layout.var_type, VariableType::Enumeration);
    assert_eq!(layout.declared_type.as_deref(), Some("Layout"));
    assert_eq!(layout.variability, Variability::Fixed);
    let items: Vec<(&str, i32)> = layout
        .enum_items
        .iter()
        .map(|i| (i.name.as_str(), i.value))
        .collect();
    assert_eq!(items, [("S0", 1), ("S1", 2), ("S2", 3)]);
    assert_eq!(layout.start, Some(Value::Integer(3)));
    assert_eq!(layout.enum_item_name(1), Some("S0"));
    assert!(md.simple_type("Layout").is_some());
    let road_class = fmu.variable("road_class").unwrap();
    let classes: Vec<&str> = road_class
        .enum_items
        .iter()
        .map(|i| i.name.as_str())
        .collect();
    assert_eq!(classes, ["A", "B", "C", "D", "E", "F", "G", "H", "custom"]);
    let rear: Vec<&str> = fmu
        .variable("rear_track")
        .unwrap()
        .enum_items
        .iter()
        .map(|i| i.name.as_str())
        .collect();
    assert_eq!(rear, ["delayed", "same", "independent"]);

    // Close names are suggested for a misspelt one.
    match fmu.variable("layuot") {
        Err(Error::UnknownVariable { suggestions, .. }) => {
            assert!(suggestions.iter().any(|s| s == "layout"), "{suggestions:?}")
        }
        other => panic!("{other:?}"),
    }
}

/// The default experiment's start and step, stopped after 3 s (the running
/// RMS counts from t_settle = 2 s by default).
fn brief() -> SimSpec {
    SimSpec::new().stop(3.0).outputs(RMS)
}

fn rms(r: &fmi2_import::SimResult) -> Vec<f64> {
    RMS.iter().map(|n| r.real(n).unwrap()).collect()
}

#[test]
fn simulates_the_default_experiment_briefly() {
    let fmu = open();
    let r = simulate(&fmu, &brief().output("body_acc").record(true)).unwrap();
    assert_eq!(r.final_time, 3.0);
    assert_eq!(r.steps, 300, "the DefaultExperiment's step of 0.01 s");
    let v = rms(&r);
    assert!(v.iter().all(|x| x.is_finite() && *x > 0.0), "{v:?}");
    let acc = r.column("body_acc").unwrap();
    assert_eq!(acc.len(), 301);
    assert!(acc.iter().all(|x| x.is_finite()));
    assert!(acc.iter().any(|x| *x != 0.0), "the car moves on its road");
    // No warnings or errors on the way.
    assert!(r.log.iter().all(|l| l.status == Status::Ok), "{:?}", r.log);
}

#[test]
fn sets_an_enumeration_by_item_name() {
    let fmu = open();
    // Set in the instantiated state, read back in initialisation mode (FMI
    // 2.0 allows no fmi2Get* before it).
    let inst = fmu.instantiate("enum", false).unwrap();
    inst.setup_experiment(None, 0.0, Some(3.0)).unwrap();
    inst.set_enum_by_name("layout", "S0").unwrap();
    inst.set_value("road_class", "C").unwrap();
    inst.set_value("rear_track", Value::from("same")).unwrap();
    inst.enter_initialization_mode().unwrap();
    assert_eq!(
        inst.get_enum_by_name("layout").unwrap().as_deref(),
        Some("S0")
    );
    assert_eq!(inst.get_integer_by_name("layout").unwrap(), 1);
    assert_eq!(inst.get_integer_by_name("road_class").unwrap(), 3);
    assert_eq!(inst.get_value("rear_track").unwrap(), Value::Integer(2));
    match inst.set_enum_by_name("layout", "S3") {
        Err(e @ Error::UnknownEnumItem { .. }) => {
            let s = e.to_string();
            assert!(s.contains("S0 (1), S1 (2), S2 (3)"), "{s}");
        }
        other => panic!("{other:?}"),
    }
    // An item name is not a Real.
    assert!(matches!(
        inst.set_value("b1", "S0"),
        Err(Error::WrongType { .. })
    ));
    drop(inst);

    // Set by name through SimSpec: each layout gives its own response, and
    // the item name gives what its value gives.
    let by_layout: Vec<Vec<f64>> = ["S0", "S1", "S2"]
        .iter()
        .map(|l| rms(&simulate(&fmu, &brief().set("layout", *l)).unwrap()))
        .collect();
    assert_ne!(by_layout[0], by_layout[1]);
    assert_ne!(by_layout[0], by_layout[2]);
    assert_ne!(by_layout[1], by_layout[2]);
    let by_value = rms(&simulate(&fmu, &brief().set("layout", 1)).unwrap());
    assert_eq!(by_value, by_layout[0]);
    let default = rms(&simulate(&fmu, &brief()).unwrap());
    assert_eq!(default, by_layout[2], "the start value is S2");
}

#[test]
fn refuses_a_guid_mismatch_with_the_fmus_log_line() {
    let original = open().model_description().guid.clone();
    let wrong = "{00000000-1111-2222-3333-444444444444}";
    let path = xml_edited_copy(
        "wrong-guid",
        &format!("guid=\"{original}\""),
        &format!("guid=\"{wrong}\""),
    );
    // The archive opens (the GUID is only checked by the binary) ...
    let fmu = Fmu::open(&path).unwrap();
    assert_eq!(fmu.model_description().guid, wrong);
    // ... and fmi2Instantiate refuses it, saying why.
    let e = fmu.instantiate("guid-check", false).unwrap_err();
    let expected = format!(
        "fmi2Instantiate: GUID {wrong} does not match this binary's {original}: \
         modelDescription.xml and the binary come from different builds"
    );
    match &e {
        Error::InstantiateFailed { instance, log } => {
            assert_eq!(instance, "guid-check");
            assert_eq!(log.len(), 1, "{log:?}");
            assert_eq!(log[0].status, Status::Error);
            assert_eq!(log[0].category, "logStatusError");
            assert_eq!(log[0].instance, "guid-check");
            assert_eq!(log[0].message, expected);
        }
        other => panic!("{other:?}"),
    }
    let shown = e.to_string();
    assert!(shown.contains("fmi2Instantiate returned NULL"), "{shown}");
    assert!(shown.contains(&expected), "{shown}");
    // The error carries the log for callers too.
    assert_eq!(e.log().len(), 1);
    // The unchanged FMU instantiates.
    open().instantiate("guid-ok", false).unwrap();
}

#[test]
fn refuses_a_model_identifier_without_its_binary() {
    let path = xml_edited_copy(
        "renamed-id",
        "<CoSimulation modelIdentifier=\"hpis\"",
        "<CoSimulation modelIdentifier=\"hpis_renamed\"",
    );
    let e = open_err(&path);
    match &e {
        Error::MissingBinary {
            expected,
            available,
        } => {
            assert_eq!(expected, Path::new("binaries/linux64/hpis_renamed.so"));
            assert_eq!(available, &["linux64", "win64"]);
        }
        other => panic!("{other:?}"),
    }
    let shown = e.to_string();
    assert!(
        shown.contains("binaries/linux64/hpis_renamed.so is missing"),
        "{shown}"
    );
    assert!(
        shown.contains("binaries present for: linux64, win64"),
        "{shown}"
    );
}

/// A shared library exporting every FMI 2.0 function the importer resolves
/// except `omit`, each an empty stub (never called: resolving comes first).
fn stub_library(omit: &[&str]) -> PathBuf {
    let tag = omit.join("-");
    let dir = work_dir().join(format!("stub-{tag}"));
    std::fs::create_dir_all(&dir).unwrap();
    let mut src = String::from("/* generated by crates/fmi2-import/tests/hpis_fmu.rs */\n");
    for f in CO_SIMULATION_FUNCTIONS.iter().filter(|f| !omit.contains(f)) {
        src.push_str(&format!("void *{f}(void) {{ return 0; }}\n"));
    }
    let c = dir.join("stub.c");
    std::fs::write(&c, src).unwrap();
    let so = dir.join("stub.so");
    let cc = std::env::var("CC").unwrap_or_else(|_| "gcc".into());
    let out = Command::new(&cc)
        .args(["-std=c99", "-O0", "-Wall", "-fPIC", "-shared", "-o"])
        .arg(&so)
        .arg(&c)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cc}: {e}"));
    assert!(
        out.status.success(),
        "{cc} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    so
}

/// A copy of hpis.fmu whose binaries/linux64/hpis.so is `so`.
fn with_binary(name: &str, so: &Path) -> PathBuf {
    let bytes = std::fs::read(so).unwrap();
    edited_copy(name, |entry, old| {
        if entry == "binaries/linux64/hpis.so" {
            bytes.clone()
        } else {
            old
        }
    })
}

#[test]
fn reports_a_missing_symbol_by_name() {
    let path = with_binary("no-dostep", &stub_library(&["fmi2DoStep"]));
    let e = open_err(&path);
    match &e {
        Error::MissingSymbol {
            symbol, library, ..
        } => {
            assert_eq!(*symbol, "fmi2DoStep");
            assert!(
                library.ends_with("binaries/linux64/hpis.so"),
                "{}",
                library.display()
            );
        }
        other => panic!("{other:?}"),
    }
    let shown = e.to_string();
    assert!(
        shown.contains("does not export the FMI 2.0 function fmi2DoStep"),
        "{shown}"
    );

    // Another function, and the first of several missing ones in the order
    // the importer resolves them.
    for omit in [
        &["fmi2Instantiate"][..],
        &["fmi2GetStringStatus", "fmi2SetupExperiment"][..],
    ] {
        let path = with_binary(&format!("no-{}", omit.join("-")), &stub_library(omit));
        let first = CO_SIMULATION_FUNCTIONS
            .iter()
            .find(|f| omit.contains(f))
            .unwrap();
        match open_err(&path) {
            Error::MissingSymbol { symbol, .. } => assert_eq!(symbol, *first),
            other => panic!("{other:?}"),
        }
    }

    // With every function present, the stubs get as far as fmi2GetVersion
    // (a stub returning NULL): refused as a bad library, not a missing symbol.
    let path = with_binary("all-stubs", &stub_library(&[]));
    match open_err(&path) {
        Error::BadLibrary { function, .. } => assert_eq!(function, "fmi2GetVersion"),
        other => panic!("{other:?}"),
    }
}
