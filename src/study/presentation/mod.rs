//! Results turned into the report folder's content: results.json, figures, tables, report.html
//! ([`report_build`]), the allocation's part ([`allocation_report`], [`allocation_review`]), the
//! summary ([`report_summary`]), the speed range's figures ([`speed_range_report`]) and the
//! side-by-side with the paper ([`paper`]), with every bound first held to its output's physical
//! range ([`physical_clip`]); statistics worded from the true-model interval
//! ([`probability_words`]). Reads results only; runs no model and no solver.

pub mod allocation_report;
pub mod allocation_review;
pub mod companion_report;
pub mod drawing_report;
pub mod paper;
pub mod physical_clip;
pub mod price_report;
pub mod probability_words;
pub mod report_build;
pub mod report_summary;
pub mod results_wire;
pub mod speed_range_report;
