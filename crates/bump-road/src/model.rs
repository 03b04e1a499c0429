//! The bump and its variables, in modelDescription.xml's order.
#![forbid(unsafe_code)]

use fmi2_export::{Causality, Failure, FmiType, Initial, Kind, Model, Phase, VarInfo, Variability};
use serde::{Deserialize, Serialize};

/// The road height [m] at `s` metres along the track: `height/2 * (1 - cos(2 pi (s - position)
/// / length))` on the bump, zero elsewhere.
pub fn height_at(s: f64, height: f64, length: f64, position: f64) -> f64 {
    let u = (s - position) / length;
    if (0.0..=1.0).contains(&u) {
        0.5 * height * (1.0 - (2.0 * std::f64::consts::PI * u).cos())
    } else {
        0.0
    }
}

#[derive(Clone, Serialize, Deserialize)]
pub struct BumpRoad {
    height: f64,
    length: f64,
    position: f64,
    speed: f64,
    wheelbase: f64,
    t: f64,
}

const fn parameter(name: &'static str, vr: u32, min: f64, positive: bool) -> VarInfo {
    VarInfo {
        name,
        vr,
        kind: Kind::Real {
            min,
            max: f64::INFINITY,
            positive,
        },
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
    }
}

const fn output(name: &'static str, vr: u32) -> VarInfo {
    VarInfo {
        name,
        vr,
        kind: Kind::Real {
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            positive: false,
        },
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
    }
}

/// Every variable, in modelDescription.xml's order (a test checks the XML against it).
pub static VARIABLES: [VarInfo; 7] = [
    parameter("height", 0, 0.0, false),
    parameter("length", 1, 0.0, true),
    parameter("position", 2, f64::NEG_INFINITY, false),
    parameter("speed", 3, 0.0, true),
    parameter("wheelbase", 4, 0.0, false),
    output("zr_front", 5),
    output("zr_rear", 6),
];

impl BumpRoad {
    fn front(&self) -> f64 {
        height_at(self.speed * self.t, self.height, self.length, self.position)
    }
    fn rear(&self) -> f64 {
        let s = self.speed * self.t - self.wheelbase;
        height_at(s, self.height, self.length, self.position)
    }
}

impl Model for BumpRoad {
    const GUID: &'static str = "{6b0f3c2e-9a41-4d8e-b7a5-2f1c0d9e8a37}";
    const MODEL_IDENTIFIER: &'static str = "bump_road";
    const STATE_MAGIC: [u8; 8] = *b"BUMPROAD";
    const LOG_CATEGORIES: &'static [&'static str] = &["logStatusError", "logStatusFatal"];
    const TOLERANCE_IGNORED: Option<&'static str> = Some("the road is a closed form");

    fn variables() -> &'static [VarInfo] {
        &VARIABLES
    }
    fn index_of(ty: FmiType, vr: u32) -> Option<usize> {
        (ty == FmiType::Real && (vr as usize) < VARIABLES.len()).then_some(vr as usize)
    }
    fn new() -> Self {
        BumpRoad {
            height: 0.05,
            length: 2.0,
            position: 20.0,
            speed: 10.0,
            wheelbase: 3.6,
            t: 0.0,
        }
    }
    fn get_real(&mut self, vr: u32, _: Phase) -> Result<f64, Failure> {
        Ok(match vr {
            0 => self.height,
            1 => self.length,
            2 => self.position,
            3 => self.speed,
            4 => self.wheelbase,
            5 => self.front(),
            _ => self.rear(),
        })
    }
    fn get_integer(&mut self, vr: u32, _: Phase) -> Result<i32, Failure> {
        Err(format!("bump_road has no Integer variable {vr}"))
    }
    fn get_boolean(&mut self, vr: u32, _: Phase) -> Result<bool, Failure> {
        Err(format!("bump_road has no Boolean variable {vr}"))
    }
    fn get_string(&mut self, vr: u32) -> Result<&'static str, Failure> {
        Err(format!("bump_road has no String variable {vr}"))
    }
    fn set_real(&mut self, vr: u32, v: f64, _: Phase) -> Result<(), Failure> {
        match vr {
            0 => self.height = v,
            1 => self.length = v,
            2 => self.position = v,
            3 => self.speed = v,
            4 => self.wheelbase = v,
            _ => return Err(format!("{} is an output", VARIABLES[vr as usize].name)),
        }
        Ok(())
    }
    fn set_integer(&mut self, vr: u32, _: i32, _: Phase) -> Result<(), Failure> {
        Err(format!("bump_road has no Integer variable {vr}"))
    }
    fn set_boolean(&mut self, vr: u32, _: bool, _: Phase) -> Result<(), Failure> {
        Err(format!("bump_road has no Boolean variable {vr}"))
    }
    fn set_input_derivative(&mut self, vr: u32, _: i32, _: f64, _: Phase) -> Result<(), Failure> {
        Err(format!("bump_road has no input {vr}"))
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
                "the state's road time {} is not its communication time {time}",
                self.t
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bump_is_a_raised_cosine() {
        assert_eq!(height_at(19.9, 0.05, 2.0, 20.0), 0.0);
        assert_eq!(height_at(20.0, 0.05, 2.0, 20.0), 0.0);
        assert!((height_at(21.0, 0.05, 2.0, 20.0) - 0.05).abs() < 1e-15);
        assert!((height_at(20.5, 0.05, 2.0, 20.0) - 0.025).abs() < 1e-15);
        assert_eq!(height_at(22.1, 0.05, 2.0, 20.0), 0.0);
    }

    #[test]
    fn the_rear_wheel_meets_the_bump_a_wheelbase_later() {
        let mut r = BumpRoad::new();
        r.t = 2.1; // front at 21 m: the crest
        assert!((r.front() - 0.05).abs() < 1e-15);
        r.t = 2.1 + 3.6 / 10.0;
        assert!((r.rear() - 0.05).abs() < 1e-12);
    }

    /// modelDescription.xml names the variables, value references, causalities and the GUID
    /// of this file.
    #[test]
    fn model_description_matches_the_table() {
        let xml = include_str!("../modelDescription.xml");
        assert!(xml.contains(&format!("guid=\"{}\"", BumpRoad::GUID)));
        assert!(xml.contains(&format!(
            "modelIdentifier=\"{}\"",
            BumpRoad::MODEL_IDENTIFIER
        )));
        let mut rest = xml;
        for v in &VARIABLES {
            let tag = format!("name=\"{}\" valueReference=\"{}\"", v.name, v.vr);
            let at = rest
                .find(&tag)
                .unwrap_or_else(|| panic!("{tag} missing or out of order"));
            rest = &rest[at..];
            let causality = match v.causality {
                Causality::Parameter => "parameter",
                Causality::Output => "output",
                _ => unreachable!(),
            };
            let end = rest.find("</ScalarVariable>").unwrap();
            assert!(
                rest[..end].contains(&format!("causality=\"{causality}\"")),
                "{}",
                v.name
            );
        }
    }
}
