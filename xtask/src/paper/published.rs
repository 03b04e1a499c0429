//! The paper's numbers (Huang et al. 2024, WEVJ 15(2) 36): Tables 2-4 and
//! the percentages its text gives for Figure 13, and the six indices.

/// One performance index: the FMU's running-RMS output and its instantaneous
/// output (whose name is also the index's column name in CSV and JSON files).
#[derive(Debug, Clone, Copy)]
pub struct Index {
    pub rms: &'static str,
    pub signal: &'static str,
    /// Short label.
    pub label: &'static str,
    pub unit: &'static str,
}

pub const INDICES: [Index; 6] = [
    Index {
        rms: "rms_body_acc",
        signal: "body_acc",
        label: "body acc",
        unit: "m/s2",
    },
    Index {
        rms: "rms_pitch_acc",
        signal: "pitch_acc",
        label: "pitch acc",
        unit: "rad/s2",
    },
    Index {
        rms: "rms_sws_front",
        signal: "sws_front",
        label: "SWS front",
        unit: "m",
    },
    Index {
        rms: "rms_sws_rear",
        signal: "sws_rear",
        label: "SWS rear",
        unit: "m",
    },
    Index {
        rms: "rms_dtl_front",
        signal: "dtl_front",
        label: "DTL front",
        unit: "N",
    },
    Index {
        rms: "rms_dtl_rear",
        signal: "dtl_rear",
        label: "DTL rear",
        unit: "N",
    },
];

/// The paper's step penalty: added once if any index is worse than S0's.
pub const PENALTY: f64 = 200.0;

/// The study's speeds [m/s].
pub const SPEEDS: [f64; 3] = [10.0, 15.0, 20.0];

/// Table 3, 10 m/s, class B: RMS of S0, S1, S2.
pub const TABLE3_S0: [f64; 6] = [0.3945, 0.0479, 0.0172, 0.0130, 3634.8, 3431.9];
pub const TABLE3_S1: [f64; 6] = [0.4067, 0.0783, 0.0102, 0.0090, 3169.9, 3240.2];
pub const TABLE3_S2: [f64; 6] = [0.3589, 0.0447, 0.0141, 0.0123, 2844.7, 2948.7];

/// Table 2 as printed, `[b1, b2, c1, c2]`. The S1 row's text run
/// "7687.77316.1" reads as c1 = 7687.7, c2 = 7316.1 (every other entry has
/// one decimal) or as c1 = 7687.7, c2 = 316.1 (dropping a digit); the
/// latter is the primary reading here (docs/MODEL.md §7).
pub const TABLE2_S1: [f64; 4] = [203.0, 212.4, 7687.7, 316.1];
/// The other reading of Table 2's S1 row.
pub const TABLE2_S1_ALT: [f64; 4] = [203.0, 212.4, 7687.7, 7316.1];
pub const TABLE2_S2: [f64; 4] = [2785.9, 2940.0, 2930.5, 2800.0];

/// Percent decrease (positive = better than S0) of S1 and S2 per speed:
/// Table 4 at 10 m/s, the text about Figure 13 at 15 and 20 m/s.
pub const PCT_S1: [[f64; 6]; 3] = [
    [-3.1, -63.4, 40.6, 30.7, 12.7, 5.6],
    [-3.2, -63.8, 40.1, 30.8, 13.0, 5.8],
    [-3.3, -64.0, 40.2, 30.9, 13.0, 5.9],
];
pub const PCT_S2: [[f64; 6]; 3] = [
    [9.0, 6.7, 18.0, 5.4, 21.7, 14.1],
    [9.2, 6.8, 18.2, 5.4, 21.8, 14.1],
    [9.3, 6.9, 18.3, 5.5, 21.9, 14.2],
];

/// Which layout a case optimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Layout {
    S0,
    S1,
    S2,
}

impl Layout {
    pub fn name(self) -> &'static str {
        match self {
            Layout::S0 => "S0",
            Layout::S1 => "S1",
            Layout::S2 => "S2",
        }
    }
}

/// The paper's percent decreases for `layout` at speed index `k`.
pub fn paper_pct(layout: Layout, k: usize) -> Option<[f64; 6]> {
    match layout {
        Layout::S0 => None,
        Layout::S1 => PCT_S1.get(k).copied(),
        Layout::S2 => PCT_S2.get(k).copied(),
    }
}

/// The paper's Table 3 row (10 m/s only).
pub fn paper_rms(layout: Layout, speed: f64) -> Option<[f64; 6]> {
    if (speed - 10.0).abs() > 1e-9 {
        return None;
    }
    Some(match layout {
        Layout::S0 => TABLE3_S0,
        Layout::S1 => TABLE3_S1,
        Layout::S2 => TABLE3_S2,
    })
}

/// The paper's Table 2 row.
pub fn paper_x(layout: Layout) -> Option<[f64; 4]> {
    match layout {
        Layout::S0 => None,
        Layout::S1 => Some(TABLE2_S1),
        Layout::S2 => Some(TABLE2_S2),
    }
}

/// Percent decrease of `v` against `base` (positive = smaller than S0).
pub fn pct_decrease(v: f64, base: f64) -> f64 {
    100.0 * (base - v) / base
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table4_matches_table3() {
        // Table 4's 10 m/s row is Table 3's percent decrease to within rounding.
        for k in 0..6 {
            let s1 = pct_decrease(TABLE3_S1[k], TABLE3_S0[k]);
            let s2 = pct_decrease(TABLE3_S2[k], TABLE3_S0[k]);
            assert!((s1 - PCT_S1[0][k]).abs() < 0.5, "S1 {k}: {s1}");
            assert!((s2 - PCT_S2[0][k]).abs() < 0.5, "S2 {k}: {s2}");
        }
    }
}
