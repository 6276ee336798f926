//! Equations of motion of the 6-DOF gear pair on its supports (paper eq 4 with eqs 8–15; docs/model.md §1–6).
//!
//! ```text
//! M q̈ + C q̇ = F_w + F_m + F_Tg − F_b,      M = diag(m_p, m_p, J_p, m_g, m_g, J_g)
//! q = [x_p, y_p, θ_p, x_g, y_g, θ_g]
//! δ = (x_p − x_g) sin ψ + (y_p − y_g) cos ψ + r_bp θ_p − r_bg θ_g − e_a sin(z_p ω_p t)       (13)
//! b = b0 + R [inv α − inv α0]                                                                 (15)
//! δ >  b:  F = k_m (δ − b) + c_m (δ̇ − ḃ),  g = ∇δ − ∇b
//! δ < −b:  F = k_m (δ + b) + c_m (δ̇ + ḃ),  g = ∇δ + ∇b          F_m = −F g                (10, 11)
//! c_m = 2 ξ_m sqrt(k_m J_p J_g / (J_g r_bp² + J_p r_bg²))                                    (14)
//! F_Tg = [0, −m_p g, T_p, 0, −m_g g, −T_g],  T = T_o + T_a sin(ω t)                           (8)
//! F_w  = [m_p ρ_p θ̇_p² cos φ_p, m_p ρ_p θ̇_p² sin φ_p, 0, m_g ρ_g θ̇_g² cos φ_g, −m_g ρ_g θ̇_g² sin φ_g, 0]  (9)
//! ```
//!
//! with G_ψ = (x_p − x_g) cos ψ − (y_p − y_g) sin ψ,
//! ∇δ = (sin ψ + G_ψ ψ_xp, cos ψ + G_ψ ψ_yp, r_bp, −sin ψ + G_ψ ψ_xg, −cos ψ + G_ψ ψ_yg, −r_bg) and
//! ∇b = R tan²α ∇α on the translations (`mesh_gradient = full`); `frozen` drops the G_ψ and ∇b terms.
//!
//! **Rotation about the nominal motion.** The integrated angles are ϑ_p = θ_p − ω_p t and
//! ϑ_g = θ_g − ω_g t with ω_g = ω_p z_p/z_g. Because r_bp ω_p = r_bg ω_g exactly, δ depends on ϑ only;
//! integrating ϑ instead of θ (which grows by ~100 rad/s) keeps the µm-level transmission error free of
//! round-off. The change of variables is exact: θ̈ = ϑ̈.

use super::bearing::{hertz_force_pair, BallBearing, Support};
use super::geometry::{CentreKinematics, GearPair, GeometryError};
use super::mesh_stiffness::{MeshStiffness, PemSettings, ToothStiffnessInputs};
use super::params::{MeshGradient, MeshPhase, MeshStiffnessModel, ModelParams, SupportModel};
use super::runout::Runout;
use super::trig;
use thiserror::Error;

pub use super::coordinates::DOF;

/// Errors building the model from parameters.
#[derive(Debug, Error)]
pub enum ModelError {
    /// A parameter key, value or combination is invalid.
    #[error(transparent)]
    Param(#[from] super::params::ParamError),
    /// The gear geometry is impossible (centre distance, contact ratio).
    #[error("impossible geometry: {0}")]
    Geometry(#[from] GeometryError),
    /// The mesh stiffness model cannot be built from the tooth geometry.
    #[error("mesh stiffness: {0}")]
    MeshStiffness(#[from] super::mesh_stiffness::MeshStiffnessError),
    /// The operating speed, in rpm, is not in (0, 100000].
    #[error("speed {0} rpm is out of range: allowed (0, 100000] rpm")]
    Speed(f64),
}

/// Which flank pair is in contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// δ > b: drive flanks.
    Drive,
    /// |δ| ≤ b: teeth separated.
    Separated,
    /// δ < −b: back (coast) flanks.
    Back,
}

pub use mesh_mode::{MeshMode, GUARD_CONTACT, GUARD_PIECE};

mod mesh_mode;

/// The excitations that depend on time alone, evaluated once per instant: static transmission error
/// e(t) and ė(t) [m, m/s], sin ω t of the two torque fluctuations, and ball 1's (cos, sin) in each
/// bearing. The integrator evaluates several stages at the same instant and reuses them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    /// Static transmission error and its rate (e, ė), in m and m/s.
    pub te: (f64, f64),
    /// sin ω t of the pinion's and the gear's torque fluctuation.
    pub torque_sin: (f64, f64),
    /// (cos, sin) of ball 1's angle in the pinion's and the gear's bearing.
    pub cages: ((f64, f64), (f64, f64)),
}

/// δ, b and their rates and directions at one instant (shared by the mesh force and the guards).
struct Transmission {
    kin: CentreKinematics,
    dte: f64,
    half_backlash: f64,
    dte_dot: f64,
    b_dot: f64,
    gd: [f64; DOF],
    gb: [f64; DOF],
}

/// Everything the mesh contributes at one instant.
#[derive(Debug, Clone, Copy)]
pub struct MeshState {
    /// Centre positions, line of centres and line-of-action angles at this instant.
    pub kin: CentreKinematics,
    /// Dynamic transmission error δ \[m\].
    pub dte: f64,
    /// Dynamic half backlash b \[m\].
    pub half_backlash: f64,
    /// Rates δ̇ and ḃ \[m/s\].
    pub dte_rate: f64,
    /// Rate of the dynamic half backlash ḃ, in m/s.
    pub half_backlash_rate: f64,
    /// Mesh stiffness k_m \[N/m\] and damping c_m \[N s/m\].
    pub stiffness: f64,
    /// Mesh damping c_m, in N s/m.
    pub damping: f64,
    /// Mesh force F \[N\] (positive on the drive flanks).
    pub force: f64,
    /// Generalised direction g (∂(δ ∓ b)/∂q).
    pub direction: [f64; DOF],
    /// Which flank pair is in contact.
    pub contact: Contact,
}

/// The deterministic gear–bearing model at one operating speed.
#[derive(Debug, Clone)]
pub struct GearBearing {
    /// The parameters the model was built from (SI units).
    pub params: ModelParams,
    /// Gear-pair geometry derived from the parameters.
    pub pair: GearPair,
    /// Time-varying mesh stiffness k_m of the pair.
    pub mesh: MeshStiffness,
    /// Pinion speed \[rpm\] and the nominal angular speeds ω_p, ω_g \[rad/s\].
    pub speed_rpm: f64,
    /// Nominal pinion angular speed ω_p, in rad/s.
    pub omega_p: f64,
    /// Nominal gear angular speed ω_g = ω_p z_p / z_g, in rad/s.
    pub omega_g: f64,
    /// Diagonal of the mass matrix M and its inverse.
    pub mass: [f64; DOF],
    inv_mass: [f64; DOF],
    /// c_m = mesh_damping_factor · sqrt(k_m).
    mesh_damping_factor: f64,
    /// Support of the pinion (ball bearing or linear spring).
    pub pinion_support: Support,
    /// Support of the gear (ball bearing or linear spring).
    pub gear_support: Support,
    /// Both supports are ball bearings with the same balls (`Support::ball_pair`): one two-lane loop.
    ball_pair: bool,
    /// The pitch circles' runout offsets; `None` without runout ([`Runout`]).
    pub runout: Option<Runout>,
}

/// One shaft's support as `p.support` decides it: a Hertzian ball bearing with the given radial
/// clearance \[m\] whose cage follows the shaft at `shaft_speed` \[rad/s\], or a linear spring of
/// stiffness `k_lin` \[N/m\]; both with the bearing damping.
fn support_of(p: &ModelParams, k_lin: f64, clearance: f64, shaft_speed: f64) -> Support {
    match p.support {
        SupportModel::HertzBall => Support::Ball {
            bearing: BallBearing::new(
                p.hertz_stiffness,
                clearance,
                p.ball_count.round() as usize,
                p.bearing_inner_radius,
                p.bearing_outer_radius,
                shaft_speed,
            ),
            damping: p.bearing_damping,
        },
        SupportModel::Linear => Support::Linear {
            stiffness: k_lin,
            damping: p.bearing_damping,
        },
    }
}

impl GearBearing {
    /// Builds and validates the model at a pinion speed \[rpm\].
    pub fn new(params: &ModelParams, speed_rpm: f64) -> Result<Self, ModelError> {
        params.validate()?;
        if !(speed_rpm.is_finite() && speed_rpm > 0.0 && speed_rpm <= 1e5) {
            return Err(ModelError::Speed(speed_rpm));
        }
        let p = params;
        let pair = GearPair::new(
            p.pinion_teeth,
            p.gear_teeth,
            p.module,
            p.pressure_angle,
            p.centre_distance,
        )?;
        let mesh = build_mesh_stiffness(p, &pair)?;
        let omega_p = speed_rpm * std::f64::consts::TAU / 60.0;
        let omega_g = omega_p * p.pinion_teeth / p.gear_teeth;
        let j_p = p.pinion_inertia_effective();
        let j_g = p.gear_inertia_effective();
        let m_eq = j_p * j_g / (j_g * pair.r_bp * pair.r_bp + j_p * pair.r_bg * pair.r_bg);
        let support = |k_lin, clearance, shaft_speed| support_of(p, k_lin, clearance, shaft_speed);
        let mass = [
            p.pinion_mass,
            p.pinion_mass,
            j_p,
            p.gear_mass,
            p.gear_mass,
            j_g,
        ];
        Ok(Self {
            params: p.clone(),
            pair,
            mesh,
            speed_rpm,
            omega_p,
            omega_g,
            mass,
            inv_mass: mass.map(|m| 1.0 / m),
            mesh_damping_factor: 2.0 * p.mesh_damping_ratio * m_eq.sqrt(),
            // The pinion turns CCW (+), the gear CW: its cage turns the other way in the x–y frame.
            pinion_support: support(
                p.pinion_support_stiffness,
                p.pinion_bearing_clearance,
                omega_p,
            ),
            gear_support: support(p.gear_support_stiffness, p.gear_bearing_clearance, -omega_g),
            runout: Runout::of(p, (omega_p, omega_g)),
            ball_pair: false,
        }
        .with_ball_pair())
    }

    /// Sets [`Self::ball_pair`] from the supports.
    fn with_ball_pair(self) -> Self {
        Self {
            ball_pair: Support::ball_pair(&self.pinion_support, &self.gear_support).is_some(),
            ..self
        }
    }

    /// Mesh phase [rad of pinion rotation] at time t for relative pinion angle ϑ_p.
    #[inline]
    pub fn mesh_phase(&self, t: f64, rel_theta_p: f64) -> f64 {
        match self.params.mesh_phase {
            MeshPhase::Actual => self.omega_p * t + rel_theta_p,
            MeshPhase::Nominal => self.omega_p * t,
        }
    }

    /// Static transmission error e(t) and its rate.
    #[inline]
    fn static_te(&self, t: f64) -> (f64, f64) {
        let w = self.pair.z_p * self.omega_p;
        let (s, c) = trig::sin_cos(w * t);
        let ea = self.params.te_amplitude();
        (ea * s, ea * w * c)
    }

    /// The time-only excitations at t ([`Excitation`]).
    #[inline]
    pub fn excitation(&self, t: f64) -> Excitation {
        let sp = trig::sin_cos(self.omega_p * t).0;
        // Equal tooth counts: ω_g = ω_p, one sine serves both torques.
        let sg = if self.omega_g == self.omega_p {
            sp
        } else {
            trig::sin_cos(self.omega_g * t).0
        };
        Excitation {
            te: self.static_te(t),
            torque_sin: (sp, sg),
            cages: self.cages(t),
        }
    }

    /// [`Self::excitation`] at N instants at once (bit-identical to N calls): each sinusoid is
    /// evaluated for all instants in one vectorised `trig::sin_cos_lanes`.
    #[inline]
    pub fn excitations<const N: usize>(&self, times: &[f64; N]) -> [Excitation; N] {
        let wave = |w: f64| trig::sin_cos_lanes(times.map(|t| w * t));
        let torque_p = wave(self.omega_p).0;
        let torque_g = if self.omega_g == self.omega_p {
            torque_p
        } else {
            wave(self.omega_g).0
        };
        let w_te = self.pair.z_p * self.omega_p;
        let (te_sin, te_cos) = wave(w_te);
        let ea = self.params.te_amplitude();
        let cage = |support: &Support| match support.cage_speed() {
            Some(w) => {
                let (s, c) = wave(w);
                (c, s)
            }
            None => ([1.0; N], [0.0; N]),
        };
        let cage_p = cage(&self.pinion_support);
        let cage_g = if self.mirrored_cages() {
            (cage_p.0, cage_p.1.map(|s| -s))
        } else {
            cage(&self.gear_support)
        };
        std::array::from_fn(|i| Excitation {
            te: (ea * te_sin[i], ea * w_te * te_cos[i]),
            torque_sin: (torque_p[i], torque_g[i]),
            cages: ((cage_p.0[i], cage_p.1[i]), (cage_g.0[i], cage_g.1[i])),
        })
    }

    /// Whether the gear's cage turns back at the pinion cage's rate (equal bearings): its ball 1 is
    /// then the pinion's mirrored in x.
    #[inline]
    fn mirrored_cages(&self) -> bool {
        matches!(
            (self.pinion_support.cage_speed(), self.gear_support.cage_speed()),
            (Some(wp), Some(wg)) if wg == -wp
        )
    }

    /// The excitations of the statics: no e(t), mean torques, the cages where they are at t.
    fn static_excitation(&self, t: f64) -> Excitation {
        Excitation {
            te: (0.0, 0.0),
            torque_sin: (0.0, 0.0),
            cages: self.cages(t),
        }
    }

    /// δ (eq 13, with the static TE (e, ė)) and b (eq 15) for positions q \[m\]; also returns ė.
    #[inline(always)]
    fn dte_and_backlash(
        &self,
        q: &[f64; DOF],
        kin: &CentreKinematics,
        te: (f64, f64),
    ) -> (f64, f64, f64) {
        let dte = (q[0] - q[3]) * kin.sin_psi + (q[1] - q[4]) * kin.cos_psi + self.pair.r_bp * q[2]
            - self.pair.r_bg * q[5]
            - te.0;
        (
            dte,
            self.pair.half_backlash_at(self.params.half_backlash, kin),
            te.1,
        )
    }

    /// Mesh state at time t for positions q and velocities v (relative angles).
    ///
    /// `stiffness` overrides k_m (statics uses the period-mean stiffness); `with_te` switches e(t).
    #[inline]
    pub fn mesh_state(
        &self,
        t: f64,
        q: &[f64; DOF],
        v: &[f64; DOF],
        stiffness: Option<f64>,
        with_te: bool,
    ) -> Result<MeshState, GeometryError> {
        let te = if with_te {
            self.static_te(t)
        } else {
            (0.0, 0.0)
        };
        self.mesh_state_in(t, q, v, stiffness, te, None)
    }

    /// [`Self::transmission`] at time t: with runout, at the pitch-circle centres ([`Runout`]).
    #[inline(always)]
    fn transmission_at(
        &self,
        t: f64,
        q: &[f64; DOF],
        v: &[f64; DOF],
        te: (f64, f64),
    ) -> Result<Transmission, GeometryError> {
        match &self.runout {
            None => self.transmission(q, v, te),
            Some(r) => {
                let (qc, vc) = r.pitch_centres(t, q, v);
                self.transmission(&qc, &vc, te)
            }
        }
    }

    /// The positions the mesh sees at time t: the shaft centres moved by the runout offsets.
    #[inline(always)]
    fn mesh_positions(&self, t: f64, q: &[f64; DOF]) -> [f64; DOF] {
        match &self.runout {
            None => *q,
            Some(r) => r.pitch_centres(t, q, &[0.0; DOF]).0,
        }
    }

    /// δ, b, their rates and the generalised directions ∇δ, ∇b at (q, v) with static TE (e, ė)
    /// (`mesh_gradient = frozen` drops the G_ψ and ∇b terms).
    #[inline(always)]
    fn transmission(
        &self,
        q: &[f64; DOF],
        v: &[f64; DOF],
        te: (f64, f64),
    ) -> Result<Transmission, GeometryError> {
        let kin = CentreKinematics::new(&self.pair, q[0], q[1], q[3], q[4])?;
        let (sp, cp) = (kin.sin_psi, kin.cos_psi);
        let (dte, half_backlash, e_dot) = self.dte_and_backlash(q, &kin, te);
        let mut gd = [sp, cp, self.pair.r_bp, -sp, -cp, -self.pair.r_bg];
        let mut gb = [0.0; DOF];
        if self.params.mesh_gradient == MeshGradient::Full {
            let g_psi = (q[0] - q[3]) * cp - (q[1] - q[4]) * sp;
            let ta = kin.tan_alpha;
            let db = self.pair.base_radius_sum() * ta * ta;
            for (i, idx) in [0usize, 1, 3, 4].into_iter().enumerate() {
                gd[idx] += g_psi * kin.grad_psi[i];
                gb[idx] = db * kin.grad_alpha[i];
            }
        }
        let dot = |g: &[f64; DOF]| g.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        Ok(Transmission {
            kin,
            dte,
            half_backlash,
            dte_dot: dot(&gd) - e_dot,
            b_dot: dot(&gb),
            gd,
            gb,
        })
    }

    /// As [`Self::mesh_state`], with the static TE given as (e, ė) and the mesh piece and flank
    /// contact held at `mode` (each formula continued past the switch) instead of read from the state.
    #[inline(always)]
    pub fn mesh_state_in(
        &self,
        t: f64,
        q: &[f64; DOF],
        v: &[f64; DOF],
        stiffness: Option<f64>,
        te: (f64, f64),
        mode: Option<MeshMode>,
    ) -> Result<MeshState, GeometryError> {
        let Transmission {
            kin,
            dte,
            half_backlash,
            dte_dot,
            b_dot,
            gd,
            gb,
        } = self.transmission_at(t, q, v, te)?;
        // A match rather than `unwrap_or_else`: the lookup is then inlined into the right-hand side.
        let k = match (stiffness, mode) {
            (Some(k), _) => k,
            (None, Some(m)) => {
                self.mesh
                    .stiffness_on(m.piece, self.mesh_phase(t, q[2]), kin.centre_distance_m)
            }
            (None, None) => self
                .mesh
                .stiffness(self.mesh_phase(t, q[2]), kin.centre_distance_m),
        };
        let c = self.mesh_damping_factor * k.sqrt();
        let contact = mode.map_or_else(|| Contact::at(dte, half_backlash), |m| m.contact);
        let (force, sign) = match contact {
            Contact::Drive => (k * (dte - half_backlash) + c * (dte_dot - b_dot), -1.0),
            Contact::Back => (k * (dte + half_backlash) + c * (dte_dot + b_dot), 1.0),
            Contact::Separated => (0.0, 0.0),
        };
        let mut direction = [0.0; DOF];
        for i in 0..DOF {
            direction[i] = gd[i] + sign * gb[i];
        }
        Ok(MeshState {
            kin,
            dte,
            half_backlash,
            dte_rate: dte_dot,
            half_backlash_rate: b_dot,
            stiffness: k,
            damping: c,
            force,
            direction,
            contact,
        })
    }

    /// Generalised forces (right-hand side of eq 4 minus C q̇ terms included) at time t.
    ///
    /// With `statics`, the torques are their means, e(t) = 0, damping and unbalance are off and k_m
    /// is the period-mean stiffness at the current centre distance.
    #[inline(always)]
    pub fn generalized_force(
        &self,
        t: f64,
        q: &[f64; DOF],
        v: &[f64; DOF],
        statics: bool,
        mode: Option<MeshMode>,
    ) -> Result<([f64; DOF], MeshState), GeometryError> {
        let ex = if statics {
            self.static_excitation(t)
        } else {
            self.excitation(t)
        };
        self.generalized_force_with(t, q, v, statics, mode, &ex)
    }

    /// As [`Self::generalized_force`], with the time-only excitations at t given.
    #[inline(always)]
    pub fn generalized_force_with(
        &self,
        t: f64,
        q: &[f64; DOF],
        v: &[f64; DOF],
        statics: bool,
        mode: Option<MeshMode>,
        ex: &Excitation,
    ) -> Result<([f64; DOF], MeshState), GeometryError> {
        let p = &self.params;
        let stiffness = if statics {
            let qm = self.mesh_positions(t, q);
            let l =
                CentreKinematics::new(&self.pair, qm[0], qm[1], qm[3], qm[4])?.centre_distance_m;
            Some(self.mesh.mean_stiffness_interpolated(l))
        } else {
            None
        };
        let ms = self.mesh_state_in(t, q, v, stiffness, ex.te, mode)?;
        let mut f = ms.direction.map(|g| -ms.force * g);
        let (tp, tg) = (
            p.pinion_torque_mean + p.pinion_torque_amplitude * ex.torque_sin.0,
            p.gear_torque_mean + p.gear_torque_amplitude * ex.torque_sin.1,
        );
        f[1] -= self.mass[0] * p.gravity;
        f[4] -= self.mass[3] * p.gravity;
        f[2] += tp;
        f[5] -= tg;
        let (vs_p, vs_g) = if statics {
            ([0.0; 2], [0.0; 2])
        } else {
            ([v[0], v[1]], [v[3], v[4]])
        };
        let [(bpx, bpy), (bgx, bgy)] = self.support_forces(ex.cages, q, vs_p, vs_g);
        f[0] += bpx;
        f[1] += bpy;
        f[3] += bgx;
        f[4] += bgy;
        if !statics && (p.pinion_eccentricity != 0.0 || p.gear_eccentricity != 0.0) {
            let wp = self.omega_p + v[2];
            let wg = self.omega_g + v[5];
            let phi_p = self.omega_p * t + q[2] + p.pinion_unbalance_phase;
            let phi_g = self.omega_g * t + q[5] + p.gear_unbalance_phase;
            let up = self.mass[0] * p.pinion_eccentricity * wp * wp;
            let ug = self.mass[3] * p.gear_eccentricity * wg * wg;
            let (sin_p, cos_p) = trig::sin_cos(phi_p);
            let (sin_g, cos_g) = trig::sin_cos(phi_g);
            f[0] += up * cos_p;
            f[1] += up * sin_p;
            f[3] += ug * cos_g;
            f[4] -= ug * sin_g;
        }
        Ok((f, ms))
    }

    /// Forces of the pinion's and the gear's support on their gears \[N\] (`Support::force_with_cage`)
    /// at positions q with journal velocities `v_p`, `v_g`; two ball bearings with the same balls
    /// are evaluated in one two-lane loop (`bearing::hertz_force_pair`, bit-identical).
    #[inline(always)]
    fn support_forces(
        &self,
        cages: ((f64, f64), (f64, f64)),
        q: &[f64; DOF],
        v_p: [f64; 2],
        v_g: [f64; 2],
    ) -> [(f64, f64); 2] {
        let elastic = self.support_elastic_forces(cages, q);
        [
            self.pinion_support.reaction(elastic[0], v_p[0], v_p[1]),
            self.gear_support.reaction(elastic[1], v_g[0], v_g[1]),
        ]
    }

    /// Elastic reactions F_b of the pinion's and the gear's support \[N\]
    /// (`Support::elastic_force_with_cage`), with ball 1's (cos, sin) of each given.
    #[inline(always)]
    pub fn support_elastic_forces(
        &self,
        (cage_p, cage_g): ((f64, f64), (f64, f64)),
        q: &[f64; DOF],
    ) -> [(f64, f64); 2] {
        let (sp, sg) = (&self.pinion_support, &self.gear_support);
        match (sp, sg) {
            (Support::Ball { bearing: bp, .. }, Support::Ball { bearing: bg, .. })
                if self.ball_pair =>
            {
                hertz_force_pair([bp, bg], [cage_p, cage_g], [(q[0], q[1]), (q[3], q[4])])
            }
            _ => [
                sp.elastic_force_with_cage(cage_p, q[0], q[1]),
                sg.elastic_force_with_cage(cage_g, q[3], q[4]),
            ],
        }
    }

    /// (cos, sin) of ball 1 of the pinion and the gear bearing at time t: one `sin_cos` when the gear's
    /// cage turns back at the pinion cage's rate (equal bearings).
    #[inline]
    pub fn cages(&self, t: f64) -> ((f64, f64), (f64, f64)) {
        let cage_p = self.pinion_support.cage(t);
        let cage_g = if self.mirrored_cages() {
            (cage_p.0, -cage_p.1)
        } else {
            self.gear_support.cage(t)
        };
        (cage_p, cage_g)
    }

    /// State derivative: y = [q; v] (relative angles), dy = [v; M⁻¹ F]; the mesh mode is read from
    /// the state, or held at `mode`.
    #[inline]
    pub fn rhs(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: Option<MeshMode>,
        dy: &mut [f64; 2 * DOF],
    ) -> Result<(), GeometryError> {
        self.rhs_with(t, y, mode, &self.excitation(t), dy)
    }

    /// As [`Self::rhs`], with the time-only excitations at t given.
    #[inline]
    pub fn rhs_with(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: Option<MeshMode>,
        ex: &Excitation,
        dy: &mut [f64; 2 * DOF],
    ) -> Result<(), GeometryError> {
        self.derivative(t, y, mode, ex, dy).map(|_| ())
    }

    /// As [`Self::rhs_with`] with the mesh mode held at `mode`, also returning the guards of `mode` at
    /// (t, y) (one evaluation of the kinematics for both).
    #[inline]
    pub fn rhs_and_guards(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: MeshMode,
        ex: &Excitation,
        dy: &mut [f64; 2 * DOF],
    ) -> Result<[(f64, f64); 2], GeometryError> {
        let ms = self.derivative(t, y, Some(mode), ex, dy)?;
        let (q, v) = split_state(y);
        Ok(self.guards_of(
            t,
            q,
            v,
            mode,
            &ms.kin,
            (ms.dte, ms.half_backlash),
            (ms.dte_rate, ms.half_backlash_rate),
        ))
    }

    /// dy = [v; M⁻¹ F] at (t, y), returning the mesh state it used.
    #[inline(always)]
    fn derivative(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: Option<MeshMode>,
        ex: &Excitation,
        dy: &mut [f64; 2 * DOF],
    ) -> Result<MeshState, GeometryError> {
        let (q, v) = split_state(y);
        let (f, ms) = self.generalized_force_with(t, q, v, false, mode, ex)?;
        for i in 0..DOF {
            dy[i] = v[i];
            dy[DOF + i] = f[i] * self.inv_mass[i];
        }
        Ok(ms)
    }

    /// The period-mean mesh stiffness at the nominal centre distance \[N/m\].
    pub fn mean_mesh_stiffness(&self, centre_distance_m: f64) -> f64 {
        self.mesh.mean_stiffness(centre_distance_m)
    }
}

/// Positions q and velocities v of the state y = [q; v].
#[inline(always)]
pub fn split_state(y: &[f64; 2 * DOF]) -> (&[f64; DOF], &[f64; DOF]) {
    let (q, v) = y.split_at(DOF);
    (
        q.try_into().expect("6 positions"),
        v.try_into().expect("6 velocities"),
    )
}

/// Builds the mesh stiffness model selected by `mesh_stiffness`.
pub fn build_mesh_stiffness(p: &ModelParams, pair: &GearPair) -> Result<MeshStiffness, ModelError> {
    let err = ModelError::MeshStiffness;
    match p.mesh_stiffness {
        MeshStiffnessModel::Constant => {
            MeshStiffness::constant(p.constant_mesh_stiffness).map_err(err)
        }
        MeshStiffnessModel::SquareWave => MeshStiffness::square_wave(
            pair,
            p.face_width,
            p.youngs_modulus,
            p.square_wave_amplitude_ratio,
        )
        .map_err(err),
        MeshStiffnessModel::PotentialEnergy => MeshStiffness::potential_energy(
            pair,
            &ToothStiffnessInputs {
                youngs_pa: p.youngs_modulus,
                poisson: p.poisson_ratio,
                face_width_m: p.face_width,
                bore_radius_p_m: p.bore_radius,
                bore_radius_g_m: p.bore_radius,
            },
            &PemSettings::default(),
        )
        .map_err(err),
    }
}
