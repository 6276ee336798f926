//! What a stage sees of a study: a [`Study`] together with the part of it the stage is about, which
//! is never optional once the view exists. A study's `[analyses]` are optional in the file; the
//! analysis stage takes an [`AnalysisView`], made only for a study that has them
//! ([`Study::analysis_view`]), so that no code of the stage asks "are there analyses?" again.

use super::validate::{Analyses, Study};
use std::ops::Deref;

/// A study with analyses: the study (its model, surrogate settings, failure policy) and its
/// `[analyses]`. Reads as the study itself (`view.surrogate`, `view.model`) and its analyses as
/// `view.analyses`.
#[derive(Debug, Clone, Copy)]
pub struct AnalysisView<'a> {
    /// The whole study.
    pub study: &'a Study,
    /// The study's `[analyses]`.
    pub analyses: &'a Analyses,
}

impl Study {
    /// The view of the analysis stage (`None` for an allocation-only study).
    pub fn analysis_view(&self) -> Option<AnalysisView<'_>> {
        self.analyses.as_ref().map(|analyses| AnalysisView {
            study: self,
            analyses,
        })
    }
}

impl Deref for AnalysisView<'_> {
    type Target = Study;

    fn deref(&self) -> &Study {
        self.study
    }
}
