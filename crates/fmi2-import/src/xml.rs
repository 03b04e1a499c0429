//! Parsing `modelDescription.xml` (FMI 2.0) with quick-xml.
//!
//! Only elements at their schema paths are read, so arbitrary content in
//! `<VendorAnnotations>` or `<Annotations>` is ignored.

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};
use quick_xml::reader::Reader;

use crate::error::{Error, Result};
use crate::model::*;
use crate::value::Value;

const ROOT: &str = "fmiModelDescription";

/// Parse a model description. Fails with [`Error::WrongFmiVersion`] for
/// anything but FMI 2.0 and [`Error::NotCoSimulation`] for an FMU without a
/// `<CoSimulation>` element.
pub fn parse_model_description(bytes: &[u8]) -> Result<ModelDescription> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let pos = e.valid_up_to();
        let (line, column) = line_col(&String::from_utf8_lossy(&bytes[..pos]), pos);
        Error::Xml {
            message: format!("not valid UTF-8 ({e})"),
            line: Some(line),
            column: Some(column),
        }
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    Parser::new(text).run()
}

/// 1-based line and column of byte offset `pos` in `text`.
fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = &text.as_bytes()[..pos];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    (line, pos - line_start + 1)
}

/// The attributes of one element, decoded.
struct Attrs(Vec<(String, String)>);

impl Attrs {
    fn get(&self, key: &str) -> Option<&str> {
        self.0
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

#[derive(Default)]
struct PendingVariable {
    name: String,
    value_reference: u32,
    description: Option<String>,
    causality: Option<Causality>,
    variability: Option<Variability>,
    initial: Option<Initial>,
    type_elem: Option<(VariableType, Attrs)>,
}

struct Parser<'a> {
    text: &'a str,
    reader: Reader<&'a [u8]>,
    md: ModelDescription,
    seen_root: bool,
    has_cs: bool,
    pending_type: Option<SimpleType>,
    /// Whether the pending SimpleType got its type element.
    simple_type_has_kind: bool,
    pending_var: Option<PendingVariable>,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str) -> Parser<'a> {
        let mut reader = Reader::from_str(text);
        let cfg = reader.config_mut();
        cfg.expand_empty_elements = true;
        cfg.trim_text(true);
        cfg.check_end_names = true;
        Parser {
            text,
            reader,
            md: ModelDescription {
                fmi_version: String::new(),
                model_name: String::new(),
                guid: String::new(),
                description: None,
                generation_tool: None,
                co_simulation: CoSimulation::default(),
                has_model_exchange: false,
                default_experiment: DefaultExperiment::default(),
                log_categories: Vec::new(),
                units: Vec::new(),
                type_definitions: Vec::new(),
                variables: Vec::new(),
            },
            seen_root: false,
            has_cs: false,
            pending_type: None,
            simple_type_has_kind: false,
            pending_var: None,
        }
    }

    /// An error at the reader's current position.
    fn err(&self, message: impl Into<String>) -> Error {
        let pos = usize::try_from(self.reader.buffer_position()).unwrap_or(usize::MAX);
        let (line, column) = line_col(self.text, pos);
        Error::Xml {
            message: message.into(),
            line: Some(line),
            column: Some(column),
        }
    }

    fn xml_err(&self, e: quick_xml::Error) -> Error {
        let pos = usize::try_from(self.reader.error_position()).unwrap_or(usize::MAX);
        let (line, column) = line_col(self.text, pos);
        Error::Xml {
            message: e.to_string(),
            line: Some(line),
            column: Some(column),
        }
    }

    fn run(mut self) -> Result<ModelDescription> {
        let mut stack: Vec<String> = Vec::new();
        loop {
            let ev = self.reader.read_event().map_err(|e| self.xml_err(e))?;
            match ev {
                Event::Start(e) => {
                    let name = e.local_name().as_ref().to_owned();
                    if stack.is_empty() && self.seen_root {
                        return Err(self.err(format!("unexpected second root element <{name}>")));
                    }
                    let attrs = self.attrs(&e)?;
                    stack.push(name);
                    self.start(&stack, attrs)?;
                }
                Event::End(_) => {
                    self.end(&stack)?;
                    stack.pop();
                }
                Event::Eof => break,
                _ => {}
            }
        }
        if !stack.is_empty() {
            return Err(self.err(format!(
                "unexpected end of file inside <{}>",
                stack.join("/")
            )));
        }
        if !self.seen_root {
            return Err(self.err(format!("no <{ROOT}> element")));
        }
        if !self.has_cs {
            return Err(Error::NotCoSimulation {
                model_name: self.md.model_name,
            });
        }
        self.resolve_types()?;
        Ok(self.md)
    }

    fn attrs(&self, e: &BytesStart<'_>) -> Result<Attrs> {
        let mut v = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|e| self.err(format!("bad attribute: {e}")))?;
            let key = a.key.local_name().as_ref().to_owned();
            let value = a
                .normalized_value(XmlVersion::Implicit1_0)
                .map_err(|e| self.xml_err(e))?
                .into_owned();
            v.push((key, value));
        }
        Ok(Attrs(v))
    }

    fn start(&mut self, path: &[String], a: Attrs) -> Result<()> {
        let p: Vec<&str> = path.iter().map(String::as_str).collect();
        match p.as_slice() {
            [root] => {
                if *root != ROOT {
                    return Err(self.err(format!(
                        "root element is <{root}>, expected <{ROOT}>: not an FMI model description"
                    )));
                }
                self.seen_root = true;
                let version = self.req(&a, "fmiVersion", ROOT)?;
                if version != "2.0" {
                    return Err(Error::WrongFmiVersion { found: version });
                }
                self.md.fmi_version = version;
                self.md.model_name = self.req(&a, "modelName", ROOT)?;
                self.md.guid = self.req(&a, "guid", ROOT)?;
                self.md.description = a.get("description").map(str::to_owned);
                self.md.generation_tool = a.get("generationTool").map(str::to_owned);
            }
            [_, "CoSimulation"] => {
                self.has_cs = true;
                let cs = CoSimulation {
                    model_identifier: self.req(&a, "modelIdentifier", "CoSimulation")?,
                    needs_execution_tool: self.flag(&a, "needsExecutionTool")?,
                    can_handle_variable_communication_step_size: self
                        .flag(&a, "canHandleVariableCommunicationStepSize")?,
                    can_interpolate_inputs: self.flag(&a, "canInterpolateInputs")?,
                    max_output_derivative_order: match a.get("maxOutputDerivativeOrder") {
                        None => 0,
                        Some(s) => s.trim().parse().map_err(|_| {
                            self.err(format!(
                                "maxOutputDerivativeOrder={s:?} is not an unsigned integer"
                            ))
                        })?,
                    },
                    can_run_asynchronuously: self.flag(&a, "canRunAsynchronuously")?,
                    can_be_instantiated_only_once_per_process: self
                        .flag(&a, "canBeInstantiatedOnlyOncePerProcess")?,
                    can_not_use_memory_management_functions: self
                        .flag(&a, "canNotUseMemoryManagementFunctions")?,
                    can_get_and_set_fmu_state: self.flag(&a, "canGetAndSetFMUstate")?,
                    can_serialize_fmu_state: self.flag(&a, "canSerializeFMUstate")?,
                    provides_directional_derivative: self
                        .flag(&a, "providesDirectionalDerivative")?,
                };
                self.md.co_simulation = cs;
            }
            [_, "ModelExchange"] => self.md.has_model_exchange = true,
            [_, "UnitDefinitions", "Unit"] => {
                let name = self.req(&a, "name", "Unit")?;
                self.md.units.push(name);
            }
            [_, "TypeDefinitions", "SimpleType"] => {
                self.pending_type = Some(SimpleType {
                    name: self.req(&a, "name", "SimpleType")?,
                    description: a.get("description").map(str::to_owned),
                    kind: SimpleTypeKind::String, // replaced by the type element
                });
                self.simple_type_has_kind = false;
            }
            [_, "TypeDefinitions", "SimpleType", t] => {
                let kind = match *t {
                    "Real" => SimpleTypeKind::Real {
                        quantity: a.get("quantity").map(str::to_owned),
                        unit: a.get("unit").map(str::to_owned),
                        min: self.opt_f64(&a, "min")?,
                        max: self.opt_f64(&a, "max")?,
                    },
                    "Integer" => SimpleTypeKind::Integer {
                        quantity: a.get("quantity").map(str::to_owned),
                        min: self.opt_f64(&a, "min")?,
                        max: self.opt_f64(&a, "max")?,
                    },
                    "Boolean" => SimpleTypeKind::Boolean,
                    "String" => SimpleTypeKind::String,
                    "Enumeration" => SimpleTypeKind::Enumeration {
                        quantity: a.get("quantity").map(str::to_owned),
                        items: Vec::new(),
                    },
                    other => {
                        return Err(self.err(format!("unknown SimpleType element <{other}>")));
                    }
                };
                if let Some(st) = self.pending_type.as_mut() {
                    st.kind = kind;
                }
                self.simple_type_has_kind = true;
            }
            [_, "TypeDefinitions", "SimpleType", "Enumeration", "Item"] => {
                let item = EnumItem {
                    name: self.req(&a, "name", "Item")?,
                    value: self.req_i32(&a, "value", "Item")?,
                    description: a.get("description").map(str::to_owned),
                };
                if let Some(SimpleType {
                    kind: SimpleTypeKind::Enumeration { items, .. },
                    ..
                }) = self.pending_type.as_mut()
                {
                    items.push(item);
                }
            }
            [_, "LogCategories", "Category"] => {
                let c = LogCategory {
                    name: self.req(&a, "name", "Category")?,
                    description: a.get("description").map(str::to_owned),
                };
                self.md.log_categories.push(c);
            }
            [_, "DefaultExperiment"] => {
                self.md.default_experiment = DefaultExperiment {
                    start_time: self.opt_f64(&a, "startTime")?,
                    stop_time: self.opt_f64(&a, "stopTime")?,
                    step_size: self.opt_f64(&a, "stepSize")?,
                    tolerance: self.opt_f64(&a, "tolerance")?,
                };
            }
            [_, "ModelVariables", "ScalarVariable"] => {
                let name = self.req(&a, "name", "ScalarVariable")?;
                let vr = self.req(&a, "valueReference", "ScalarVariable")?;
                let value_reference = vr.trim().parse().map_err(|_| {
                    self.err(format!(
                        "valueReference={vr:?} of {name:?} is not an unsigned integer"
                    ))
                })?;
                let pv = PendingVariable {
                    value_reference,
                    description: a.get("description").map(str::to_owned),
                    causality: a.get("causality").map(|s| self.causality(s)).transpose()?,
                    variability: a
                        .get("variability")
                        .map(|s| self.variability(s))
                        .transpose()?,
                    initial: a.get("initial").map(|s| self.initial(s)).transpose()?,
                    type_elem: None,
                    name,
                };
                self.pending_var = Some(pv);
            }
            [_, "ModelVariables", "ScalarVariable", t] => {
                let vt = match *t {
                    "Real" => Some(VariableType::Real),
                    "Integer" => Some(VariableType::Integer),
                    "Boolean" => Some(VariableType::Boolean),
                    "String" => Some(VariableType::String),
                    "Enumeration" => Some(VariableType::Enumeration),
                    _ => None, // e.g. <Annotations>
                };
                if let Some(vt) = vt {
                    let dup = self
                        .pending_var
                        .as_ref()
                        .is_some_and(|v| v.type_elem.is_some());
                    if dup {
                        return Err(self.err("ScalarVariable has more than one type element"));
                    }
                    if let Some(v) = self.pending_var.as_mut() {
                        v.type_elem = Some((vt, a));
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn end(&mut self, path: &[String]) -> Result<()> {
        let p: Vec<&str> = path.iter().map(String::as_str).collect();
        match p.as_slice() {
            [_, "TypeDefinitions", "SimpleType"] => {
                if let Some(st) = self.pending_type.take() {
                    if !self.simple_type_has_kind {
                        return Err(self.err(format!(
                            "SimpleType {:?} has no Real/Integer/Boolean/String/Enumeration element",
                            st.name
                        )));
                    }
                    self.md.type_definitions.push(st);
                }
            }
            [_, "ModelVariables", "ScalarVariable"] => {
                if let Some(pv) = self.pending_var.take() {
                    let v = self.finish_variable(pv)?;
                    self.md.variables.push(v);
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn finish_variable(&self, pv: PendingVariable) -> Result<ScalarVariable> {
        let Some((var_type, a)) = pv.type_elem else {
            return Err(self.err(format!(
                "ScalarVariable {:?} has no Real/Integer/Boolean/String/Enumeration element",
                pv.name
            )));
        };
        let start = match a.get("start") {
            None => None,
            Some(s) => Some(self.parse_value(var_type, s, &pv.name)?),
        };
        let (min, max, unit) = match var_type {
            VariableType::Real | VariableType::Integer | VariableType::Enumeration => (
                self.opt_f64(&a, "min")?,
                self.opt_f64(&a, "max")?,
                a.get("unit").map(str::to_owned),
            ),
            _ => (None, None, None),
        };
        Ok(ScalarVariable {
            name: pv.name,
            value_reference: pv.value_reference,
            description: pv.description,
            causality: pv.causality.unwrap_or(Causality::Local),
            variability: pv.variability.unwrap_or(Variability::Continuous),
            initial: pv.initial,
            var_type,
            declared_type: a.get("declaredType").map(str::to_owned),
            start,
            min,
            max,
            unit,
            enum_items: Vec::new(),
        })
    }

    /// Inherit unit/min/max and enumeration items from declared types, and
    /// check names are unique.
    fn resolve_types(&mut self) -> Result<()> {
        let mut seen = std::collections::HashSet::new();
        for v in &mut self.md.variables {
            if !seen.insert(v.name.clone()) {
                return Err(Error::Xml {
                    message: format!("variable name {:?} is used twice", v.name),
                    line: None,
                    column: None,
                });
            }
            let Some(tn) = v.declared_type.as_deref() else {
                continue;
            };
            let Some(st) = self.md.type_definitions.iter().find(|t| t.name == tn) else {
                return Err(Error::Xml {
                    message: format!("variable {:?} has unknown declaredType {tn:?}", v.name),
                    line: None,
                    column: None,
                });
            };
            if st.kind.variable_type() != v.var_type {
                return Err(Error::Xml {
                    message: format!(
                        "variable {:?} is {} but its declaredType {tn:?} is {}",
                        v.name,
                        v.var_type,
                        st.kind.variable_type()
                    ),
                    line: None,
                    column: None,
                });
            }
            match &st.kind {
                SimpleTypeKind::Real { unit, min, max, .. } => {
                    v.unit = v.unit.take().or_else(|| unit.clone());
                    v.min = v.min.or(*min);
                    v.max = v.max.or(*max);
                }
                SimpleTypeKind::Integer { min, max, .. } => {
                    v.min = v.min.or(*min);
                    v.max = v.max.or(*max);
                }
                SimpleTypeKind::Enumeration { items, .. } => v.enum_items = items.clone(),
                SimpleTypeKind::Boolean | SimpleTypeKind::String => {}
            }
        }
        Ok(())
    }

    fn req(&self, a: &Attrs, key: &str, elem: &str) -> Result<String> {
        a.get(key)
            .map(str::to_owned)
            .ok_or_else(|| self.err(format!("<{elem}> lacks the required attribute {key}")))
    }

    fn req_i32(&self, a: &Attrs, key: &str, elem: &str) -> Result<i32> {
        let s = self.req(a, key, elem)?;
        s.trim()
            .parse()
            .map_err(|_| self.err(format!("{key}={s:?} of <{elem}> is not an integer")))
    }

    fn flag(&self, a: &Attrs, key: &str) -> Result<bool> {
        match a.get(key) {
            None => Ok(false),
            Some(s) => parse_bool(s)
                .ok_or_else(|| self.err(format!("{key}={s:?} is not a boolean (true/false)"))),
        }
    }

    fn opt_f64(&self, a: &Attrs, key: &str) -> Result<Option<f64>> {
        match a.get(key) {
            None => Ok(None),
            Some(s) => parse_f64(s)
                .map(Some)
                .ok_or_else(|| self.err(format!("{key}={s:?} is not a number"))),
        }
    }

    fn parse_value(&self, t: VariableType, s: &str, var: &str) -> Result<Value> {
        let bad = || self.err(format!("start={s:?} of {var:?} is not a valid {t}"));
        Ok(match t {
            VariableType::Real => Value::Real(parse_f64(s).ok_or_else(bad)?),
            VariableType::Integer | VariableType::Enumeration => {
                Value::Integer(s.trim().parse().map_err(|_| bad())?)
            }
            VariableType::Boolean => Value::Boolean(parse_bool(s).ok_or_else(bad)?),
            VariableType::String => Value::String(s.to_owned()),
        })
    }

    fn causality(&self, s: &str) -> Result<Causality> {
        Ok(match s {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            _ => return Err(self.err(format!("unknown causality {s:?}"))),
        })
    }

    fn variability(&self, s: &str) -> Result<Variability> {
        Ok(match s {
            "constant" => Variability::Constant,
            "fixed" => Variability::Fixed,
            "tunable" => Variability::Tunable,
            "discrete" => Variability::Discrete,
            "continuous" => Variability::Continuous,
            _ => return Err(self.err(format!("unknown variability {s:?}"))),
        })
    }

    fn initial(&self, s: &str) -> Result<Initial> {
        Ok(match s {
            "exact" => Initial::Exact,
            "approx" => Initial::Approx,
            "calculated" => Initial::Calculated,
            _ => return Err(self.err(format!("unknown initial {s:?}"))),
        })
    }
}

/// xs:boolean.
fn parse_bool(s: &str) -> Option<bool> {
    match s.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// xs:double (accepts INF, -INF and NaN).
fn parse_f64(s: &str) -> Option<f64> {
    match s.trim() {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        t if t.eq_ignore_ascii_case("inf") || t.eq_ignore_ascii_case("nan") => None,
        t => t.parse().ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        assert_eq!(line_col("ab\ncd", 0), (1, 1));
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
    }

    #[test]
    fn doubles() {
        assert_eq!(parse_f64(" 1e-3 "), Some(1e-3));
        assert_eq!(parse_f64("-INF"), Some(f64::NEG_INFINITY));
        assert_eq!(parse_f64("inf"), None);
        assert_eq!(parse_f64("x"), None);
    }

    #[test]
    fn minimal_cs_description() {
        let xml = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <CoSimulation modelIdentifier="m" canGetAndSetFMUstate="true"/>
  <VendorAnnotations><Tool name="t"><Real name="ignored"/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="3" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;
        let md = parse_model_description(xml.as_bytes()).unwrap();
        assert_eq!(md.co_simulation.model_identifier, "m");
        assert!(md.co_simulation.can_get_and_set_fmu_state);
        assert_eq!(md.variables.len(), 1);
        assert_eq!(md.variables[0].value_reference, 3);
        assert_eq!(md.variables[0].variability, Variability::Continuous);
    }

    #[test]
    fn malformed_reports_position() {
        let xml = "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\n<CoSimulation modelIdentifier=\"m\">\n</Oops>";
        match parse_model_description(xml.as_bytes()) {
            Err(Error::Xml { line: Some(3), .. }) => {}
            other => panic!("unexpected {other:?}"),
        }
    }
}
