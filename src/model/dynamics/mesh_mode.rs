//! The mesh mode of the switched integration (`simulate::switched_rk`): which piece of the mesh
//! cycle k_m is on and which flanks are in contact, the guards that say when either changes, and
//! the mode that follows.
//!
//! ```text
//! piece guard    u_s(L) − u (double-contact piece),  1 − u (single),  u = φ/θ_m − period  [periods]
//! contact guard  δ − b (drive flanks),  −δ − b (back flanks),  b − |δ| (separated)        [m]
//! ```
//!
//! Each guard comes with its time rate (−φ̇/θ_m; δ̇ ∓ ḃ), which lets the integrator notice a guard
//! that dips below zero and recovers within one step.

use super::{Contact, GearBearing, DOF};
use crate::model::geometry::{CentreKinematics, GeometryError};
use crate::model::mesh_stiffness::MeshPiece;
use crate::model::params::MeshPhase;

impl Contact {
    /// The flank contact at transmission error δ and half backlash b.
    #[inline]
    pub fn at(dte: f64, half_backlash: f64) -> Self {
        if dte > half_backlash {
            Contact::Drive
        } else if dte < -half_backlash {
            Contact::Back
        } else {
            Contact::Separated
        }
    }
}

/// The contact guard of `contact` and its rate from (δ, b) and (δ̇, ḃ) \[m, m/s\].
#[inline(always)]
fn contact_guard(contact: Contact, (d, b): (f64, f64), (dd, db): (f64, f64)) -> (f64, f64) {
    match contact {
        Contact::Drive => (d - b, dd - db),
        Contact::Back => (-d - b, -dd - db),
        Contact::Separated if d >= 0.0 => (b - d, db - dd),
        Contact::Separated => (b + d, db + dd),
    }
}

/// The discrete state of the mesh: the piece of the mesh cycle (k_m is smooth on it) and the flank
/// contact (the mesh force formula). The integrator holds it fixed within a step and switches it
/// where a guard of [`GearBearing::mode_guards`] crosses zero (`simulate::switched_rk`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshMode {
    /// The piece of the mesh cycle (k_m is smooth on it).
    pub piece: MeshPiece,
    /// The flank pair in contact (selects the mesh force formula).
    pub contact: Contact,
}

/// Guard indices of [`GearBearing::mode_guards`].
pub const GUARD_PIECE: usize = 0;
/// Guard index of the flank-contact switch (δ ∓ b crossing zero).
pub const GUARD_CONTACT: usize = 1;

impl GearBearing {
    /// The mesh mode at time t and positions q, as [`Self::mesh_state`] reads it.
    pub fn mesh_mode(&self, t: f64, q: &[f64; DOF]) -> Result<MeshMode, GeometryError> {
        let q = &self.mesh_positions(t, q);
        let kin = CentreKinematics::new(&self.pair, q[0], q[1], q[3], q[4])?;
        let (dte, b, _) = self.dte_and_backlash(q, &kin, self.static_te(t));
        Ok(MeshMode {
            piece: self
                .mesh
                .piece_at(self.mesh_phase(t, q[2]), kin.centre_distance_m),
            contact: Contact::at(dte, b),
        })
    }

    /// Guards of `mode` at (t, q, v), with the static TE (e, ė) at t given, and their time rates, each value ≥ 0 while the mode holds:
    /// [`GUARD_PIECE`] the distance to the end of the mesh piece [mesh periods], [`GUARD_CONTACT`] the
    /// distance to the contact switch (δ − b on the drive flanks, −δ − b on the back flanks,
    /// b − |δ| when separated) \[m\].
    #[inline]
    pub fn mode_guards(
        &self,
        t: f64,
        q: &[f64; DOF],
        v: &[f64; DOF],
        mode: MeshMode,
        te: (f64, f64),
    ) -> Result<[(f64, f64); 2], GeometryError> {
        let tr = self.transmission_at(t, q, v, te)?;
        let rates = (tr.dte_dot, tr.b_dot);
        Ok(self.guards_of(t, q, v, mode, &tr.kin, (tr.dte, tr.half_backlash), rates))
    }

    /// The value of guard `which` of `mode` at (t, q), with the static TE at t given: equal to
    /// `mode_guards(..)[which].0` bit for bit, without the rates (a root search needs none) and,
    /// for [`GUARD_PIECE`], from the centre distance alone.
    #[inline(always)]
    pub fn mode_guard(
        &self,
        t: f64,
        q: &[f64; DOF],
        mode: MeshMode,
        te: (f64, f64),
        which: usize,
    ) -> Result<f64, GeometryError> {
        let qm = &self.mesh_positions(t, q);
        if which == GUARD_PIECE {
            let l = CentreKinematics::centre_distance(&self.pair, qm[0], qm[1], qm[3], qm[4])?;
            return Ok(self
                .mesh
                .piece_guard(mode.piece, self.mesh_phase(t, q[2]), l));
        }
        let kin = CentreKinematics::new(&self.pair, qm[0], qm[1], qm[3], qm[4])?;
        let (d, b, _) = self.dte_and_backlash(qm, &kin, te);
        Ok(contact_guard(mode.contact, (d, b), (0.0, 0.0)).0)
    }

    /// The guards from the transmission quantities (δ, b) and their rates at (t, q, v).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn guards_of(
        &self,
        t: f64,
        q: &[f64; DOF],
        v: &[f64; DOF],
        mode: MeshMode,
        kin: &CentreKinematics,
        (d, b): (f64, f64),
        (dd, db): (f64, f64),
    ) -> [(f64, f64); 2] {
        let phase = self.mesh_phase(t, q[2]);
        let piece = self
            .mesh
            .piece_guard(mode.piece, phase, kin.centre_distance_m);
        // The phase advances at ω_p (+ ϑ̇_p): the piece guard falls at that rate in periods.
        let phase_rate = match self.params.mesh_phase {
            MeshPhase::Actual => self.omega_p + v[2],
            MeshPhase::Nominal => self.omega_p,
        };
        let piece_rate = -phase_rate / self.pair.mesh_angle();
        [
            (piece, piece_rate),
            contact_guard(mode.contact, (d, b), (dd, db)),
        ]
    }

    /// The mode after guard `which` of `mode` crossed zero at (t, q).
    pub fn next_mode(
        &self,
        t: f64,
        q: &[f64; DOF],
        mode: MeshMode,
        which: usize,
    ) -> Result<MeshMode, GeometryError> {
        Ok(if which == GUARD_PIECE {
            MeshMode {
                piece: mode.piece.next(),
                ..mode
            }
        } else {
            let contact = match mode.contact {
                Contact::Drive | Contact::Back => Contact::Separated,
                Contact::Separated => {
                    let q = &self.mesh_positions(t, q);
                    let kin = CentreKinematics::new(&self.pair, q[0], q[1], q[3], q[4])?;
                    if self.dte_and_backlash(q, &kin, self.static_te(t)).0 > 0.0 {
                        Contact::Drive
                    } else {
                        Contact::Back
                    }
                }
            };
            MeshMode { contact, ..mode }
        })
    }
}
