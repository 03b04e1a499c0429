//! The model's FMI 2.0 face: [`Hpis`], the [`Model`](fmi2_export::Model) and
//! [`ContinuousModel`](fmi2_export::ContinuousModel) the generic adapter `fmi2_export` drives,
//! and the one invocation that exports every `fmi2*` function of Co-Simulation and Model
//! Exchange (and [`FUNCTIONS`] and [`ME_FUNCTIONS`], the same functions for a master in this
//! process).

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

/// The six running-RMS outputs, in the order of the native API's indices
/// (`Simulation::rms`): body acc, pitch acc, SWS front/rear, DTL front/rear.
pub const RMS_OUTPUTS: [&str; 6] = [
    "rms_body_acc",
    "rms_pitch_acc",
    "rms_sws_front",
    "rms_sws_rear",
    "rms_dtl_front",
    "rms_dtl_rear",
];

fmi2_export::export_fmi2!(Hpis, model_exchange);
