//! A road with one bump, as an FMI 2.0 Co-Simulation FMU behind the same generic adapter as
//! `hpis` (`export_fmi2!`). Its outputs `zr_front` and `zr_rear` are the road heights under the
//! two wheels of a car driving at `speed`: a raised-cosine bump of `height` and `length`
//! starting at `position` along the track, met by the rear wheel `wheelbase` later. The tests
//! wire it to hpis.fmu's road inputs inside a container FMU (fmu-tests/test_container.py).
//! Its model description is `modelDescription.xml` beside this crate's manifest; the model
//! (`model.rs`) forbids `unsafe`, which only the adapter's generated functions hold.
mod model;

pub use model::{BumpRoad, height_at};

fmi2_export::export_fmi2!(BumpRoad);
