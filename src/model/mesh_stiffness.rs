//! Mesh stiffness (temporary stand-in while the potential-energy implementation is written on its branch).

use super::geometry::GearPair;

#[derive(Debug, Clone)]
pub enum MeshStiffness {
    Constant(f64),
    SquareWave {
        pair: GearPair,
        mean: f64,
        amplitude_ratio: f64,
    },
}

impl MeshStiffness {
    #[inline]
    pub fn stiffness(&self, phase_rad: f64, centre_distance_m: f64) -> f64 {
        match self {
            MeshStiffness::Constant(k) => *k,
            MeshStiffness::SquareWave {
                pair,
                mean,
                amplitude_ratio,
            } => {
                let eps = pair.contact_ratio(centre_distance_m).unwrap_or(1.5);
                let theta_m = pair.mesh_angle();
                let frac = (phase_rad / theta_m).rem_euclid(1.0);
                let a2 = 2.0 * amplitude_ratio;
                if frac < eps - 1.0 {
                    mean * (1.0 + a2 * (2.0 - eps))
                } else {
                    mean * (1.0 - a2 * (eps - 1.0))
                }
            }
        }
    }

    pub fn mean_stiffness(&self, _centre_distance_m: f64) -> f64 {
        match self {
            MeshStiffness::Constant(k) => *k,
            MeshStiffness::SquareWave { mean, .. } => *mean,
        }
    }
}
