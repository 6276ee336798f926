//! Parameter boxes and the affine map to the unit cube (paper eq. 19).
//!
//! A box is a list of named intervals `κ_i ∈ [κ̲_i, κ̄_i]`. With midpoint `c_i = (κ̲_i + κ̄_i)/2` and
//! radius `r_i = (κ̄_i − κ̲_i)/2`,
//!
//! ```text
//! κ_i = c_i + r_i x_i,   x_i ∈ [−1, 1]          (eq. 19, x_i = cos φ_i)
//! x_i = (κ_i − c_i) / r_i
//! ```
//!
//! A *fit* box must have `r_i > 0` for every parameter; a fixed parameter belongs outside the box.
//! Sub-boxes used for bounds (see [`crate::interval::bounds`]) are plain `lo`/`hi` slices and may be
//! degenerate.

use serde::{Deserialize, Serialize};

use super::error::{IntervalError, Result};

/// One named interval parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Param {
    /// Parameter name (unique within a box).
    pub name: String,
    /// Lower bound, in the parameter's own unit.
    pub lo: f64,
    /// Upper bound, in the parameter's own unit.
    pub hi: f64,
}

impl Param {
    /// Midpoint `c = (lo + hi)/2`.
    pub fn centre(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }
    /// Radius `r = (hi − lo)/2`.
    pub fn radius(&self) -> f64 {
        0.5 * (self.hi - self.lo)
    }
}

/// A validated box of named, non-degenerate intervals: the domain of a surrogate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamBox {
    params: Vec<Param>,
    centre: Vec<f64>,
    radius: Vec<f64>,
}

impl ParamBox {
    /// Builds a box from `(name, lo, hi)` triples.
    ///
    /// Errors: [`IntervalError::EmptyBox`], [`IntervalError::EmptyName`],
    /// [`IntervalError::DuplicateName`], [`IntervalError::NonFiniteParameter`],
    /// [`IntervalError::InvertedInterval`], [`IntervalError::ZeroWidth`].
    pub fn new<S: Into<String>>(params: impl IntoIterator<Item = (S, f64, f64)>) -> Result<Self> {
        let params: Vec<Param> = params
            .into_iter()
            .map(|(name, lo, hi)| Param {
                name: name.into(),
                lo,
                hi,
            })
            .collect();
        Self::from_params(params)
    }

    /// Builds a box from [`Param`] values (validated as in [`ParamBox::new`]).
    pub fn from_params(params: Vec<Param>) -> Result<Self> {
        if params.is_empty() {
            return Err(IntervalError::EmptyBox);
        }
        for (index, p) in params.iter().enumerate() {
            if p.name.trim().is_empty() {
                return Err(IntervalError::EmptyName { index });
            }
            if let Some(first) = params[..index].iter().position(|q| q.name == p.name) {
                return Err(IntervalError::DuplicateName {
                    name: p.name.clone(),
                    first,
                    second: index,
                });
            }
            for (what, value) in [("lower bound", p.lo), ("upper bound", p.hi)] {
                if !value.is_finite() {
                    return Err(IntervalError::NonFiniteParameter {
                        param: p.name.clone(),
                        index,
                        what,
                        value,
                    });
                }
            }
            if p.lo > p.hi {
                return Err(IntervalError::InvertedInterval {
                    param: p.name.clone(),
                    index,
                    lo: p.lo,
                    hi: p.hi,
                });
            }
            // `radius() > 0` also rejects intervals so narrow that (hi - lo)/2 underflows.
            if p.lo == p.hi || p.radius() <= 0.0 || !p.radius().is_finite() {
                return Err(IntervalError::ZeroWidth {
                    param: p.name.clone(),
                    index,
                    lo: p.lo,
                    hi: p.hi,
                });
            }
        }
        let centre = params.iter().map(Param::centre).collect();
        let radius = params.iter().map(Param::radius).collect();
        Ok(Self {
            params,
            centre,
            radius,
        })
    }

    /// Box from nominal values and relative deviation rates: `κ_i ∈ [κ_c(1 − r), κ_c(1 + r)]`
    /// (for a negative nominal the bounds are ordered, i.e. `κ_c ± r|κ_c|`).
    ///
    /// A zero nominal or zero rate gives [`IntervalError::ZeroWidth`].
    pub fn from_rates<S: Into<String>>(
        params: impl IntoIterator<Item = (S, f64, f64)>,
    ) -> Result<Self> {
        Self::from_deviation(params, "deviation rate", |nominal, rate| {
            rate * nominal.abs()
        })
    }

    /// Box from nominal values and absolute half-widths: `κ_i ∈ [κ_c − h, κ_c + h]`.
    pub fn from_half_widths<S: Into<String>>(
        params: impl IntoIterator<Item = (S, f64, f64)>,
    ) -> Result<Self> {
        Self::from_deviation(params, "half-width", |_, h| h)
    }

    fn from_deviation<S: Into<String>>(
        params: impl IntoIterator<Item = (S, f64, f64)>,
        what: &'static str,
        half_width: impl Fn(f64, f64) -> f64,
    ) -> Result<Self> {
        let mut out = Vec::new();
        for (index, (name, nominal, dev)) in params.into_iter().enumerate() {
            let name: String = name.into();
            for (w, value) in [("nominal value", nominal), (what, dev)] {
                if !value.is_finite() {
                    return Err(IntervalError::NonFiniteParameter {
                        param: name,
                        index,
                        what: w,
                        value,
                    });
                }
            }
            if dev < 0.0 {
                return Err(IntervalError::NegativeDeviation {
                    param: name,
                    index,
                    what,
                    value: dev,
                });
            }
            let h = half_width(nominal, dev);
            out.push(Param {
                name,
                lo: nominal - h,
                hi: nominal + h,
            });
        }
        Self::from_params(out)
    }

    /// Number of parameters `m`.
    pub fn dim(&self) -> usize {
        self.params.len()
    }

    /// The parameters, in order.
    pub fn params(&self) -> &[Param] {
        &self.params
    }

    /// Parameter names, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.params.iter().map(|p| p.name.as_str())
    }

    /// Index of the parameter called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// Midpoints `c_i`.
    pub fn centre(&self) -> &[f64] {
        &self.centre
    }

    /// Radii `r_i`.
    pub fn radius(&self) -> &[f64] {
        &self.radius
    }

    /// Lower bounds.
    pub fn lower(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.lo).collect()
    }

    /// Upper bounds.
    pub fn upper(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.hi).collect()
    }

    /// Physical → unit: `x_i = (κ_i − c_i)/r_i`. No allocation.
    ///
    /// `kappa` and `x` must both have length `dim()` (checked in debug builds only: hot path).
    #[inline]
    pub fn to_unit_into(&self, kappa: &[f64], x: &mut [f64]) {
        debug_assert_eq!(kappa.len(), self.dim());
        debug_assert_eq!(x.len(), self.dim());
        for i in 0..self.dim() {
            x[i] = (kappa[i] - self.centre[i]) / self.radius[i];
        }
    }

    /// Unit → physical: `κ_i = c_i + r_i x_i` (eq. 19). No allocation.
    #[inline]
    pub fn to_physical_into(&self, x: &[f64], kappa: &mut [f64]) {
        debug_assert_eq!(kappa.len(), self.dim());
        debug_assert_eq!(x.len(), self.dim());
        for i in 0..self.dim() {
            kappa[i] = self.centre[i] + self.radius[i] * x[i];
        }
    }

    /// Physical → unit, checked and allocating.
    pub fn to_unit(&self, kappa: &[f64]) -> Result<Vec<f64>> {
        self.check_len("physical point", kappa.len())?;
        let mut x = vec![0.0; self.dim()];
        self.to_unit_into(kappa, &mut x);
        Ok(x)
    }

    /// Unit → physical, checked and allocating.
    pub fn to_physical(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.check_len("unit point", x.len())?;
        let mut k = vec![0.0; self.dim()];
        self.to_physical_into(x, &mut k);
        Ok(k)
    }

    /// Whether `kappa` lies in the box (with a relative slack of `1e-12` of the radius).
    pub fn contains(&self, kappa: &[f64]) -> bool {
        kappa.len() == self.dim()
            && self.params.iter().zip(kappa).all(|(p, &k)| {
                let slack = 1e-12 * p.radius();
                k >= p.lo - slack && k <= p.hi + slack
            })
    }

    /// Checks that `[lo, hi]` (physical) is a valid sub-box of this box and writes its unit-cube
    /// image into `ulo`, `uhi`. Degenerate (zero-width) sub-box intervals are allowed.
    ///
    /// A relative slack of `1e-9` of the radius absorbs round-off at the faces; the unit bounds are
    /// clamped to [−1, 1].
    pub fn sub_box_to_unit(
        &self,
        lo: &[f64],
        hi: &[f64],
        ulo: &mut [f64],
        uhi: &mut [f64],
    ) -> Result<()> {
        self.check_len("sub-box lower bounds", lo.len())?;
        self.check_len("sub-box upper bounds", hi.len())?;
        for (i, p) in self.params.iter().enumerate() {
            let (l, h) = (lo[i], hi[i]);
            if !l.is_finite() || !h.is_finite() {
                return Err(IntervalError::NonFiniteParameter {
                    param: p.name.clone(),
                    index: i,
                    what: if l.is_finite() {
                        "sub-box upper bound"
                    } else {
                        "sub-box lower bound"
                    },
                    value: if l.is_finite() { h } else { l },
                });
            }
            if l > h {
                return Err(IntervalError::InvertedInterval {
                    param: p.name.clone(),
                    index: i,
                    lo: l,
                    hi: h,
                });
            }
            let slack = 1e-9 * p.radius();
            if l < p.lo - slack || h > p.hi + slack {
                return Err(IntervalError::SubBoxOutside {
                    param: p.name.clone(),
                    index: i,
                    lo: l,
                    hi: h,
                    fit_lo: p.lo,
                    fit_hi: p.hi,
                });
            }
            ulo[i] = ((l - self.centre[i]) / self.radius[i]).clamp(-1.0, 1.0);
            uhi[i] = ((h - self.centre[i]) / self.radius[i]).clamp(-1.0, 1.0);
        }
        Ok(())
    }

    pub(crate) fn check_len(&self, what: &'static str, got: usize) -> Result<()> {
        if got != self.dim() {
            return Err(IntervalError::LengthMismatch {
                what,
                expected: self.dim(),
                got,
            });
        }
        Ok(())
    }
}
