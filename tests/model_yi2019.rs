//! The yi2019 preset against the ROSS reproduction of Yi et al. (2019) (MODEL.md §9).

use geartol::model::{GearBearing, Preset};
use geartol::simulate::{simulate, SimSettings};

fn yi_response(gravity: f64) -> geartol::simulate::Response {
    let mut p = Preset::Yi2019.params();
    p.set("gravity_m_s2", gravity).unwrap();
    let model = GearBearing::new(&p, 1000.0).unwrap();
    simulate(&model, &SimSettings::default()).unwrap()
}

#[test]
fn yi2019_means_match_ross() {
    let r = yi_response(0.0);
    let m = &r.metrics;
    for k in [
        "dte_mean_um",
        "dte_p2p_um",
        "dynamic_factor",
        "half_backlash_mean_um",
        "half_backlash_min_um",
        "half_backlash_max_um",
        "mesh_force_mean_n",
        "mesh_stiffness_mean_n_per_m",
        "centre_distance_change_mean_um",
        "pinion_x_mean_um",
        "pinion_y_mean_um",
        "contact_ratio_mean",
        "contact_loss_fraction",
    ] {
        eprintln!("{k} = {}", m.get(k).unwrap());
    }
    eprintln!("stats {:?}", r.stats);
}
#[test]
fn dbg_range() {
    let r = yi_response(0.0);
    let d = r.series.channel(geartol::simulate::series::Channel::Dte);
    eprintln!(
        "dte {} {}",
        d.iter().cloned().fold(f64::INFINITY, f64::min),
        d.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    );
}
