//! One Markov chain of the annealer: its point and random stream.

use super::config::{AnnealConfig, Neighbourhood};
use super::random::ChainRng;
use super::result::ChainSummary;
use super::space::SearchBox;

pub(crate) struct Chain {
    pub(crate) index: usize,
    rng: ChainRng,
    start: Vec<f64>,
    start_f: f64,
    pub(crate) x: Vec<f64>,
    pub(crate) f: f64,
    best_x: Vec<f64>,
    best_f: f64,
    proposals: usize,
    accepted: usize,
    /// Whether the start point has been evaluated.
    pub(crate) started: bool,
    /// Stopped by pruning.
    pub(crate) pruned: bool,
}

impl Chain {
    pub(crate) fn new(index: usize, start: Vec<f64>, config: &AnnealConfig) -> Chain {
        Chain {
            index,
            rng: ChainRng::new(config.seed, index as u64),
            start_f: f64::INFINITY,
            x: start.clone(),
            best_x: start.clone(),
            start,
            f: f64::INFINITY,
            best_f: f64::INFINITY,
            proposals: 0,
            accepted: 0,
            started: false,
            pruned: false,
        }
    }

    pub(crate) fn start_point(&self) -> &[f64] {
        &self.start
    }

    /// Record the value of the start point.
    pub(crate) fn set_start_value(&mut self, f: f64) {
        self.start_f = f;
        self.f = f;
        self.best_f = f;
        self.started = true;
    }

    /// A neighbour of the current point: one coordinate (chosen uniformly)
    /// or every coordinate moves by a normal step of `step_size * range`,
    /// reflected back into the box. Draws the same numbers either way (one
    /// uniform, then one normal per coordinate), so the neighbourhood does
    /// not shift the random stream.
    pub(crate) fn propose(
        &mut self,
        space: &SearchBox,
        step_size: f64,
        neighbourhood: Neighbourhood,
    ) -> Vec<f64> {
        let n = space.dimension();
        let pick = ((self.rng.uniform() * n as f64) as usize).min(n - 1);
        (0..n)
            .map(|i| {
                let z = self.rng.normal();
                if neighbourhood == Neighbourhood::All || i == pick {
                    space.reflect(i, self.x[i] + step_size * space.span(i) * z)
                } else {
                    self.x[i]
                }
            })
            .collect()
    }

    /// Metropolis decision on a proposal with value `f` at temperature
    /// `t`: accept a point that is not worse (two failures count as "not
    /// worse", so a chain can walk out of a failing region), else accept
    /// with probability `exp(-(f - f_current) / t)`. Draws one uniform
    /// either way.
    pub(crate) fn decide(&mut self, candidate: Vec<f64>, f: f64, t: f64) -> bool {
        let u = self.rng.uniform();
        // `inf <= inf` holds, so a failure may replace a failure.
        let accept = f <= self.f || u < (-(f - self.f) / t).exp();
        self.proposals += 1;
        if accept {
            self.x = candidate;
            self.f = f;
            self.accepted += 1;
            if f < self.best_f {
                self.best_f = f;
                self.best_x = self.x.clone();
            }
        }
        accept
    }

    /// Move to `x` (value `f`), where a local search from the chain's
    /// point ended; draws no random number.
    pub(crate) fn relocate(&mut self, x: Vec<f64>, f: f64) {
        if f < self.best_f {
            self.best_f = f;
            self.best_x = x.clone();
        }
        self.x = x;
        self.f = f;
    }

    /// The lowest value the chain has held.
    pub(crate) fn best_f(&self) -> f64 {
        self.best_f
    }

    /// Go on from the best point the chain has held.
    pub(crate) fn return_to_best(&mut self) {
        self.x = self.best_x.clone();
        self.f = self.best_f;
    }

    pub(crate) fn summary(&self) -> ChainSummary {
        ChainSummary {
            start: self.start.clone(),
            start_f: self.start_f,
            final_x: self.x.clone(),
            final_f: self.f,
            best_x: self.best_x.clone(),
            best_f: self.best_f,
            proposals: self.proposals,
            accepted: self.accepted,
        }
    }
}
