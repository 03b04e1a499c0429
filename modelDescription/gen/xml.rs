//! modelDescription.xml and the GUID.

use crate::table::{Start, Table, real_text};
use quick_xml::escape::escape;
use sha2::{Digest, Sha256};
use std::fmt::Write;

/// The GUID is a hash of the XML itself (written with a placeholder GUID), so it changes with
/// any change of meaning of the table and a stale XML is refused by the binary.
pub fn guid(t: &Table) -> String {
    let body = model_description(t, "{GUID}");
    let d = Sha256::digest(body.as_bytes());
    let h: String = d.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

fn attr(out: &mut String, name: &str, value: &str) {
    write!(out, " {name}=\"{}\"", escape(value)).expect("writing to a String");
}

/// `<name a="v" .../>` on its own line, indented one level.
fn empty_element(out: &mut String, name: &str, attrs: &[(&str, &str)]) {
    *out += "  <";
    *out += name;
    for (k, v) in attrs {
        attr(out, k, v);
    }
    *out += "/>\n";
}

pub fn model_description(t: &Table, guid: &str) -> String {
    let m = &t.model;
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x += "<fmiModelDescription";
    attr(&mut x, "fmiVersion", "2.0");
    attr(&mut x, "modelName", &m.name);
    attr(&mut x, "guid", guid);
    attr(&mut x, "description", &m.description);
    attr(&mut x, "author", &m.author);
    attr(&mut x, "version", &m.version);
    attr(&mut x, "license", &m.license);
    attr(&mut x, "generationTool", &m.generation_tool);
    attr(&mut x, "variableNamingConvention", "flat");
    attr(
        &mut x,
        "numberOfEventIndicators",
        &m.event_indicators.to_string(),
    );
    x += ">\n";

    // Both interfaces share the one binary and its state format (the schema puts ME first).
    empty_element(
        &mut x,
        "ModelExchange",
        &[
            ("modelIdentifier", m.identifier.as_str()),
            ("needsExecutionTool", "false"),
            ("completedIntegratorStepNotNeeded", "false"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canNotUseMemoryManagementFunctions", "false"),
            ("canGetAndSetFMUstate", "true"),
            ("canSerializeFMUstate", "true"),
            ("providesDirectionalDerivative", "false"),
        ],
    );

    // What the binary really does: see crates/fmi2-export/ (state machine, FMU state) and
    // src/fmi/ (input derivatives).
    empty_element(
        &mut x,
        "CoSimulation",
        &[
            ("modelIdentifier", m.identifier.as_str()),
            ("needsExecutionTool", "false"),
            ("canHandleVariableCommunicationStepSize", "true"),
            ("canInterpolateInputs", "true"),
            ("maxOutputDerivativeOrder", "0"),
            ("canRunAsynchronuously", "false"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canNotUseMemoryManagementFunctions", "false"),
            ("canGetAndSetFMUstate", "true"),
            ("canSerializeFMUstate", "true"),
            ("providesDirectionalDerivative", "false"),
        ],
    );

    x += "  <UnitDefinitions>\n";
    for (name, base) in &t.units {
        x += "    <Unit";
        attr(&mut x, "name", name);
        if base.is_empty() {
            x += "/>\n";
        } else {
            x += ">\n      <BaseUnit";
            for (k, e) in base {
                attr(&mut x, k, &e.to_string());
            }
            x += "/>\n    </Unit>\n";
        }
    }
    x += "  </UnitDefinitions>\n";

    x += "  <TypeDefinitions>\n";
    for (name, e) in &t.enums {
        x += "    <SimpleType";
        attr(&mut x, "name", name);
        attr(&mut x, "description", &e.description);
        x += ">\n      <Enumeration>\n";
        for (i, it) in e.items.iter().enumerate() {
            x += "        <Item";
            attr(&mut x, "name", &it.name);
            attr(&mut x, "value", &(i + 1).to_string());
            attr(&mut x, "description", &it.description);
            x += "/>\n";
        }
        x += "      </Enumeration>\n    </SimpleType>\n";
    }
    x += "  </TypeDefinitions>\n";

    x += "  <LogCategories>\n";
    for (name, d) in &t.log_categories {
        x += "    <Category";
        attr(&mut x, "name", name);
        attr(&mut x, "description", d);
        x += "/>\n";
    }
    x += "  </LogCategories>\n";

    x += "  <DefaultExperiment";
    attr(&mut x, "startTime", &real_text(t.experiment.start));
    attr(&mut x, "stopTime", &real_text(t.experiment.stop));
    attr(&mut x, "stepSize", &real_text(t.experiment.step));
    x += "/>\n";

    x += "  <ModelVariables>\n";
    for (i, v) in t.var.iter().enumerate() {
        write!(x, "    <!-- index {} -->\n    <ScalarVariable", i + 1).expect("String");
        attr(&mut x, "name", &v.name);
        attr(&mut x, "valueReference", &v.vr.to_string());
        attr(&mut x, "description", &v.description);
        attr(&mut x, "causality", &v.causality);
        attr(&mut x, "variability", &v.variability);
        if v.causality != "input"
            && let Some(init) = t.initial(v)
        {
            attr(&mut x, "initial", &init);
        }
        x += ">\n      <";
        x += &v.ty;
        if let Some(e) = &v.enum_name {
            attr(&mut x, "declaredType", e);
        }
        if let Some(state) = &v.derivative {
            let index = t.index_of(state).expect("checked at load");
            attr(&mut x, "derivative", &index.to_string());
        }
        if let Some(u) = &v.unit {
            attr(&mut x, "unit", u);
        }
        if let Some(lo) = t.min(v) {
            attr(&mut x, "min", &number_text(&v.ty, lo));
        }
        if let Some(hi) = t.max(v) {
            attr(&mut x, "max", &number_text(&v.ty, hi));
        }
        match t.start(v).expect("checked at load") {
            Some(Start::Real(s)) => attr(&mut x, "start", &real_text(s)),
            Some(Start::Integer(s)) | Some(Start::Enum(s, _)) => {
                attr(&mut x, "start", &s.to_string())
            }
            Some(Start::Boolean(s)) => attr(&mut x, "start", if s { "true" } else { "false" }),
            Some(Start::Str(s)) => attr(&mut x, "start", &s),
            None => {}
        }
        x += "/>\n    </ScalarVariable>\n";
    }
    x += "  </ModelVariables>\n";

    // Outputs: every output. Derivatives: every state derivative. InitialUnknowns: outputs with
    // initial approx/calculated, every calculated parameter, and the states and derivatives
    // (all calculated), in index order. No dependencies attribute: "depends on all".
    x += "  <ModelStructure>\n    <Outputs>\n";
    for (i, v) in t.var.iter().enumerate() {
        if v.causality == "output" {
            writeln!(x, "      <Unknown index=\"{}\"/>", i + 1).expect("String");
        }
    }
    x += "    </Outputs>\n    <Derivatives>\n";
    for (i, v) in t.var.iter().enumerate() {
        if v.derivative.is_some() {
            writeln!(x, "      <Unknown index=\"{}\"/>", i + 1).expect("String");
        }
    }
    x += "    </Derivatives>\n    <InitialUnknowns>\n";
    for (i, v) in t.var.iter().enumerate() {
        let calc = matches!(t.initial(v).as_deref(), Some("approx" | "calculated"));
        let out_calc = v.causality == "output" && calc;
        let state = v.bind.starts_with("x.") || v.bind.starts_with("dx.");
        if out_calc || v.causality == "calculatedParameter" || state {
            writeln!(x, "      <Unknown index=\"{}\"/>", i + 1).expect("String");
        }
    }
    x += "    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n";
    x
}

fn number_text(ty: &str, v: f64) -> String {
    if ty == "Integer" {
        format!("{}", v as i64)
    } else {
        real_text(v)
    }
}
