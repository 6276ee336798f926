//! Gear-pair geometry: centre distance, deflection angle, operating pressure angle, dynamic half backlash
//! and the contact kinematics along the line of action (paper eqs 1–3 and 15; docs/model.md §2).
//!
//! Coordinates (docs/model.md §1): pinion centre (x_p, y_p), gear centre (L0 + x_g, y_g), +y up.
//!
//! ```text
//! D_x = L0 + x_g − x_p,  D_y = y_g − y_p,  L = hypot(D_x, D_y),  β = atan2(D_y, D_x)          (1, 2)
//! R = r_bp + r_bg,  α = acos(R / L),  ψ = α − β,  inv(a) = tan a − a                          (3)
//! b = b0 + R [inv(α) − inv(α0)]                                   half normal backlash (15)
//! ∂α/∂L = R / (L sqrt(L² − R²)),   ∂b/∂q = R tan²α ∂α/∂q
//! ∂L/∂(x_p, y_p, x_g, y_g) = (−D_x, −D_y, D_x, D_y)/L,  ∂β/∂(x_p, y_p, x_g, y_g) = (D_y, −D_x, −D_y, D_x)/L²
//! ```
//!
//! Contact kinematics (positions s measured along the line of action from the pinion tangent point T1):
//!
//! ```text
//! T1T2(L) = sqrt(L² − R²),  s_A = T1T2 − sqrt(r_ag² − r_bg²)  (start of contact, gear tip)
//! s_E = sqrt(r_ap² − r_bp²) (end of contact, pinion tip),  p_b = 2π r_bp / z_p,  ε(L) = (s_E − s_A)/p_b
//! ```
//!
//! All lengths in metres, angles in radians. Standard full-depth teeth (addendum m, dedendum 1.25 m),
//! no profile shift.

use thiserror::Error;

/// Geometry errors: each names the quantity and the numbers that make the geometry impossible.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GeometryError {
    /// Eq 3 needs L > r_bp + r_bg.
    #[error(
        "centre distance {centre_distance_m:.6} m is not larger than the sum of base radii {base_radius_sum_m:.6} m \
         (eq 3, α = acos(R/L), is undefined): check module_mm, tooth counts and centre_distance_mm"
    )]
    CentreDistanceTooSmall {
        /// The centre distance, in m.
        centre_distance_m: f64,
        /// Sum of the base radii R = r_bp + r_bg, in m.
        base_radius_sum_m: f64,
    },
    /// The tip circles do not overlap the line of action: no contact at all.
    #[error("contact ratio {contact_ratio:.4} at centre distance {centre_distance_m:.6} m is below 1: the gears cannot transmit motion continuously")]
    ContactRatioBelowOne {
        /// The contact ratio at that centre distance.
        contact_ratio: f64,
        /// The centre distance, in m.
        centre_distance_m: f64,
    },
    /// Non-physical basic dimension.
    #[error("{name} = {value} is out of range ({allowed})")]
    OutOfRange {
        /// The dimension's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range as text.
        allowed: &'static str,
    },
}

/// Involute function inv(a) = tan a − a.
#[inline]
pub fn involute(a: f64) -> f64 {
    a.tan() - a
}

/// Checks the basic dimensions of [`GearPair::new`] (tooth counts, module \[m\], standard pressure
/// angle \[rad\], nominal centre distance \[m\]), naming the first bad one.
fn check_dimensions(
    z_p: f64,
    z_g: f64,
    module_m: f64,
    alpha0_rad: f64,
    centre_distance0_m: f64,
) -> Result<(), GeometryError> {
    let check = |name, value: f64, ok: bool, allowed| {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(GeometryError::OutOfRange {
                name,
                value,
                allowed,
            })
        }
    };
    check("pinion_teeth", z_p, z_p >= 8.0, ">= 8")?;
    check("gear_teeth", z_g, z_g >= 8.0, ">= 8")?;
    check("module_mm", module_m * 1e3, module_m > 0.0, "> 0")?;
    check(
        "pressure_angle_deg",
        alpha0_rad.to_degrees(),
        alpha0_rad > 0.0 && alpha0_rad < 0.7,
        "0 < α0 < 40°",
    )?;
    check(
        "centre_distance_mm",
        centre_distance0_m * 1e3,
        centre_distance0_m > 0.0,
        "> 0",
    )?;
    Ok(())
}

/// Fixed geometry of a spur gear pair (standard teeth, no profile shift).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearPair {
    /// Pinion tooth count z_p.
    pub z_p: f64,
    /// Gear tooth count z_g.
    pub z_g: f64,
    /// Module m \[m\].
    pub module_m: f64,
    /// Standard pressure angle α0 \[rad\].
    pub alpha0_rad: f64,
    /// Nominal (assembly) centre distance L0 \[m\].
    pub centre_distance0_m: f64,
    /// Base radii r_bp, r_bg \[m\].
    pub r_bp: f64,
    /// Gear base radius r_bg, in m.
    pub r_bg: f64,
    /// Tip radii r_ap, r_ag \[m\].
    pub r_ap: f64,
    /// Gear tip radius r_ag, in m.
    pub r_ag: f64,
    /// Root radii r_fp, r_fg \[m\] (dedendum 1.25 m).
    pub r_fp: f64,
    /// Gear root radius r_fg, in m.
    pub r_fg: f64,
    /// inv α0 (precomputed for eq 15).
    pub inv_alpha0: f64,
    /// 1/R = 1/(r_bp + r_bg) [1/m].
    pub inv_base_radius_sum: f64,
    /// α(L0) and its sine and cosine (= R/L0): the reference of [`CentreKinematics::new`]'s α.
    pub alpha_l0_rad: f64,
    /// sin α(L0).
    pub sin_alpha_l0: f64,
    /// cos α(L0) = R/L0.
    pub cos_alpha_l0: f64,
}

/// Where the line of action is engaged at a given centre distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineOfAction {
    /// Distance between the tangent points T1T2 = sqrt(L² − R²) \[m\].
    pub t1t2_m: f64,
    /// Start of contact s_A (gear tip) [m from T1].
    pub s_start_m: f64,
    /// End of contact s_E (pinion tip) [m from T1].
    pub s_end_m: f64,
    /// Base pitch p_b \[m\].
    pub base_pitch_m: f64,
    /// Contact ratio ε = (s_E − s_A)/p_b.
    pub contact_ratio: f64,
}

impl GearPair {
    /// Builds the pair; errors if a dimension is non-physical or eq 3 is undefined at L0.
    pub fn new(
        z_p: f64,
        z_g: f64,
        module_m: f64,
        alpha0_rad: f64,
        centre_distance0_m: f64,
    ) -> Result<Self, GeometryError> {
        check_dimensions(z_p, z_g, module_m, alpha0_rad, centre_distance0_m)?;
        let r_pp = module_m * z_p / 2.0;
        let r_pg = module_m * z_g / 2.0;
        let pair = Self {
            z_p,
            z_g,
            module_m,
            alpha0_rad,
            centre_distance0_m,
            r_bp: r_pp * alpha0_rad.cos(),
            r_bg: r_pg * alpha0_rad.cos(),
            r_ap: r_pp + module_m,
            r_ag: r_pg + module_m,
            r_fp: r_pp - 1.25 * module_m,
            r_fg: r_pg - 1.25 * module_m,
            inv_alpha0: involute(alpha0_rad),
            inv_base_radius_sum: 0.0,
            alpha_l0_rad: 0.0,
            sin_alpha_l0: 0.0,
            cos_alpha_l0: 0.0,
        };
        let alpha_l0 = pair.pressure_angle(centre_distance0_m)?;
        let pair = Self {
            inv_base_radius_sum: 1.0 / pair.base_radius_sum(),
            alpha_l0_rad: alpha_l0,
            sin_alpha_l0: alpha_l0.sin(),
            cos_alpha_l0: alpha_l0.cos(),
            ..pair
        };
        let loa = pair.line_of_action(centre_distance0_m)?;
        if loa.contact_ratio < 1.0 {
            return Err(GeometryError::ContactRatioBelowOne {
                contact_ratio: loa.contact_ratio,
                centre_distance_m: centre_distance0_m,
            });
        }
        Ok(pair)
    }

    /// R = r_bp + r_bg \[m\].
    #[inline]
    pub fn base_radius_sum(&self) -> f64 {
        self.r_bp + self.r_bg
    }

    /// Mesh period in pinion angle θ_m = 2π / z_p \[rad\].
    #[inline]
    pub fn mesh_angle(&self) -> f64 {
        std::f64::consts::TAU / self.z_p
    }

    /// Operating pressure angle α(L) = acos(R/L) (eq 3).
    pub fn pressure_angle(&self, centre_distance_m: f64) -> Result<f64, GeometryError> {
        let r = self.base_radius_sum();
        if centre_distance_m.is_finite() && centre_distance_m > r {
            Ok((r / centre_distance_m).acos())
        } else {
            Err(GeometryError::CentreDistanceTooSmall {
                centre_distance_m,
                base_radius_sum_m: r,
            })
        }
    }

    /// Dynamic half backlash b = b0 + R[inv α − inv α0] (eq 15) for an operating pressure angle α.
    #[inline]
    pub fn half_backlash(&self, b0_m: f64, alpha_rad: f64) -> f64 {
        b0_m + self.base_radius_sum() * (involute(alpha_rad) - involute(self.alpha0_rad))
    }

    /// Eq 15 from the kinematics (tan α = sin α / cos α, no `tan` call in the right-hand side).
    #[inline]
    pub fn half_backlash_at(&self, b0_m: f64, kin: &CentreKinematics) -> f64 {
        let inv = kin.tan_alpha - kin.alpha_rad;
        b0_m + self.base_radius_sum() * (inv - self.inv_alpha0)
    }

    /// Contact kinematics at centre distance L.
    pub fn line_of_action(&self, centre_distance_m: f64) -> Result<LineOfAction, GeometryError> {
        let r = self.base_radius_sum();
        if !(centre_distance_m > r && centre_distance_m.is_finite()) {
            self.pressure_angle(centre_distance_m)?; // eq 3's error
        }
        // T1T2 = L sin α = sqrt(L² − R²).
        let t1t2 = ((centre_distance_m - r) * (centre_distance_m + r)).sqrt();
        let s_start = t1t2 - (self.r_ag * self.r_ag - self.r_bg * self.r_bg).sqrt();
        let s_end = (self.r_ap * self.r_ap - self.r_bp * self.r_bp).sqrt();
        let base_pitch = std::f64::consts::TAU * self.r_bp / self.z_p;
        Ok(LineOfAction {
            t1t2_m: t1t2,
            s_start_m: s_start,
            s_end_m: s_end,
            base_pitch_m: base_pitch,
            contact_ratio: (s_end - s_start) / base_pitch,
        })
    }

    /// Contact ratio ε(L).
    pub fn contact_ratio(&self, centre_distance_m: f64) -> Result<f64, GeometryError> {
        Ok(self.line_of_action(centre_distance_m)?.contact_ratio)
    }
}

/// Instantaneous meshing parameters and their gradients with respect to the centre translations
/// (x_p, y_p, x_g, y_g), in that order.
///
/// Evaluated in the ODE right-hand side, so it avoids `atan2`: ψ's sine and cosine come from
/// sin(α − β) with cos α = R/L, sin β = D_y/L, cos β = D_x/L; β itself is computed on demand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentreKinematics {
    /// Centre distance L \[m\].
    pub centre_distance_m: f64,
    /// Line of centres D = (D_x, D_y) \[m\].
    pub dx: f64,
    /// y-component D_y of the line of centres, in m.
    pub dy: f64,
    /// Operating pressure angle α \[rad\] and its sine and cosine.
    pub alpha_rad: f64,
    /// sin α.
    pub sin_alpha: f64,
    /// cos α = R/L.
    pub cos_alpha: f64,
    /// tan α = T1T2/R.
    pub tan_alpha: f64,
    /// sin ψ and cos ψ, ψ = α − β the angle of the line of action.
    pub sin_psi: f64,
    /// cos ψ.
    pub cos_psi: f64,
    /// ∂α/∂(x_p, y_p, x_g, y_g) \[rad/m\].
    pub grad_alpha: [f64; 4],
    /// ∂ψ/∂(x_p, y_p, x_g, y_g) \[rad/m\].
    pub grad_psi: [f64; 4],
}

impl CentreKinematics {
    /// Evaluates eqs 1–3 and their gradients at the given centre displacements \[m\].
    #[inline(always)]
    pub fn new(
        pair: &GearPair,
        x_p: f64,
        y_p: f64,
        x_g: f64,
        y_g: f64,
    ) -> Result<Self, GeometryError> {
        let (dx, dy, l2, l) = Self::line_of_centres(pair, x_p, y_p, x_g, y_g)?;
        let r = pair.base_radius_sum();
        // T1T2 = sqrt(L² − R²) alongside L (independent square roots), then one division:
        // 1/L = T1T2 / (L T1T2), sin α = T1T2/L, cos α = R/L, dα/dL = R/(L T1T2).
        let t1t2 = (l2 - r * r).sqrt();
        let inv_l_t12 = 1.0 / (l * t1t2);
        let inv_l = t1t2 * inv_l_t12;
        let cos_alpha = r * inv_l;
        let sin_alpha = t1t2 * inv_l;
        // α = α(L0) + asin(sin(α − α(L0))): the difference is small, and its arcsine series is
        // cheaper than acos(R/L) at full precision.
        let alpha = pair.alpha_l0_rad
            + asin_small(sin_alpha * pair.cos_alpha_l0 - cos_alpha * pair.sin_alpha_l0);
        let (sin_beta, cos_beta) = (dy * inv_l, dx * inv_l);
        let dalpha_dl = r * inv_l_t12;
        let inv_l2 = inv_l * inv_l;
        let grad_l = [-dx * inv_l, -dy * inv_l, dx * inv_l, dy * inv_l];
        let grad_beta = [dy * inv_l2, -dx * inv_l2, -dy * inv_l2, dx * inv_l2];
        let mut grad_alpha = [0.0; 4];
        let mut grad_psi = [0.0; 4];
        for i in 0..4 {
            grad_alpha[i] = dalpha_dl * grad_l[i];
            grad_psi[i] = grad_alpha[i] - grad_beta[i];
        }
        Ok(Self {
            centre_distance_m: l,
            dx,
            dy,
            alpha_rad: alpha,
            sin_alpha,
            cos_alpha,
            tan_alpha: t1t2 * pair.inv_base_radius_sum,
            sin_psi: sin_alpha * cos_beta - cos_alpha * sin_beta,
            cos_psi: cos_alpha * cos_beta + sin_alpha * sin_beta,
            grad_alpha,
            grad_psi,
        })
    }

    /// The centre distance L \[m\] alone (as [`Self::new`] computes it), with eq 3's error where
    /// L ≤ R.
    #[inline(always)]
    pub fn centre_distance(
        pair: &GearPair,
        x_p: f64,
        y_p: f64,
        x_g: f64,
        y_g: f64,
    ) -> Result<f64, GeometryError> {
        Ok(Self::line_of_centres(pair, x_p, y_p, x_g, y_g)?.3)
    }

    /// D_x, D_y, L² and L (eq 1), checking that eq 3 is defined (L > R).
    #[inline(always)]
    fn line_of_centres(
        pair: &GearPair,
        x_p: f64,
        y_p: f64,
        x_g: f64,
        y_g: f64,
    ) -> Result<(f64, f64, f64, f64), GeometryError> {
        let dx = pair.centre_distance0_m + x_g - x_p;
        let dy = y_g - y_p;
        // sqrt, not hypot: the centre distance is ~0.2 m, far from overflow or underflow.
        let l2 = dx * dx + dy * dy;
        let l = l2.sqrt();
        if !(l > pair.base_radius_sum() && l.is_finite()) {
            // The error of eq 3 itself.
            pair.pressure_angle(l)?;
        }
        Ok((dx, dy, l2, l))
    }

    /// Deflection angle β of the line of centres \[rad\].
    pub fn beta_rad(&self) -> f64 {
        self.dy.atan2(self.dx)
    }

    /// ψ = α − β \[rad\].
    pub fn psi_rad(&self) -> f64 {
        self.alpha_rad - self.beta_rad()
    }
}

/// asin x: for |x| ≤ 0.05 its Maclaurin series to x¹¹ (the next term is below 1e-16 |x|), else `asin`.
#[inline(always)]
fn asin_small(x: f64) -> f64 {
    if x.abs() > 0.05 {
        return x.asin();
    }
    // Estrin's scheme in x²: shorter dependency chain than Horner.
    let x2 = x * x;
    let x4 = x2 * x2;
    let p01 = 1.0 / 6.0 + x2 * (3.0 / 40.0);
    let p23 = 5.0 / 112.0 + x2 * (35.0 / 1152.0);
    let p = p01 + x4 * (p23 + x4 * (63.0 / 2816.0));
    x + x * x2 * p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_arcsine_series_matches_asin() {
        for i in -1000..=1000 {
            let x = i as f64 * 0.06 / 1000.0;
            let err = (asin_small(x) - x.asin()).abs();
            assert!(
                err <= 2.0 * f64::EPSILON * x.abs().max(1e-300),
                "x {x}: {err:e}"
            );
        }
    }

    #[test]
    fn kinematic_pressure_angle_equals_acos_of_eq_3() {
        let p = pair();
        for d in [-3e-3, -1e-4, -1e-6, 0.0, 2e-6, 5e-5, 4e-4, 6e-3] {
            let k = CentreKinematics::new(&p, -d, 0.3 * d, 0.0, 0.0).unwrap();
            let exact = (p.base_radius_sum() / k.centre_distance_m).acos();
            assert!(
                (k.alpha_rad - exact).abs() < 4.0 * f64::EPSILON,
                "d {d}: {} vs {exact}",
                k.alpha_rad
            );
        }
    }

    fn pair() -> GearPair {
        GearPair::new(20.0, 20.0, 0.010, 20f64.to_radians(), 0.200).unwrap()
    }

    #[test]
    fn gradients_match_finite_differences() {
        let p = pair();
        let q = [-21e-6, -30e-6, 22e-6, 29e-6];
        let k = CentreKinematics::new(&p, q[0], q[1], q[2], q[3]).unwrap();
        for i in 0..4 {
            let h = 1e-9;
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let kp = CentreKinematics::new(&p, qp[0], qp[1], qp[2], qp[3]).unwrap();
            let km = CentreKinematics::new(&p, qm[0], qm[1], qm[2], qm[3]).unwrap();
            let fd_alpha = (kp.alpha_rad - km.alpha_rad) / (2.0 * h);
            let fd_psi = (kp.psi_rad() - km.psi_rad()) / (2.0 * h);
            assert!((fd_alpha - k.grad_alpha[i]).abs() < 1e-5 * k.grad_alpha[i].abs().max(1.0));
            assert!((fd_psi - k.grad_psi[i]).abs() < 1e-5 * k.grad_psi[i].abs().max(1.0));
        }
        let psi = k.psi_rad();
        assert!((psi.sin() - k.sin_psi).abs() < 1e-14 && (psi.cos() - k.cos_psi).abs() < 1e-14);
    }

    #[test]
    fn module_30_is_rejected() {
        let e = GearPair::new(20.0, 20.0, 0.030, 20f64.to_radians(), 0.200).unwrap_err();
        assert!(matches!(e, GeometryError::CentreDistanceTooSmall { .. }));
    }
}
