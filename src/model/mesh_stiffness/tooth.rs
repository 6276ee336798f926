//! Per-tooth and per-pair compliances of the potential energy method (Yang–Lin / Tian integrals,
//! root-below-base-circle segment, Sainsot fillet foundation, Hertz contact).
//!
//! All compliances are first computed in the dimensionless form `c̃ = E B / k` and divided by
//! `E B` at the end. The equations are written out in the parent module's documentation.

use super::{
    FilletAngleRule, PemSettings, PemWarning, RootSegmentForm, ToothStiffnessInputs, Wheel,
};
use crate::model::geometry::{involute, GearPair};
use crate::model::trig;

/// Sainsot, Velex & Duverger (2004) coefficients A…F of X*(h_f, θ_f) for X* = L*, M*, P*, Q*.
const SAINSOT: [[f64; 6]; 4] = [
    [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
    [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
    [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
    [
        -6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904,
    ],
];

/// Validity range of the Sainsot polynomial in h_f = r_f / r_bore.
pub(super) const SAINSOT_HF_RANGE: (f64, f64) = (1.4, 7.0);

/// Fixed n-point Gauss–Legendre rule on [−1, 1] (nodes by Newton iteration on P_n).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// Builds the rule; `n ≥ 1` is checked by `PemSettings::validate`.
    pub(super) fn new(n: usize) -> Self {
        if n <= 1 {
            return Self {
                nodes: vec![0.0],
                weights: vec![2.0],
            };
        }
        let nf = n as f64;
        let mut nodes = Vec::with_capacity(n);
        let mut weights = Vec::with_capacity(n);
        for i in 1..=n {
            // Tricomi's initial guess, then Newton on P_n (P_n and P_n' by the three-term recurrence).
            let mut x = (std::f64::consts::PI * (i as f64 - 0.25) / (nf + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let kf = k as f64;
                    let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                    p0 = p1;
                    p1 = p2;
                }
                dp = nf * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            nodes.push(x);
            weights.push(2.0 / ((1.0 - x * x) * dp * dp));
        }
        Self { nodes, weights }
    }

    /// ∫_a^b f, for a vector-valued integrand of three components.
    #[inline]
    pub(super) fn integrate3(&self, a: f64, b: f64, f: impl Fn(f64) -> [f64; 3]) -> [f64; 3] {
        let h = 0.5 * (b - a);
        let c = 0.5 * (a + b);
        let mut acc = [0.0; 3];
        let mut add = |w: f64, v: [f64; 3]| {
            for (a, v) in acc.iter_mut().zip(v) {
                *a += w * v;
            }
        };
        // Four nodes per pass (summed in node order, as one by one): the integrand evaluations are
        // independent, and side by side the compiler pairs them (SIMD) and overlaps the pairs.
        const PASS: usize = 4;
        let chunks = self
            .nodes
            .chunks_exact(PASS)
            .zip(self.weights.chunks_exact(PASS));
        for (x, w) in chunks {
            let v: [[f64; 3]; PASS] = std::array::from_fn(|i| f(c + h * x[i]));
            for i in 0..PASS {
                add(w[i], v[i]);
            }
        }
        for i in self.nodes.len() - self.nodes.len() % PASS..self.nodes.len() {
            add(self.weights[i], f(c + h * self.nodes[i]));
        }
        acc.map(|a| a * h)
    }

    /// ∫_a^b f for a scalar integrand.
    #[inline]
    pub(super) fn integrate(&self, a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
        self.integrate3(a, b, |x| [f(x), 0.0, 0.0])[0]
    }
}

/// Stiffness components of one tooth at one contact \[N/m\]. A term that is switched off
/// (fillet disabled) is reported as `f64::INFINITY` (zero compliance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothComponents {
    /// Bending stiffness k_b \[N/m\] (involute part plus root segment when enabled).
    pub bending_n_per_m: f64,
    /// Shear stiffness k_s \[N/m\].
    pub shear_n_per_m: f64,
    /// Axial compressive stiffness k_a \[N/m\].
    pub axial_n_per_m: f64,
    /// Fillet-foundation stiffness k_f \[N/m\] (Sainsot); ∞ when the fillet term is off.
    pub fillet_n_per_m: f64,
    /// α1 at this contact \[rad\] (angle between the contact force and the normal to the tooth centre-line).
    pub alpha1_rad: f64,
}

impl ToothComponents {
    /// Total compliance of this tooth 1/k_b + 1/k_s + 1/k_a + 1/k_f \[m/N\].
    pub fn compliance_m_per_n(&self) -> f64 {
        1.0 / self.bending_n_per_m
            + 1.0 / self.shear_n_per_m
            + 1.0 / self.axial_n_per_m
            + 1.0 / self.fillet_n_per_m
    }
}

/// Stiffness breakdown of one tooth pair in contact at a point of the line of action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairComponents {
    /// Contact position s along the line of action, from the pinion tangent point T1 \[m\].
    pub position_m: f64,
    /// Hertz contact stiffness k_h = π E B / (4(1 − ν²)) \[N/m\].
    pub hertz_n_per_m: f64,
    /// Pinion tooth components.
    pub pinion: ToothComponents,
    /// Gear (wheel) tooth components.
    pub gear: ToothComponents,
    /// Pair stiffness 1 / (1/k_h + Σ_{p,g}(1/k_b + 1/k_s + 1/k_a + 1/k_f)) \[N/m\].
    pub pair_n_per_m: f64,
}

/// The dimensions of one gear the tooth model needs.
#[derive(Debug, Clone, Copy)]
pub(super) struct GearBlank {
    pub(super) wheel: Wheel,
    /// Tooth count z.
    pub(super) z: f64,
    /// Standard pressure angle α0 \[rad\].
    pub(super) alpha0: f64,
    /// Base and root radius \[m\].
    pub(super) r_b: f64,
    pub(super) r_f: f64,
    /// Bore radius \[m\].
    pub(super) bore_radius: f64,
}

/// Constants of one gear's tooth model.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct ToothModel {
    /// Base radius r_b \[m\].
    pub(super) r_b: f64,
    /// Half tooth angle on the base circle α2 = π/(2z) + inv α0 \[rad\].
    pub(super) alpha2: f64,
    /// Straight root segment present and enabled (r_f < r_b and root correction on).
    root_segment: bool,
    /// (r_f/r_b) cos α3 (start of the straight segment, normalised by r_b).
    xf_over_rb: f64,
    /// Normalised segment length used in the shear/axial terms (d1/r_b, or d1 in metres for NotesScript).
    d1_eff: f64,
    /// Fillet on.
    fillet: bool,
    /// r_f cos θ_f \[m\].
    rf_cos_thf: f64,
    /// S_f = 2 r_f θ_f \[m\].
    s_f: f64,
    /// Sainsot L*, M*, P*, Q* evaluated at (clamped h_f, θ_f).
    lmpq: [f64; 4],
    /// Shear factor 1.2 (1 + ν).
    shear_factor: f64,
}

/// Half tooth angle θ_f at the root \[rad\] under `rule`: α3 (the simplified tooth's own root), or
/// Ma et al.'s cutter-based θ_f = (1/z)(π/2 + 2 tan α0 (h_a* − ρ*) + 2ρ*/cos α0),
/// ρ* = c*/(1 − sin α0), h_a* = 1, c* = 0.25 (α0 the standard pressure angle \[rad\], z teeth).
fn fillet_angle(rule: FilletAngleRule, alpha3: f64, alpha0: f64, z: f64) -> f64 {
    match rule {
        FilletAngleRule::Alpha3 => alpha3,
        FilletAngleRule::MaCutter => {
            let rho = 0.25 / (1.0 - alpha0.sin());
            (std::f64::consts::FRAC_PI_2
                + 2.0 * alpha0.tan() * (1.0 - rho)
                + 2.0 * rho / alpha0.cos())
                / z
        }
    }
}

impl ToothModel {
    /// Builds the tooth model of one gear; records a warning if h_f is clamped.
    pub(super) fn new(
        gear: &GearBlank,
        poisson: f64,
        settings: &PemSettings,
        warnings: &mut Vec<PemWarning>,
    ) -> Self {
        let GearBlank {
            wheel,
            z,
            alpha0,
            r_b,
            r_f,
            bore_radius,
        } = *gear;
        let alpha2 = std::f64::consts::PI / (2.0 * z) + involute(alpha0);
        // Straight segment between r_f and r_b (half thickness r_b sin α2); α3 is where it meets
        // the root circle.
        let alpha3 = ((r_b * alpha2.sin() / r_f).min(1.0)).asin();
        let d1 = r_b * alpha2.cos() - r_f * alpha3.cos();
        let root_segment = settings.root_correction && r_f < r_b;
        let d1_eff = match settings.root_segment_form {
            RootSegmentForm::Consistent => d1 / r_b,
            RootSegmentForm::NotesScript => d1,
        };
        let theta_f = fillet_angle(settings.fillet_angle, alpha3, alpha0, z);
        let h_f_raw = r_f / bore_radius;
        let (lo, hi) = SAINSOT_HF_RANGE;
        let h_f = h_f_raw.clamp(lo, hi);
        if settings.fillet && h_f != h_f_raw {
            warnings.push(PemWarning::FilletRatioClamped {
                wheel,
                h_f: h_f_raw,
                clamped_to: h_f,
            });
        }
        let lmpq = SAINSOT.map(|[a, b, c, d, e, f]| {
            a / (theta_f * theta_f) + b * h_f * h_f + c * h_f / theta_f + d / theta_f + e * h_f + f
        });
        Self {
            r_b,
            alpha2,
            root_segment,
            xf_over_rb: r_f / r_b * alpha3.cos(),
            d1_eff,
            fillet: settings.fillet,
            rf_cos_thf: r_f * theta_f.cos(),
            s_f: 2.0 * r_f * theta_f,
            lmpq,
            shear_factor: 1.2 * (1.0 + poisson),
        }
    }

    /// S(α) = sin α + (α2 − α) cos α, the half thickness over r_b.
    #[inline]
    pub(super) fn half_thickness(&self, alpha: f64) -> f64 {
        alpha.sin() + (self.alpha2 - alpha) * alpha.cos()
    }

    /// Dimensionless compliances E B/k for (bending, shear, axial, fillet) at α1.
    pub(super) fn compliances(&self, alpha1: f64, gl: &GaussLegendre) -> [f64; 4] {
        let a2 = self.alpha2;
        // The fast sin/cos of `trig` (|α| < π/2 here, well inside its fast range, so the branch-free
        // form): the table build evaluates ~5e5 of them.
        let (s1, c1) = trig::sin_cos(alpha1);
        let sf = self.shear_factor;
        let [mut b, mut s, mut a] = gl.integrate3(-alpha1, a2, |al| {
            let (sa, ca) = trig::sin_cos_moderate(al);
            let sfun = sa + (a2 - al) * ca;
            let dx = (a2 - al) * ca; // dx / r_b
            let arm = 1.0 + c1 * ((a2 - al) * sa - ca); // M / (F r_b)
                                                        // One division for the three terms.
            let inv_s = 1.0 / sfun;
            let dx_over_s = dx * inv_s;
            [
                1.5 * arm * arm * dx_over_s * (inv_s * inv_s),
                sf * c1 * c1 * dx_over_s,
                0.5 * s1 * s1 * dx_over_s,
            ]
        });
        if self.root_segment {
            let sin2 = a2.sin();
            let cos2 = a2.cos();
            let p = 1.0 - self.xf_over_rb * c1;
            let q = 1.0 - c1 * cos2;
            b += (p * p * p - q * q * q) / (2.0 * c1 * sin2 * sin2 * sin2);
            s += sf * c1 * c1 * self.d1_eff / sin2;
            a += s1 * s1 * self.d1_eff / (2.0 * sin2);
        }
        let f = if self.fillet {
            // u_f: from the fillet-circle point to where the force line crosses the centre-line.
            let u = (self.r_b / c1 - self.rf_cos_thf) / self.s_f;
            let [l, m, p, q] = self.lmpq;
            let t1 = s1 / c1;
            c1 * c1 * (l * u * u + m * u + p * (1.0 + q * t1 * t1))
        } else {
            0.0
        };
        [b, s, a, f]
    }
}

/// Everything needed to evaluate a pair stiffness at a contact position s and centre distance L.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PairModel {
    pub(super) pinion: ToothModel,
    pub(super) gear: ToothModel,
    /// E B \[N/m\].
    pub(super) eb: f64,
    /// Dimensionless Hertz compliance 4(1 − ν²)/π.
    pub(super) hertz: f64,
    pub(super) gl: GaussLegendre,
    /// R² = (r_bp + r_bg)² [m²].
    pub(super) r_sum_sq: f64,
}

impl PairModel {
    pub(super) fn new(
        pair: &GearPair,
        inputs: &ToothStiffnessInputs,
        settings: &PemSettings,
        warnings: &mut Vec<PemWarning>,
    ) -> Self {
        let pinion = ToothModel::new(
            &GearBlank {
                wheel: Wheel::Pinion,
                z: pair.z_p,
                alpha0: pair.alpha0_rad,
                r_b: pair.r_bp,
                r_f: pair.r_fp,
                bore_radius: inputs.bore_radius_p_m,
            },
            inputs.poisson,
            settings,
            warnings,
        );
        let gear = ToothModel::new(
            &GearBlank {
                wheel: Wheel::Gear,
                z: pair.z_g,
                alpha0: pair.alpha0_rad,
                r_b: pair.r_bg,
                r_f: pair.r_fg,
                bore_radius: inputs.bore_radius_g_m,
            },
            inputs.poisson,
            settings,
            warnings,
        );
        let r = pair.base_radius_sum();
        Self {
            pinion,
            gear,
            eb: inputs.youngs_pa * inputs.face_width_m,
            hertz: 4.0 * (1.0 - inputs.poisson * inputs.poisson) / std::f64::consts::PI,
            gl: GaussLegendre::new(settings.quadrature_points),
            r_sum_sq: r * r,
        }
    }

    /// T1T2(L) = sqrt(L² − R²).
    #[inline]
    pub(super) fn t1t2(&self, centre_distance_m: f64) -> f64 {
        (centre_distance_m * centre_distance_m - self.r_sum_sq)
            .max(0.0)
            .sqrt()
    }

    /// α1 of pinion and gear at contact position s for tangent-point distance T1T2.
    #[inline]
    pub(super) fn alpha1(&self, s: f64, t1t2: f64) -> (f64, f64) {
        (
            s / self.pinion.r_b - self.pinion.alpha2,
            (t1t2 - s) / self.gear.r_b - self.gear.alpha2,
        )
    }

    /// Pair stiffness \[N/m\] at position s for tangent-point distance T1T2.
    pub(super) fn pair_stiffness(&self, s: f64, t1t2: f64) -> f64 {
        let (a1p, a1g) = self.alpha1(s, t1t2);
        let cp = self.pinion.compliances(a1p, &self.gl);
        let cg = self.gear.compliances(a1g, &self.gl);
        let total: f64 = self.hertz + cp.iter().sum::<f64>() + cg.iter().sum::<f64>();
        self.eb / total
    }

    /// Component breakdown at position s for tangent-point distance T1T2.
    pub(super) fn components(&self, s: f64, t1t2: f64) -> PairComponents {
        let (a1p, a1g) = self.alpha1(s, t1t2);
        let to_k = |c: [f64; 4], alpha1| ToothComponents {
            bending_n_per_m: self.eb / c[0],
            shear_n_per_m: self.eb / c[1],
            axial_n_per_m: self.eb / c[2],
            fillet_n_per_m: self.eb / c[3],
            alpha1_rad: alpha1,
        };
        let cp = self.pinion.compliances(a1p, &self.gl);
        let cg = self.gear.compliances(a1g, &self.gl);
        let total: f64 = self.hertz + cp.iter().sum::<f64>() + cg.iter().sum::<f64>();
        PairComponents {
            position_m: s,
            hertz_n_per_m: self.eb / self.hertz,
            pinion: to_k(cp, a1p),
            gear: to_k(cg, a1g),
            pair_n_per_m: self.eb / total,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in [1usize, 2, 5, 20, 32, 64] {
            let gl = GaussLegendre::new(n);
            let wsum: f64 = gl.weights.iter().sum();
            assert!((wsum - 2.0).abs() < 1e-13, "n = {n}: Σw = {wsum}");
            // Degree 2n − 1 is exact.
            let deg = 2 * n - 1;
            let exact = (3f64.powi(deg as i32 + 1) - 1.0) / (deg as f64 + 1.0);
            let got = gl.integrate(1.0, 3.0, |x| x.powi(deg as i32));
            assert!(
                ((got - exact) / exact).abs() < 1e-12,
                "n = {n}: {got} vs {exact}"
            );
        }
    }

    #[test]
    fn gauss_legendre_smooth_function() {
        let gl = GaussLegendre::new(20);
        let got = gl.integrate(0.0, std::f64::consts::PI, f64::sin);
        assert!((got - 2.0).abs() < 1e-14);
    }
}
