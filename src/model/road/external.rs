//! The road given through the inputs.

use super::RoadSample;
use serde::{Deserialize, Serialize};

/// The road given through the inputs: the value set at `t_anchor`, ramped with `slope`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ExternalRoad {
    pub value: [f64; 2],
    pub slope: [f64; 2],
    pub t_anchor: f64,
}

impl ExternalRoad {
    #[inline]
    pub fn at(&self, t: f64) -> RoadSample {
        let dt = t - self.t_anchor;
        RoadSample {
            zr: [
                self.value[0] + self.slope[0] * dt,
                self.value[1] + self.slope[1] * dt,
            ],
            zrd: self.slope,
        }
    }
}
