//! What `modelDescription.xml` says about an FMU (the parts an importer uses).

use std::fmt;

use crate::value::Value;

/// The parsed `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub generation_tool: Option<String>,
    pub co_simulation: CoSimulation,
    /// Whether the FMU also declares `<ModelExchange>` (not used here).
    pub has_model_exchange: bool,
    pub default_experiment: DefaultExperiment,
    pub log_categories: Vec<LogCategory>,
    /// Names of the `<Unit>`s in `<UnitDefinitions>`.
    pub units: Vec<String>,
    pub type_definitions: Vec<SimpleType>,
    pub variables: Vec<ScalarVariable>,
}

impl ModelDescription {
    pub fn simple_type(&self, name: &str) -> Option<&SimpleType> {
        self.type_definitions.iter().find(|t| t.name == name)
    }
}

/// The `<CoSimulation>` element and its capability flags.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

/// `<DefaultExperiment>`; every attribute is optional.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
    pub tolerance: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogCategory {
    pub name: String,
    pub description: Option<String>,
}

/// A `<SimpleType>` of `<TypeDefinitions>`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimpleType {
    pub name: String,
    pub description: Option<String>,
    pub kind: SimpleTypeKind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SimpleTypeKind {
    Real {
        quantity: Option<String>,
        unit: Option<String>,
        min: Option<f64>,
        max: Option<f64>,
    },
    Integer {
        quantity: Option<String>,
        min: Option<f64>,
        max: Option<f64>,
    },
    Boolean,
    String,
    Enumeration {
        quantity: Option<String>,
        items: Vec<EnumItem>,
    },
}

impl SimpleTypeKind {
    pub fn variable_type(&self) -> VariableType {
        match self {
            SimpleTypeKind::Real { .. } => VariableType::Real,
            SimpleTypeKind::Integer { .. } => VariableType::Integer,
            SimpleTypeKind::Boolean => VariableType::Boolean,
            SimpleTypeKind::String => VariableType::String,
            SimpleTypeKind::Enumeration { .. } => VariableType::Enumeration,
        }
    }
}

/// One `<Item>` of an enumeration type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnumItem {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

/// The type element of a `<ScalarVariable>`. Enumerations are accessed with
/// the Integer functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VariableType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl fmt::Display for VariableType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            VariableType::Real => "Real",
            VariableType::Integer => "Integer",
            VariableType::Boolean => "Boolean",
            VariableType::String => "String",
            VariableType::Enumeration => "Enumeration",
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// A `<ScalarVariable>`. `unit`, `min` and `max` fall back to the declared
/// type's; for an Enumeration, `enum_items` are the declared type's items.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    /// As written (`None` when the attribute is absent).
    pub initial: Option<Initial>,
    pub var_type: VariableType,
    pub declared_type: Option<String>,
    /// Typed start value (Enumeration starts are `Value::Integer`).
    pub start: Option<Value>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub unit: Option<String>,
    pub enum_items: Vec<EnumItem>,
}

impl ScalarVariable {
    /// The item of an Enumeration variable with this name.
    pub fn enum_item(&self, name: &str) -> Option<&EnumItem> {
        self.enum_items.iter().find(|i| i.name == name)
    }

    /// The name of the item with this value.
    pub fn enum_item_name(&self, value: i32) -> Option<&str> {
        self.enum_items
            .iter()
            .find(|i| i.value == value)
            .map(|i| i.name.as_str())
    }
}
