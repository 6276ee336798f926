//! The outputs a study can bound: the natural frequencies `f1_hz`, `f2_hz`, … and the response
//! metrics of [`crate::simulate::metrics::METRICS`], with the labels the report gives them.

use crate::simulate::metrics::metric_spec;

/// Human label of an output name.
pub fn output_label(name: &str) -> String {
    if let Some(i) = name.strip_prefix('f').and_then(|s| s.strip_suffix("_hz")) {
        return format!("natural frequency f{i}");
    }
    metric_spec(name).map_or_else(|| name.to_string(), |m| m.doc.to_string())
}
