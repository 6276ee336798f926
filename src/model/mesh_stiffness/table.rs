//! k_m(φ, L) table with the contact-switch jump kept sharp.
//!
//! Layout: for each centre-distance node L_i (uniform, L_lo … L_hi) one row of
//! `n_a + 1` samples of the (n+1)-pair piece φ ∈ [0, φ_s(L_i)] followed by `n_b + 1` samples of the
//! n-pair piece φ ∈ [φ_s(L_i), θ_m], both uniform in a normalised coordinate t ∈ [0, 1], where
//! φ_s(L) = (ε(L) − n) θ_m. The end samples are one-sided limits, so the jump at φ_s and the jump at the
//! period wrap are represented exactly. For the lookup the samples are packed per (L cell, piece interval)
//! as the four bilinear corners, and per L cell u_s = ε − n, 1/u_s and 1/(1 − u_s) are stored as quadratics
//! in the cell coordinate (through the exact values at both ends and the middle; error ~1e-10 of a period).
//! Lookup: u = frac(φ/θ_m), piece select u < u_s(L), t = (u − u0) / width, bilinear in (t, L).

use super::tooth::{PairComponents, PairModel, ToothModel};
use super::{frac, MeshStiffnessError, PemSettings, PemWarning, ToothStiffnessInputs, Wheel};
use crate::model::geometry::GearPair;

/// Tabulated potential-energy mesh stiffness k_m(φ, L). Built once; `stiffness` allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshStiffnessTable {
    model: PairModel,
    settings: PemSettings,
    /// Nominal centre distance L0 \[m\].
    l0: f64,
    /// Mesh angle θ_m and its inverse.
    theta_m: f64,
    inv_theta_m: f64,
    /// 1 / p_b [1/m].
    inv_pb: f64,
    /// p_b \[m\].
    pb: f64,
    /// s_E + sqrt(r_ag² − r_bg²) \[m\]: ε(L) p_b = this − T1T2(L).
    s_e_plus_cg: f64,
    /// s_E \[m\].
    s_e: f64,
    /// sqrt(r_ag² − r_bg²) \[m\].
    c_g: f64,
    /// n: pairs in the short piece are n + 1, in the long piece n.
    n_pairs: usize,
    /// Table range in L \[m\] and node spacing.
    l_lo: f64,
    l_hi: f64,
    inv_dl: f64,
    /// (n_l − 1) as f64 and the last cell index n_l − 2.
    x_max: f64,
    cell_max: i64,
    /// Intervals per piece, as integers and floats.
    n_a: usize,
    n_b: usize,
    n_a_f: f64,
    n_b_f: f64,
    /// Four bilinear corners [v(i, j), v(i, j+1), v(i+1, j), v(i+1, j+1)] per L cell i and interval j;
    /// cell i occupies entries i (n_a + n_b) … with the (n+1)-pair piece first.
    corners: Vec<[f64; 4]>,
    /// Per L cell, quadratics in the cell coordinate w ∈ [0, 1] (through w = 0, ½, 1, from the exact
    /// geometry) of u_s = ε − n, 1/u_s and 1/(1 − u_s): `[a, b, c]` for a + w(b + w c), three of them.
    cells: Vec<[f64; 9]>,
    /// Exact period means at the L nodes \[N/m\] (for `mean_stiffness_interpolated`).
    node_means: Vec<f64>,
    warnings: Vec<PemWarning>,
}

impl MeshStiffnessTable {
    /// Validates the inputs and builds the table.
    pub fn new(
        pair: &GearPair,
        inputs: &ToothStiffnessInputs,
        settings: &PemSettings,
    ) -> Result<Self, MeshStiffnessError> {
        settings.validate()?;
        inputs.validate(pair)?;
        let mut warnings = Vec::new();
        let model = PairModel::new(pair, inputs, settings, &mut warnings);

        let g = Span::of(pair, settings, &model)?;
        let theta_m = pair.mesh_angle();
        let n_a = ((settings.phase_points as f64 * g.frac0).round() as usize).max(4);
        let n_b = settings.phase_points.saturating_sub(n_a).max(4);
        let n_l = settings.centre_distance_points;
        let dl = (g.l_hi - g.l_lo) / (n_l - 1) as f64;
        let values = g.node_values(&model, n_l, dl, n_a, n_b);
        let corners = pack_corners(&values, n_l, n_a, n_b);
        let cells = g.cell_quadratics(&model, n_l, dl);

        let mut table = Self {
            model,
            settings: settings.clone(),
            l0: g.l0,
            theta_m,
            inv_theta_m: 1.0 / theta_m,
            inv_pb: 1.0 / g.pb,
            pb: g.pb,
            s_e_plus_cg: g.s_e + g.c_g,
            s_e: g.s_e,
            c_g: g.c_g,
            n_pairs: g.n_pairs,
            l_lo: g.l_lo,
            l_hi: g.l_hi,
            inv_dl: 1.0 / dl,
            x_max: (n_l - 1) as f64,
            cell_max: n_l as i64 - 2,
            n_a,
            n_b,
            n_a_f: n_a as f64,
            n_b_f: n_b as f64,
            corners,
            cells,
            node_means: Vec::new(),
            warnings,
        };
        table.node_means = (0..n_l)
            .map(|i| table.mean_stiffness(g.node(i, n_l, dl)))
            .collect();
        Ok(table)
    }

    /// k_m \[N/m\] at mesh phase φ \[rad\] (pinion angle, any real; wrapped by θ_m) and centre distance L \[m\].
    /// L is clamped to [`Self::centre_distance_range`]. Allocation free, O(1).
    #[inline]
    pub fn stiffness(&self, phase_rad: f64, centre_distance_m: f64) -> f64 {
        let (i, w) = self.cell(centre_distance_m);
        let u_s = self.quadratic(i, w, 0);
        let u = frac(phase_rad * self.inv_theta_m);
        self.on_piece(i, w, u_s, u, u < u_s, (0.0, 0.0))
    }

    /// k_m on the given piece of mesh period `period` (φ/θ_m − period is the position in the period),
    /// continued linearly by one table interval past the piece's ends, so that an integrator holding
    /// the piece over a step sees a smooth function (see `simulate::switched_rk`).
    #[inline(always)]
    pub fn stiffness_on_piece(
        &self,
        period: f64,
        multi_pair: bool,
        phase_rad: f64,
        centre_distance_m: f64,
    ) -> f64 {
        let (i, w) = self.cell(centre_distance_m);
        let u_s = self.quadratic(i, w, 0);
        let u = phase_rad * self.inv_theta_m - period;
        self.on_piece(i, w, u_s, u, multi_pair, (1.0, 1.0))
    }

    /// Bilinear lookup at position u of the period on the (n+1)-pair piece (`multi_pair`) or the
    /// n-pair piece, in L cell (i, w); the normalised piece coordinate is clamped to
    /// [−pad.0, n + pad.1] intervals (pad 0: the piece itself; pad 1: one interval of linear continuation).
    #[inline(always)]
    fn on_piece(
        &self,
        i: usize,
        w: f64,
        u_s: f64,
        u: f64,
        multi_pair: bool,
        pad: (f64, f64),
    ) -> f64 {
        let (num, q, off, nf, j_max) = if multi_pair {
            (u, 3, 0, self.n_a_f, self.n_a as i64 - 1)
        } else {
            (u - u_s, 6, self.n_a, self.n_b_f, self.n_b as i64 - 1)
        };
        let inv_width = self.quadratic(i, w, q);
        // max/min rather than clamp: no assertion, and NaN maps to −pad.
        let y = (num * inv_width * nf).max(-pad.0).min(nf + pad.1);
        let j = (y as i64).clamp(0, j_max);
        let v = y - j as f64;
        let idx = i
            .wrapping_mul(self.n_a + self.n_b)
            .wrapping_add(off)
            .wrapping_add(j as usize);
        let k = &self.corners[idx];
        let lo = k[0] + v * (k[1] - k[0]);
        let hi = k[2] + v * (k[3] - k[2]);
        lo + w * (hi - lo)
    }

    /// Quadratic `q` (0: u_s, 3: 1/u_s, 6: 1/(1 − u_s)) of L cell i at cell coordinate w.
    #[inline(always)]
    fn quadratic(&self, i: usize, w: f64, q: usize) -> f64 {
        let c = &self.cells[i];
        c[q] + w * (c[q + 1] + w * c[q + 2])
    }

    /// 1/θ_m and u_s = ε(L) − n: where the (n+1)-pair piece ends, in mesh periods, as the lookup
    /// splits the period.
    #[inline]
    pub(crate) fn piece_split(&self, centre_distance_m: f64) -> (f64, f64) {
        (self.inv_theta_m, self.switch_fraction(centre_distance_m))
    }

    /// Cell index i ∈ [0, n_l − 2] and coordinate w ∈ [0, 1] of the clamped L (NaN → cell 0).
    #[inline(always)]
    fn cell(&self, centre_distance_m: f64) -> (usize, f64) {
        let x = ((centre_distance_m - self.l_lo) * self.inv_dl)
            .max(0.0)
            .min(self.x_max);
        let i = (x as i64).min(self.cell_max);
        (i as usize, x - i as f64)
    }

    /// u_s = ε(L) − n at the (clamped) L, as used by the lookup.
    #[inline]
    fn switch_fraction(&self, centre_distance_m: f64) -> f64 {
        let (i, w) = self.cell(centre_distance_m);
        self.quadratic(i, w, 0)
    }

    /// Number of pairs in contact at (φ, L), consistent with [`Self::stiffness`] (L clamped likewise).
    #[inline]
    pub fn contact_pairs(&self, phase_rad: f64, centre_distance_m: f64) -> usize {
        let u = frac(phase_rad * self.inv_theta_m);
        if u < self.switch_fraction(centre_distance_m) {
            self.n_pairs + 1
        } else {
            self.n_pairs
        }
    }

    /// True when more than the minimum number of pairs is in contact (double contact for 1 < ε < 2).
    #[inline]
    pub fn double_contact(&self, phase_rad: f64, centre_distance_m: f64) -> bool {
        self.contact_pairs(phase_rad, centre_distance_m) > self.n_pairs
    }

    /// Share of the mesh period with n + 1 pairs, ε(L) − n, at the (clamped) centre distance.
    pub fn multi_contact_share(&self, centre_distance_m: f64) -> f64 {
        let l = self.clamp_l(centre_distance_m);
        (self.s_e_plus_cg - self.model.t1t2(l)) * self.inv_pb - self.n_pairs as f64
    }

    /// Contact ratio ε(L) at the (clamped) centre distance.
    pub fn contact_ratio(&self, centre_distance_m: f64) -> f64 {
        self.multi_contact_share(centre_distance_m) + self.n_pairs as f64
    }

    /// Minimum number of pairs in contact n (the long piece); n + 1 in the short piece.
    pub fn min_pairs(&self) -> usize {
        self.n_pairs
    }

    /// Mesh period in pinion angle θ_m = 2π/z_p \[rad\].
    pub fn mesh_angle(&self) -> f64 {
        self.theta_m
    }

    /// Tabulated centre-distance range [L_lo, L_hi] \[m\]; outside it lookups are clamped.
    pub fn centre_distance_range(&self) -> (f64, f64) {
        (self.l_lo, self.l_hi)
    }

    /// Whether L lies inside the tabulated range.
    #[inline]
    pub fn contains(&self, centre_distance_m: f64) -> bool {
        (self.l_lo..=self.l_hi).contains(&centre_distance_m)
    }

    /// Nominal centre distance L0 \[m\].
    pub fn nominal_centre_distance(&self) -> f64 {
        self.l0
    }

    /// Settings the table was built with.
    pub fn settings(&self) -> &PemSettings {
        &self.settings
    }

    /// Phase intervals of the (n+1)-pair and n-pair pieces.
    pub fn phase_intervals(&self) -> (usize, usize) {
        (self.n_a, self.n_b)
    }

    /// Warnings recorded while building (Sainsot h_f clamped, …).
    pub fn warnings(&self) -> &[PemWarning] {
        &self.warnings
    }

    fn clamp_l(&self, centre_distance_m: f64) -> f64 {
        centre_distance_m.clamp(self.l_lo, self.l_hi)
    }

    /// Exact k_m(φ, L) by direct summation over the active pairs (no table; for tests and reports).
    /// L is clamped to the table range (where the path of contact was validated).
    pub fn direct_stiffness(&self, phase_rad: f64, centre_distance_m: f64) -> f64 {
        let l = self.clamp_l(centre_distance_m);
        let t1t2 = self.model.t1t2(l);
        let s_a = t1t2 - self.c_g;
        let u = frac(phase_rad * self.inv_theta_m);
        (0..=self.n_pairs + 1)
            .map(|j| s_a + self.pb * (u + j as f64))
            .filter(|&s| s <= self.s_e)
            .map(|s| self.model.pair_stiffness(s, t1t2))
            .sum()
    }

    /// Single-pair stiffness k_pair(s, L) \[N/m\] at contact position s [m from T1] (L clamped).
    pub fn pair_stiffness(&self, position_m: f64, centre_distance_m: f64) -> f64 {
        self.model
            .pair_stiffness(position_m, self.model.t1t2(self.clamp_l(centre_distance_m)))
    }

    /// Component breakdown of one pair at contact position s [m from T1] and centre distance L (clamped).
    pub fn pair_components(&self, position_m: f64, centre_distance_m: f64) -> PairComponents {
        self.model
            .components(position_m, self.model.t1t2(self.clamp_l(centre_distance_m)))
    }

    /// Component breakdown at the pitch point of the nominal centre distance,
    /// s = T1T2(L0) r_bp/(r_bp + r_bg).
    pub fn pitch_point_components(&self) -> PairComponents {
        let t1t2 = self.model.t1t2(self.l0);
        let r_bp = self.model.pinion.r_b;
        let s = t1t2 * r_bp / (r_bp + self.model.gear.r_b);
        self.model.components(s, t1t2)
    }

    /// Mean k_m over one mesh period \[N/m\] from the exact integral (1/p_b) ∫_{s_A}^{s_E} k_pair ds
    /// (Gauss–Legendre, not the table). L is clamped to the table range. Costs ~10⁴ integrand evaluations.
    pub fn mean_stiffness(&self, centre_distance_m: f64) -> f64 {
        let l = self.clamp_l(centre_distance_m);
        let t1t2 = self.model.t1t2(l);
        let s_a = t1t2 - self.c_g;
        // Two panels per base pitch keep the rule far inside its convergence region.
        let panels = 2 * (self.n_pairs + 1);
        let h = (self.s_e - s_a) / panels as f64;
        (0..panels)
            .map(|p| {
                let a = s_a + p as f64 * h;
                self.model
                    .gl
                    .integrate(a, a + h, |s| self.model.pair_stiffness(s, t1t2))
            })
            .sum::<f64>()
            * self.inv_pb
    }

    /// Period mean \[N/m\] by linear interpolation of the exact means at the L nodes (L clamped): O(1), for
    /// loops such as static-equilibrium iterations. Agrees with [`Self::mean_stiffness`] to ~1e-6 relative
    /// with the default grid (see the tests).
    #[inline]
    pub fn mean_stiffness_interpolated(&self, centre_distance_m: f64) -> f64 {
        let (i, w) = self.cell(centre_distance_m);
        let m = &self.node_means[i..i + 2];
        m[0] + w * (m[1] - m[0])
    }

    /// Minimum and maximum of k_m over one mesh period at L, from table lookups on a grid 4× finer than the
    /// table plus the one-sided limits at both jumps.
    pub fn stiffness_range(&self, centre_distance_m: f64) -> (f64, f64) {
        let n = 4 * (self.n_a + self.n_b);
        (0..n)
            .map(|k| self.stiffness(self.theta_m * k as f64 / n as f64, centre_distance_m))
            .chain([
                self.stiffness(
                    self.theta_m * (self.multi_contact_share(centre_distance_m) - 1e-12),
                    centre_distance_m,
                ),
                self.stiffness(self.theta_m * (1.0 - 1e-12), centre_distance_m),
            ])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), k| {
                (lo.min(k), hi.max(k))
            })
    }
}

/// The centre-distance span of a table and the contact geometry it is built on, checked: the path
/// of contact inside (0, T1T2), n < ε < n + 1 with n ≥ 1 throughout, positive tooth thickness at
/// the tip contacts.
struct Span {
    /// Nominal centre distance L0 and the table range \[m\].
    l0: f64,
    l_lo: f64,
    l_hi: f64,
    /// n: pairs in the short piece are n + 1, in the long piece n.
    n_pairs: usize,
    /// sqrt(r_ag² − r_bg²), s_E and p_b at L0 \[m\].
    c_g: f64,
    s_e: f64,
    pb: f64,
    /// ε(L0) − n: the share of the period on the (n+1)-pair piece at L0.
    frac0: f64,
}

impl Span {
    fn of(
        pair: &GearPair,
        settings: &PemSettings,
        model: &PairModel,
    ) -> Result<Self, MeshStiffnessError> {
        let l0 = pair.centre_distance0_m;
        let l_lo = l0 - settings.centre_distance_below_m;
        let l_hi = l0 + settings.centre_distance_above_m;
        let loa_lo = pair.line_of_action(l_lo)?;
        let loa_hi = pair.line_of_action(l_hi)?;
        let loa_0 = pair.line_of_action(l0)?;

        // Path of contact must stay inside (0, T1T2) over the span: s_A smallest and T1T2 smallest at L_lo.
        if loa_lo.s_start_m <= 0.0 || loa_lo.s_end_m >= loa_lo.t1t2_m {
            return Err(MeshStiffnessError::Interference {
                centre_distance_m: l_lo,
                s_start_m: loa_lo.s_start_m,
                s_end_m: loa_lo.s_end_m,
                t1t2_m: loa_lo.t1t2_m,
            });
        }
        // ε decreases with L: ε_max at L_lo, ε_min at L_hi. Need n < ε < n + 1 throughout, n ≥ 1, so that
        // both pieces have positive length everywhere (u_s = ε − n ∈ (0, 1)).
        let eps_max = loa_lo.contact_ratio;
        let eps_min = loa_hi.contact_ratio;
        let n_pairs = eps_max.floor().max(0.0) as usize;
        if n_pairs < 1 || eps_min <= n_pairs as f64 {
            return Err(MeshStiffnessError::ContactRatioSpan {
                contact_ratio_min: eps_min,
                contact_ratio_max: eps_max,
                centre_distance_lo_m: l_lo,
                centre_distance_hi_m: l_hi,
            });
        }
        // Tip contacts must see a positive tooth thickness (α1 is largest at the own tip).
        let c_g = (pair.r_ag * pair.r_ag - pair.r_bg * pair.r_bg).sqrt();
        let s_e = loa_0.s_end_m;
        check_tip(&model.pinion, Wheel::Pinion, s_e / pair.r_bp)?;
        check_tip(&model.gear, Wheel::Gear, c_g / pair.r_bg)?;
        Ok(Span {
            l0,
            l_lo,
            l_hi,
            n_pairs,
            c_g,
            s_e,
            pb: loa_0.base_pitch_m,
            frac0: loa_0.contact_ratio - n_pairs as f64,
        })
    }

    /// L node i of `n_l` at spacing `dl` (the last one exactly L_hi).
    fn node(&self, i: usize, n_l: usize, dl: f64) -> f64 {
        if i + 1 == n_l {
            self.l_hi
        } else {
            self.l_lo + i as f64 * dl
        }
    }

    /// The samples, one row per L node: `n_a + 1` of the (n+1)-pair piece, then `n_b + 1` of the
    /// n-pair piece (see the module docs).
    fn node_values(
        &self,
        model: &PairModel,
        n_l: usize,
        dl: f64,
        n_a: usize,
        n_b: usize,
    ) -> Vec<f64> {
        let (s_e, pb, n_pairs) = (self.s_e, self.pb, self.n_pairs);
        let mut values = Vec::with_capacity((n_a + n_b + 2) * n_l);
        for i in 0..n_l {
            let l = self.node(i, n_l, dl);
            let t1t2 = model.t1t2(l);
            let s_a = t1t2 - self.c_g;
            let u_s = (s_e - s_a) / pb - n_pairs as f64;
            let km = |u: f64, pairs: usize| -> f64 {
                (0..pairs)
                    .map(|j| {
                        let s = (s_a + pb * (u + j as f64)).clamp(s_a, s_e);
                        model.pair_stiffness(s, t1t2)
                    })
                    .sum()
            };
            for k in 0..=n_a {
                let u = u_s * k as f64 / n_a as f64;
                values.push(km(u, n_pairs + 1));
            }
            for k in 0..=n_b {
                let u = u_s + (1.0 - u_s) * k as f64 / n_b as f64;
                values.push(km(u, n_pairs));
            }
        }
        values
    }

    /// Per L cell, the quadratics of u_s, 1/u_s and 1/(1 − u_s) through the cell's ends and middle.
    fn cell_quadratics(&self, model: &PairModel, n_l: usize, dl: f64) -> Vec<[f64; 9]> {
        let (s_e, c_g, pb, n_pairs) = (self.s_e, self.c_g, self.pb, self.n_pairs);
        let (l_lo, l_hi) = (self.l_lo, self.l_hi);
        let u_s_at = |l: f64| (s_e + c_g - model.t1t2(l)) / pb - n_pairs as f64;
        let quad = |f0: f64, fm: f64, f1: f64| {
            let c = 2.0 * (f0 + f1 - 2.0 * fm);
            [f0, f1 - f0 - c, c]
        };
        (0..n_l - 1)
            .map(|i| {
                let x0 = l_lo + i as f64 * dl;
                let [u0, um, u1] = [x0, x0 + 0.5 * dl, (x0 + dl).min(l_hi)].map(u_s_at);
                let [a0, a1, a2] = quad(u0, um, u1);
                let [b0, b1, b2] = quad(1.0 / u0, 1.0 / um, 1.0 / u1);
                let [c0, c1, c2] = quad(1.0 / (1.0 - u0), 1.0 / (1.0 - um), 1.0 / (1.0 - u1));
                [a0, a1, a2, b0, b1, b2, c0, c1, c2]
            })
            .collect()
    }
}

/// The four bilinear corners of every (L cell, piece interval), cell by cell with the (n+1)-pair
/// piece first, from the node rows of [`Span::node_values`].
fn pack_corners(values: &[f64], n_l: usize, n_a: usize, n_b: usize) -> Vec<[f64; 4]> {
    let stride = n_a + n_b + 2;
    let mut corners = Vec::with_capacity((n_l - 1) * (n_a + n_b));
    for i in 0..n_l - 1 {
        let row = |k: usize| i * stride + k;
        for (start, n) in [(0, n_a), (n_a + 1, n_b)] {
            for j in 0..n {
                let k0 = row(start + j);
                let k1 = k0 + stride;
                corners.push([values[k0], values[k0 + 1], values[k1], values[k1 + 1]]);
            }
        }
    }
    corners
}

fn check_tip(
    tooth: &ToothModel,
    wheel: Wheel,
    tan_alpha_tip: f64,
) -> Result<(), MeshStiffnessError> {
    let alpha1 = tan_alpha_tip - tooth.alpha2;
    let s = tooth.half_thickness(-alpha1);
    if s > 0.0 && s.is_finite() {
        Ok(())
    } else {
        Err(MeshStiffnessError::PointedTooth {
            wheel,
            half_thickness_ratio: s,
            alpha1_rad: alpha1,
        })
    }
}
