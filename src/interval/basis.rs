//! Multivariate Chebyshev bases: multi-index sets, evaluation, derivatives, and exact changes of
//! one-dimensional basis (re-expansion on a sub-interval, conversion to Legendre).
//!
//! A basis of order `k` in `m` unit variables `x ∈ [−1, 1]^m` is a *downward-closed* set `I` of
//! multi-indices `i = (i_1, …, i_m)`:
//!
//! ```text
//! tensor:        I = { i : max_l i_l ≤ k }     (k+1)^m terms
//! total degree:  I = { i : Σ_l i_l ≤ k }       C(m+k, k) terms
//! p(x) = Σ_{i∈I} c_i Π_l T_{i_l}(x_l)
//! ```
//!
//! Terms are stored in lexicographic order (first index slowest), so the constant term is term 0.
//! The coefficients `c_i` are those of the products of `T` *as written*: the halving of eq. 18's
//! constant terms (`2^{−p(i)}`) is already applied by the fit.
//!
//! Chebyshev polynomials and their derivatives follow the three-term recurrences (stable on [−1, 1]):
//!
//! ```text
//! T_0 = 1,  T_1 = x,  T_{n+1} = 2x T_n − T_{n−1}
//! T'_{n+1}  = 2 T_n  + 2x T'_n  − T'_{n−1}
//! T''_{n+1} = 4 T'_n + 2x T''_n − T''_{n−1}
//! ```
//!
//! Evaluation tabulates `T_j(x_l)` per dimension (`m(k+1)` numbers in a caller-owned
//! [`BasisScratch`]) and sums the products over each term's non-zero indices only (`T_0 = 1`),
//! padded to the basis's largest count `w` (at most `m`, at most `k` for total degree):
//! `O(|I|·w)` for the value and gradient and `O(|I|·w²)` with the Hessian, without allocation.

use serde::{Deserialize, Serialize};

use super::error::{IntervalError, Result};
use super::prefix::PrefixTree;

/// Largest supported order.
pub const MAX_ORDER: usize = 64;
/// Largest supported number of basis terms.
pub const MAX_TERMS: usize = 200_000;
const NONE: u32 = u32::MAX;

/// Which multi-indices a basis contains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BasisKind {
    /// Every index `≤ k`: `(k+1)^m` terms (the paper's grid, eq. 18).
    Tensor,
    /// Index sum `≤ k`: `C(m+k, k)` terms; for many parameters.
    TotalDegree,
}

impl BasisKind {
    /// Name for messages.
    pub fn name(self) -> &'static str {
        match self {
            BasisKind::Tensor => "tensor",
            BasisKind::TotalDegree => "total-degree",
        }
    }
}

/// A Chebyshev basis: kind, dimension, order and its enumerated multi-indices.
///
/// Serialised as `(kind, dim, order)`; deserialisation rebuilds the index tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BasisWire", into = "BasisWire")]
pub struct Basis {
    kind: BasisKind,
    dim: usize,
    order: usize,
    /// `n_terms × dim`, row-major.
    indices: Vec<u16>,
    /// `n_terms × dim`: the term whose index is this one's with `i_l + 1`, or `u32::MAX`.
    up: Vec<u32>,
    /// The index set as a prefix tree (grid values by sum factorisation).
    prefix: PrefixTree,
    /// The non-zero entries of every multi-index (point evaluation, see [`NonZeros`]).
    nz: NonZeros,
}

/// The non-zero entries `i_l > 0` of every multi-index, in increasing `l`, as fixed-width rows:
/// row `t` of `at` holds the offsets `l·(k+1) + i_l` of term `t`'s `r_t` factors in the
/// per-dimension tables and row `t` of `var` their variables `l`, both padded at the end (`width`
/// entries per row) with offset 0 (`T_0(x_1) = 1`, `T_0' = T_0'' = 0`) and variable `m`, a slot
/// past the last variable whose gradient and Hessian sums are discarded.
///
/// Point evaluation multiplies only these factors. The skipped ones, like the padding, are
/// `T_0 = 1` exactly, and a product with exactly 1 is exact, so every product, and so every sum,
/// is bit-identical to the one over all `m` factors, at a cost of `width` (at most `k` for total
/// degree) instead of `m` per term. The padding's derivative products are exact zeros, which leave
/// a sum started at `+0` unchanged bit for bit; they land in the discarded slot except for the
/// second derivative of `T_0`/`T_1` factors, added to their own diagonal entry. The fixed width,
/// a compile-time constant in the kernels ([`width_kernels`]), keeps the loops free of
/// data-dependent branches and fully unrolled.
#[derive(Debug, Clone, PartialEq)]
struct NonZeros {
    width: usize,
    at: Vec<u32>,
    var: Vec<u16>,
}

/// Row widths the kernels are compiled for: every width up to 8 and, padded to it, the largest a
/// basis can have ([`MAX_TERMS`] < 2¹⁸ allows a tensor basis of at most 17 variables and a
/// total-degree one of at most 10 non-zero indices per term).
const KERNEL_WIDTHS: [usize; 9] = [1, 2, 3, 4, 5, 6, 7, 8, MAX_WIDTH];
const MAX_WIDTH: usize = 17;

impl NonZeros {
    fn new(indices: &[u16], dim: usize, order: usize) -> Self {
        let non_zero = |idx: &[u16]| idx.iter().filter(|&&i| i > 0).count();
        // at least 1 so that the rows are never empty (order ≥ 1 makes it so anyway)
        let r_max = indices
            .chunks_exact(dim)
            .map(non_zero)
            .max()
            .unwrap_or(0)
            .max(1);
        let width = KERNEL_WIDTHS
            .into_iter()
            .find(|&w| w >= r_max)
            .expect("MAX_TERMS bounds the non-zero indices per term by MAX_WIDTH");
        let mut nz = NonZeros {
            width,
            at: Vec::with_capacity(indices.len() / dim * width),
            var: Vec::with_capacity(indices.len() / dim * width),
        };
        for idx in indices.chunks_exact(dim) {
            let row = nz.at.len();
            for (l, &i) in idx.iter().enumerate().filter(|(_, &i)| i > 0) {
                nz.var.push(l as u16);
                nz.at.push((l * (order + 1) + i as usize) as u32);
            }
            let pad = width - (nz.at.len() - row);
            nz.at.extend(std::iter::repeat_n(0, pad));
            nz.var.extend(std::iter::repeat_n(dim as u16, pad));
        }
        nz
    }
}

/// The `n` multi-indices of the set in lexicographic order (last index fastest), `n × dim`
/// row-major.
fn enumerate_indices(kind: BasisKind, dim: usize, order: usize, n: usize) -> Vec<u16> {
    let mut indices = Vec::with_capacity(n * dim);
    let mut cur = vec![0usize; dim];
    loop {
        indices.extend(cur.iter().map(|&v| v as u16));
        // Lexicographic successor within the set.
        let mut l = dim;
        let advanced = loop {
            if l == 0 {
                break false;
            }
            l -= 1;
            cur[l] += 1;
            let ok = match kind {
                BasisKind::Tensor => cur[l] <= order,
                BasisKind::TotalDegree => cur.iter().sum::<usize>() <= order,
            };
            if ok {
                break true;
            }
            cur[l] = 0;
        };
        if !advanced {
            break;
        }
    }
    debug_assert_eq!(indices.len(), n * dim);
    indices
}

/// The neighbour table `up` of [`Basis`]: for every term and variable `l`, the term whose index
/// is this one's with `i_l + 1`, or `u32::MAX` (through a hash map of the indices).
fn neighbours(indices: &[u16], dim: usize) -> Vec<u32> {
    let n = indices.len() / dim;
    let mut up = vec![NONE; n * dim];
    let mut map = std::collections::HashMap::with_capacity(n);
    for (t, idx) in indices.chunks_exact(dim).enumerate() {
        map.insert(idx, t as u32);
    }
    let mut key = vec![0u16; dim];
    for (t, idx) in indices.chunks_exact(dim).enumerate() {
        for l in 0..dim {
            key.copy_from_slice(idx);
            key[l] += 1;
            if let Some(&u) = map.get(key.as_slice()) {
                up[t * dim + l] = u;
            }
        }
    }
    up
}

/// Calls `$kernel::<W>` with the row width `W = $width` as a compile-time constant.
macro_rules! width_kernels {
    ($width:expr, $kernel:ident, $($arg:expr),*) => {
        match $width {
            1 => $kernel::<1>($($arg),*),
            2 => $kernel::<2>($($arg),*),
            3 => $kernel::<3>($($arg),*),
            4 => $kernel::<4>($($arg),*),
            5 => $kernel::<5>($($arg),*),
            6 => $kernel::<6>($($arg),*),
            7 => $kernel::<7>($($arg),*),
            8 => $kernel::<8>($($arg),*),
            _ => $kernel::<MAX_WIDTH>($($arg),*),
        }
    };
}

/// Number of terms of a basis, as a wide integer (no overflow).
pub fn term_count(kind: BasisKind, dim: usize, order: usize) -> u128 {
    match kind {
        BasisKind::Tensor => {
            let mut n: u128 = 1;
            for _ in 0..dim {
                n = n.saturating_mul(order as u128 + 1);
            }
            n
        }
        BasisKind::TotalDegree => {
            // C(m + k, k), computed incrementally: exact at each step.
            let mut n: u128 = 1;
            for j in 1..=order as u128 {
                n = n.saturating_mul(dim as u128 + j) / j;
            }
            n
        }
    }
}

/// Wire form of [`Basis`].
#[derive(Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct BasisWire {
    kind: BasisKind,
    dim: usize,
    order: usize,
}

impl TryFrom<BasisWire> for Basis {
    type Error = IntervalError;
    fn try_from(w: BasisWire) -> Result<Self> {
        Basis::new(w.kind, w.dim, w.order)
    }
}

impl From<Basis> for BasisWire {
    fn from(b: Basis) -> Self {
        BasisWire {
            kind: b.kind,
            dim: b.dim,
            order: b.order,
        }
    }
}

impl Basis {
    /// Builds the basis. Errors: order 0 or above [`MAX_ORDER`] ([`IntervalError::InvalidOrder`]),
    /// `dim == 0` ([`IntervalError::EmptyBox`]), more than [`MAX_TERMS`] terms.
    pub fn new(kind: BasisKind, dim: usize, order: usize) -> Result<Self> {
        if order == 0 || order > MAX_ORDER {
            return Err(IntervalError::InvalidOrder {
                order,
                max: MAX_ORDER,
            });
        }
        if dim == 0 {
            return Err(IntervalError::EmptyBox);
        }
        let terms = term_count(kind, dim, order);
        if terms > MAX_TERMS as u128 {
            return Err(IntervalError::TooManyTerms {
                kind: kind.name(),
                dim,
                order,
                terms,
                limit: MAX_TERMS,
            });
        }
        let indices = enumerate_indices(kind, dim, order, terms as usize);
        let up = neighbours(&indices, dim);
        let prefix = PrefixTree::new(&indices, dim);
        let nz = NonZeros::new(&indices, dim, order);
        Ok(Self {
            kind,
            dim,
            order,
            indices,
            up,
            prefix,
            nz,
        })
    }

    /// Basis kind.
    pub fn kind(&self) -> BasisKind {
        self.kind
    }
    /// Number of parameters `m`.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Order `k`.
    pub fn order(&self) -> usize {
        self.order
    }
    /// Number of terms `|I|`.
    pub fn len(&self) -> usize {
        self.indices.len() / self.dim
    }
    /// Always false (a basis has at least the constant and the linear terms).
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }
    /// Multi-index of term `t`.
    #[inline]
    pub fn multi_index(&self, t: usize) -> &[u16] {
        &self.indices[t * self.dim..(t + 1) * self.dim]
    }
    /// All multi-indices, `len() × dim()` row-major.
    pub fn indices(&self) -> &[u16] {
        &self.indices
    }
    /// Iterator over the multi-indices.
    pub fn multi_indices(&self) -> impl Iterator<Item = &[u16]> {
        self.indices.chunks_exact(self.dim)
    }
    /// Degree of term `t` as the basis counts it: the largest index (tensor) or the index sum
    /// (total degree). Shells of equal degree give the coefficient-tail decay.
    pub fn degree(&self, t: usize) -> usize {
        let i = self.multi_index(t);
        match self.kind {
            BasisKind::Tensor => i.iter().copied().max().unwrap_or(0) as usize,
            BasisKind::TotalDegree => i.iter().map(|&v| v as usize).sum(),
        }
    }
    /// The index set as a prefix tree.
    pub(crate) fn prefix_tree(&self) -> &PrefixTree {
        &self.prefix
    }
    /// Term with index `i_l + 1` along `l`, if in the set.
    #[inline]
    pub(crate) fn up(&self, t: usize, l: usize) -> Option<usize> {
        let u = self.up[t * self.dim + l];
        (u != NONE).then_some(u as usize)
    }

    /// Scratch space sized for this basis.
    pub fn scratch(&self) -> BasisScratch {
        BasisScratch::new(self.dim, self.order)
    }

    /// Value `p(x) = Σ c_t Π T_{i_l}(x_l)` at a unit point. No allocation.
    ///
    /// `coeffs.len() == len()` and `x.len() == dim()` (debug-checked).
    pub fn eval(&self, coeffs: &[f64], x: &[f64], s: &mut BasisScratch) -> f64 {
        debug_assert_eq!(coeffs.len(), self.len());
        debug_assert_eq!(x.len(), self.dim);
        let k1 = self.order + 1;
        for l in 0..self.dim {
            chebyshev_t(x[l], &mut s.t[l * k1..(l + 1) * k1]);
        }
        width_kernels!(self.nz.width, value_rows, coeffs, &self.nz, &s.t)
    }

    /// Values of all basis functions at a unit point (one row of the collocation matrix).
    pub fn eval_basis(&self, x: &[f64], s: &mut BasisScratch, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.len());
        let k1 = self.order + 1;
        for l in 0..self.dim {
            chebyshev_t(x[l], &mut s.t[l * k1..(l + 1) * k1]);
        }
        for (o, idx) in out.iter_mut().zip(self.indices.chunks_exact(self.dim)) {
            let mut p = 1.0;
            for (l, &i) in idx.iter().enumerate() {
                p *= s.t[l * k1 + i as usize];
            }
            *o = p;
        }
    }

    /// Value and gradient `∂p/∂x_l` (unit coordinates) at a unit point. No allocation.
    pub fn eval_grad(
        &self,
        coeffs: &[f64],
        x: &[f64],
        s: &mut BasisScratch,
        grad: &mut [f64],
    ) -> f64 {
        debug_assert_eq!(grad.len(), self.dim);
        let m = self.dim;
        let k1 = self.order + 1;
        for l in 0..m {
            chebyshev_t_d(
                x[l],
                &mut s.t[l * k1..(l + 1) * k1],
                &mut s.dt[l * k1..(l + 1) * k1],
            );
        }
        let BasisScratch { t, dt, g, .. } = s;
        g.iter_mut().for_each(|v| *v = 0.0);
        let tables = Tables { t, dt, ddt: &[] };
        let sum = width_kernels!(self.nz.width, grad_rows, coeffs, &self.nz, &tables, g);
        grad.copy_from_slice(&g[..m]);
        sum
    }

    /// Value, gradient and Hessian (row-major `m × m`) in unit coordinates. No allocation.
    pub fn eval_hess(
        &self,
        coeffs: &[f64],
        x: &[f64],
        s: &mut BasisScratch,
        grad: &mut [f64],
        hess: &mut [f64],
    ) -> f64 {
        let m = self.dim;
        debug_assert_eq!(grad.len(), m);
        debug_assert_eq!(hess.len(), m * m);
        let k1 = self.order + 1;
        for l in 0..m {
            chebyshev_t_d2(
                x[l],
                &mut s.t[l * k1..(l + 1) * k1],
                &mut s.dt[l * k1..(l + 1) * k1],
                &mut s.ddt[l * k1..(l + 1) * k1],
            );
        }
        let BasisScratch { t, dt, ddt, g, h } = s;
        g.iter_mut().for_each(|v| *v = 0.0);
        h.iter_mut().for_each(|v| *v = 0.0);
        let tables = Tables { t, dt, ddt };
        let sum = width_kernels!(self.nz.width, hess_rows, coeffs, &self.nz, &tables, g, h);
        grad.copy_from_slice(&g[..m]);
        for l in 0..m {
            for q in l..m {
                hess[l * m + q] = h[l * (m + 1) + q];
                hess[q * m + l] = hess[l * m + q];
            }
        }
        sum
    }

    /// Applies one-dimensional changes of basis along every dimension:
    /// `B_i(x_l) = Σ_{j ≤ i} M_l[i][j] B'_j(u_l)`, with `M_l` lower-triangular `(k+1)×(k+1)`,
    /// row-major in `mats[l·(k+1)²..]`. Because the index set is downward closed the result lives in
    /// the same basis. `tmp` must have `len()` entries; the result is written to `out`.
    pub(crate) fn transform(&self, coeffs: &[f64], mats: &[f64], out: &mut [f64], tmp: &mut [f64]) {
        let n = self.len();
        let m = self.dim;
        let k1 = self.order + 1;
        debug_assert_eq!(mats.len(), m * k1 * k1);
        out.copy_from_slice(coeffs);
        for l in 0..m {
            tmp.copy_from_slice(out);
            let mat = &mats[l * k1 * k1..(l + 1) * k1 * k1];
            for j in 0..n {
                let jl = self.indices[j * m + l] as usize;
                let mut acc = 0.0;
                let mut t = j;
                loop {
                    let il = self.indices[t * m + l] as usize;
                    acc += mat[il * k1 + jl] * tmp[t];
                    match self.up(t, l) {
                        Some(u) => t = u,
                        None => break,
                    }
                }
                out[j] = acc;
            }
        }
    }
}

/// Per-dimension tables `T_j(x_l)`, `T_j'(x_l)`, `T_j''(x_l)` at offset `l·(k+1) + j`.
struct Tables<'a> {
    t: &'a [f64],
    dt: &'a [f64],
    ddt: &'a [f64],
}

/// `pre[a] = Π_{e<a} T[at[e]]` (left to right, from 1) and `suf[a] = Π_{e≥a} T[at[e]]` (right to
/// left, from 1), `a = 0..=W`: the product without factor `a` is `pre[a]·suf[a+1]`.
#[inline(always)]
fn prefix_suffix<const W: usize>(
    t: &[f64],
    at: &[u32],
) -> ([f64; MAX_WIDTH + 1], [f64; MAX_WIDTH + 1]) {
    let (mut pre, mut suf) = ([1.0; MAX_WIDTH + 1], [1.0; MAX_WIDTH + 1]);
    for a in 0..W {
        pre[a + 1] = pre[a] * t[at[a] as usize];
    }
    for a in (0..W).rev() {
        suf[a] = suf[a + 1] * t[at[a] as usize];
    }
    (pre, suf)
}

/// Value sum over rows of width `W`: `Σ_t ((c_t·T_{a_1})·T_{a_2})⋯`.
fn value_rows<const W: usize>(coeffs: &[f64], nz: &NonZeros, t: &[f64]) -> f64 {
    let mut sum = 0.0;
    for (c, at) in coeffs.iter().zip(nz.at.chunks_exact(W)) {
        let mut p = *c;
        for &a in at {
            p *= t[a as usize];
        }
        sum += p;
    }
    sum
}

/// Value and gradient sums over rows of width `W` (gradient into `g`, `m + 1` slots).
fn grad_rows<const W: usize>(coeffs: &[f64], nz: &NonZeros, tab: &Tables, g: &mut [f64]) -> f64 {
    let mut sum = 0.0;
    let rows = nz.at.chunks_exact(W).zip(nz.var.chunks_exact(W));
    for (c, (at, var)) in coeffs.iter().zip(rows) {
        let (pre, suf) = prefix_suffix::<W>(tab.t, at);
        sum += c * pre[W];
        for a in 0..W {
            g[var[a] as usize] += c * tab.dt[at[a] as usize] * pre[a] * suf[a + 1];
        }
    }
    sum
}

/// Value, gradient and upper Hessian sums over rows of width `W` (gradient into `g`, `m + 1`
/// slots; Hessian into `h`, `(m + 1)²` row-major).
fn hess_rows<const W: usize>(
    coeffs: &[f64],
    nz: &NonZeros,
    tab: &Tables,
    g: &mut [f64],
    h: &mut [f64],
) -> f64 {
    let m1 = g.len();
    let mut sum = 0.0;
    let rows = nz.at.chunks_exact(W).zip(nz.var.chunks_exact(W));
    for (c, (at, var)) in coeffs.iter().zip(rows) {
        let (pre, suf) = prefix_suffix::<W>(tab.t, at);
        sum += c * pre[W];
        for a in 0..W {
            let (l, o) = (var[a] as usize, at[a] as usize);
            let excl = pre[a] * suf[a + 1];
            g[l] += c * tab.dt[o] * excl;
            h[l * m1 + l] += c * tab.ddt[o] * excl;
            // Off-diagonal: product of T over the factors other than a and b.
            let dl = c * tab.dt[o];
            let mut mid = 1.0; // Π_{a < e < b} T
            for b in a + 1..W {
                let (q, ob) = (var[b] as usize, at[b] as usize);
                h[l * m1 + q] += dl * tab.dt[ob] * pre[a] * mid * suf[b + 1];
                mid *= tab.t[ob];
            }
        }
    }
    sum
}

/// Caller-owned scratch for allocation-free evaluation.
#[derive(Debug, Clone)]
pub struct BasisScratch {
    t: Vec<f64>,
    dt: Vec<f64>,
    ddt: Vec<f64>,
    /// Gradient sums, `m + 1` slots (the last one the padding's).
    g: Vec<f64>,
    /// Hessian sums, `(m + 1)²` row-major (the last row and column the padding's).
    h: Vec<f64>,
}

impl BasisScratch {
    /// Scratch for `dim` parameters and order `order`.
    pub fn new(dim: usize, order: usize) -> Self {
        let n = dim * (order + 1);
        Self {
            t: vec![0.0; n],
            dt: vec![0.0; n],
            ddt: vec![0.0; n],
            g: vec![0.0; dim + 1],
            h: vec![0.0; (dim + 1) * (dim + 1)],
        }
    }
}

/// `out[j] = T_j(x)` for `j < out.len()`.
#[inline]
pub fn chebyshev_t(x: f64, out: &mut [f64]) {
    let n = out.len();
    if n == 0 {
        return;
    }
    out[0] = 1.0;
    if n == 1 {
        return;
    }
    out[1] = x;
    for j in 2..n {
        out[j] = 2.0 * x * out[j - 1] - out[j - 2];
    }
}

/// `t[j] = T_j(x)`, `d[j] = T'_j(x)`.
#[inline]
pub fn chebyshev_t_d(x: f64, t: &mut [f64], d: &mut [f64]) {
    let n = t.len();
    chebyshev_t(x, t);
    if n == 0 {
        return;
    }
    d[0] = 0.0;
    if n == 1 {
        return;
    }
    d[1] = 1.0;
    for j in 2..n {
        d[j] = 2.0 * t[j - 1] + 2.0 * x * d[j - 1] - d[j - 2];
    }
}

/// `t[j] = T_j(x)`, `d[j] = T'_j(x)`, `dd[j] = T''_j(x)`.
#[inline]
pub fn chebyshev_t_d2(x: f64, t: &mut [f64], d: &mut [f64], dd: &mut [f64]) {
    let n = t.len();
    chebyshev_t_d(x, t, d);
    if n == 0 {
        return;
    }
    dd[0] = 0.0;
    if n == 1 {
        return;
    }
    dd[1] = 0.0;
    for j in 2..n {
        dd[j] = 4.0 * d[j - 1] + 2.0 * x * dd[j - 1] - dd[j - 2];
    }
}

/// Matrix of the affine re-expansion `T_i(α + β u) = Σ_{j ≤ i} M[i][j] T_j(u)`, `i, j ≤ k`,
/// row-major `(k+1)²` into `out`. Built by the recurrence
/// `T_{i+1}(α+βu) = 2α T_i + 2β u T_i − T_{i−1}` with `u T_j = (T_{j+1} + T_{|j−1|})/2`.
pub(crate) fn affine_matrix(alpha: f64, beta: f64, k: usize, out: &mut [f64]) {
    let k1 = k + 1;
    debug_assert_eq!(out.len(), k1 * k1);
    out.iter_mut().for_each(|v| *v = 0.0);
    out[0] = 1.0;
    if k == 0 {
        return;
    }
    out[k1] = alpha;
    out[k1 + 1] = beta;
    for i in 1..k {
        // row i+1 = 2α row_i + 2β (u · row_i) − row_{i−1}
        for j in 0..=i + 1 {
            let mut v = 0.0;
            if j <= i {
                v += 2.0 * alpha * out[i * k1 + j];
            }
            // (u · row_i)_j = ½ row_i[j−1] + ½ row_i[j+1]
            let mut u = 0.0;
            if j >= 1 && j - 1 <= i {
                u += 0.5 * out[i * k1 + j - 1];
            }
            if j < i {
                u += 0.5 * out[i * k1 + j + 1];
            }
            if j == 1 {
                // u·T_0 = T_1 (full weight): the ½ above counted only half of it.
                u += 0.5 * out[i * k1];
            }
            v += 2.0 * beta * u;
            if j < i {
                v -= out[(i - 1) * k1 + j];
            }
            out[(i + 1) * k1 + j] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_xoshiro::rand_core::{RngCore, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The sums of [`Basis::eval`], [`Basis::eval_grad`] and [`Basis::eval_hess`] written out over
    /// all `m` factors of every term, `T_0 = 1` included, each in its function's association.
    struct AllFactors {
        value: f64,
        grad_pass: (f64, Vec<f64>),
        hess_pass: (f64, Vec<f64>, Vec<f64>),
    }

    fn all_factors(basis: &Basis, c: &[f64], x: &[f64]) -> AllFactors {
        let (m, k1) = (basis.dim(), basis.order() + 1);
        let (mut t, mut dt, mut ddt) = (vec![0.0; m * k1], vec![0.0; m * k1], vec![0.0; m * k1]);
        for l in 0..m {
            let r = l * k1..(l + 1) * k1;
            chebyshev_t_d2(x[l], &mut t[r.clone()], &mut dt[r.clone()], &mut ddt[r]);
        }
        let at = |l: usize, i: u16| l * k1 + i as usize;
        let mut out = AllFactors {
            value: 0.0,
            grad_pass: (0.0, vec![0.0; m]),
            hess_pass: (0.0, vec![0.0; m], vec![0.0; m * m]),
        };
        for (&ct, idx) in c.iter().zip(basis.indices().chunks_exact(m)) {
            let mut p = ct;
            for l in 0..m {
                p *= t[at(l, idx[l])];
            }
            out.value += p;
            let (mut pre, mut suf) = (vec![1.0; m + 1], vec![1.0; m + 1]);
            for l in 0..m {
                pre[l + 1] = pre[l] * t[at(l, idx[l])];
            }
            for l in (0..m).rev() {
                suf[l] = suf[l + 1] * t[at(l, idx[l])];
            }
            out.grad_pass.0 += ct * pre[m];
            for l in (0..m).filter(|&l| idx[l] > 0) {
                out.grad_pass.1[l] += ct * dt[at(l, idx[l])] * pre[l] * suf[l + 1];
            }
            if ct == 0.0 {
                continue;
            }
            let (v, g, h) = &mut out.hess_pass;
            *v += ct * pre[m];
            for l in (0..m).filter(|&l| idx[l] > 0) {
                let excl = pre[l] * suf[l + 1];
                g[l] += ct * dt[at(l, idx[l])] * excl;
                if idx[l] > 1 {
                    h[l * m + l] += ct * ddt[at(l, idx[l])] * excl;
                }
                let dl = ct * dt[at(l, idx[l])];
                let mut mid = 1.0;
                for q in l + 1..m {
                    if idx[q] > 0 {
                        h[l * m + q] += dl * dt[at(q, idx[q])] * pre[l] * mid * suf[q + 1];
                    }
                    mid *= t[at(q, idx[q])];
                }
            }
        }
        let h = &mut out.hess_pass.2;
        for l in 0..m {
            for q in l + 1..m {
                h[q * m + l] = h[l * m + q];
            }
        }
        out
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Summing over the non-zero indices only ([`NonZeros`]) gives bit for bit the sums over all
    /// factors: value, gradient and Hessian at random points, for total-degree and tensor bases
    /// with zero coefficients among the terms, for row widths 1, 3, 4, 5 and 9 (padded to 17).
    #[test]
    fn non_zero_factor_sums_are_bit_identical_to_all_factor_sums() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(20261218);
        let mut uniform = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        for (kind, m, k) in [
            (BasisKind::TotalDegree, 10, 4),
            (BasisKind::TotalDegree, 6, 5),
            (BasisKind::Tensor, 3, 4),
            (BasisKind::Tensor, 4, 2),
            (BasisKind::TotalDegree, 1, 6),
            (BasisKind::Tensor, 9, 1), // 9 non-zero indices: rows padded to MAX_WIDTH
        ] {
            let basis = Basis::new(kind, m, k).unwrap();
            let c: Vec<f64> = (0..basis.len())
                .map(|t| if t % 7 == 3 { 0.0 } else { uniform() })
                .collect();
            let mut s = basis.scratch();
            let (mut g, mut h) = (vec![0.0; m], vec![0.0; m * m]);
            for _ in 0..20 {
                let x: Vec<f64> = (0..m).map(|_| uniform()).collect();
                let want = all_factors(&basis, &c, &x);
                let v = basis.eval(&c, &x, &mut s);
                assert_eq!(v.to_bits(), want.value.to_bits(), "{kind:?} m={m}: value");
                let v = basis.eval_grad(&c, &x, &mut s, &mut g);
                assert_eq!(v.to_bits(), want.grad_pass.0.to_bits(), "{kind:?} m={m}");
                assert_eq!(
                    bits(&g),
                    bits(&want.grad_pass.1),
                    "{kind:?} m={m}: gradient"
                );
                let v = basis.eval_hess(&c, &x, &mut s, &mut g, &mut h);
                let (wv, wg, wh) = &want.hess_pass;
                assert_eq!(v.to_bits(), wv.to_bits(), "{kind:?} m={m}");
                assert_eq!(bits(&g), bits(wg), "{kind:?} m={m}: Hessian pass gradient");
                assert_eq!(bits(&h), bits(wh), "{kind:?} m={m}: Hessian");
            }
        }
    }
}
