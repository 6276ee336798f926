//! Gear supports: deep-groove ball bearings with radial clearance and a rotating cage (paper eq 12,
//! docs/model.md §5), or isotropic linear spring–dampers.
//!
//! ```text
//! θ_k = ω_c t + 2π(k − 1)/N_b,   ω_c = ω_shaft r_i/(r_i + r_o)        (outer race fixed)
//! δ_k = x cos θ_k + y sin θ_k − δ0,   F_b = K_b Σ_k max(δ_k, 0)^{3/2} [cos θ_k, sin θ_k]
//! gap_k = max(0, δ0 − (x cos θ_k + y sin θ_k))                        (a ball's "bearing clearance")
//! ```
//!
//! plus viscous damping c_b on x and y. Symbols: x, y journal-centre displacement \[m\]; δ0 radial clearance
//! \[m\]; K_b Hertz constant per ball \[N/m^1.5\]; N_b ball count. The force returned by [`Support::force`]
//! is the force *on the gear* (−F_b − c_b v), as it enters eq 4.
//!
//! The linearised stiffness used for natural frequencies is the analytic tangent
//! ∂F_b/∂(x, y) = (3/2) K_b Σ_k max(δ_k, 0)^{1/2} n_k n_kᵀ, n_k = (cos θ_k, sin θ_k).

use super::trig;

/// A ball bearing with radial clearance.
#[derive(Debug, Clone, PartialEq)]
pub struct BallBearing {
    /// Hertz contact stiffness per ball K_b \[N/m^1.5\].
    pub hertz_stiffness: f64,
    /// Radial clearance δ0 \[m\].
    pub clearance: f64,
    /// Ball count N_b.
    pub balls: usize,
    /// Signed cage angular speed ω_c \[rad/s\] (negative for the clockwise gear).
    pub cage_speed: f64,
    /// (cos, sin) of each ball's offset 2π k/N_b from ball 1 (shared: models are cloned per point).
    offsets: std::sync::Arc<[(f64, f64)]>,
}

impl BallBearing {
    /// `shaft_speed` is the signed shaft angular speed \[rad/s\] in the x–y frame.
    pub fn new(
        hertz_stiffness: f64,
        clearance: f64,
        balls: usize,
        inner_radius: f64,
        outer_radius: f64,
        shaft_speed: f64,
    ) -> Self {
        let pitch = std::f64::consts::TAU / balls as f64;
        Self {
            hertz_stiffness,
            clearance,
            balls,
            cage_speed: shaft_speed * inner_radius / (inner_radius + outer_radius),
            offsets: (0..balls)
                .map(|k| {
                    let (s, c) = (pitch * k as f64).sin_cos();
                    (c, s)
                })
                .collect(),
        }
    }

    /// Angle of ball 1 at time t \[rad\].
    #[inline]
    pub fn cage_angle(&self, t: f64) -> f64 {
        self.cage_speed * t
    }

    /// Calls `f(k, cos θ_k, sin θ_k)` for every ball, by rotating (cos, sin) of ball 1 through the pitch.
    #[inline]
    fn for_each_ball(&self, t: f64, f: impl FnMut(usize, f64, f64)) {
        let (s, c) = trig::sin_cos(self.cage_angle(t));
        self.for_each_ball_from(c, s, f);
    }

    /// As [`Self::for_each_ball`], from ball 1's (cos θ_1, sin θ_1): θ_k = θ_1 + 2π(k − 1)/N_b by the
    /// angle-sum formulas with the tabulated offsets (independent per ball, no rounding build-up).
    #[inline]
    fn for_each_ball_from(&self, c1: f64, s1: f64, mut f: impl FnMut(usize, f64, f64)) {
        for (k, &(ck, sk)) in self.offsets.iter().enumerate() {
            f(k, c1 * ck - s1 * sk, s1 * ck + c1 * sk);
        }
    }

    /// Hertz force F_b = K_b Σ max(δ_k, 0)^{3/2} n_k \[N\] (the bearing's elastic reaction magnitude).
    #[inline]
    pub fn hertz_force(&self, t: f64, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = trig::sin_cos(self.cage_angle(t));
        self.hertz_force_from(c, s, x, y)
    }

    /// As [`Self::hertz_force`], from ball 1's (cos θ_1, sin θ_1) (the right-hand side computes the
    /// cage angle once for both bearings).
    ///
    /// Evaluated in the cage frame: with (a, b) the displacement rotated by −θ_1 and (c_k, s_k) the
    /// ball offsets, δ_k = a c_k + b s_k − δ0, and the sum Σ f_k (c_k, s_k) is rotated back once.
    #[inline]
    pub fn hertz_force_from(&self, c1: f64, s1: f64, x: f64, y: f64) -> (f64, f64) {
        let a = x * c1 + y * s1;
        let b = y * c1 - x * s1;
        let (mut fa, mut fb) = (0.0, 0.0);
        for &(ck, sk) in self.offsets.iter() {
            let d = a * ck + b * sk - self.clearance;
            if d > 0.0 {
                let f = d * d.sqrt();
                fa += f * ck;
                fb += f * sk;
            }
        }
        let k = self.hertz_stiffness;
        (k * (c1 * fa - s1 * fb), k * (s1 * fa + c1 * fb))
    }

    /// Whether [`hertz_force_pair`] can evaluate `self` and `other` in one loop (the same balls).
    pub fn pairs_with(&self, other: &BallBearing) -> bool {
        self.offsets == other.offsets
    }

    /// Tangent stiffness ∂F_b/∂(x, y) \[N/m\] as [[kxx, kxy], [kyx, kyy]].
    pub fn tangent_stiffness(&self, t: f64, x: f64, y: f64) -> [[f64; 2]; 2] {
        let mut k = [[0.0; 2]; 2];
        self.for_each_ball(t, |_, c, s| {
            let d = x * c + y * s - self.clearance;
            if d > 0.0 {
                let kk = 1.5 * self.hertz_stiffness * d.sqrt();
                k[0][0] += kk * c * c;
                k[0][1] += kk * c * s;
                k[1][1] += kk * s * s;
            }
        });
        k[1][0] = k[0][1];
        k
    }

    /// Gap of ball `k` (0-based) to the outer race, max(0, δ0 − (x cos θ_k + y sin θ_k)) \[m\].
    pub fn ball_gap(&self, t: f64, ball: usize, x: f64, y: f64) -> f64 {
        let theta = self.cage_angle(t) + std::f64::consts::TAU * ball as f64 / self.balls as f64;
        (self.clearance - (x * theta.cos() + y * theta.sin())).max(0.0)
    }

    /// Gap of ball 1 from its (cos θ_1, sin θ_1) \[m\].
    #[inline]
    pub fn ball1_gap_from(&self, c1: f64, s1: f64, x: f64, y: f64) -> f64 {
        (self.clearance - (x * c1 + y * s1)).max(0.0)
    }

    /// Mean gap over all balls, (1/N_b) Σ_k max(0, δ0 − (x cos θ_k + y sin θ_k)) \[m\]: ball 1's gap
    /// averaged over a cage revolution, independent of where the balls happen to be.
    pub fn mean_ball_gap(&self, t: f64, x: f64, y: f64) -> f64 {
        let (s, c) = trig::sin_cos(self.cage_angle(t));
        self.mean_ball_gap_from(c, s, x, y)
    }

    /// As [`Self::mean_ball_gap`], from ball 1's (cos θ_1, sin θ_1).
    pub fn mean_ball_gap_from(&self, c1: f64, s1: f64, x: f64, y: f64) -> f64 {
        // In the cage frame, as in `hertz_force_from`.
        let a = x * c1 + y * s1;
        let b = y * c1 - x * s1;
        let sum: f64 = self
            .offsets
            .iter()
            .map(|&(ck, sk)| (self.clearance - (a * ck + b * sk)).max(0.0))
            .sum();
        sum / self.balls as f64
    }

    /// Number of loaded balls (δ_k > 0).
    pub fn loaded_balls(&self, t: f64, x: f64, y: f64) -> usize {
        let mut n = 0;
        self.for_each_ball(t, |_, c, s| {
            if x * c + y * s > self.clearance {
                n += 1;
            }
        });
        n
    }
}

/// [`BallBearing::hertz_force_from`] of two bearings with the same balls
/// ([`BallBearing::pairs_with`]) in one loop whose two lanes are the two bearings, for ball 1's
/// (cos, sin) `cages` and journal displacements `xy` of each: the ball offsets are loaded once and
/// the two square roots of a ball share one instruction.
///
/// Each lane performs the operations of [`BallBearing::hertz_force_from`] in the same order, with the
/// test `δ_k > 0` replaced by max(δ_k, 0) (an unloaded ball adds an exact zero), so the forces are
/// bit-identical to two separate calls.
#[inline(always)]
pub fn hertz_force_pair(
    bearings: [&BallBearing; 2],
    cages: [(f64, f64); 2],
    xy: [(f64, f64); 2],
) -> [(f64, f64); 2] {
    debug_assert!(bearings[0].pairs_with(bearings[1]));
    let lanes = [0, 1];
    let (c1, s1) = (lanes.map(|l| cages[l].0), lanes.map(|l| cages[l].1));
    let (x, y) = (lanes.map(|l| xy[l].0), lanes.map(|l| xy[l].1));
    let a = lanes.map(|l| x[l] * c1[l] + y[l] * s1[l]);
    let b = lanes.map(|l| y[l] * c1[l] - x[l] * s1[l]);
    let clearance = bearings.map(|br| br.clearance);
    let (mut fa, mut fb) = ([0.0; 2], [0.0; 2]);
    for &(ck, sk) in bearings[0].offsets.iter() {
        for l in lanes {
            let d = (a[l] * ck + b[l] * sk - clearance[l]).max(0.0);
            let f = d * d.sqrt();
            fa[l] += f * ck;
            fb[l] += f * sk;
        }
    }
    lanes.map(|l| {
        let k = bearings[l].hertz_stiffness;
        (
            k * (c1[l] * fa[l] - s1[l] * fb[l]),
            k * (s1[l] * fa[l] + c1[l] * fb[l]),
        )
    })
}

/// The support of one gear.
#[derive(Debug, Clone, PartialEq)]
pub enum Support {
    /// Ball bearing with viscous damping c \[N s/m\].
    Ball {
        /// The ball bearing (balls, raceways, clearance, Hertz stiffness).
        bearing: BallBearing,
        /// Viscous damping c on x and y, in N s/m.
        damping: f64,
    },
    /// Linear isotropic spring k \[N/m\] and damper c \[N s/m\].
    Linear {
        /// Spring stiffness k per axis, in N/m.
        stiffness: f64,
        /// Damping c per axis, in N s/m.
        damping: f64,
    },
}

impl Support {
    /// Force on the gear \[N\]: −F_b(x, y) − c (ẋ, ẏ).
    #[inline]
    pub fn force(&self, t: f64, x: f64, y: f64, vx: f64, vy: f64) -> (f64, f64) {
        self.force_with_cage(self.cage(t), x, y, vx, vy)
    }

    /// Signed cage speed \[rad/s\] of a ball bearing; `None` for a linear support.
    pub fn cage_speed(&self) -> Option<f64> {
        match self {
            Support::Ball { bearing, .. } => Some(bearing.cage_speed),
            Support::Linear { .. } => None,
        }
    }

    /// As [`Self::force`], with ball 1's (cos, sin) given (ignored by a linear support).
    #[inline]
    pub fn force_with_cage(
        &self,
        cage: (f64, f64),
        x: f64,
        y: f64,
        vx: f64,
        vy: f64,
    ) -> (f64, f64) {
        self.reaction(self.elastic_force_with_cage(cage, x, y), vx, vy)
    }

    /// Force on the gear \[N\] from the elastic reaction F_b and the journal velocity: −F_b − c (ẋ, ẏ).
    #[inline(always)]
    pub fn reaction(&self, (fx, fy): (f64, f64), vx: f64, vy: f64) -> (f64, f64) {
        let damping = match self {
            Support::Ball { damping, .. } | Support::Linear { damping, .. } => damping,
        };
        (-fx - damping * vx, -fy - damping * vy)
    }

    /// The ball bearings of two supports when [`hertz_force_pair`] can evaluate them together.
    pub fn ball_pair<'a>(a: &'a Support, b: &'a Support) -> Option<[&'a BallBearing; 2]> {
        match (a, b) {
            (Support::Ball { bearing: p, .. }, Support::Ball { bearing: g, .. })
                if p.pairs_with(g) =>
            {
                Some([p, g])
            }
            _ => None,
        }
    }

    /// (cos θ_1, sin θ_1) of ball 1 at time t; (1, 0) for a linear support (no balls).
    #[inline]
    pub fn cage(&self, t: f64) -> (f64, f64) {
        self.cage_speed().map_or((1.0, 0.0), |w| {
            let (s, c) = trig::sin_cos(w * t);
            (c, s)
        })
    }

    /// Elastic reaction F_b \[N\] (no damping), for the bearing-force metric.
    #[inline]
    pub fn elastic_force(&self, t: f64, x: f64, y: f64) -> (f64, f64) {
        self.elastic_force_with_cage(self.cage(t), x, y)
    }

    /// As [`Self::elastic_force`], with ball 1's (cos, sin) given.
    #[inline]
    pub fn elastic_force_with_cage(&self, cage: (f64, f64), x: f64, y: f64) -> (f64, f64) {
        match self {
            Support::Ball { bearing, .. } => bearing.hertz_force_from(cage.0, cage.1, x, y),
            Support::Linear { stiffness, .. } => (stiffness * x, stiffness * y),
        }
    }

    /// Tangent stiffness of the elastic reaction \[N/m\].
    pub fn tangent_stiffness(&self, t: f64, x: f64, y: f64) -> [[f64; 2]; 2] {
        match self {
            Support::Ball { bearing, .. } => bearing.tangent_stiffness(t, x, y),
            Support::Linear { stiffness, .. } => [[*stiffness, 0.0], [0.0, *stiffness]],
        }
    }

    /// Mean gap over all balls \[m\], with ball 1's (cos, sin) given; for a linear support, NaN.
    pub fn mean_ball_gap_with_cage(&self, cage: (f64, f64), x: f64, y: f64) -> f64 {
        match self {
            Support::Ball { bearing, .. } => bearing.mean_ball_gap_from(cage.0, cage.1, x, y),
            Support::Linear { .. } => f64::NAN,
        }
    }

    /// Mean gap over all balls at time t \[m\]; for a linear support, NaN.
    pub fn mean_ball_gap(&self, t: f64, x: f64, y: f64) -> f64 {
        self.mean_ball_gap_with_cage(self.cage(t), x, y)
    }

    /// Gap of ball 1 to the outer race \[m\], with its (cos, sin) given; for a linear support, NaN.
    pub fn ball1_gap_with_cage(&self, cage: (f64, f64), x: f64, y: f64) -> f64 {
        match self {
            Support::Ball { bearing, .. } => bearing.ball1_gap_from(cage.0, cage.1, x, y),
            Support::Linear { .. } => f64::NAN,
        }
    }

    /// Gap of ball 1 to the outer race at time t \[m\]; for a linear support, NaN (no balls).
    pub fn ball1_gap(&self, t: f64, x: f64, y: f64) -> f64 {
        self.ball1_gap_with_cage(self.cage(t), x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bearing() -> BallBearing {
        BallBearing::new(5e9, 30e-6, 10, 0.010, 0.0235, 104.72)
    }

    #[test]
    fn no_force_inside_the_clearance() {
        let b = bearing();
        assert_eq!(b.hertz_force(0.01, 20e-6, -10e-6), (0.0, 0.0));
        assert_eq!(b.loaded_balls(0.01, 20e-6, -10e-6), 0);
    }

    #[test]
    fn tangent_matches_finite_difference() {
        let b = bearing();
        let (x, y, t) = (30e-6, -55e-6, 0.0123);
        let k = b.tangent_stiffness(t, x, y);
        let h = 1e-10;
        let fxp = b.hertz_force(t, x + h, y);
        let fxm = b.hertz_force(t, x - h, y);
        let kxx = (fxp.0 - fxm.0) / (2.0 * h);
        let kyx = (fxp.1 - fxm.1) / (2.0 * h);
        assert!((kxx - k[0][0]).abs() < 1e-5 * k[0][0].abs());
        assert!((kyx - k[1][0]).abs() < 1e-5 * k[0][0].abs());
    }

    #[test]
    fn the_two_lane_loop_equals_two_single_bearings_bit_for_bit() {
        let p = bearing();
        let g = BallBearing::new(4e9, 20e-6, 10, 0.010, 0.0235, -104.72);
        assert!(p.pairs_with(&g));
        for i in 0..200 {
            let t = i as f64 * 1.3e-3;
            let (sp, cp) = trig::sin_cos(p.cage_angle(t));
            let (sg, cg) = trig::sin_cos(g.cage_angle(t));
            // Journals inside and beyond the clearance, all directions.
            let r = 10e-6 + 0.4e-6 * i as f64;
            let (xp, yp) = (r * (0.7 * t * 1e3).cos(), -r * (0.3 * t * 1e3).sin());
            let (xg, yg) = (-0.5 * yp, 1.2 * xp);
            let pair = hertz_force_pair([&p, &g], [(cp, sp), (cg, sg)], [(xp, yp), (xg, yg)]);
            assert_eq!(pair[0], p.hertz_force_from(cp, sp, xp, yp), "t {t}");
            assert_eq!(pair[1], g.hertz_force_from(cg, sg, xg, yg), "t {t}");
        }
        assert!(!p.pairs_with(&BallBearing::new(5e9, 30e-6, 9, 0.010, 0.0235, 104.72)));
    }

    #[test]
    fn ball_rotation_matches_direct_angles() {
        let b = bearing();
        let t = 0.037;
        let mut fx = 0.0;
        let (x, y) = (10e-6, -60e-6);
        for k in 0..10 {
            let th = b.cage_angle(t) + std::f64::consts::TAU * k as f64 / 10.0;
            let d = x * th.cos() + y * th.sin() - 30e-6;
            if d > 0.0 {
                fx += 5e9 * d.powf(1.5) * th.cos();
            }
        }
        assert!((fx - b.hertz_force(t, x, y).0).abs() < 1e-9 * fx.abs().max(1.0));
    }
}
