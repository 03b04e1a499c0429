//! Each way an FMU can fail to open or instantiate gives its own error.

mod common;

use std::path::Path;

use common::*;
use fmi2_import::{Error, Fmu, Status};

/// The fixture XML with the `<CoSimulation .../>` element replaced.
fn replace_cosimulation(xml: &str, with: &str) -> String {
    let start = xml.find("<CoSimulation").unwrap();
    let end = start + xml[start..].find("/>").unwrap() + 2;
    format!("{}{}{}", &xml[..start], with, &xml[end..])
}

fn open_err(path: &Path) -> Error {
    match Fmu::open(path) {
        Ok(_) => panic!("{} opened", path.display()),
        Err(e) => e,
    }
}

#[test]
fn missing_file() {
    let path = work_dir().join("does-not-exist.fmu");
    let e = open_err(&path);
    assert!(
        matches!(&e, Error::FileNotFound { path: p } if *p == path),
        "{e:?}"
    );
    assert!(e.to_string().contains("does-not-exist.fmu"), "{e}");
}

#[test]
fn not_a_zip() {
    let path = work_dir().join("not-a-zip.fmu");
    std::fs::write(&path, "this is plain text, not a zip archive\n").unwrap();
    let e = open_err(&path);
    assert!(matches!(e, Error::NotZip { .. }), "{e:?}");
    assert!(e.to_string().contains("is not a zip archive"), "{e}");
}

#[test]
fn zip_without_model_description() {
    let path = work_dir().join("no-md.fmu");
    write_zip(&path, &[("documentation/index.html", b"<html/>")]);
    let e = open_err(&path);
    assert!(matches!(e, Error::NoModelDescription { .. }), "{e:?}");
    assert!(e.to_string().contains("no modelDescription.xml"), "{e}");
}

#[test]
fn malformed_xml_reports_line() {
    let xml = oscillator_xml().replace("</ModelVariables>", "</ModelVariablez>");
    let e = open_err(&make_fmu("malformed", &xml, Some(&oscillator_so())));
    let expected_line = xml
        .lines()
        .position(|l| l.contains("</ModelVariablez>"))
        .unwrap()
        + 1;
    match &e {
        Error::Xml { line, .. } => assert_eq!(*line, Some(expected_line), "{e}"),
        other => panic!("{other:?}"),
    }
    assert!(
        e.to_string().contains(&format!("line {expected_line}")),
        "{e}"
    );
}

#[test]
fn semantic_xml_error_names_the_problem() {
    let xml = oscillator_xml().replace("valueReference=\"2\"", "valueReference=\"two\"");
    let e = open_err(&make_fmu("bad-vr", &xml, Some(&oscillator_so())));
    assert!(matches!(e, Error::Xml { line: Some(_), .. }), "{e:?}");
    assert!(e.to_string().contains("\"two\""), "{e}");
}

#[test]
fn fmi_1_0_is_refused() {
    let xml = oscillator_xml().replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
    let e = open_err(&make_fmu("fmi1", &xml, Some(&oscillator_so())));
    assert!(
        matches!(&e, Error::WrongFmiVersion { found } if found == "1.0"),
        "{e:?}"
    );
    assert!(e.to_string().contains("only FMI 2.0"), "{e}");
}

#[test]
fn model_exchange_only_is_refused() {
    let xml = replace_cosimulation(
        &oscillator_xml(),
        "<ModelExchange modelIdentifier=\"oscillator\"/>",
    );
    let e = open_err(&make_fmu("me-only", &xml, Some(&oscillator_so())));
    assert!(
        matches!(&e, Error::NotCoSimulation { model_name } if model_name == "oscillator"),
        "{e:?}"
    );
    assert!(e.to_string().contains("Model Exchange only"), "{e}");
}

#[test]
fn missing_linux64_binary() {
    let e = open_err(&make_fmu("no-binary", &oscillator_xml(), None));
    match &e {
        Error::MissingBinary {
            expected,
            available,
        } => {
            assert_eq!(expected, Path::new("binaries/linux64/oscillator.so"));
            assert!(available.is_empty());
        }
        other => panic!("{other:?}"),
    }
    assert!(
        e.to_string().contains("binaries/linux64/oscillator.so"),
        "{e}"
    );

    // Only a Windows binary.
    let path = work_dir().join("win-only.fmu");
    write_zip(
        &path,
        &[
            ("modelDescription.xml", oscillator_xml().as_bytes()),
            ("binaries/win64/oscillator.dll", b"MZ"),
        ],
    );
    let e = open_err(&path);
    assert!(
        matches!(&e, Error::MissingBinary { available, .. } if available == &["win64"]),
        "{e:?}"
    );
    assert!(e.to_string().contains("binaries present for: win64"), "{e}");
}

#[test]
fn binary_named_after_another_model_identifier() {
    let xml = oscillator_xml().replace(
        "modelIdentifier=\"oscillator\"",
        "modelIdentifier=\"renamed\"",
    );
    let e = open_err(&make_fmu("renamed-id", &xml, Some(&oscillator_so())));
    assert!(
        matches!(&e, Error::MissingBinary { expected, .. } if expected == Path::new("binaries/linux64/renamed.so")),
        "{e:?}"
    );
}

#[test]
fn unloadable_binary() {
    let path = work_dir().join("garbage-so.fmu");
    write_zip(
        &path,
        &[
            ("modelDescription.xml", oscillator_xml().as_bytes()),
            ("binaries/linux64/oscillator.so", b"not an ELF file"),
        ],
    );
    let e = open_err(&path);
    match &e {
        Error::Dlopen { path, message } => {
            assert!(path.ends_with("binaries/linux64/oscillator.so"));
            assert!(!message.is_empty());
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn missing_symbol() {
    let e = open_err(&make_fmu(
        "no-dostep",
        &oscillator_xml(),
        Some(&oscillator_so_without_dostep()),
    ));
    assert!(
        matches!(
            e,
            Error::MissingSymbol {
                symbol: "fmi2DoStep",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("fmi2DoStep"), "{e}");
}

#[test]
fn wrong_guid_is_refused_at_instantiate_with_the_fmu_log() {
    let xml = oscillator_xml().replace(
        "{5f1c7b2e-8a4d-4c3b-9e6f-0a1b2c3d4e5f}",
        "{00000000-0000-0000-0000-000000000000}",
    );
    let fmu = Fmu::open(make_fmu("wrong-guid", &xml, Some(&oscillator_so()))).unwrap();
    let e = fmu.instantiate("guid-check", false).unwrap_err();
    match &e {
        Error::InstantiateFailed { instance, log } => {
            assert_eq!(instance, "guid-check");
            assert_eq!(log.len(), 1);
            assert_eq!(log[0].status, Status::Error);
            assert!(
                log[0].message.contains(
                    "wrong GUID {00000000-0000-0000-0000-000000000000}, expected {5f1c7b2e"
                ),
                "{}",
                log[0].message
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("wrong GUID"), "{e}");
}

#[test]
fn instance_name_with_nul_is_refused() {
    let fmu = Fmu::open(oscillator_fmu()).unwrap();
    assert!(matches!(
        fmu.instantiate("a\0b", false),
        Err(Error::NulInString(_))
    ));
}

#[test]
fn unknown_variable_suggests_names() {
    let fmu = Fmu::open(oscillator_fmu()).unwrap();
    match fmu.variable("F_IN") {
        Err(Error::UnknownVariable { suggestions, .. }) => assert_eq!(suggestions[0], "F_in"),
        other => panic!("{other:?}"),
    }
    match fmu.variable("completely_unrelated_name") {
        Err(e @ Error::UnknownVariable { .. }) => {
            assert!(!e.to_string().contains("did you mean"), "{e}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn thread_safety_markers() {
    fn send_sync<T: Send + Sync + 'static>() {}
    fn send<T: Send>() {}
    send_sync::<Fmu>();
    send_sync::<Error>();
    send::<fmi2_import::Instance>();
}
