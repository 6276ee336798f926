//! Uniformly sampled time series of the steady window, by named channel.
//!
//! Channel names (with units) are a contract: study files choose envelopes by these names and the CSV
//! export writes them as column headers.

use crate::model::dynamics::{Contact, Excitation, GearBearing, DOF};
use crate::model::geometry::GeometryError;

/// One recorded channel: name, unit and what it is.
pub struct ChannelSpec {
    /// Channel name with its unit (e.g. `dte_um`): the key of study-file output channels and of
    /// recorded series.
    pub name: &'static str,
    /// Unit of the recorded values.
    pub unit: &'static str,
    /// What the channel records.
    pub doc: &'static str,
}

macro_rules! channels {
    ($($id:ident = ($name:literal, $unit:literal, $doc:literal)),* $(,)?) => {
        /// Index of each channel in [`CHANNELS`].
        #[allow(non_camel_case_types)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[repr(usize)]
        pub enum Channel { $(#[doc = concat!($doc, " (`", $name, "`, unit ", $unit, ").")] $id),* }
        /// Every channel, in [`Channel`] order.
        pub static CHANNELS: &[ChannelSpec] = &[$(ChannelSpec { name: $name, unit: $unit, doc: $doc }),*];
    };
}

channels! {
    PinionX = ("x_p_um", "µm", "pinion centre displacement x"),
    PinionY = ("y_p_um", "µm", "pinion centre displacement y"),
    GearX = ("x_g_um", "µm", "gear centre displacement x"),
    GearY = ("y_g_um", "µm", "gear centre displacement y"),
    Dte = ("dte_um", "µm", "dynamic transmission error δ"),
    HalfBacklash = ("half_backlash_um", "µm", "dynamic half backlash b (gear clearance)"),
    MeshForce = ("mesh_force_n", "N", "mesh force F"),
    MeshStiffness = ("mesh_stiffness_n_per_m", "N/m", "mesh stiffness k_m"),
    CentreDistance = ("centre_distance_mm", "mm", "centre distance L"),
    PressureAngle = ("pressure_angle_deg", "deg", "operating pressure angle α"),
    DeflectionAngle = ("deflection_angle_deg", "deg", "deflection angle β of the line of centres"),
    ContactRatio = ("contact_ratio", "-", "contact ratio ε(L)"),
    PinionBall1Gap = ("pinion_ball1_gap_um", "µm", "gap of ball 1 to the outer race, pinion bearing"),
    GearBall1Gap = ("gear_ball1_gap_um", "µm", "gap of ball 1 to the outer race, gear bearing"),
    PinionMeanBallGap = ("pinion_mean_ball_gap_um", "µm", "gap averaged over all balls, pinion bearing"),
    PinionBearingForce = ("pinion_bearing_force_n", "N", "elastic reaction of the pinion support |F_b|"),
    GearBearingForce = ("gear_bearing_force_n", "N", "elastic reaction of the gear support |F_b|"),
    ContactState = ("contact_state", "-", "1 drive flanks, 0 separated, −1 back flanks"),
}

impl Channel {
    /// Number of channels.
    pub const COUNT: usize = CHANNELS.len();

    /// Looks a channel up by name.
    pub fn from_name(name: &str) -> Option<Channel> {
        CHANNELS
            .iter()
            .position(|c| c.name == name)
            .map(|i| Self::ALL[i])
    }

    /// The channel's name, unit and description.
    pub fn spec(self) -> &'static ChannelSpec {
        &CHANNELS[self as usize]
    }

    /// Every channel, in index order.
    pub const ALL: [Channel; 18] = [
        Channel::PinionX,
        Channel::PinionY,
        Channel::GearX,
        Channel::GearY,
        Channel::Dte,
        Channel::HalfBacklash,
        Channel::MeshForce,
        Channel::MeshStiffness,
        Channel::CentreDistance,
        Channel::PressureAngle,
        Channel::DeflectionAngle,
        Channel::ContactRatio,
        Channel::PinionBall1Gap,
        Channel::GearBall1Gap,
        Channel::PinionMeanBallGap,
        Channel::PinionBearingForce,
        Channel::GearBearingForce,
        Channel::ContactState,
    ];
}

impl serde::Serialize for Channel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.spec().name)
    }
}

/// The steady-window time series: `t[i]` and `values[channel][i]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimeSeries {
    /// Sample times \[s\].
    pub t: Vec<f64>,
    /// One vector per channel, in [`Channel`] order.
    pub values: Vec<Vec<f64>>,
}

impl TimeSeries {
    /// An empty series with room for `n` samples per channel.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            t: Vec::with_capacity(n),
            values: (0..Channel::COUNT).map(|_| Vec::with_capacity(n)).collect(),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The samples of one channel, in its unit.
    pub fn channel(&self, c: Channel) -> &[f64] {
        &self.values[c as usize]
    }

    /// Records the observables of state (q, v) at time t.
    pub fn push(
        &mut self,
        model: &GearBearing,
        t: f64,
        q: &[f64; DOF],
        v: &[f64; DOF],
    ) -> Result<(), GeometryError> {
        self.push_with(model, &model.excitation(t), t, q, v)
    }

    /// As [`Self::push`], with the time-only excitations `ex` at t given (bit-identical:
    /// [`GearBearing::excitations`] evaluates them for several samples in one vectorised pass).
    pub fn push_with(
        &mut self,
        model: &GearBearing,
        ex: &Excitation,
        t: f64,
        q: &[f64; DOF],
        v: &[f64; DOF],
    ) -> Result<(), GeometryError> {
        let ms = model.mesh_state_in(t, q, v, None, ex.te, None)?;
        let eps = model.pair.contact_ratio(ms.kin.centre_distance_m)?;
        let (cage_p, cage_g) = ex.cages;
        let (sp, sg) = (&model.pinion_support, &model.gear_support);
        let [(fpx, fpy), (fgx, fgy)] = model.support_elastic_forces((cage_p, cage_g), q);
        let row = [
            q[0] * 1e6,
            q[1] * 1e6,
            q[3] * 1e6,
            q[4] * 1e6,
            ms.dte * 1e6,
            ms.half_backlash * 1e6,
            ms.force,
            ms.stiffness,
            ms.kin.centre_distance_m * 1e3,
            ms.kin.alpha_rad.to_degrees(),
            ms.kin.beta_rad().to_degrees(),
            eps,
            sp.ball1_gap_with_cage(cage_p, q[0], q[1]) * 1e6,
            sg.ball1_gap_with_cage(cage_g, q[3], q[4]) * 1e6,
            sp.mean_ball_gap_with_cage(cage_p, q[0], q[1]) * 1e6,
            // sqrt, not hypot: bearing forces are far from overflow or underflow.
            (fpx * fpx + fpy * fpy).sqrt(),
            (fgx * fgx + fgy * fgy).sqrt(),
            match ms.contact {
                Contact::Drive => 1.0,
                Contact::Separated => 0.0,
                Contact::Back => -1.0,
            },
        ];
        self.t.push(t);
        for (col, x) in self.values.iter_mut().zip(row) {
            col.push(x);
        }
        Ok(())
    }

    /// CSV text with a header row naming each channel and its unit.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t_s");
        for c in CHANNELS {
            s.push(',');
            s.push_str(c.name);
        }
        s.push('\n');
        for i in 0..self.len() {
            s.push_str(&format!("{:.9}", self.t[i]));
            for col in &self.values {
                s.push_str(&format!(",{:.9e}", col[i]));
            }
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Preset;

    #[test]
    fn batched_excitations_give_the_rows_of_single_pushes_bit_for_bit() {
        let model = GearBearing::new(&Preset::Song2025.params(), 4000.0).unwrap();
        let times: [f64; 8] = std::array::from_fn(|j| 0.0123 + j as f64 * 3.7e-5);
        let excitations = model.excitations(&times);
        let (mut single, mut batched) = (TimeSeries::default(), TimeSeries::default());
        single.values = vec![Vec::new(); Channel::COUNT];
        batched.values = vec![Vec::new(); Channel::COUNT];
        for (j, (&t, ex)) in times.iter().zip(&excitations).enumerate() {
            // Journals past the clearance (30 µm) so that the bearing forces are not zero.
            let s = j as f64;
            let q = [40e-6, -45e-6 + s * 1e-6, 1e-5, -38e-6, 42e-6, -2e-5];
            let v = [1e-3, -2e-3, 0.1, 3e-3, s * 1e-3, -0.2];
            single.push(&model, t, &q, &v).unwrap();
            batched.push_with(&model, ex, t, &q, &v).unwrap();
        }
        let bits = |s: &TimeSeries| -> Vec<u64> {
            s.values.iter().flatten().map(|x| x.to_bits()).collect()
        };
        assert_eq!(bits(&single), bits(&batched));
        assert!(single.channel(Channel::PinionBearingForce)[0] > 0.0);
    }
}
