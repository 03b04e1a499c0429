//! The function and its variables, in modelDescription.xml's order.
#![forbid(unsafe_code)]

use fmi2_export::{Causality, Failure, FmiType, Initial, Kind, Model, Phase, VarInfo, Variability};
use serde::{Deserialize, Serialize};

/// The box `[lo, hi]` of each parameter (its declared min and max). Unequal widths and units,
/// so that a method working in raw coordinates meets four different scales.
pub const BOX: [(f64, f64); 4] = [(-5.12, 5.12), (-3.0, 3.0), (-10.0, 10.0), (0.0, 100.0)];
/// The global minimum (f = 0): off the box's centre and off the 3-point start grid, so neither
/// a search from the centre nor one from a grid point starts in its basin.
pub const MINIMUM: [f64; 4] = [1.3, -2.1, 3.7, 31.4];
/// The period of each coordinate's ripple: 11, 13, 9 and 11 local minima along the box.
pub const SCALE: [f64; 4] = [1.0, 0.5, 2.5, 10.0];
/// The depth of each coordinate's term (anisotropic: some coordinates matter more).
pub const WEIGHT: [f64; 4] = [1.0, 2.0, 0.5, 1.0];

/// `sum_i WEIGHT_i (z_i^2 + 10 (1 - cos 2 pi z_i))`, `z_i = (x_i - MINIMUM_i) / SCALE_i`:
/// 0 at `MINIMUM` and at least `WEIGHT_i z_i^2` elsewhere, with a local minimum near every
/// integer `z`.
pub fn rastrigin(x: &[f64; 4]) -> f64 {
    (0..4)
        .map(|i| {
            let z = (x[i] - MINIMUM[i]) / SCALE[i];
            WEIGHT[i] * (z * z + 10.0 * (1.0 - (2.0 * std::f64::consts::PI * z).cos()))
        })
        .sum()
}

#[derive(Clone, Serialize, Deserialize)]
pub struct Rastrigin {
    x: [f64; 4],
    t: f64,
}

const fn parameter(name: &'static str, vr: u32) -> VarInfo {
    VarInfo {
        name,
        vr,
        kind: Kind::Real {
            min: BOX[vr as usize].0,
            max: BOX[vr as usize].1,
            positive: false,
        },
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
    }
}

/// Every variable, in modelDescription.xml's order (a test checks the XML against it).
pub static VARIABLES: [VarInfo; 5] = [
    parameter("x1", 0),
    parameter("x2", 1),
    parameter("x3", 2),
    parameter("x4", 3),
    VarInfo {
        name: "f",
        vr: 4,
        kind: Kind::Real {
            min: 0.0,
            max: f64::INFINITY,
            positive: false,
        },
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
    },
];

impl Model for Rastrigin {
    const GUID: &'static str = "{9c2d51e7-3f08-4b6a-a1d4-7e5b0c83f219}";
    const MODEL_IDENTIFIER: &'static str = "rastrigin";
    const STATE_MAGIC: [u8; 8] = *b"RASTRGIN";
    const LOG_CATEGORIES: &'static [&'static str] = &["logStatusError", "logStatusFatal"];
    const TOLERANCE_IGNORED: Option<&'static str> = Some("f is a closed form");

    fn variables() -> &'static [VarInfo] {
        &VARIABLES
    }
    fn index_of(ty: FmiType, vr: u32) -> Option<usize> {
        (ty == FmiType::Real && (vr as usize) < VARIABLES.len()).then_some(vr as usize)
    }
    fn new() -> Self {
        // The box's centre, as modelDescription.xml's start values.
        Rastrigin {
            x: [0.0, 0.0, 0.0, 50.0],
            t: 0.0,
        }
    }
    fn get_real(&mut self, vr: u32, _: Phase) -> Result<f64, Failure> {
        Ok(match vr {
            0..=3 => self.x[vr as usize],
            _ => rastrigin(&self.x),
        })
    }
    fn get_integer(&mut self, vr: u32, _: Phase) -> Result<i32, Failure> {
        Err(format!("rastrigin has no Integer variable {vr}"))
    }
    fn get_boolean(&mut self, vr: u32, _: Phase) -> Result<bool, Failure> {
        Err(format!("rastrigin has no Boolean variable {vr}"))
    }
    fn get_string(&mut self, vr: u32) -> Result<&'static str, Failure> {
        Err(format!("rastrigin has no String variable {vr}"))
    }
    fn set_real(&mut self, vr: u32, v: f64, _: Phase) -> Result<(), Failure> {
        match vr {
            0..=3 => self.x[vr as usize] = v,
            _ => return Err("f is an output".into()),
        }
        Ok(())
    }
    fn set_integer(&mut self, vr: u32, _: i32, _: Phase) -> Result<(), Failure> {
        Err(format!("rastrigin has no Integer variable {vr}"))
    }
    fn set_boolean(&mut self, vr: u32, _: bool, _: Phase) -> Result<(), Failure> {
        Err(format!("rastrigin has no Boolean variable {vr}"))
    }
    fn set_input_derivative(&mut self, vr: u32, _: i32, _: f64, _: Phase) -> Result<(), Failure> {
        Err(format!("rastrigin has no input {vr}"))
    }
    fn setup_experiment(&mut self, _: Option<f64>, start: f64, _: Option<f64>) {
        self.t = start;
    }
    fn exit_initialization(&mut self) -> Result<(), Failure> {
        Ok(())
    }
    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        _: Option<&mut dyn FnMut(String)>,
    ) -> Result<(), Failure> {
        self.t = t + h;
        Ok(())
    }
    fn last_successful_time(&self) -> f64 {
        self.t
    }
    fn restored(&mut self, time: f64) -> Result<(), Failure> {
        if self.t == time {
            Ok(())
        } else {
            Err(format!(
                "the state's time {} is not its communication time {time}",
                self.t
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_global_minimum_is_zero_inside_the_box_and_off_its_centre() {
        assert_eq!(rastrigin(&MINIMUM), 0.0);
        for i in 0..4 {
            let (lo, hi) = BOX[i];
            assert!(lo < MINIMUM[i] && MINIMUM[i] < hi);
            // At least a quarter period from the centre: the centre is in another basin.
            let z = (0.5 * (lo + hi) - MINIMUM[i]) / SCALE[i];
            assert!(z.abs() > 0.25, "coordinate {i}");
        }
        let mut centre = [0.0; 4];
        for i in 0..4 {
            centre[i] = 0.5 * (BOX[i].0 + BOX[i].1);
        }
        assert!(rastrigin(&centre) > 10.0);
    }

    #[test]
    fn a_one_period_offset_is_a_local_minimum_above_the_global_one() {
        for i in 0..4 {
            let mut x = MINIMUM;
            x[i] += SCALE[i];
            let f = rastrigin(&x);
            // f = WEIGHT_i at z_i = 1, and both neighbours a twentieth of a period away are higher.
            assert!((f - WEIGHT[i]).abs() < 1e-12, "coordinate {i}: {f}");
            for d in [-0.05, 0.05] {
                let mut y = x;
                y[i] += d * SCALE[i];
                assert!(rastrigin(&y) > f, "coordinate {i}");
            }
        }
    }

    /// modelDescription.xml names the variables, value references, causalities, bounds and the
    /// GUID of this file.
    #[test]
    fn model_description_matches_the_table() {
        let xml = include_str!("../modelDescription.xml");
        assert!(xml.contains(&format!("guid=\"{}\"", Rastrigin::GUID)));
        assert!(xml.contains(&format!(
            "modelIdentifier=\"{}\"",
            Rastrigin::MODEL_IDENTIFIER
        )));
        let mut rest = xml;
        for v in &VARIABLES {
            let tag = format!("name=\"{}\" valueReference=\"{}\"", v.name, v.vr);
            let at = rest
                .find(&tag)
                .unwrap_or_else(|| panic!("{tag} missing or out of order"));
            rest = &rest[at..];
            let end = rest.find("</ScalarVariable>").unwrap();
            let element = &rest[..end];
            let Kind::Real { min, max, .. } = v.kind else {
                unreachable!()
            };
            match v.causality {
                Causality::Parameter => {
                    assert!(element.contains("causality=\"parameter\""), "{}", v.name);
                    assert!(
                        element.contains(&format!("min=\"{min}\" max=\"{max}\"")),
                        "{}",
                        v.name
                    );
                }
                Causality::Output => {
                    assert!(element.contains("causality=\"output\""), "{}", v.name)
                }
                _ => unreachable!(),
            }
        }
    }
}
