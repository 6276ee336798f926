//! A small builder for clarabel conic programs.
//!
//! Clarabel solves
//!
//! ```text
//!   minimise  ½ xᵀP x + qᵀx   subject to   A x + s = b,   s ∈ K = K₁ × … × K_r
//! ```
//!
//! Every cone constraint is written here as "an affine expression `e(x) = c·x + d` lies in the cone",
//! which clarabel receives as the row `−c` of `A` and the entry `d` of `b` (so that `s = b − A x = e(x)`).
//! All non-negative rows are gathered into one `NonnegativeConeT` block placed first; the 3-dimensional
//! exponential and power cones follow in the order they were added.
//!
//! Cone conventions (Clarabel.rs documentation):
//! * exponential cone `K_exp = cl{(x, y, z) : y > 0, y·e^(x/y) ≤ z}`;
//! * power cone `K_pow(α) = {(x, y, z) : x^α·y^(1−α) ≥ |z|, x ≥ 0, y ≥ 0}`, `0 < α < 1`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

/// An affine expression `Σ coef·x[var] + constant`.
#[derive(Debug, Clone, Default)]
pub(crate) struct Affine {
    pub terms: Vec<(usize, f64)>,
    pub constant: f64,
}

impl Affine {
    /// The constant expression `c`.
    pub fn constant(c: f64) -> Self {
        Affine {
            terms: Vec::new(),
            constant: c,
        }
    }
    /// The expression `coef·x[var]`.
    pub fn var(var: usize, coef: f64) -> Self {
        Affine {
            terms: vec![(var, coef)],
            constant: 0.0,
        }
    }
    /// Adds `coef·x[var]`.
    pub fn plus(mut self, var: usize, coef: f64) -> Self {
        self.terms.push((var, coef));
        self
    }
    /// Adds a constant.
    pub fn plus_const(mut self, c: f64) -> Self {
        self.constant += c;
        self
    }
}

#[derive(Debug, Clone, Copy)]
enum Cone3 {
    Exp,
    Pow(f64),
}

/// Accumulates variables, a linear objective and cone constraints.
#[derive(Debug, Default)]
pub(crate) struct ConicBuilder {
    q: Vec<f64>,
    /// Upper-triangle entries `(row, col, value)` of `P`, `row ≤ col`.
    p_upper: Vec<(usize, usize, f64)>,
    nonneg: Vec<Affine>,
    cones3: Vec<(Cone3, [Affine; 3])>,
}

/// Assembled clarabel data.
pub(crate) struct ConicProgram {
    pub p: CscMatrix<f64>,
    pub q: Vec<f64>,
    pub a: CscMatrix<f64>,
    pub b: Vec<f64>,
    pub cones: Vec<SupportedConeT<f64>>,
}

impl ConicBuilder {
    /// Adds a variable with objective coefficient `obj`; returns its index.
    pub fn new_var(&mut self, obj: f64) -> usize {
        self.q.push(obj);
        self.q.len() - 1
    }
    /// Number of variables so far.
    pub fn n_vars(&self) -> usize {
        self.q.len()
    }
    /// Adds `e(x) ≥ 0`; returns the row index inside the non-negative block (which is also the row
    /// index in the assembled `A`, since that block comes first).
    pub fn nonneg(&mut self, e: Affine) -> usize {
        self.nonneg.push(e);
        self.nonneg.len() - 1
    }
    /// Adds `coef` to the objective coefficient of `var`.
    pub fn add_linear(&mut self, var: usize, coef: f64) {
        self.q[var] += coef;
    }
    /// Adds the quadratic term `½ xᵀ H x` over the variables `vars` (`H` symmetric, dense).
    pub fn add_quadratic(&mut self, vars: &[usize], h: &[Vec<f64>]) {
        for (a, &va) in vars.iter().enumerate() {
            for (b, &vb) in vars.iter().enumerate() {
                let (r, c) = (va.min(vb), va.max(vb));
                // each off-diagonal pair appears twice in the double loop; keep the upper copy only
                if a <= b && h[a][b] != 0.0 {
                    self.p_upper.push((r, c, h[a][b]));
                }
            }
        }
    }
    /// Adds `(e₀, e₁, e₂) ∈ K_exp`.
    pub fn exp_cone(&mut self, e: [Affine; 3]) {
        self.cones3.push((Cone3::Exp, e));
    }
    /// Adds `(e₀, e₁, e₂) ∈ K_pow(α)`.
    pub fn pow_cone(&mut self, alpha: f64, e: [Affine; 3]) {
        self.cones3.push((Cone3::Pow(alpha), e));
    }

    /// Assembles `P` (upper triangle), `q`, `A`, `b` and the cone list.
    pub fn build(self) -> ConicProgram {
        let n = self.q.len();
        let mut rows: Vec<&Affine> = self.nonneg.iter().collect();
        let mut cones = Vec::with_capacity(1 + self.cones3.len());
        if !self.nonneg.is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(self.nonneg.len()));
        }
        for (kind, es) in &self.cones3 {
            rows.extend(es.iter());
            cones.push(match kind {
                Cone3::Exp => SupportedConeT::ExponentialConeT(),
                Cone3::Pow(alpha) => SupportedConeT::PowerConeT(*alpha),
            });
        }
        let m = rows.len();
        let mut ii = Vec::new();
        let mut jj = Vec::new();
        let mut vv = Vec::new();
        let mut b = Vec::with_capacity(m);
        for (r, e) in rows.iter().enumerate() {
            for &(var, coef) in &e.terms {
                if coef != 0.0 {
                    ii.push(r);
                    jj.push(var);
                    vv.push(-coef);
                }
            }
            b.push(e.constant);
        }
        let a = CscMatrix::new_from_triplets(m, n, ii, jj, vv);
        let p = if self.p_upper.is_empty() {
            CscMatrix::zeros((n, n))
        } else {
            let (pi, pj, pv) = self.p_upper.iter().fold(
                (Vec::new(), Vec::new(), Vec::new()),
                |(mut i, mut j, mut v), &(r, c, x)| {
                    i.push(r);
                    j.push(c);
                    v.push(x);
                    (i, j, v)
                },
            );
            CscMatrix::new_from_triplets(n, n, pi, pj, pv)
        };
        ConicProgram {
            p,
            q: self.q,
            a,
            b,
            cones,
        }
    }
}
