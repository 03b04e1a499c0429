//! By-name, type-checked value access on an [`Instance`].
//!
//! Enumeration variables are read and written with the Integer functions;
//! [`Instance::set_enum_by_name`] (or [`Instance::set_value`] with a
//! `Value::String`) sets one by item name.

use crate::error::{Error, Result};
use crate::instance::Instance;
use crate::model::{ScalarVariable, VariableType};
use crate::value::Value;

impl Instance {
    /// The variable `name`, checked to be of one of the `accepted` types.
    fn typed_variable(
        &self,
        name: &str,
        requested: &str,
        accepted: &[VariableType],
    ) -> Result<&ScalarVariable> {
        let v = self.fmu().variable(name)?;
        if accepted.contains(&v.var_type) {
            Ok(v)
        } else {
            Err(Error::WrongType {
                name: name.to_owned(),
                actual: v.var_type,
                requested: requested.to_owned(),
            })
        }
    }

    pub fn get_real_by_name(&self, name: &str) -> Result<f64> {
        let v = self.typed_variable(name, "Real", &[VariableType::Real])?;
        Ok(self.get_real(&[v.value_reference])?[0])
    }

    pub fn set_real_by_name(&self, name: &str, value: f64) -> Result<()> {
        let v = self.typed_variable(name, "Real", &[VariableType::Real])?;
        self.set_real(&[v.value_reference], &[value])
    }

    /// Integer or Enumeration variable.
    pub fn get_integer_by_name(&self, name: &str) -> Result<i32> {
        let v = self.typed_variable(
            name,
            "Integer",
            &[VariableType::Integer, VariableType::Enumeration],
        )?;
        Ok(self.get_integer(&[v.value_reference])?[0])
    }

    /// Integer or Enumeration variable (an enumeration takes the item value).
    pub fn set_integer_by_name(&self, name: &str, value: i32) -> Result<()> {
        let v = self.typed_variable(
            name,
            "Integer",
            &[VariableType::Integer, VariableType::Enumeration],
        )?;
        self.set_integer(&[v.value_reference], &[value])
    }

    pub fn get_boolean_by_name(&self, name: &str) -> Result<bool> {
        let v = self.typed_variable(name, "Boolean", &[VariableType::Boolean])?;
        Ok(self.get_boolean(&[v.value_reference])?[0])
    }

    pub fn set_boolean_by_name(&self, name: &str, value: bool) -> Result<()> {
        let v = self.typed_variable(name, "Boolean", &[VariableType::Boolean])?;
        self.set_boolean(&[v.value_reference], &[value])
    }

    pub fn get_string_by_name(&self, name: &str) -> Result<String> {
        let v = self.typed_variable(name, "String", &[VariableType::String])?;
        Ok(self.get_string(&[v.value_reference])?.remove(0))
    }

    pub fn set_string_by_name(&self, name: &str, value: &str) -> Result<()> {
        let v = self.typed_variable(name, "String", &[VariableType::String])?;
        self.set_string(&[v.value_reference], &[value])
    }

    /// Set an Enumeration variable by item name.
    pub fn set_enum_by_name(&self, name: &str, item: &str) -> Result<()> {
        let v = self.typed_variable(name, "Enumeration", &[VariableType::Enumeration])?;
        let value = enum_value(v, item)?;
        self.set_integer(&[v.value_reference], &[value])
    }

    /// The current item name of an Enumeration variable (`None` if the FMU
    /// reports a value that is not one of the declared items).
    pub fn get_enum_by_name(&self, name: &str) -> Result<Option<String>> {
        let v = self.typed_variable(name, "Enumeration", &[VariableType::Enumeration])?;
        let value = self.get_integer(&[v.value_reference])?[0];
        Ok(v.enum_item_name(value).map(str::to_owned))
    }

    /// Read any variable; Enumeration gives `Value::Integer`.
    pub fn get_value(&self, name: &str) -> Result<Value> {
        let v = self.fmu().variable(name)?;
        let vr = [v.value_reference];
        Ok(match v.var_type {
            VariableType::Real => Value::Real(self.get_real(&vr)?[0]),
            VariableType::Integer | VariableType::Enumeration => {
                Value::Integer(self.get_integer(&vr)?[0])
            }
            VariableType::Boolean => Value::Boolean(self.get_boolean(&vr)?[0]),
            VariableType::String => Value::String(self.get_string(&vr)?.remove(0)),
        })
    }

    /// Write any variable; the value's type must match (Enumeration takes
    /// `Value::Integer` or an item name as `Value::String`). No implicit
    /// conversion, e.g. `Value::Integer` into a Real is refused.
    pub fn set_value(&self, name: &str, value: impl Into<Value>) -> Result<()> {
        let value = value.into();
        let v = self.fmu().variable(name)?;
        if !value.fits(v.var_type) {
            return Err(Error::WrongType {
                name: name.to_owned(),
                actual: v.var_type,
                requested: value.type_name().to_owned(),
            });
        }
        let vr = [v.value_reference];
        match (v.var_type, value) {
            (VariableType::Enumeration, Value::String(item)) => {
                self.set_integer(&vr, &[enum_value(v, &item)?])
            }
            (_, Value::Real(x)) => self.set_real(&vr, &[x]),
            (_, Value::Integer(x)) => self.set_integer(&vr, &[x]),
            (_, Value::Boolean(x)) => self.set_boolean(&vr, &[x]),
            (_, Value::String(x)) => self.set_string(&vr, &[x]),
        }
    }
}

fn enum_value(v: &ScalarVariable, item: &str) -> Result<i32> {
    match v.enum_item(item) {
        Some(i) => Ok(i.value),
        None => {
            let items = v
                .enum_items
                .iter()
                .map(|i| format!("{} ({})", i.name, i.value))
                .collect();
            Err(Error::UnknownEnumItem {
                variable: v.name.clone(),
                item: item.to_owned(),
                items,
            })
        }
    }
}
