//! The hydro-pneumatic strut (docs/MODEL.md §2): polytropic gas spring, turbulent-orifice
//! damping and the jounce/rebound stops. Forces are compressive-positive, `x` is compression.

/// Cells of the power table over the gas volume ratios a strut sees between its stops.
const CELLS: usize = 256;
// `PowNegR::eval` indexes the tables with a `u8`.
const _: () = assert!(CELLS == 256);
const W_LO: f64 = 0.75;
const W_HI: f64 = 1.25;

/// `w^(-r)`, the gas law's power, fast and exact to round-off: on `[0.75, 1.25)` (every ratio
/// between the default stops) as `c^(-r) * (1 + d)^(-r)` with `c` the nearest of 256 cell
/// centres (tabulated with `powf`) and `d = w/c - 1`, `|d| <= 1.3e-3`, whose degree-5 Taylor
/// polynomial is exact to ~1e-17; elsewhere as `exp(-r ln w)`. Two libm calls per evaluation
/// are most of the right-hand side's cost otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowNegR {
    r: f64,
    centre_pow: [f64; CELLS],
    inv_centre: [f64; CELLS],
    /// Binomial coefficients `C(-r, k)`, k = 0..=5.
    taylor: [f64; 6],
}

impl PowNegR {
    pub fn new(r: f64) -> Self {
        let width = (W_HI - W_LO) / CELLS as f64;
        let centre = |i: usize| W_LO + (i as f64 + 0.5) * width;
        let mut taylor = [1.0; 6];
        for k in 1..6 {
            taylor[k] = taylor[k - 1] * (-r - (k - 1) as f64) / k as f64;
        }
        PowNegR {
            r,
            centre_pow: std::array::from_fn(|i| centre(i).powf(-r)),
            inv_centre: std::array::from_fn(|i| 1.0 / centre(i)),
            taylor,
        }
    }

    #[inline(always)]
    pub fn eval(&self, w: f64) -> f64 {
        if (W_LO..W_HI).contains(&w) {
            self.table(w)
        } else {
            (-self.r * w.ln()).exp()
        }
    }

    /// The table's branch of `eval`, for `w` in `[W_LO, W_HI)` only.
    #[inline(always)]
    pub(crate) fn table(&self, w: f64) -> f64 {
        // Exact and in [0, 256): `as u8` is the same truncation as `as usize`, without its
        // saturation code or a bounds check on the tables.
        let i = ((w - W_LO) * (CELLS as f64 / (W_HI - W_LO))) as u8 as usize;
        let d = w * self.inv_centre[i] - 1.0;
        let c = &self.taylor;
        let d2 = d * d;
        let q = (c[0] + c[1] * d) + d2 * ((c[2] + c[3] * d) + d2 * (c[4] + c[5] * d));
        self.centre_pow[i] * q
    }
}

/// The smallest volume ratio `Strut::gas_force` takes the table for, without the other checks:
/// at or above it the strut is nonlinear, the ratio allowed and not NaN.
pub fn table_from(ratio_min: f64, linear: bool) -> f64 {
    if linear {
        f64::INFINITY
    } else {
        W_LO.max(ratio_min)
    }
}

/// The gas law's tangent at the static compression: `strut_model = linear` (docs/MODEL.md §2.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangent {
    /// Static compression and the gas force and stiffness there.
    pub x: f64,
    pub force: f64,
    pub k: f64,
}

/// Constants of one strut, derived once from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strut {
    /// `A1*P0`: the gas force at `x = 0`.
    pub f0: f64,
    /// `kappa/H0 = A1/(A2*H0)`: the gas volume ratio falls by this per metre of compression.
    pub kappa_h: f64,
    /// Polytropic exponent.
    pub r: f64,
    pub pow: PowNegR,
    /// Orifice coefficient in use (0 when the ISD damper replaces the orifice): `Cp`, or with a
    /// linear strut the damping `c0`.
    pub cp: f64,
    /// `Some`: the linear strut, its gas spring this tangent and its orifice `cp*v`.
    pub linear: Option<Tangent>,
    /// Smallest gas volume ratio the gas law may be evaluated at.
    pub ratio_min: f64,
    /// `table_from(ratio_min, linear.is_some())`: the fast path's one test (keep it in step).
    pub table_from: f64,
    pub x_jounce: f64,
    pub x_rebound: f64,
    pub k_stop: f64,
    pub c_stop: f64,
}

/// The gas law was asked for a volume ratio below the safety margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearSingular {
    pub ratio: f64,
}

impl Strut {
    /// Gas volume ratio `1 - kappa*x/H0` (1 at the charge state, 0 at the singularity).
    #[inline(always)]
    pub fn volume_ratio(&self, x: f64) -> f64 {
        1.0 - self.kappa_h * x
    }

    /// Whether `gas_force` at volume ratio `w` is `f0 * pow.table(w)`: one range test
    /// instead of the linear, NaN and ratio tests, true in nearly every call.
    #[inline(always)]
    pub fn takes_table(&self, w: f64) -> bool {
        w >= self.table_from && w < W_HI
    }

    /// `F_gas(x) = A1*P0*(1 - kappa*x/H0)^(-r)`, the full power law. (Not forced inline: the
    /// step takes `takes_table`'s branch, and this is its rare other path.)
    pub fn gas_force(&self, x: f64) -> Result<f64, NearSingular> {
        let w = self.volume_ratio(x);
        if self.takes_table(w) {
            return Ok(self.f0 * self.pow.table(w));
        }
        if let Some(t) = &self.linear {
            return Ok(t.force + t.k * (x - t.x));
        }
        if w.is_nan() || w < self.ratio_min {
            return Err(NearSingular { ratio: w });
        }
        Ok(self.f0 * self.pow.eval(w))
    }

    /// The linear strut of this one: the gas law's tangent at compression `x` (the nonlinear
    /// law, evaluated there once), orifice coefficient `c0`.
    pub fn linearised(&self, x: f64, c0: f64) -> Result<Strut, NearSingular> {
        let force = self.gas_force(x)?;
        let k = self.gas_stiffness(x);
        Ok(Strut {
            cp: c0,
            linear: Some(Tangent { x, force, k }),
            table_from: table_from(self.ratio_min, true),
            ..*self
        })
    }

    /// `dF_gas/dx = A1*P0*kappa*r/H0 * w^(-r-1)`.
    pub fn gas_stiffness(&self, x: f64) -> f64 {
        if let Some(t) = &self.linear {
            return t.k;
        }
        let w = self.volume_ratio(x);
        self.f0 * self.kappa_h * self.r * w.powf(-self.r - 1.0)
    }

    /// The compression at which the gas spring alone carries `load`: the inverse of `gas_force`.
    pub fn gas_compression_for(&self, load: f64) -> f64 {
        (1.0 - (self.f0 / load).powf(1.0 / self.r)) / self.kappa_h
    }

    /// `Cp*v*|v|^0.75`, with `|v|^0.75 = sqrt(|v|)*sqrt(sqrt(|v|))` (exact, and cheap).
    #[inline(always)]
    pub fn orifice_force(&self, v: f64) -> f64 {
        if self.linear.is_some() {
            return self.cp * v;
        }
        let s = v.abs().sqrt();
        self.cp * v * (s * s.sqrt())
    }

    /// Stop force: a spring-damper beyond each limit that can push the strut back but never pull.
    #[inline(always)]
    pub fn stop_force(&self, x: f64, v: f64) -> f64 {
        if x > self.x_jounce {
            (self.k_stop * (x - self.x_jounce) + self.c_stop * v).max(0.0)
        } else if x < self.x_rebound {
            -(self.k_stop * (self.x_rebound - x) - self.c_stop * v).max(0.0)
        } else {
            0.0
        }
    }

    /// Whether a stop is engaged at this compression.
    #[inline(always)]
    pub fn stop_engaged(&self, x: f64) -> bool {
        x > self.x_jounce || x < self.x_rebound
    }
}

/// `Cp` of `n` identical parallel orifices by the paper's Eqs. 8-13 (turbulent flow, Blasius
/// friction factor), as docs/MODEL.md §2.2 states them:
/// `Cp = 0.1582*rho*nu^0.25*A1^2.75 * [n*(D^1.25*A^1.75/L)^(1/1.75)]^(-1.75)`, `A = pi*D^2/4`.
pub fn orifice_cp(rho: f64, nu: f64, a1: f64, n: u32, d: f64, l: f64) -> f64 {
    let area = std::f64::consts::PI * d * d / 4.0;
    let per_orifice = (d.powf(1.25) * area.powf(1.75) / l).powf(1.0 / 1.75);
    0.1582 * rho * nu.powf(0.25) * a1.powf(2.75) * (n as f64 * per_orifice).powf(-1.75)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table1() -> Strut {
        Strut {
            f0: 5.8e-3 * 9.04e6,
            kappa_h: (5.8e-3 / 13.2e-3) / 0.237,
            r: 1.2,
            pow: PowNegR::new(1.2),
            cp: 5000.0,
            ratio_min: 0.1,
            table_from: table_from(0.1, false),
            x_jounce: 0.12,
            x_rebound: -0.10,
            k_stop: 5e6,
            c_stop: 2e4,
            linear: None,
        }
    }

    #[test]
    fn the_linear_strut_is_the_tangent_and_a_linear_damper() {
        let s = table1();
        let xs = 0.03;
        let l = s.linearised(xs, 2500.0).unwrap();
        assert_eq!(l.gas_force(xs).unwrap(), s.gas_force(xs).unwrap());
        assert_eq!(l.gas_stiffness(0.1), s.gas_stiffness(xs));
        let dx = 0.02;
        let want = s.gas_force(xs).unwrap() + s.gas_stiffness(xs) * dx;
        assert!((l.gas_force(xs + dx).unwrap() - want).abs() < 1e-9 * want);
        // Far from static the tangent and the power law part: stiffening is what it drops.
        assert!(l.gas_force(0.1).unwrap() < s.gas_force(0.1).unwrap());
        assert_eq!(l.orifice_force(0.4), 2500.0 * 0.4);
        assert_eq!(l.orifice_force(-0.4), -2500.0 * 0.4);
        // No singularity on a line: the linear strut evaluates where the gas law refuses.
        assert!(l.gas_force(0.95 / s.kappa_h).is_ok());
        // The stops are the same.
        assert_eq!(l.stop_force(0.13, 0.1), s.stop_force(0.13, 0.1));
    }

    #[test]
    fn derived_constants_match_the_specification() {
        let s = table1();
        assert!((s.f0 - 52_432.0).abs() < 1.0);
        // k(0) = 116 650 N/m and the singularity at x* = H0/kappa = 0.5394 m.
        assert!(
            (s.gas_stiffness(0.0) - 116_650.0).abs() < 10.0,
            "{}",
            s.gas_stiffness(0.0)
        );
        assert!((1.0 / s.kappa_h - 0.5394).abs() < 1e-4);
    }

    #[test]
    fn gas_force_is_the_power_law() {
        let s = table1();
        for x in [-0.2, -0.05, 0.0, 0.03, 0.1, 0.3] {
            let exact = s.f0 * (1.0 - s.kappa_h * x).powf(-s.r);
            let got = s.gas_force(x).unwrap();
            assert!((got / exact - 1.0).abs() < 1e-14, "x = {x}");
        }
    }

    #[test]
    fn fast_power_is_powf_to_round_off() {
        for r in [1.0, 1.2, 1.4, 1.67] {
            let p = PowNegR::new(r);
            let mut worst: f64 = 0.0;
            for k in 0..=100_000 {
                let w = 0.2 + 1.6 * k as f64 / 100_000.0;
                worst = worst.max((p.eval(w) / w.powf(-r) - 1.0).abs());
            }
            assert!(worst < 1e-15, "r = {r}: {worst}");
        }
    }

    #[test]
    fn stiffness_is_the_derivative_of_force() {
        let s = table1();
        for x in [-0.08, 0.0, 0.05, 0.11] {
            let h = 1e-6;
            let fd = (s.gas_force(x + h).unwrap() - s.gas_force(x - h).unwrap()) / (2.0 * h);
            assert!((fd / s.gas_stiffness(x) - 1.0).abs() < 1e-7, "x = {x}");
        }
    }

    #[test]
    fn compression_for_load_inverts_gas_force() {
        let s = table1();
        for load in [20_000.0, 52_432.0, 80_000.0] {
            let x = s.gas_compression_for(load);
            assert!((s.gas_force(x).unwrap() / load - 1.0).abs() < 1e-13);
        }
    }

    #[test]
    fn near_singularity_is_refused_not_evaluated() {
        let s = table1();
        let x_star = 1.0 / s.kappa_h;
        assert!(s.gas_force(0.95 * x_star).is_err());
        assert!(s.gas_force(x_star).is_err());
        assert!(s.gas_force(2.0 * x_star).is_err());
        assert!(s.gas_force(f64::NAN).is_err());
        assert!(s.gas_force(0.85 * x_star).is_ok());
    }

    #[test]
    fn the_fast_path_keeps_the_refusals_and_the_linear_strut() {
        // A margin above the table's lowest ratio is still refused there.
        let s = Strut {
            ratio_min: 0.9,
            table_from: table_from(0.9, false),
            ..table1()
        };
        let x_at = |w: f64| (1.0 - w) / s.kappa_h;
        assert!(s.gas_force(x_at(0.85)).is_err());
        assert_eq!(s.gas_force(x_at(0.95)), table1().gas_force(x_at(0.95)));
        // A linear strut is its tangent inside the table's range too.
        let l = table1().linearised(0.0, 2500.0).unwrap();
        let x = x_at(1.1);
        assert_eq!(
            l.gas_force(x).unwrap(),
            l.gas_force(0.0).unwrap() + s.gas_stiffness(0.0) * x
        );
    }

    #[test]
    fn orifice_force_is_odd_with_power_1_75() {
        let s = table1();
        for v in [0.0, 1e-6, 0.01, 0.3, 2.0] {
            let exact = s.cp * v * v.abs().powf(0.75);
            assert!((s.orifice_force(v) - exact).abs() <= 1e-12 * exact.abs().max(1e-300));
            assert_eq!(s.orifice_force(-v), -s.orifice_force(v));
        }
    }

    #[test]
    fn stops_push_back_and_never_pull() {
        let s = table1();
        assert_eq!(s.stop_force(0.0, 1.0), 0.0);
        assert!(s.stop_force(0.13, 0.0) > 0.0);
        assert!(s.stop_force(-0.11, 0.0) < 0.0);
        // Leaving a stop fast: the damper would pull, the stop does not.
        assert_eq!(s.stop_force(0.121, -10.0), 0.0);
        assert_eq!(s.stop_force(-0.101, 10.0), 0.0);
    }

    #[test]
    fn orifice_geometry_reproduces_the_specified_examples() {
        // docs/MODEL.md §2.2: 4 orifices of L = 10 mm give Cp ~ 5.7e4 (D 2.0 mm), 3.6e4
        // (2.2 mm), 8.3e3 (3.0 mm).
        for (d, expect) in [(2.0e-3, 5.7e4), (2.2e-3, 3.6e4), (3.0e-3, 8.3e3)] {
            let cp = orifice_cp(850.0, 2e-5, 5.8e-3, 4, d, 0.01);
            assert!((cp / expect - 1.0).abs() < 0.03, "D = {d}: {cp}");
        }
    }
}
