//! The physics of the HPIS half-car: pure, safe Rust that knows nothing of FMI.
//! docs/MODEL.md is its specification; the comments cite its sections.

#![forbid(unsafe_code)]

pub mod error;
pub mod halfcar;
pub mod road;
pub mod strut;
pub mod types;
