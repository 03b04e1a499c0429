//! Improvement 3, local search: a bounded compass search.
//!
//! From a point `x` with step `s` (a fraction of each range) it polls the
//! `2n` points `x +- s * range_i * e_i`, clamped into the box (a poll that
//! clamps back onto `x` is skipped), plus, after two successful moves
//! `d1, d2`, the pattern point `x + d1 + d2` (a Hooke-Jeeves-like
//! extrapolation that follows curved valleys diagonally and accelerates
//! while it keeps succeeding), and, after a poll in which two or more
//! coordinates improved on their own, the point that takes each of them
//! to its better value at once. It moves to the best polled point that is
//! strictly better than `x` (the first in stencil order on ties) and keeps
//! the step; if none is better it halves the step and forgets the moves.
//! It stops when the step falls below the minimum. All points being
//! polished are polled in one batch, so the search is parallel too, and it
//! uses no randomness.

use super::result::PolishSummary;
use super::space::SearchBox;

pub(crate) struct Compass {
    start_x: Vec<f64>,
    start_f: f64,
    pub(crate) x: Vec<f64>,
    pub(crate) f: f64,
    pub(crate) step: f64,
    /// The last two successful displacements (older first).
    moves: [Option<Vec<f64>>; 2],
    /// After a poll in which two or more coordinates improved on their
    /// own: the point that takes every such coordinate's better value.
    combined: Option<Vec<f64>>,
    polls: usize,
    pub(crate) converged: bool,
    /// The search it stopped at (see `engine::merge`).
    pub(crate) merged_into: Option<usize>,
}

impl Compass {
    pub(crate) fn new(x: Vec<f64>, f: f64, initial_step: f64) -> Compass {
        Compass {
            start_x: x.clone(),
            start_f: f,
            x,
            f,
            step: initial_step,
            moves: [None, None],
            combined: None,
            polls: 0,
            converged: false,
            merged_into: None,
        }
    }

    /// The poll points around the current point.
    pub(crate) fn stencil(&self, space: &SearchBox) -> Vec<Vec<f64>> {
        let mut points = Vec::with_capacity(2 * space.dimension());
        for i in 0..space.dimension() {
            for sign in [1.0, -1.0] {
                let v = space.clamp(i, self.x[i] + sign * self.step * space.span(i));
                if v != self.x[i] {
                    let mut y = self.x.clone();
                    y[i] = v;
                    points.push(y);
                }
            }
        }
        if let [Some(d1), Some(d2)] = &self.moves {
            let pattern: Vec<f64> = (0..space.dimension())
                .map(|i| space.clamp(i, self.x[i] + d1[i] + d2[i]))
                .collect();
            if pattern != self.x && !points.contains(&pattern) {
                points.push(pattern);
            }
        }
        if let Some(c) = &self.combined
            && *c != self.x
            && !points.contains(c)
        {
            points.push(c.clone());
        }
        points
    }

    /// Apply the values of the leading `values.len()` stencil points;
    /// `complete` says whether the whole stencil was evaluated.
    pub(crate) fn update(
        &mut self,
        stencil: &[Vec<f64>],
        values: &[f64],
        complete: bool,
        min_step: f64,
    ) {
        self.polls += 1;
        // Per coordinate, the best single-coordinate poll that beats x.
        let mut combined = self.x.clone();
        let mut improved = 0;
        for i in 0..self.x.len() {
            let mut best_i: Option<(f64, f64)> = None;
            for (y, &v) in stencil.iter().zip(values) {
                let only_i = (0..y.len()).all(|k| (k == i) != (y[k] == self.x[k]));
                if only_i && v < best_i.map_or(self.f, |b| b.0) {
                    best_i = Some((v, y[i]));
                }
            }
            if let Some((_, v)) = best_i {
                combined[i] = v;
                improved += 1;
            }
        }
        self.combined = (improved >= 2).then_some(combined);
        let mut best: Option<usize> = None;
        for (i, &v) in values.iter().enumerate() {
            if v < best.map_or(self.f, |b| values[b]) {
                best = Some(i);
            }
        }
        if let Some(b) = best {
            let d: Vec<f64> = stencil[b].iter().zip(&self.x).map(|(a, x)| a - x).collect();
            self.moves = [self.moves[1].take(), Some(d)];
            self.x = stencil[b].clone();
            self.f = values[b];
        } else if complete {
            self.moves = [None, None];
            self.step *= 0.5;
            if self.step < min_step {
                self.converged = true;
            }
        }
    }

    pub(crate) fn summary(&self) -> PolishSummary {
        PolishSummary {
            start_x: self.start_x.clone(),
            start_f: self.start_f,
            final_x: self.x.clone(),
            final_f: self.f,
            final_step: self.step,
            polls: self.polls,
            converged: self.converged,
            merged_into: self.merged_into,
        }
    }
}
