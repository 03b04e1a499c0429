//! The model's FMI 2.0 face: [`Hpis`], the [`Model`](fmi2_export::Model) the generic adapter
//! `fmi2_export` drives, and the one invocation that exports every `fmi2*` function (and
//! [`FUNCTIONS`], the same functions for a master in this process).

mod binding;

/// The variable table and value-reference dispatch generated from
/// `modelDescription/variables.toml` by build.rs.
mod generated {
    use crate::model::types::*;
    use fmi2_export::vars::{Causality, Initial, Kind, VarInfo, Variability};
    include!(concat!(env!("OUT_DIR"), "/binding.rs"));
}

pub use binding::Hpis;
pub use generated::{GUID, MODEL_IDENTIFIER, vr};

fmi2_export::export_fmi2!(Hpis);
