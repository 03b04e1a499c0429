//! [`SearchBox`]: the box `lower <= x <= upper` the search runs in.

use serde::Serialize;

/// Why a box cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpaceError {
    #[error("the search box has no dimensions: tune at least one variable")]
    Empty,
    #[error("the bounds of {name:?} must be finite numbers, got [{lower}, {upper}]")]
    NotFinite {
        name: String,
        lower: f64,
        upper: f64,
    },
    #[error("the bounds of {name:?} are inverted: lower {lower} > upper {upper}")]
    Inverted {
        name: String,
        lower: f64,
        upper: f64,
    },
    #[error("{name:?} appears twice in the search box")]
    Duplicate { name: String },
}

/// One closed interval per tuned variable. A dimension with
/// `lower == upper` is allowed and stays fixed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchBox {
    names: Vec<String>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl SearchBox {
    /// A box from `(name, lower, upper)` triples, in this order.
    pub fn new<S: Into<String>>(
        dims: impl IntoIterator<Item = (S, f64, f64)>,
    ) -> Result<SearchBox, SpaceError> {
        let mut b = SearchBox {
            names: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
        };
        for (name, lower, upper) in dims {
            let name = name.into();
            if !(lower.is_finite() && upper.is_finite()) {
                return Err(SpaceError::NotFinite { name, lower, upper });
            }
            if lower > upper {
                return Err(SpaceError::Inverted { name, lower, upper });
            }
            if b.names.contains(&name) {
                return Err(SpaceError::Duplicate { name });
            }
            b.names.push(name);
            b.lower.push(lower);
            b.upper.push(upper);
        }
        if b.names.is_empty() {
            return Err(SpaceError::Empty);
        }
        Ok(b)
    }

    /// A box with dimensions named `x0`, `x1`, ... (handy for functions).
    pub fn unnamed(bounds: &[(f64, f64)]) -> Result<SearchBox, SpaceError> {
        SearchBox::new(
            bounds
                .iter()
                .enumerate()
                .map(|(i, &(lo, hi))| (format!("x{i}"), lo, hi)),
        )
    }

    pub fn dimension(&self) -> usize {
        self.names.len()
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// `upper - lower` of dimension `i`.
    pub fn span(&self, i: usize) -> f64 {
        self.upper[i] - self.lower[i]
    }

    /// Whether every coordinate of `x` is inside the box.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.dimension()
            && x.iter()
                .enumerate()
                .all(|(i, &v)| v >= self.lower[i] && v <= self.upper[i])
    }

    /// The centre of the box.
    pub fn centre(&self) -> Vec<f64> {
        (0..self.dimension())
            .map(|i| self.lower[i] + 0.5 * self.span(i))
            .collect()
    }

    /// `v` clamped into dimension `i`.
    pub fn clamp(&self, i: usize, v: f64) -> f64 {
        v.clamp(self.lower[i], self.upper[i])
    }

    /// `v` folded back into dimension `i` by reflection at the bounds (a
    /// symmetric proposal stays symmetric), then clamped against rounding.
    pub fn reflect(&self, i: usize, v: f64) -> f64 {
        let (lo, span) = (self.lower[i], self.span(i));
        if span == 0.0 || !v.is_finite() {
            return self.clamp(i, if v.is_finite() { v } else { lo });
        }
        let mut t = (v - lo).rem_euclid(2.0 * span);
        if t > span {
            t = 2.0 * span - t;
        }
        self.clamp(i, lo + t)
    }

    /// The largest per-dimension distance between `a` and `b` in units of
    /// each span (dimensions of zero span are ignored).
    pub fn scaled_distance(&self, a: &[f64], b: &[f64]) -> f64 {
        (0..self.dimension())
            .filter(|&i| self.span(i) > 0.0)
            .map(|i| (a[i] - b[i]).abs() / self.span(i))
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_stays_inside_and_mirrors() {
        let b = SearchBox::unnamed(&[(0.0, 1.0), (2.0, 2.0)]).unwrap();
        assert_eq!(b.reflect(0, 1.25), 0.75);
        assert_eq!(b.reflect(0, -0.25), 0.25);
        assert_eq!(b.reflect(0, 2.5), 0.5);
        assert_eq!(b.reflect(1, 7.0), 2.0);
        for k in -50..50 {
            let v = b.reflect(0, k as f64 * 0.37);
            assert!((0.0..=1.0).contains(&v), "{v}");
        }
    }

    #[test]
    fn refuses_bad_boxes() {
        assert_eq!(
            SearchBox::new(Vec::<(String, f64, f64)>::new()),
            Err(SpaceError::Empty)
        );
        assert!(matches!(
            SearchBox::new([("c", 2.0, 1.0)]),
            Err(SpaceError::Inverted { .. })
        ));
        assert!(matches!(
            SearchBox::new([("c", 0.0, f64::NAN)]),
            Err(SpaceError::NotFinite { .. })
        ));
        assert!(matches!(
            SearchBox::new([("c", 0.0, 1.0), ("c", 0.0, 1.0)]),
            Err(SpaceError::Duplicate { .. })
        ));
    }
}
