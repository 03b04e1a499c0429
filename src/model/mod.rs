//! The physics of the HPIS half-car: pure, safe Rust that knows nothing of FMI.
//! MODEL.md is its specification; the comments cite its sections.

pub mod error;
pub mod halfcar;
pub mod road;
pub mod road_cache;
pub mod strut;
pub mod types;
