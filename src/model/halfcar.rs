//! The 4-DOF half-car (docs/MODEL.md §1, §3, §4): equations of motion for the layouts S0, S1,
//! S2, the static equilibrium, and the linearisation used to check the integrator's stability.
//!
//! Coordinates are absolute, with gravity: `q = 0` has every strut at `x = 0` and every tyre
//! undeformed. The state is `y = [q, q', u]`: `q = [z3, theta, zu1, zu2]` and, in S2, the series
//! branch forces `u = [u1, u2]`.

use super::road::RoadSample;
use super::strut::{NearSingular, PowNegR, Strut, orifice_cp, table_from};
use super::types::{Layout, Params, StrutModel};
use nalgebra::{Matrix2x4, Matrix4, SMatrix, Vector4};

/// Length of the state vector `[q(4), q'(4), u(2)]`.
pub const NY: usize = 10;
pub type State = [f64; NY];

/// Const-generic layout tags: the right-hand side is compiled once per layout.
pub const S0: u8 = 0;
pub const S1: u8 = 1;
pub const S2: u8 = 2;

/// The strut of `corner` is too close to the gas law's singularity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    pub corner: usize,
    pub x: f64,
    pub ratio: f64,
}

/// Everything the right-hand side knows at one instant, for outputs and events.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Forces {
    /// Strut compressions and their rates.
    pub x: [f64; 2],
    pub v: [f64; 2],
    /// Total strut force (gas + orifice + stop + ISD), compressive positive.
    pub strut: [f64; 2],
    /// The ISD branch's share of it.
    pub isd: [f64; 2],
    /// Tyre contact forces (total, pushing up).
    pub tyre: [f64; 2],
    /// Generalised accelerations.
    pub qdd: [f64; 4],
}

/// The half-car's constants, derived from validated parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    pub layout: Layout,
    pub a: f64,
    pub b: f64,
    /// `diag(M0) = [m3, J, m1, m2]`.
    pub mass: [f64; 4],
    inv_mass: [f64; 4],
    /// S1: `(M0 + G^T B G)^-1`, refactored only when the inertances change.
    minv: [[f64; 4]; 4],
    pub strut: [Strut; 2],
    /// Inertances `b1, b2` and ISD damping `c1, c2`.
    pub inertance: [f64; 2],
    pub damping: [f64; 2],
    pub kt: [f64; 2],
    pub ct: [f64; 2],
    pub one_sided: bool,
    /// Gravity forces on `q`: `[m3 g, 0, m1 g, m2 g]`.
    pub weight: [f64; 4],
}

impl Vehicle {
    /// `p` must have passed `Params::check_ranges` (positive masses, and so on).
    pub fn new(p: &Params) -> Vehicle {
        let cp_orifice = Self::cp_effective(p);
        let isd_layout = p.layout != Layout::S0;
        let cp = if isd_layout && p.c_replaces_orifice {
            0.0
        } else {
            cp_orifice
        };
        let strut = Strut {
            f0: p.A1 * p.P0,
            kappa_h: p.A1 / (p.A2 * p.H0),
            r: p.r,
            pow: PowNegR::new(p.r),
            cp,
            ratio_min: p.gas_volume_min,
            table_from: table_from(p.gas_volume_min, false),
            x_jounce: p.x_jounce,
            x_rebound: p.x_rebound,
            k_stop: p.k_stop,
            c_stop: p.c_stop,
            linear: None,
        };
        let mass = [p.m3, p.J, p.m1, p.m2];
        let (a, b, w) = (p.a, p.b, p.m3 * p.g);
        let loads = [w * b / (a + b), w * a / (a + b)];
        let struts = std::array::from_fn(|i| match p.strut_model {
            StrutModel::Nonlinear => strut,
            // The tangent where the gas alone carries the static load, which is the static
            // position whenever the simulation accepts one (no stop engaged there). A load the
            // gas law cannot carry keeps the nonlinear strut, whose equilibrium then fails
            // with the message that names the cause.
            StrutModel::Linear => {
                let c0 = if isd_layout && p.c_replaces_orifice {
                    0.0
                } else {
                    p.c0
                };
                strut
                    .linearised(strut.gas_compression_for(loads[i]), c0)
                    .unwrap_or(strut)
            }
        });
        let mut v = Vehicle {
            layout: p.layout,
            a: p.a,
            b: p.b,
            mass,
            inv_mass: mass.map(|m| 1.0 / m),
            minv: [[0.0; 4]; 4],
            strut: struts,
            inertance: [0.0; 2],
            damping: [0.0; 2],
            kt: [p.kt1, p.kt2],
            ct: [p.ct1, p.ct2],
            one_sided: p.tyre_one_sided,
            weight: [p.m3 * p.g, 0.0, p.m1 * p.g, p.m2 * p.g],
        };
        v.set_isd([p.b1, p.b2], [p.c1, p.c2]);
        v
    }

    /// The orifice coefficient in use (Cp, or from the geometry), before any ISD replacement.
    pub fn cp_effective(p: &Params) -> f64 {
        if p.Cp_from_orifice {
            orifice_cp(
                p.rho,
                p.nu,
                p.A1,
                p.orifice_n as u32,
                p.orifice_D,
                p.orifice_L,
            )
        } else {
            p.Cp
        }
    }

    /// `G = [[-1, a, 1, 0], [-1, -b, 0, 1]]`: `x = G q`.
    pub fn g_matrix(&self) -> Matrix2x4<f64> {
        Matrix2x4::new(-1.0, self.a, 1.0, 0.0, -1.0, -self.b, 0.0, 1.0)
    }

    /// The generalised mass matrix: `M0`, plus `G^T B G` in S1.
    pub fn mass_matrix(&self) -> Matrix4<f64> {
        let m0 = Matrix4::from_diagonal(&Vector4::from(self.mass));
        if self.layout == Layout::S1 {
            let g = self.g_matrix();
            let bm = nalgebra::Matrix2::from_diagonal(&nalgebra::Vector2::from(self.inertance));
            m0 + g.transpose() * bm * g
        } else {
            m0
        }
    }

    /// New ISD parameters; in S1 the mass matrix is refactored here and only here.
    pub fn set_isd(&mut self, b: [f64; 2], c: [f64; 2]) {
        self.inertance = b;
        self.damping = c;
        if self.layout == Layout::S1 {
            // Symmetric positive definite (M0 > 0, B >= 0): Cholesky cannot fail.
            let chol = self.mass_matrix().cholesky().expect("M0 + G^T B G is SPD");
            let inv = chol.inverse();
            self.minv = std::array::from_fn(|i| std::array::from_fn(|j| inv[(i, j)]));
        }
    }

    /// Whether the S2 branch of a corner carries force at all (`b = 0` or `c = 0`: it does not).
    pub fn branch_active(&self, corner: usize) -> bool {
        self.layout == Layout::S2 && self.inertance[corner] > 0.0 && self.damping[corner] > 0.0
    }

    /// S2: the branch relaxation rate `c/b` (infinite for `b = 0`).
    pub fn branch_rate(&self, corner: usize) -> f64 {
        if self.branch_active(corner) {
            self.damping[corner] / self.inertance[corner]
        } else {
            0.0
        }
    }

    /// The right-hand side `dy = f(y)` for layout `L`, except the S2 branch's stiff linear part
    /// `-(c/b)*u`, which the integrator applies exactly: `dy[8 + i]` is `c_i * x''_i`.
    #[inline(always)]
    pub fn eval<const L: u8>(
        &self,
        y: &State,
        road: &RoadSample,
        dy: &mut State,
    ) -> Result<Forces, Fault> {
        let (a, b) = (self.a, self.b);
        let x = [-y[0] + a * y[1] + y[2], -y[0] - b * y[1] + y[3]];
        let v = [-y[4] + a * y[5] + y[6], -y[4] - b * y[5] + y[7]];
        let gas = self.gas_forces(x)?;
        let orifice = self.orifice_forces(v);
        let mut f_strut = [0.0; 2];
        let mut f_isd = [0.0; 2];
        let mut tyre = [0.0; 2];
        for i in 0..2 {
            let s = &self.strut[i];
            let mut f = gas[i] + orifice[i] + s.stop_force(x[i], v[i]);
            if L == S1 {
                f += self.damping[i] * v[i];
            } else if L == S2 {
                f_isd[i] = y[8 + i];
                f += y[8 + i];
            }
            f_strut[i] = f;
            let zu = y[2 + i];
            let zud = y[6 + i];
            let ft = self.kt[i] * (road.zr[i] - zu) + self.ct[i] * (road.zrd[i] - zud);
            tyre[i] = if self.one_sided { ft.max(0.0) } else { ft };
        }
        // Generalised forces -G^T F + E^T Ft - weight.
        let gf = [
            f_strut[0] + f_strut[1] - self.weight[0],
            -a * f_strut[0] + b * f_strut[1],
            -f_strut[0] + tyre[0] - self.weight[2],
            -f_strut[1] + tyre[1] - self.weight[3],
        ];
        let qdd = if L == S1 {
            let m = &self.minv;
            std::array::from_fn(|r| {
                m[r][0] * gf[0] + m[r][1] * gf[1] + m[r][2] * gf[2] + m[r][3] * gf[3]
            })
        } else {
            [
                gf[0] * self.inv_mass[0],
                gf[1] * self.inv_mass[1],
                gf[2] * self.inv_mass[2],
                gf[3] * self.inv_mass[3],
            ]
        };
        let xdd = [-qdd[0] + a * qdd[1] + qdd[2], -qdd[0] - b * qdd[1] + qdd[3]];
        if L == S1 {
            for i in 0..2 {
                f_isd[i] = self.damping[i] * v[i] + self.inertance[i] * xdd[i];
                f_strut[i] += self.inertance[i] * xdd[i];
            }
        }
        dy[..4].copy_from_slice(&y[4..8]);
        dy[4..8].copy_from_slice(&qdd);
        if L == S2 {
            dy[8] = self.damping[0] * xdd[0];
            dy[9] = self.damping[1] * xdd[1];
        } else {
            dy[8] = 0.0;
            dy[9] = 0.0;
        }
        Ok(Forces {
            x,
            v,
            strut: f_strut,
            isd: f_isd,
            tyre,
            qdd,
        })
    }

    /// Both struts' gas forces: in the common case both from the table in one branch (side
    /// by side, so the two evaluations can share instructions), else each by `gas_force`,
    /// the front strut's refusal first.
    #[inline(always)]
    fn gas_forces(&self, x: [f64; 2]) -> Result<[f64; 2], Fault> {
        let [s0, s1] = &self.strut;
        let w = [s0.volume_ratio(x[0]), s1.volume_ratio(x[1])];
        if s0.takes_table(w[0]) & s1.takes_table(w[1]) {
            return Ok([s0.f0 * s0.pow.table(w[0]), s1.f0 * s1.pow.table(w[1])]);
        }
        let mut gas = [0.0; 2];
        for i in 0..2 {
            gas[i] = self.strut[i]
                .gas_force(x[i])
                .map_err(|NearSingular { ratio }| Fault {
                    corner: i,
                    x: x[i],
                    ratio,
                })?;
        }
        Ok(gas)
    }

    /// Both struts' orifice forces, side by side in the common case (both nonlinear: the
    /// square roots of both in one instruction) for the same values as `orifice_force`.
    #[inline(always)]
    fn orifice_forces(&self, v: [f64; 2]) -> [f64; 2] {
        let [s0, s1] = &self.strut;
        if s0.linear.is_some() || s1.linear.is_some() {
            return [s0.orifice_force(v[0]), s1.orifice_force(v[1])];
        }
        let r = v.map(|v| v.abs().sqrt());
        let r = [r[0] * r[0].sqrt(), r[1] * r[1].sqrt()];
        [s0.cp * v[0] * r[0], s1.cp * v[1] * r[1]]
    }

    /// `eval` for this vehicle's layout.
    pub fn eval_any(&self, y: &State, road: &RoadSample, dy: &mut State) -> Result<Forces, Fault> {
        match self.layout {
            Layout::S0 => self.eval::<S0>(y, road, dy),
            Layout::S1 => self.eval::<S1>(y, road, dy),
            Layout::S2 => self.eval::<S2>(y, road, dy),
        }
    }

    /// How the six indices depend directly on the road heights at a fixed state, while the
    /// tyres' contact is as given: `index_j = s_j(state) + sum_w c[j][w] * zr_w`. The dynamic
    /// tyre loads carry `-kt`; in S1 the inerters couple the axles' tyre forces into the body's
    /// accelerations through the mass matrix.
    pub fn road_coupling(&self, contact: [bool; 2]) -> [[f64; 2]; 6] {
        let mut c = [[0.0; 2]; 6];
        for w in 0..2 {
            if !contact[w] {
                continue;
            }
            if self.layout == Layout::S1 {
                c[0][w] = self.minv[0][2 + w] * self.kt[w];
                c[1][w] = self.minv[1][2 + w] * self.kt[w];
            }
            c[4 + w][w] = -self.kt[w];
        }
        c
    }

    /// Whether the tyres damp (then the road's velocity matters, not only its height).
    pub fn has_tyre_damping(&self) -> bool {
        self.ct != [0.0; 2]
    }

    /// The static loads the struts carry (from the body's weight alone).
    pub fn static_strut_loads(&self) -> [f64; 2] {
        let w = self.weight[0];
        [
            w * self.b / (self.a + self.b),
            w * self.a / (self.a + self.b),
        ]
    }

    /// Static equilibrium on road heights `zr`: Newton's method on the same force laws the
    /// simulation uses (gas spring, stops, one-sided tyres, gravity), so the result is a rest
    /// point of `eval` to round-off. Starts from the undeflected struts.
    pub fn static_equilibrium(&self, zr: [f64; 2]) -> Result<[f64; 4], String> {
        let road = RoadSample { zr, zrd: [0.0; 2] };
        let loads = self.static_strut_loads();
        // Start: struts at x = 0, tyres deflected by their static load.
        let wheel_load = [loads[0] + self.weight[2], loads[1] + self.weight[3]];
        let zu = [
            zr[0] - wheel_load[0] / self.kt[0],
            zr[1] - wheel_load[1] / self.kt[1],
        ];
        let theta = (zu[1] - zu[0]) / (self.a + self.b);
        let mut q = Vector4::new(zu[0] + self.a * theta, theta, zu[0], zu[1]);
        let g = self.g_matrix();
        let residual = |q: &Vector4<f64>| -> Result<Vector4<f64>, Fault> {
            let mut y = [0.0; NY];
            y[..4].copy_from_slice(q.as_slice());
            let mut dy = [0.0; NY];
            // At rest S0's right-hand side is M0^-1 times the generalised force: the residual.
            self.eval::<S0>(&y, &road, &mut dy)?;
            Ok(Vector4::from(std::array::from_fn(|i| {
                dy[4 + i] * self.mass[i]
            })))
        };
        let fault_text = |e: Fault| {
            format!(
                "the {} strut's static load of {:.1} N compresses its gas spring to its \
                 singularity (gas volume ratio {:.4} below gas_volume_min): the gas spring cannot \
                 carry this load; raise P0 or A1, or lower the load",
                super::error::corner_name(e.corner),
                loads[e.corner],
                e.ratio
            )
        };
        let mut r = residual(&q).map_err(fault_text)?;
        for _ in 0..100 {
            // Tangent stiffness: K = G^T diag(k_strut) G + E^T diag(kt) E.
            let x = g * q;
            let mut k = Matrix4::zeros();
            for i in 0..2 {
                let s = &self.strut[i];
                let mut ks = s.gas_stiffness(x[i]);
                if s.stop_engaged(x[i]) {
                    ks += s.k_stop;
                }
                let gi = g.row(i);
                k += gi.transpose() * gi * ks;
                let contact = !self.one_sided || self.kt[i] * (zr[i] - q[2 + i]) > 0.0;
                if contact {
                    k[(2 + i, 2 + i)] += self.kt[i];
                }
            }
            let dq = k.lu().solve(&r).ok_or_else(|| {
                "the tangent stiffness is singular (a wheel off the ground?)".to_string()
            })?;
            // Halve the step while it would enter the gas law's forbidden region.
            let mut step = 1.0;
            let (q_new, r_new) = loop {
                let qn = q + dq * step;
                match residual(&qn) {
                    Ok(rn) => break (qn, rn),
                    Err(_) if step > 1e-6 => step *= 0.5,
                    Err(e) => return Err(fault_text(e)),
                }
            };
            q = q_new;
            r = r_new;
            if (dq * step).amax() < 1e-13 && r.amax() < 1e-6 * self.weight[0].max(1.0) {
                return Ok([q[0], q[1], q[2], q[3]]);
            }
        }
        Err(format!(
            "Newton's method did not converge (residual {:.3e} N)",
            r.amax()
        ))
    }

    /// Jacobian of the integrator's explicit part, linearised at the static compressions `xs`
    /// with both stops engaged (the stiffest the vehicle gets) and the tyres in contact.
    pub fn explicit_jacobian(&self, xs: [f64; 2]) -> SMatrix<f64, NY, NY> {
        let g = self.g_matrix();
        let mut k = Matrix4::zeros();
        let mut c = Matrix4::zeros();
        for i in 0..2 {
            let s = &self.strut[i];
            let gi = g.row(i);
            let ks = s.gas_stiffness(xs[i]) + s.k_stop;
            let mut cs = s.c_stop;
            if s.linear.is_some() {
                cs += s.cp;
            }
            if self.layout == Layout::S1 {
                cs += self.damping[i];
            }
            k += gi.transpose() * gi * ks;
            c += gi.transpose() * gi * cs;
            k[(2 + i, 2 + i)] += self.kt[i];
            c[(2 + i, 2 + i)] += self.ct[i];
        }
        let minv = self
            .mass_matrix()
            .try_inverse()
            .expect("mass matrix is SPD");
        let mut j = SMatrix::<f64, NY, NY>::zeros();
        for i in 0..4 {
            j[(i, 4 + i)] = 1.0;
        }
        let mk = -minv * k;
        let mc = -minv * c;
        // q'' = -M^-1 (K q + C q' + G^T u)
        let gu = -minv * g.transpose();
        for r in 0..4 {
            for col in 0..4 {
                j[(4 + r, col)] = mk[(r, col)];
                j[(4 + r, 4 + col)] = mc[(r, col)];
            }
            if self.layout == Layout::S2 {
                for i in 0..2 {
                    if self.branch_active(i) {
                        j[(4 + r, 8 + i)] = gu[(r, i)];
                    }
                }
            }
        }
        if self.layout == Layout::S2 {
            // N_u = c_i * (G q'')_i
            for i in 0..2 {
                if !self.branch_active(i) {
                    continue;
                }
                for col in 0..NY {
                    let mut acc = 0.0;
                    for r in 0..4 {
                        acc += g[(i, r)] * j[(4 + r, col)];
                    }
                    j[(8 + i, col)] = self.damping[i] * acc;
                }
            }
        }
        j
    }
}
