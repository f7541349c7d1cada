//! Shift-invert block Arnoldi on the sparse state pencil: the modes nearest a real shift, with
//! left eigenvectors by inverse iteration on the transposed quadratic problem.
//!
//! With the scaled pencil A x = λ̂ B x of [`super::Pencil`] and a real shift σ, the operator
//! T = (A − σB)⁻¹B is applied without forming A: for y = T x,
//! Q(σ) y₁ = −M x₂ − (Ĉ + σM) x₁, y₂ = x₁ + σ y₁, with Q(σ) = K̂ + σĈ + σ²M factorised once
//! (sparse LU). Its eigenvalues θ = 1/(λ̂ − σ) are largest for the λ̂ nearest σ, i.e. the
//! lowest modes for σ just below 0.
//!
//! A left eigenvector ψ (ψᴴA = λ̂ψᴴB) of the real pencil has ψ̄ = [z₁; z₂] with
//! Q(λ̂)ᵀz₂ = 0 and z₁ = (λ̂Mᵀ + Ĉᵀ)z₂, Q(λ) = K̂ + λĈ + λ²M. With λ̂ converged to rounding, one
//! complex factorisation of Q(λ̂) and two transposed solves give z₂ (inverse iteration with an
//! exact shift); this is far cheaper than a second Krylov process on the adjoint operator.
//!
//! Everything runs in real arithmetic (T is real for a real shift): a complex mode is a
//! conjugate pair of Ritz values of the real block-Hessenberg matrix.

use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Col, Mat, c64};

use super::band::{BandLu, BandPlan, Scalar};
use super::relu::{Csc, Relu, Template};
use super::{EigenError, StatePair, biorthonormalise_with};
use crate::assembly::{Sparse, triplets};

/// Options of the sparse eigensolver.
#[derive(Debug, Clone)]
pub struct SparseOptions {
    /// Modes wanted (eigenvalues with Im λ ≥ 0 nearest the shift, rigid-body ones excluded).
    pub nev: usize,
    /// Real shift in units of the pencil's frequency scale (just below 0: the lowest modes).
    pub shift: f64,
    /// Relative Ritz residual for convergence (the Krylov part ‖H_tail y‖ / |θ|; the small
    /// eigenproblem's own rounding is left out, as no larger space lowers it). At the default,
    /// 1e-11, the eigenvalues agree with the dense solver's to 1e-9.
    pub tol: f64,
    /// Start vectors (the block size of the Krylov process); 0: two, or one when a warm start
    /// shows no close eigenvalues. One finds a single vector of a repeated eigenvalue's space.
    pub block: usize,
    /// Whether to compute left eigenvectors (otherwise `left` is empty and the right vectors
    /// are only normalised).
    pub left: bool,
    /// The sweep parameter of this problem (the reference speed of a Campbell step): with a
    /// warm start from two solves that carried the same pairs, the eigenvalues are predicted
    /// by a straight line through them.
    pub at: Option<f64>,
}

impl Default for SparseOptions {
    fn default() -> Self {
        Self {
            nev: 12,
            shift: -1e-3,
            tol: 1e-11,
            block: 0,
            left: true,
            at: None,
        }
    }
}

/// The 2-norm of a real vector. The Krylov vectors are well scaled, so the plain sum of squares
/// (four independent accumulators, which the compiler vectorises) needs none of the overflow
/// guards of faer's `norm_l2`, which cost 14 % of a Campbell sweep here.
fn norm2(x: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let chunks = x.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v * v;
        }
    }
    let tail: f64 = rest.iter().map(|v| v * v).sum();
    (acc[0] + acc[1] + acc[2] + acc[3] + tail).sqrt()
}

fn col_norm(c: &Col<f64>) -> f64 {
    norm2(c.try_as_col_major().expect("contiguous").as_slice())
}

/// A fixed pseudo-random number in [−1, 1) for index `i` of stream `salt` (SplitMix64): start
/// vectors that are deterministic and cheap (trigonometric ones cost 7 % of a sweep).
fn pseudo(i: usize, salt: usize) -> f64 {
    let mut z = (i as u64)
        .wrapping_add((salt as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15))
        .wrapping_add(0x632b_e59b_d9b4_e019);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// y += s·A x.
fn spmv(a: &Sparse, x: &[f64], out: &mut [f64], s: f64) {
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    for j in 0..a.ncols() {
        let xj = s * x[j];
        if xj != 0.0 {
            for p in cp[j]..cp[j + 1] {
                out[ri[p]] += v[p] * xj;
            }
        }
    }
}

/// A template slot: the last template, replaced when its pivots no longer hold. A copy of the
/// pattern (each solver thread of a sweep holds one) starts from the template of the moment
/// and goes its own way: which template a factorisation meets never depends on the timing of
/// another thread.
#[derive(Default)]
struct Slot(std::sync::Mutex<Option<std::sync::Arc<Template>>>);

impl Clone for Slot {
    fn clone(&self) -> Self {
        Self(std::sync::Mutex::new(self.get()))
    }
}

impl Slot {
    fn get(&self) -> Option<std::sync::Arc<Template>> {
        self.0.lock().ok().and_then(|g| g.clone())
    }

    fn set(&self, t: std::sync::Arc<Template>) {
        if let Ok(mut g) = self.0.lock() {
            *g = Some(t);
        }
    }
}

/// The sparsity pattern of Q(λ) = K̂ + λĈ + λ²M with its symbolic LU analysis, made once and
/// reused for every factorisation of a sweep (the pattern does not change with speed or with
/// λ, only the values).
#[derive(Clone)]
pub struct ShiftPattern {
    symbolic: SymbolicLu<usize>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// The banded ordering, where the band is narrow enough to factorise in band form.
    band: Option<std::sync::Arc<BandPlan>>,
    /// The fill-reducing column order of the sparse LU (COLAMD).
    col_order: Vec<usize>,
    /// The structure and pivots of the last real and the last complex sparse LU that chose its
    /// own pivots, which later factorisations reuse ([`super::relu`]).
    templates: [Slot; 2],
    /// Diagonal pivots in the AMD order of the pattern, tried first by every sparse
    /// factorisation ([`Template::diagonal`]).
    diagonal: Option<std::sync::Arc<Template>>,
}

/// Whether to factorise in band form: when the band is narrow and mostly filled. A single
/// shaft's band (7 + 7 on the 340-DOF benchmark rotor, 79 % of it nonzero) factorises three
/// times faster in band form than by the general sparse LU; a rotor in a casing (19 + 19, 23 %
/// filled) has too much band the sparse LU never touches, and takes it 1.4 times slower.
fn banded(plan: &BandPlan, nnz: usize) -> bool {
    let n = plan.order.len();
    let width = plan.kl + plan.ku + 1;
    width <= 97 && 2 * nnz >= n * width
}

/// LU factors of Q(σ) or Q(λ) for the eigensolver: banded where the pattern allows.
pub(crate) enum Factor<T> {
    Band(BandLu<T>, std::sync::Arc<BandPlan>),
    Sparse(Box<Relu<T>>),
}

/// x ← A⁻¹x (`transpose`: A⁻ᵀx) with banded factors of A, x in the original numbering.
fn band_solve<T: Scalar, R: super::band::Rhs<T>>(
    lu: &BandLu<T>,
    plan: &BandPlan,
    x: &mut [R],
    transpose: bool,
    scratch: &mut Vec<R>,
) {
    scratch.clear();
    scratch.extend(plan.order.iter().map(|&o| x[o]));
    if transpose {
        lu.solve_transpose(scratch);
    } else {
        lu.solve(scratch);
    }
    for (new, &old) in plan.order.iter().enumerate() {
        x[old] = scratch[new];
    }
}

impl<T> Factor<T>
where
    T: Scalar + faer::traits::ComplexField,
{
    /// x ← Q⁻¹x (`transpose`: x ← Q⁻ᵀx).
    pub(crate) fn solve_in_place(&self, x: &mut [T], transpose: bool, scratch: &mut Vec<T>) {
        match self {
            Factor::Band(lu, plan) => band_solve(lu, plan, x, transpose, scratch),
            Factor::Sparse(lu) => lu.solve(x, transpose, scratch),
        }
    }
}

impl Factor<f64> {
    /// x ← Q⁻¹x (`transpose`: Q⁻ᵀ) for a complex x and real factors: both parts in one pass
    /// over the factors.
    pub(crate) fn solve_complex(&self, x: &mut [c64], transpose: bool, scratch: &mut Vec<c64>) {
        match self {
            Factor::Band(lu, plan) => band_solve(lu, plan, x, transpose, scratch),
            Factor::Sparse(lu) => lu.solve(x, transpose, scratch),
        }
    }
}

impl std::fmt::Debug for ShiftPattern {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShiftPattern")
            .field("n", &(self.col_ptr.len() - 1))
            .field("nnz", &self.row_idx.len())
            .finish()
    }
}

impl ShiftPattern {
    /// Analyses the union pattern of K, C, M and the diagonal.
    pub fn new(m: &Sparse, c: &Sparse, k: &Sparse) -> Result<Self, EigenError> {
        let n = m.nrows();
        let mut t = triplets(k, 1.0);
        t.extend(triplets(c, 1.0));
        t.extend(triplets(m, 1.0));
        t.extend((0..n).map(|i| Triplet::new(i, i, 0.0)));
        let q = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t)
            .map_err(|_| EigenError::NoConvergence)?;
        let symbolic = SymbolicLu::try_new(q.symbolic()).map_err(|_| EigenError::Singular)?;
        let plan = BandPlan::new(q.col_ptr(), q.row_idx());
        let band = banded(&plan, q.row_idx().len()).then(|| std::sync::Arc::new(plan));
        let col_order = if band.is_some() {
            Vec::new()
        } else {
            let own =
                faer::sparse::linalg::lu::factorize_symbolic_lu(q.symbolic(), Default::default())
                    .map_err(|_| EigenError::Singular)?;
            own.col_perm().arrays().0.to_vec()
        };
        let diagonal = if band.is_none() {
            Template::diagonal(n, q.col_ptr(), q.row_idx()).map(std::sync::Arc::new)
        } else {
            None
        };
        Ok(Self {
            diagonal,
            symbolic,
            col_ptr: q.col_ptr().to_vec(),
            row_idx: q.row_idx().to_vec(),
            band,
            col_order,
            templates: Default::default(),
        })
    }

    /// Whether every entry of `a` lies in the pattern.
    pub fn covers(&self, a: &Sparse) -> bool {
        let n = self.col_ptr.len() - 1;
        if a.nrows() != n || a.ncols() != n {
            return false;
        }
        let (cp, ri) = (a.col_ptr(), a.row_idx());
        (0..n).all(|j| {
            let col = &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]];
            ri[cp[j]..cp[j + 1]]
                .iter()
                .all(|r| col.binary_search(r).is_ok())
        })
    }

    /// Σ wᵢ·Aᵢ on this pattern, or `None` when some Aᵢ has an entry outside it.
    fn combine<T>(&self, parts: &[(&Sparse, T)]) -> Option<SparseColMat<usize, T>>
    where
        T: Copy + Default + std::ops::AddAssign + std::ops::Mul<f64, Output = T>,
    {
        let n = self.col_ptr.len() - 1;
        let val = self.combined_values(parts)?;
        let sym = faer::sparse::SymbolicSparseColMat::new_checked(
            n,
            n,
            self.col_ptr.clone(),
            None,
            self.row_idx.clone(),
        );
        Some(SparseColMat::new(sym, val))
    }

    /// The values of Σ wᵢ·Aᵢ on this pattern, or `None` when some Aᵢ has an entry outside it.
    fn combined_values<T>(&self, parts: &[(&Sparse, T)]) -> Option<Vec<T>>
    where
        T: Copy + Default + std::ops::AddAssign + std::ops::Mul<f64, Output = T>,
    {
        let n = self.col_ptr.len() - 1;
        let mut val = vec![T::default(); self.row_idx.len()];
        for (a, w) in parts {
            if a.nrows() != n || a.ncols() != n {
                return None;
            }
            let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
            for j in 0..n {
                let (lo, hi) = (self.col_ptr[j], self.col_ptr[j + 1]);
                let mut q = lo;
                for p in cp[j]..cp[j + 1] {
                    // Both columns are sorted by row: a merge walk.
                    while q < hi && self.row_idx[q] < ri[p] {
                        q += 1;
                    }
                    if q == hi || self.row_idx[q] != ri[p] {
                        return None;
                    }
                    val[q] += *w * v[p];
                }
            }
        }
        Some(val)
    }

    /// The LU factors of Σ wᵢ·Aᵢ for the eigensolver, in band form where the band is narrow.
    pub(crate) fn factor_any<T>(&self, parts: &[(&Sparse, T)]) -> Result<Factor<T>, EigenError>
    where
        T: Scalar
            + faer::traits::ComplexField
            + Default
            + std::ops::AddAssign
            + std::ops::Mul<f64, Output = T>,
    {
        let Some(plan) = &self.band else {
            // Diagonal pivots first: they hold for nine factorisations in ten on the 2000-node
            // benchmark, and leave less fill than faer's pivots in the COLAMD order (on its
            // lateral block 93 000 entries against 92 000–120 000, and fewer operations).
            // Where one fails (a pivot below the tolerance, usually one of the last, where a
            // shift next to an eigenvalue leaves its small pivot), the last pivoting
            // factorisation of this kind (real or complex) serves, unless a kept pivot would
            // have become too small there as well; then a new one runs.
            let val = self
                .combined_values(parts)
                .ok_or(EigenError::NoConvergence)?;
            let a = Csc {
                col_ptr: &self.col_ptr,
                row_idx: &self.row_idx,
                val: &val,
            };
            let slot = &self.templates[usize::from(T::COMPLEX)];
            let kept = self
                .diagonal
                .as_ref()
                .and_then(|t| Relu::refactor(t, &a))
                .or_else(|| slot.get().and_then(|t| Relu::refactor(&t, &a)));
            if let Some(lu) = kept {
                return Ok(Factor::Sparse(Box::new(lu)));
            }
            let lu = Relu::factor(&a, &self.col_order).ok_or(EigenError::Singular)?;
            slot.set(lu.template());
            return Ok(Factor::Sparse(Box::new(lu)));
        };
        let n = plan.order.len();
        if parts.iter().any(|(a, _)| a.nrows() != n || a.ncols() != n) {
            return Err(EigenError::NoConvergence);
        }
        // Straight into the band: no combined sparse matrix in between. (Callers factorise only
        // matrices the pattern covers; an entry outside the band would make this an error.)
        BandLu::factor(plan, |push| {
            for (a, w) in parts {
                let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
                for j in 0..n {
                    for p in cp[j]..cp[j + 1] {
                        push.push(ri[p], j, *w * v[p]);
                    }
                }
            }
        })
        .map(|lu| Factor::Band(lu, plan.clone()))
        .ok_or(EigenError::Singular)
    }

    /// K̂, Ĉ and M (scaled by `ks` and `cs`) in the band storage of this pattern's plan, for
    /// the many factorisations of K̂ + σĈ + σ²M at one speed ([`ShiftPattern::factor_quadratic`]);
    /// None without a band plan or when an entry lies outside the band.
    pub(crate) fn band_parts(
        &self,
        [k, c, m]: [&Sparse; 3],
        [ks, cs]: [f64; 2],
    ) -> Option<BandParts> {
        let plan = self.band.as_ref()?;
        let n = plan.order.len();
        let laid_out = |a: &Sparse, w: f64| {
            if a.nrows() != n || a.ncols() != n {
                return None;
            }
            BandLu::<f64>::band(plan, |push| {
                let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
                for j in 0..n {
                    for p in cp[j]..cp[j + 1] {
                        push.push(ri[p], j, w * v[p]);
                    }
                }
            })
        };
        Some(BandParts {
            k: laid_out(k, ks)?,
            c: laid_out(c, cs)?,
            m: laid_out(m, 1.0)?,
        })
    }

    /// The LU factors of K̂ + σĈ + σ²M from its parts in band storage: one pass over the band
    /// in place of a scatter of every entry of the three matrices.
    pub(crate) fn factor_quadratic(
        &self,
        parts: &BandParts,
        sigma: c64,
    ) -> Result<Factor<c64>, EigenError> {
        let plan = self.band.as_ref().ok_or(EigenError::NoConvergence)?;
        let s2 = sigma * sigma;
        let ab: Vec<c64> = parts
            .k
            .iter()
            .zip(&parts.c)
            .zip(&parts.m)
            .map(|((&k, &c), &m)| c64::new(k, 0.0) + sigma * c + s2 * m)
            .collect();
        BandLu::factor_band(plan, ab)
            .map(|lu| Factor::Band(lu, plan.clone()))
            .ok_or(EigenError::Singular)
    }

    /// The LU factors of Σ wᵢ·Aᵢ.
    pub(crate) fn factor<T>(&self, parts: &[(&Sparse, T)]) -> Result<Lu<usize, T>, EigenError>
    where
        T: faer::traits::ComplexField
            + Copy
            + Default
            + std::ops::AddAssign
            + std::ops::Mul<f64, Output = T>,
    {
        let q = self.combine(parts).ok_or(EigenError::NoConvergence)?;
        Lu::try_new_with_symbolic(self.symbolic.clone(), q.as_ref())
            .map_err(|_| EigenError::Singular)
    }
}

/// The three matrices of a quadratic problem in the band storage of a [`BandPlan`]
/// ([`ShiftPattern::band_parts`]).
pub(crate) struct BandParts {
    k: Vec<f64>,
    c: Vec<f64>,
    m: Vec<f64>,
}

struct Operator<'a> {
    m: &'a Sparse,
    c: &'a Sparse,
    lu: Factor<f64>,
    n: usize,
    shift: f64,
    c_scale: f64,
    scratch: Vec<f64>,
}

impl Operator<'_> {
    /// y = T x, x and y of length 2n.
    fn apply(&mut self, x: &[f64], y: &mut [f64]) {
        let n = self.n;
        let s = self.shift;
        let (x1, x2) = x.split_at(n);
        let (y1, y2) = y.split_at_mut(n);
        y1.fill(0.0);
        // −M x₂ − sM x₁ = −M (x₂ + s x₁): one pass over M; y₂ holds the sum until the end.
        for i in 0..n {
            y2[i] = x2[i] + s * x1[i];
        }
        spmv(self.m, y2, y1, -1.0);
        spmv(self.c, x1, y1, -self.c_scale);
        self.lu.solve_in_place(y1, false, &mut self.scratch);
        for i in 0..n {
            y2[i] = x1[i] + s * y1[i];
        }
    }
}

/// A block Arnoldi process T V[:, ..k] = V[:, ..nv] H[..nv, ..k]: the basis grows by applying
/// T to its columns in order, so `b` start vectors give a block Krylov space of block size b
/// (an isotropic rotor has every eigenvalue twice, and a single-vector Krylov space holds only
/// one vector of each eigenspace).
struct Arnoldi {
    v: Mat<f64>,
    h: Mat<f64>,
    nv: usize,
    k: usize,
}

/// Rows of the basis taken at a time by the fused pass of [`orthogonalise`] (a block of
/// 256 rows of a 120-column basis stays in a 256 KiB cache).
const ORTH_ROWS: usize = 256;

/// Classical Gram–Schmidt, twice, against the first `nv` columns of `v`; the coefficients are
/// added to `coef`. Returns ‖w‖ after orthogonalisation.
///
/// On large models the basis does not fit in cache and the passes over it set the time. The
/// first pass's update w −= V h and the second pass's projection Vᵀw are fused, block of rows
/// by block of rows (each block of w is final once its update is done): three passes over V
/// instead of four.
fn orthogonalise(v: &Mat<f64>, nv: usize, w: &mut Col<f64>, coef: &mut Col<f64>) -> f64 {
    use faer::linalg::matmul::matmul;
    use faer::reborrow::{Reborrow, ReborrowMut};
    use faer::{Accum, Par};
    if nv == 0 {
        return col_norm(w);
    }
    let basis = v.subcols(0, nv);
    let len = basis.nrows();
    let norm = col_norm(w);
    let h = basis.transpose() * &*w;
    let mut h2 = Col::<f64>::zeros(nv);
    let mut r0 = 0;
    while r0 < len {
        let rows = ORTH_ROWS.min(len - r0);
        let vb = basis.subrows(r0, rows);
        let mut wb = w.subrows_mut(r0, rows);
        matmul(
            wb.rb_mut().as_mat_mut(),
            Accum::Add,
            vb,
            h.as_mat(),
            -1.0,
            Par::Seq,
        );
        matmul(
            h2.as_mat_mut(),
            Accum::Add,
            vb.transpose(),
            wb.rb().as_mat(),
            1.0,
            Par::Seq,
        );
        r0 += rows;
    }
    {
        let mut c = coef.subrows_mut(0, nv);
        c += &h;
    }
    let after = col_norm(w);
    // Twice is enough (Kahan–Parlett); the second pass only when the first cancelled much of
    // the vector (the DGKS criterion).
    if after > 0.7 * norm {
        return after;
    }
    *w -= basis * &h2;
    let mut c = coef.subrows_mut(0, nv);
    c += &h2;
    col_norm(w)
}

impl Arnoldi {
    fn new(len: usize, cap: usize, starts: &[Col<f64>]) -> Self {
        let cap = cap.min(len);
        let mut a = Self {
            v: Mat::zeros(len, cap),
            h: Mat::zeros(cap, cap),
            nv: 0,
            k: 0,
        };
        let mut scratch = Col::zeros(cap);
        for st in starts {
            if a.nv == cap {
                break;
            }
            let mut w = st.clone();
            let before = col_norm(&w);
            let after = orthogonalise(&a.v, a.nv, &mut w, &mut scratch);
            if after > 1e-8 * before && after > 0.0 {
                a.v.col_mut(a.nv).copy_from(&w * faer::Scale(1.0 / after));
                a.nv += 1;
            }
        }
        a
    }

    /// Applies T to columns until `upto` of them have been applied (or the space is exhausted).
    fn grow(&mut self, op: &mut Operator, upto: usize) {
        let len = self.v.nrows();
        let cap = self.v.ncols();
        let mut w = Col::<f64>::zeros(len);
        let mut coef = Col::<f64>::zeros(cap);
        while self.k < upto.min(cap) && self.k < self.nv {
            {
                let x = self
                    .v
                    .col(self.k)
                    .try_as_col_major()
                    .expect("contiguous")
                    .as_slice();
                let y = w.try_as_col_major_mut().expect("contiguous").as_slice_mut();
                op.apply(x, y);
            }
            let before = col_norm(&w);
            coef.fill(0.0);
            let after = orthogonalise(&self.v, self.nv, &mut w, &mut coef);
            let j = self.k;
            for i in 0..self.nv {
                self.h[(i, j)] = coef[i];
            }
            if self.nv < cap && after > 1e-12 * before && after > 0.0 {
                let nv = self.nv;
                self.v.col_mut(nv).copy_from(&w * faer::Scale(1.0 / after));
                self.h[(nv, j)] = after;
                self.nv += 1;
            }
            self.k += 1;
        }
    }

    /// The `count` Ritz values of largest |θ| among those with Im θ ≤ 0 (one of each conjugate
    /// pair), by decreasing |θ|; `rigid` more are added for every θ beyond `rigid_theta`
    /// (rigid-body modes, which the caller drops). Their vectors and residuals are formed on
    /// demand ([`Ritzes::pair`]): a failed convergence check needs only the slowest one.
    ///
    /// The projected matrix H_k is block upper Hessenberg (lower bandwidth = the block size)
    /// until a thick restart fills its leading block. While it is banded, only its eigenvalues
    /// come from QR, and the wanted vectors from inverse iteration on H_k − θI, which costs
    /// O(k²) each with the band: at k = 80 that halves the cost of the projected problem, the
    /// largest single item of a sweep.
    fn ritz(&self, count: usize, rigid_theta: f64) -> Ritzes {
        let k = self.k;
        let hk = self.h.submatrix(0, 0, k, k).to_owned();
        let band = (0..k)
            .map(|j| {
                (j..k)
                    .rev()
                    .find(|&i| hk[(i, j)] != 0.0)
                    .map_or(0, |i| i - j)
            })
            .max()
            .unwrap_or(0);
        let banded = band <= 4;
        let hessenberg = band <= 1 && k >= 3;
        let quick = hessenberg.then(|| hessenberg_values(&hk)).flatten();
        let empty = Ritzes {
            hk: Rows::new(&Mat::zeros(0, 0)),
            band: 1,
            theta: Vec::new(),
            u: None,
            pairs: Vec::new(),
            scratch: Vec::new(),
        };
        if k == 0 {
            return empty;
        }
        let Some((theta, u)) = quick
            .map(|t| (t, None))
            .or_else(|| small_eigen(&hk, !banded))
        else {
            return empty;
        };
        let mut order: Vec<usize> = (0..k).filter(|&c| theta[c].im <= 0.0).collect();
        order.sort_by(|&a, &b| theta[b].norm().total_cmp(&theta[a].norm()));
        let rigid = order
            .iter()
            .filter(|&&c| theta[c].norm() > rigid_theta)
            .count();
        let mut take = (count + rigid).min(order.len());
        // Never split a cluster of repeated values between taken and left.
        while take < order.len()
            && (theta[order[take]] - theta[order[take - 1]]).norm()
                <= 1e-10 * theta[order[take - 1]].norm()
        {
            take += 1;
        }
        order.truncate(take);
        // QR's eigenvectors (when it formed them) in the taken order.
        let u = u.map(|u| {
            Mat::<c64>::from_fn(k, order.len(), |i, j| {
                let c = u.col(order[j]);
                let ny = c
                    .iter()
                    .map(|z| z.norm_sqr())
                    .sum::<f64>()
                    .sqrt()
                    .max(1e-300);
                c[i] / ny
            })
        });
        Ritzes {
            hk: Rows::new(&hk),
            band: band.max(1),
            theta: order.iter().map(|&c| theta[c]).collect(),
            u,
            pairs: vec![None; order.len()],
            scratch: Vec::new(),
        }
    }

    /// ‖H_tail y‖, the Krylov part of the residual of x = V y: ‖Tx − θx‖² = ‖H_k y − θy‖² +
    /// ‖H_tail y‖². The first term is the small eigenproblem's rounding, about ε·‖H_k‖, which no
    /// larger space lowers (relative to a small θ it reaches a few 1e-13 on the benchmark
    /// rotors, and decided when a sweep stopped); in a cluster it measures the cluster's width.
    /// The second is the Krylov space's own residual: convergence is judged on it alone.
    fn tail_residual(&self, y: &[c64]) -> f64 {
        let mut r2 = 0.0;
        for i in self.k..self.nv {
            let mut acc = c64::new(0.0, 0.0);
            for (j, yj) in y.iter().enumerate() {
                acc += *yj * self.h[(i, j)];
            }
            r2 += acc.norm_sqr();
        }
        r2.sqrt()
    }

    /// Thick restart: the basis shrinks to an orthonormal basis of the invariant subspace of
    /// H_k that belongs to the `keep` (or a few more, to finish a conjugate pair or cluster)
    /// Ritz values of largest |θ|, plus the unapplied tail; the Arnoldi relation carries over
    /// with H = [[UᵀH_kU], [H_tail U]]. Returns false when nothing would be gained.
    fn restart(&mut self, ritz: &mut Ritzes, keep: usize) -> bool {
        let (k, nv) = (self.k, self.nv);
        let tail = nv - k;
        if ritz.len() == 0 || tail == 0 {
            return false;
        }
        // `ritz` is sorted by decreasing |θ| and holds one of each conjugate pair, whose real
        // and imaginary parts span the pair's real invariant subspace.
        let mut u: Vec<Vec<f64>> = Vec::new();
        let mut last = f64::NAN;
        for a in 0..ritz.len() {
            let t = ritz.theta[a].norm();
            if u.len() >= keep && (t - last).abs() > 1e-10 * t {
                break;
            }
            last = t;
            let y = ritz.pair(self, a).0.to_vec();
            for part in 0..2 {
                let mut z: Vec<f64> = y
                    .iter()
                    .map(|c| if part == 0 { c.re } else { c.im })
                    .collect();
                let before = z.iter().map(|x| x * x).sum::<f64>().sqrt();
                for _ in 0..2 {
                    for q in &u {
                        let h: f64 = q.iter().zip(&z).map(|(a, b)| a * b).sum();
                        for (zi, qi) in z.iter_mut().zip(q) {
                            *zi -= h * qi;
                        }
                    }
                }
                let after = z.iter().map(|x| x * x).sum::<f64>().sqrt();
                if after > 1e-8 * before && after > 1e-14 {
                    u.push(z.into_iter().map(|x| x / after).collect());
                }
            }
        }
        let p = u.len();
        if p == 0 || p + tail >= k {
            return false;
        }
        let u = Mat::<f64>::from_fn(k, p, |i, j| u[j][i]);
        let hk = self.h.submatrix(0, 0, k, k);
        let h11 = u.transpose() * (hk * &u);
        let h21 = self.h.submatrix(k, 0, tail, k) * &u;
        let w = self.v.subcols(0, k) * &u;
        let vt = self.v.subcols(k, tail).to_owned();
        self.v.subcols_mut(0, p).copy_from(&w);
        self.v.subcols_mut(p, tail).copy_from(&vt);
        self.h.fill(0.0);
        self.h.submatrix_mut(0, 0, p, p).copy_from(&h11);
        self.h.submatrix_mut(p, 0, tail, p).copy_from(&h21);
        self.k = p;
        self.nv = p + tail;
        true
    }

    /// x = V[:, ..k] y for several y at once (two real matrix products).
    fn vectors(&self, ys: &[Vec<c64>]) -> Vec<Vec<c64>> {
        let k = ys.first().map_or(0, Vec::len);
        let yr = Mat::<f64>::from_fn(k, ys.len(), |i, j| ys[j][i].re);
        let yi = Mat::<f64>::from_fn(k, ys.len(), |i, j| ys[j][i].im);
        let basis = self.v.subcols(0, k);
        let (xr, xi) = (basis * &yr, basis * &yi);
        (0..ys.len())
            .map(|j| {
                xr.col(j)
                    .iter()
                    .zip(xi.col(j).iter())
                    .map(|(a, b)| c64::new(*a, *b))
                    .collect()
            })
            .collect()
    }
}

/// Modified Gram–Schmidt, twice, on the columns of `z`; false if a column is not finite or
/// vanishes.
fn orthonormalise_columns(z: &mut Mat<c64>) -> bool {
    for j in 0..z.ncols() {
        for _ in 0..2 {
            for p in 0..j {
                let h = z.col(p).adjoint() * z.col(j);
                let zj = z.col(j) - z.col(p) * faer::Scale(h);
                z.col_mut(j).copy_from(zj);
            }
        }
        let nz = z.col(j).iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
        if !(nz.is_finite() && nz > 0.0) {
            return false;
        }
        let zj = z.col(j) * faer::Scale(c64::new(1.0 / nz, 0.0));
        z.col_mut(j).copy_from(zj);
    }
    true
}

/// Eigenvalues (and, if `vectors`, right eigenvectors) of a small real matrix, by faer's
/// unblocked Francis QR. Measured here it is about 1.5× faster than the default multishift path
/// at 80 rows and no faster at 120; without vectors it takes 0.55× the time at 80 rows.
fn small_eigen(h: &Mat<f64>, vectors: bool) -> Option<(Vec<c64>, Option<Mat<c64>>)> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd;
    let n = h.nrows();
    let mut params = <evd::EvdParams as faer::Auto<f64>>::auto();
    params.schur.blocking_threshold = usize::MAX;
    let (mut re, mut im) = (
        faer::diag::Diag::<f64>::zeros(n),
        faer::diag::Diag::<f64>::zeros(n),
    );
    let mut u = Mat::<f64>::zeros(if vectors { n } else { 0 }, if vectors { n } else { 0 });
    let par = faer::Par::Seq;
    let want = if vectors {
        evd::ComputeEigenvectors::Yes
    } else {
        evd::ComputeEigenvectors::No
    };
    let scratch =
        evd::evd_scratch::<f64>(n, evd::ComputeEigenvectors::No, want, par, params.into())
            .or(faer::linalg::temp_mat_scratch::<f64>(n + 8, 8));
    let mut buf = MemBuffer::try_new(scratch).ok()?;
    evd::evd_real(
        h.as_ref(),
        re.as_mut(),
        im.as_mut(),
        None,
        vectors.then(|| u.as_mut()),
        par,
        MemStack::new(&mut buf),
        params.into(),
    )
    .ok()?;
    let mut theta = vec![c64::new(0.0, 0.0); n];
    let mut y = vectors.then(|| Mat::<c64>::zeros(n, n));
    let mut j = 0;
    while j < n {
        if im[j] == 0.0 || j + 1 == n {
            theta[j] = c64::new(re[j], 0.0);
            if let Some(y) = y.as_mut() {
                for i in 0..n {
                    y[(i, j)] = c64::new(u[(i, j)], 0.0);
                }
            }
            j += 1;
        } else {
            theta[j] = c64::new(re[j], im[j]);
            theta[j + 1] = c64::new(re[j], -im[j]);
            if let Some(y) = y.as_mut() {
                for i in 0..n {
                    y[(i, j)] = c64::new(u[(i, j)], u[(i, j + 1)]);
                    y[(i, j + 1)] = c64::new(u[(i, j)], -u[(i, j + 1)]);
                }
            }
            j += 2;
        }
    }
    Some((theta, y))
}

/// [`hessenberg_eigenvalues`] of the upper Hessenberg part of `h` (its entries below the
/// subdiagonal are not read).
fn hessenberg_values(h: &Mat<f64>) -> Option<Vec<c64>> {
    let k = h.nrows();
    let mut a = vec![0.0; k * k];
    for j in 0..k {
        for i in 0..k.min(j + 2) {
            a[i * k + j] = h[(i, j)];
        }
    }
    hessenberg_eigenvalues(&mut a, k)
}

/// Eigenvalues of an upper Hessenberg matrix (row-major, overwritten) by the Francis
/// double-shift QR iteration on the active window only, as in EISPACK's `hqr`: no Schur vectors
/// and no reduction to Hessenberg form, which the projected matrix of a single-vector Arnoldi
/// process already has. faer's general path reduces it again and accumulates the
/// transformations, twice the work. None if an eigenvalue takes more than 60 iterations.
fn hessenberg_eigenvalues(a: &mut [f64], n: usize) -> Option<Vec<c64>> {
    let at = |i: usize, j: usize| i * n + j;
    let sign = |a: f64, b: f64| if b >= 0.0 { a.abs() } else { -a.abs() };
    let mut wr = vec![0.0; n];
    let mut wi = vec![0.0; n];
    let mut anorm = 0.0;
    for i in 0..n {
        for j in i.saturating_sub(1)..n {
            anorm += a[at(i, j)].abs();
        }
    }
    let mut nn = n as isize - 1;
    let mut t = 0.0;
    while nn >= 0 {
        let mut its = 0;
        loop {
            let un = nn as usize;
            // A negligible subdiagonal entry splits the window.
            let mut l = un;
            while l >= 1 {
                let mut s = a[at(l - 1, l - 1)].abs() + a[at(l, l)].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[at(l, l - 1)].abs() <= f64::EPSILON * s {
                    a[at(l, l - 1)] = 0.0;
                    break;
                }
                l -= 1;
            }
            let mut x = a[at(un, un)];
            if l == un {
                wr[un] = x + t;
                wi[un] = 0.0;
                nn -= 1;
                break;
            }
            let mut y = a[at(un - 1, un - 1)];
            let mut w = a[at(un, un - 1)] * a[at(un - 1, un)];
            if l == un - 1 {
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let mut z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    z = p + sign(z, p);
                    wr[un - 1] = x + z;
                    wr[un] = if z != 0.0 { x - w / z } else { x + z };
                    wi[un - 1] = 0.0;
                    wi[un] = 0.0;
                } else {
                    wr[un - 1] = x + p;
                    wr[un] = x + p;
                    wi[un - 1] = -z;
                    wi[un] = z;
                }
                nn -= 2;
                break;
            }
            if its == 60 {
                return None;
            }
            if its % 10 == 0 && its > 0 {
                // Exceptional shift.
                t += x;
                for i in 0..=un {
                    a[at(i, i)] -= x;
                }
                let s = a[at(un, un - 1)].abs() + a[at(un - 1, un - 2)].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // Two consecutive small subdiagonal entries: where the double step starts.
            let mut m = un - 2;
            let (mut p, mut q, mut r);
            loop {
                let z = a[at(m, m)];
                let rr = x - z;
                let ss = y - z;
                p = (rr * ss - w) / a[at(m + 1, m)] + a[at(m, m + 1)];
                q = a[at(m + 1, m + 1)] - z - rr - ss;
                r = a[at(m + 2, m + 1)];
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = a[at(m, m - 1)].abs() * (q.abs() + r.abs());
                let v = p.abs() * (a[at(m - 1, m - 1)].abs() + z.abs() + a[at(m + 1, m + 1)].abs());
                if u <= f64::EPSILON * v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=un {
                a[at(i, i - 2)] = 0.0;
                if i != m + 2 {
                    a[at(i, i - 3)] = 0.0;
                }
            }
            for k in m..un {
                if k != m {
                    p = a[at(k, k - 1)];
                    q = a[at(k + 1, k - 1)];
                    r = if k != un - 1 {
                        a[at(k + 2, k - 1)]
                    } else {
                        0.0
                    };
                    x = p.abs() + q.abs() + r.abs();
                    if x != 0.0 {
                        p /= x;
                        q /= x;
                        r /= x;
                    }
                }
                let s = sign((p * p + q * q + r * r).sqrt(), p);
                if s == 0.0 {
                    continue;
                }
                if k == m {
                    if l != m {
                        a[at(k, k - 1)] = -a[at(k, k - 1)];
                    }
                } else {
                    a[at(k, k - 1)] = -s * x;
                }
                p += s;
                x = p / s;
                y = q / s;
                let z = r / s;
                q /= p;
                r /= p;
                for j in k..=un {
                    let mut pp = a[at(k, j)] + q * a[at(k + 1, j)];
                    if k != un - 1 {
                        pp += r * a[at(k + 2, j)];
                        a[at(k + 2, j)] -= pp * z;
                    }
                    a[at(k + 1, j)] -= pp * y;
                    a[at(k, j)] -= pp * x;
                }
                let mmin = un.min(k + 3);
                for i in l..=mmin {
                    let mut pp = x * a[at(i, k)] + y * a[at(i, k + 1)];
                    if k != un - 1 {
                        pp += z * a[at(i, k + 2)];
                        a[at(i, k + 2)] -= pp * r;
                    }
                    a[at(i, k + 1)] -= pp * q;
                    a[at(i, k)] -= pp;
                }
            }
        }
    }
    let out: Vec<c64> = wr
        .into_iter()
        .zip(wi)
        .map(|(r, i)| c64::new(r, i))
        .collect();
    out.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(out)
}

/// A small projected matrix in row-major order with its largest column sum, as inverse
/// iteration reads it (formed once for all the Ritz values of a check).
struct Rows {
    k: usize,
    a: Vec<f64>,
    norm1: f64,
}

impl Rows {
    fn new(h: &Mat<f64>) -> Self {
        let k = h.nrows();
        let mut a = vec![0.0; k * k];
        let mut norm1 = 0.0f64;
        for j in 0..k {
            let col = h.col(j).try_as_col_major().expect("contiguous").as_slice();
            norm1 = norm1.max(col.iter().map(|v| v.abs()).sum());
            for (i, v) in col.iter().enumerate() {
                a[i * k + j] = *v;
            }
        }
        Self { k, a, norm1 }
    }
}

/// Orthonormal vectors spanning the eigenspace of the `count`-fold eigenvalue θ of the small
/// matrix `h` (lower bandwidth `band`): two steps of block inverse iteration on h − θI, with
/// the shift nudged off θ so that the factorisation stays regular. Partial pivoting only
/// looks `band` rows down, so the factorisation costs O(band·k²); only the entries on or
/// above the lower band are copied (those below are zero and never read), into `scratch`.
fn inverse_iteration(
    h: &Rows,
    theta: c64,
    count: usize,
    band: usize,
    scratch: &mut Vec<c64>,
) -> Mat<c64> {
    let k = h.k;
    let t = theta * (1.0 + 1e-13);
    let zero = c64::new(0.0, 0.0);
    // Row-major copy of h − tI: elimination and back substitution then walk rows.
    scratch.resize(k * k, zero);
    let a = &mut scratch[..];
    for i in 0..k {
        let from = i.saturating_sub(band);
        for (x, v) in a[i * k + from..(i + 1) * k]
            .iter_mut()
            .zip(&h.a[i * k + from..(i + 1) * k])
        {
            *x = c64::new(*v, 0.0);
        }
        a[i * k + i] -= t;
    }
    let scale = h.norm1;
    let tiny = f64::EPSILON * scale.max(f64::MIN_POSITIVE);
    // LU with partial pivoting inside the band; `piv[j]` is the row swapped with row j, and
    // the multipliers of column j are kept in `l[j]`.
    let mut piv = vec![0usize; k];
    let mut l = vec![zero; k * band];
    for j in 0..k {
        let last = (j + band).min(k - 1);
        let p = (j..=last)
            .max_by(|&x, &y| a[x * k + j].norm_sqr().total_cmp(&a[y * k + j].norm_sqr()))
            .unwrap_or(j);
        piv[j] = p;
        if p != j {
            for c in j..k {
                a.swap(j * k + c, p * k + c);
            }
        }
        if a[j * k + j].norm() < tiny {
            a[j * k + j] = c64::new(tiny, 0.0);
        }
        let d = a[j * k + j];
        let (top, rest) = a.split_at_mut((j + 1) * k);
        let row_j = &top[j * k + j + 1..j * k + k];
        for (r, i) in (j + 1..=last).enumerate() {
            let row_i = &mut rest[(i - j - 1) * k..(i - j) * k];
            let m = row_i[j] / d;
            l[j * band + r] = m;
            if m != zero {
                for (x, u) in row_i[j + 1..].iter_mut().zip(row_j) {
                    *x -= m * *u;
                }
            }
        }
    }
    let mut y = Mat::<c64>::from_fn(k, count, |i, j| {
        c64::new(pseudo(i, 2 * j + 1), pseudo(i, 2 * j + 2))
    });
    let mut v = vec![zero; k];
    for _ in 0..2 {
        for c in 0..count {
            for (i, vi) in v.iter_mut().enumerate() {
                *vi = y[(i, c)];
            }
            // Forward: the row swaps and L (unit, `band` below the diagonal).
            for j in 0..k {
                v.swap(j, piv[j]);
                let vj = v[j];
                for r in 0..band.min(k - 1 - j) {
                    v[j + 1 + r] -= l[j * band + r] * vj;
                }
            }
            // Backward: U, row by row.
            for j in (0..k).rev() {
                let row = &a[j * k..(j + 1) * k];
                let mut acc = v[j];
                for (u, x) in row[j + 1..].iter().zip(&v[j + 1..]) {
                    acc -= *u * *x;
                }
                v[j] = acc / row[j];
            }
            for (i, vi) in v.iter().enumerate() {
                y[(i, c)] = *vi;
            }
        }
        orthonormalise_columns(&mut y);
    }
    y
}

/// The Ritz values of the projected matrix taken by [`Arnoldi::ritz`] (by decreasing |θ|), with
/// their vectors y (‖y‖ = 1) and residuals ‖T V y − θ V y‖ formed when first asked for.
struct Ritzes {
    hk: Rows,
    /// Lower bandwidth of the projected matrix (at least 1), for inverse iteration.
    band: usize,
    theta: Vec<c64>,
    /// QR's eigenvectors, when it formed them (a projected matrix that is not banded); a
    /// single value then takes its vector from here instead of from inverse iteration.
    u: Option<Mat<c64>>,
    pairs: Vec<Option<(Vec<c64>, f64)>>,
    scratch: Vec<c64>,
}

impl Ritzes {
    fn len(&self) -> usize {
        self.theta.len()
    }

    /// The vector and residual of Ritz value `a`.
    ///
    /// Repeated Ritz values (an isotropic rotor at rest): the eigenvectors QR returns for them
    /// need not span the eigenspace, so clusters always take block inverse iteration on
    /// H_k − θI, which gives an orthonormal basis of it; with a banded H_k every value does (a
    /// cluster of one). The whole cluster is formed at once.
    fn pair(&mut self, kr: &Arnoldi, a: usize) -> (&[c64], f64) {
        if self.pairs[a].is_none() {
            let ta = self.theta[a];
            let close = |t: c64| (t - ta).norm() <= 1e-10 * ta.norm();
            let group: Vec<usize> = (0..self.len())
                .filter(|&b| self.pairs[b].is_none() && close(self.theta[b]))
                .collect();
            let ys: Vec<Vec<c64>> = match &self.u {
                Some(u) if group.len() < 2 => vec![u.col(a).iter().copied().collect()],
                _ => {
                    let y =
                        inverse_iteration(&self.hk, ta, group.len(), self.band, &mut self.scratch);
                    (0..group.len())
                        .map(|j| y.col(j).iter().copied().collect())
                        .collect()
                }
            };
            for (&b, y) in group.iter().zip(ys) {
                let resid = kr.tail_residual(&y);
                self.pairs[b] = Some((y, resid));
            }
        }
        let (y, r) = self.pairs[a].as_ref().expect("formed above");
        (y, *r)
    }
}

/// |θ| of a rigid-body mode (|λ̂| ≤ 1e-6) seen from the shift: larger than any elastic one.
fn rigid_theta(s: f64) -> f64 {
    1.0 / (s.abs() + 1e-6)
}

/// Eigenvalue candidates from Ritz values: λ̂ = σ + 1/θ, upper half plane, finite, not rigid.
struct Cand {
    lambda: c64,
    /// Index into the Ritz values.
    at: usize,
    theta: f64,
}

fn candidates(ritz: &Ritzes, s: f64) -> Vec<Cand> {
    let rigid = 1e-6;
    let mut c: Vec<Cand> = ritz
        .theta
        .iter()
        .enumerate()
        .filter(|(_, t)| t.norm() > 0.0)
        .map(|(at, t)| Cand {
            lambda: c64::new(s, 0.0) + c64::new(1.0, 0.0) / *t,
            at,
            theta: t.norm(),
        })
        .filter(|c| c.lambda.im >= -1e-9 * c.lambda.norm() && c.lambda.norm() > rigid)
        .collect();
    c.sort_by(|a, b| b.theta.total_cmp(&a.theta));
    c
}

fn start_block(len: usize, count: usize, warm: Option<&[Vec<c64>]>) -> Vec<Col<f64>> {
    // Fixed pseudo-random vectors (deterministic results) plus, for a warm start, the real and
    // imaginary parts of the previous speed's vectors folded into the same block.
    (0..count)
        .map(|b| {
            let mut v = Col::from_fn(len, |i| pseudo(i, 100 + b));
            if let Some(w) = warm {
                let norm = col_norm(&v);
                let mut acc = Col::<f64>::zeros(len);
                for (j, x) in w.iter().enumerate() {
                    let (a, c) = (pseudo(j, 200 + b), pseudo(j, 300 + b));
                    let nx = super::vec_norm(x).max(1e-300);
                    for i in 0..len {
                        acc[i] += (a * x[i].re + c * x[i].im) / nx;
                    }
                }
                let na = col_norm(&acc);
                if na > 0.0 {
                    v = &v * faer::Scale(1e-3 / norm) + &acc * faer::Scale(1.0 / na);
                }
            }
            v
        })
        .collect()
}

/// Warm start for [`sparse_eigenpairs`]: the eigenpairs of a nearby problem (the previous
/// speed of a sweep) and the Krylov dimension that converged there.
#[derive(Debug, Clone, Default)]
pub struct WarmStart {
    /// Right state vectors.
    pub right: Vec<Vec<c64>>,
    /// Their eigenvalues (scaled pencil).
    pub lambda: Vec<c64>,
    /// Krylov dimension at which to check first (where the process converged, less what the
    /// margin by which it converged suggests it could spare).
    pub dim: usize,
    /// Left state vectors of the same pairs (empty when the solve made none).
    pub left: Vec<Vec<c64>>,
    /// The sweep parameter of `lambda` ([`SparseOptions::at`]).
    at: Option<f64>,
    /// The solve before, when this one carried its pairs in the same order (see
    /// [`WarmStart::predict`]).
    before: Option<Before>,
    /// The rounding floors of the right and left residuals of carried pairs (empty after a
    /// Krylov solve).
    floors: Vec<super::track::Floors>,
}

/// Eigenpairs expected at a new parameter ([`WarmStart::predict`]); the vectors are the warm
/// start's own when there is no line to extrapolate on.
struct Prediction<'a> {
    lambda: Vec<c64>,
    /// How far each eigenvalue may lie from its prediction (about).
    radius: Vec<f64>,
    right: std::borrow::Cow<'a, [Vec<c64>]>,
    left: std::borrow::Cow<'a, [Vec<c64>]>,
}

/// Uncertainty, relative to its size, of an eigenvalue predicted without a line through two
/// earlier solves: the move of a forward or backward mode over a step of a sweep from rest
/// can be as large as the split the step opens (about 10⁻⁴ for the benchmark rotor's lowest
/// pair at 200 rpm).
const COLD_RADIUS: f64 = 1e-3;

/// The pairs of the solve before the last: parameter, eigenvalues, right and left vectors.
#[derive(Debug, Clone)]
struct Before {
    at: f64,
    lambda: Vec<c64>,
    right: Vec<Vec<c64>>,
    left: Vec<Vec<c64>>,
}

/// x₁ + t(x₁ − x₀), with x₀ first turned to x₁'s phase and scaled to its norm (eigenvectors
/// carry an arbitrary complex factor).
fn extrapolate(x1: &[c64], x0: &[c64], t: f64) -> Vec<c64> {
    let d: c64 = x0.iter().zip(x1).map(|(a, b)| a.conj() * b).sum();
    let (n0, n1) = (super::vec_norm(x0), super::vec_norm(x1));
    if !(d.norm() > 0.0 && n0 > 0.0) {
        return x1.to_vec();
    }
    let f = d / d.norm() * (n1 / n0);
    x1.iter()
        .zip(x0)
        .map(|(a, b)| a + (a - b * f) * t)
        .collect()
}

/// Krylov dimensions per decade of residual, as measured on the benchmark rotors (the
/// slowest wanted Ritz values gain about a decade every three dimensions near convergence).
const DIMS_PER_DECADE: f64 = 3.0;

impl WarmStart {
    fn record(&mut self, pairs: &[StatePair], scale: f64, dim: usize, worst: f64, at: Option<f64>) {
        self.hold(pairs, scale, at);
        self.before = None;
        self.floors.clear();
        // `worst` = the largest residual relative to the tolerance (≤ 1 when converged). A
        // failed first check costs as much as some fifteen dimensions on small models, so the
        // next speed tries one fewer only with a margin of a decade, and about half what the
        // margin would allow beyond that (a process that converged long before the dimension
        // it was given, after a larger first solve).
        let spare = if worst < 0.1 {
            (((-worst.log10() - 0.5) * 0.5 * DIMS_PER_DECADE) as usize).clamp(1, 8)
        } else {
            0
        };
        self.dim = dim.saturating_sub(spare);
    }

    /// Records pairs carried from this warm start's own, in the same order (the Krylov
    /// dimension stays, for the next solve that needs one).
    fn record_carried(
        &mut self,
        (pairs, floors): (&[StatePair], Vec<super::track::Floors>),
        scale: f64,
        at: Option<f64>,
    ) {
        self.before = self.hold(pairs, scale, at);
        self.floors = floors;
    }

    /// Holds `pairs` (solved at parameter `at`) in place of the current ones, which it returns
    /// when they had a parameter.
    fn hold(&mut self, pairs: &[StatePair], scale: f64, at: Option<f64>) -> Option<Before> {
        let lambda = pairs.iter().map(|p| p.lambda / scale).collect();
        let right = pairs.iter().map(|p| p.right.clone()).collect();
        let left = pairs.iter().map(|p| p.left.clone()).collect();
        let (lambda, right, left) = (
            std::mem::replace(&mut self.lambda, lambda),
            std::mem::replace(&mut self.right, right),
            std::mem::replace(&mut self.left, left),
        );
        std::mem::replace(&mut self.at, at).map(|at| Before {
            at,
            lambda,
            right,
            left,
        })
    }

    /// The eigenvalues and state vectors (right, left) expected at parameter `at`, with the
    /// uncertainty of each eigenvalue: on the line through the last two solves when they
    /// carried the same pairs and `at` lies within two of their steps (uncertain by half the
    /// move the line predicts), else the last ones (uncertain by [`COLD_RADIUS`] of their size).
    fn predict(&self, at: Option<f64>) -> Prediction<'_> {
        if let (Some(a), Some(a1), Some(b)) = (at, self.at, self.before.as_ref()) {
            let step = a1 - b.at;
            if b.lambda.len() == self.lambda.len()
                && step != 0.0
                && (a - a1).abs() <= 2.0 * step.abs()
            {
                let t = (a - a1) / step;
                let lines = |v1: &[Vec<c64>], v0: &[Vec<c64>]| -> Vec<Vec<c64>> {
                    v1.iter()
                        .zip(v0)
                        .map(|(x1, x0)| extrapolate(x1, x0, t))
                        .collect()
                };
                let moves: Vec<c64> = self
                    .lambda
                    .iter()
                    .zip(&b.lambda)
                    .map(|(l1, l0)| (l1 - l0) * t)
                    .collect();
                return Prediction {
                    lambda: self.lambda.iter().zip(&moves).map(|(l, d)| l + d).collect(),
                    radius: moves.iter().map(|d| 0.5 * d.norm()).collect(),
                    right: lines(&self.right, &b.right).into(),
                    left: lines(&self.left, &b.left).into(),
                };
            }
        }
        Prediction {
            lambda: self.lambda.clone(),
            radius: self.lambda.iter().map(|l| COLD_RADIUS * l.norm()).collect(),
            right: self.right[..].into(),
            left: self.left[..].into(),
        }
    }

    /// Seeds the warm start with pairs found by other means (the dense undamped path), which
    /// leave no Krylov dimension to go by: the next solve checks first where a cold one would.
    pub fn seed(&mut self, pairs: &[StatePair], scale: f64) {
        self.hold(pairs, scale, None);
        self.dim = 0;
        self.before = None;
        self.floors.clear();
    }

    /// Whether the previous eigenvalues hold a close pair (relative gap below 0.1 %), which a
    /// single start vector would resolve slowly or, for an exact repeat, not at all. (A
    /// block of two costs some ten more dimensions on the benchmark rotor.)
    fn has_close_pair(&self) -> bool {
        let l = &self.lambda;
        (0..l.len()).any(|i| (i + 1..l.len()).any(|j| (l[i] - l[j]).norm() < 1e-3 * l[i].norm()))
    }
}

/// Grows `kr` until the residuals of its `nev` wanted Ritz pairs are within `tol` of |θ|
/// (checked first at `first`, then every few steps) or the space is exhausted; returns the last
/// Ritz values, their candidates, the worst residual relative to the tolerance and whether they
/// were accepted. `count` Ritz values are formed at each check (enough for the wanted modes and
/// for what a thick restart keeps).
fn converge(
    kr: &mut Arnoldi,
    op: &mut Operator,
    first: usize,
    (nev, count, keep): (usize, usize, usize),
    (shift, tol): (f64, f64),
) -> (Ritzes, Vec<Cand>, f64, bool) {
    let cap = kr.v.ncols();
    let mut dim = first.min(cap);
    let mut restarts = 0;
    loop {
        kr.grow(op, dim);
        let mut ritz = kr.ritz(count, rigid_theta(shift));
        let cands = candidates(&ritz, shift);
        let at_end = kr.k >= kr.nv || kr.k >= cap;
        let w = if cands.len() < nev {
            f64::INFINITY
        } else {
            let mut ratio = |c: &Cand| ritz.pair(kr, c.at).1 / (tol * c.theta);
            // The wanted value of smallest |θ| usually converges last: while it is far from
            // converged, the others are not formed (each costs an inverse iteration), and its
            // ratio stands for the worst in choosing the next dimension. Near convergence (and
            // at the end of the space) all are formed: a value that has just entered the
            // wanted set can lag far behind it, and the next step must be sized by that one.
            let slowest = ratio(&cands[nev - 1]);
            if slowest > FAR && !at_end {
                slowest
            } else {
                cands[..nev].iter().map(&mut ratio).fold(slowest, f64::max)
            }
        };
        if w <= 1.0 || kr.k >= kr.nv {
            return (ritz, cands, w, w <= 1.0);
        }
        // Within a decade of the tolerance at the full dimension, the residual is at its
        // rounding floor (a few 1e-12 on large models): a restart would not lower it.
        if kr.k >= cap && w <= NEAR_FLOOR {
            return (ritz, cands, w, true);
        }
        if kr.k >= cap {
            if restarts >= MAX_RESTARTS || !kr.restart(&mut ritz, keep) {
                return (ritz, cands, w, false);
            }
            restarts += 1;
            dim = cap;
            continue;
        }
        // Each check costs an eigendecomposition of the projected matrix: not too often. Near
        // convergence the residual says how many more dimensions it needs.
        let need = if w.is_finite() {
            (w.log10() * DIMS_PER_DECADE).ceil() as usize + 2
        } else {
            usize::MAX
        };
        dim = (dim + need.clamp(2, (dim / 4).max(8))).min(cap);
    }
}

/// Residual ratio to the tolerance beyond which a check forms only the slowest wanted value
/// (whose step then exceeds ten dimensions anyway).
const FAR: f64 = 1e3;

/// How far above the tolerance a residual at the full Krylov dimension still counts as
/// converged.
const NEAR_FLOOR: f64 = 10.0;

/// Thick restarts allowed before giving up.
const MAX_RESTARTS: usize = 60;

/// The `nev` modes nearest the shift (Im λ ≥ 0), with left eigenvectors, biorthonormalised.
/// `pattern` (from [`ShiftPattern::new`] on the same structure) skips the symbolic analysis;
/// `start` seeds the Krylov spaces (e.g. with the previous speed's vectors) and is updated
/// with this solve's vectors and dimensions.
pub fn sparse_eigenpairs(
    m: &Sparse,
    c: &Sparse,
    k: &Sparse,
    scale: f64,
    opts: &SparseOptions,
    pattern: Option<&ShiftPattern>,
    mut start: Option<&mut WarmStart>,
) -> Result<Vec<StatePair>, EigenError> {
    let n = m.nrows();
    let s = opts.shift;
    let (ks, cs) = (1.0 / (scale * scale), 1.0 / scale);
    let own;
    let pattern = match pattern.filter(|p| [m, c, k].iter().all(|a| p.covers(a))) {
        Some(p) => p,
        None => {
            own = ShiftPattern::new(m, c, k)?;
            &own
        }
    };
    let lu = pattern.factor_any(&[(k, ks), (c, s * cs), (m, s * s)])?;
    let mut op = Operator {
        m,
        c,
        lu,
        n,
        shift: s,
        c_scale: cs,
        scratch: Vec::with_capacity(n),
    };
    let len = 2 * n;
    let nev = opts.nev.min(n);
    // The previous pairs carried over when the warm start has all of them with left vectors;
    // a Krylov process when they do not converge or another mode has come nearer the shift.
    if let Some(w) = start
        .as_deref_mut()
        .filter(|w| opts.left && len >= 4 * CHECK_DIM && w.carries(nev, len))
    {
        let got = carried_pairs(&mut op, [k, c, m], [ks, cs], scale, opts, pattern, w);
        if let Some((pairs, floors)) = got {
            w.record_carried((&pairs, floors), scale, opts.at);
            return Ok(pairs);
        }
    }
    // Krylov dimension before a thick restart, and what a restart keeps (real dimensions:
    // two per complex mode, plus room for the rigid-body and neighbouring Ritz values).
    let cap = 5 * nev + 24;
    // A small problem is cheaper in one pass over its whole space than in restarted cycles.
    let cap = if len <= (2 * cap).max(200) { len } else { cap };
    let keep = 2 * nev + 8;
    let warm = start
        .as_deref()
        .filter(|w| !w.right.is_empty() && w.right[0].len() == len);
    // With a warm start, the first check where the previous speed converged.
    // Without one, where a cold start converges: about 4.5·nev on the benchmark rotors (the
    // critical-speed real form at 127 dimensions for 28 values, a Campbell sweep's first speed
    // at 80 for 16); checks before that only cost a projected eigenproblem each.
    let first = match warm {
        Some(w) if w.dim > 0 => w.dim.max(nev + 4),
        _ => 4 * nev + 8,
    };
    // An isotropic rotor has every eigenvalue twice: a block of two start vectors, unless the
    // previous speed showed every eigenvalue well apart (a single vector then needs a smaller
    // space for the same accuracy).
    let block = if opts.block > 0 {
        opts.block
    } else if warm.is_some_and(|w| w.lambda.len() == w.right.len() && !w.has_close_pair()) {
        1
    } else {
        2
    };
    let starts = start_block(len, block, warm.map(|w| &w.right[..]));
    let mut right = Arnoldi::new(len, cap, &starts);
    let (mut ritz, cands, worst, ok) = converge(
        &mut right,
        &mut op,
        first,
        (nev, nev.max(keep / 2) + 4, keep),
        (s, opts.tol),
    );
    // An exhausted space (invariant, or all of it) holds every finite eigenvalue there is:
    // fewer than `nev` when M is singular and the problem small.
    let exhausted = right.k >= right.nv || right.k >= len;
    if !ok && !exhausted {
        return Err(EigenError::NoConvergence);
    }
    let wanted: Vec<Cand> = cands.into_iter().take(nev).collect();
    let lambdas: Vec<c64> = wanted.iter().map(|w| w.lambda).collect();
    let ys: Vec<Vec<c64>> = wanted
        .iter()
        .map(|w| ritz.pair(&right, w.at).0.to_vec())
        .collect();
    let rights = right.vectors(&ys);
    if !opts.left {
        let pairs: Vec<StatePair> = wanted
            .iter()
            .zip(rights)
            .map(|(w, right)| StatePair {
                lambda: w.lambda * scale,
                right,
                left: Vec::new(),
            })
            .collect();
        if let Some(w) = start {
            w.record(&pairs, scale, right.k, worst, opts.at);
        }
        return Ok(pairs);
    }
    let lefts = left_vectors(m, c, k, [ks, cs], &lambdas, pattern)?;
    let mut pairs: Vec<StatePair> = wanted
        .iter()
        .zip(rights)
        .zip(lefts)
        .map(|((w, right), left)| StatePair {
            lambda: w.lambda * scale,
            right,
            left,
        })
        .collect();
    let bprod = |psi: &[c64], phi: &[c64]| b_product(m, psi, phi);
    biorthonormalise_with(scale, &bprod, &mut pairs);
    if let Some(w) = start {
        w.record(&pairs, scale, right.k, worst, opts.at);
    }
    Ok(pairs)
}

/// ψᴴBφ for the state pencil's B = [[I, 0], [0, M]].
pub(crate) fn b_product(m: &Sparse, psi: &[c64], phi: &[c64]) -> c64 {
    let n = m.nrows();
    let mut acc = c64::new(0.0, 0.0);
    for i in 0..n {
        acc += psi[i].conj() * phi[i];
    }
    let (cp, ri, v) = (m.col_ptr(), m.row_idx(), m.val());
    for j in 0..n {
        for p in cp[j]..cp[j + 1] {
            acc += psi[n + ri[p]].conj() * phi[n + j] * v[p];
        }
    }
    acc
}

/// Dimension of the deflated Krylov space that checks carried pairs for a nearer mode.
const CHECK_DIM: usize = 16;

impl WarmStart {
    /// Whether the warm start holds `nev` pairs of state length `len` with left vectors.
    fn carries(&self, nev: usize, len: usize) -> bool {
        nev > 0
            && self.lambda.len() == nev
            && self.right.len() == nev
            && self.left.len() == nev
            && self.right.iter().chain(&self.left).all(|v| v.len() == len)
    }
}

/// The warm start's pairs carried to this problem ([`super::track`]), biorthonormalised, with
/// the rounding floors of their residuals, or None when they do not converge, when two of them
/// have become the same, or when the deflated check finds another mode nearer the shift than
/// the farthest of them.
fn carried_pairs(
    op: &mut Operator,
    [k, c, m]: [&Sparse; 3],
    [ks, cs]: [f64; 2],
    scale: f64,
    opts: &SparseOptions,
    pattern: &ShiftPattern,
    warm: &WarmStart,
) -> Option<(Vec<StatePair>, Vec<super::track::Floors>)> {
    let s = opts.shift;
    let band = pattern.band_parts([k, c, m], [ks, cs]);
    let q = super::track::Quadratic {
        m,
        c,
        k,
        ks,
        cs,
        band: band.as_ref(),
    };
    let p = warm.predict(opts.at);
    let got = super::track::carry(
        &q,
        pattern,
        (&op.lu, s, opts.tol),
        (&p.lambda, &p.radius),
        (&p.right, &p.left),
        &warm.floors,
    )?;
    // A mode that has left the upper half plane (a pair turned into two real roots) or become
    // rigid is not the same set of candidates the Krylov solver would give.
    if got
        .iter()
        .any(|g| g.lambda.im < -1e-9 * g.lambda.norm() || g.lambda.norm() <= 1e-6)
    {
        return None;
    }
    let mut pairs: Vec<StatePair> = got
        .iter()
        .map(|g| {
            let (right, left) = super::track::state_vectors(&q, g);
            StatePair {
                lambda: g.lambda * scale,
                right,
                left,
            }
        })
        .collect();
    let bprod = |psi: &[c64], phi: &[c64]| b_product(m, psi, phi);
    if !biorthonormalise_with(scale, &bprod, &mut pairs).is_empty() {
        return None;
    }
    let cut = got
        .iter()
        .map(|g| 1.0 / (g.lambda - c64::new(s, 0.0)).norm())
        .fold(f64::INFINITY, f64::min);
    let (theta, resid) = nearest_outside(op, m, &pairs)?;
    let floors = got.iter().map(|g| g.floor).collect();
    (theta + resid < cut).then_some((pairs, floors))
}

/// |θ| of the largest non-rigid Ritz value of T on the complement of `pairs` (deflated by the
/// spectral projector I − Σ xψᴴB over the pairs and their conjugates), with its residual: the
/// mode nearest the shift that `pairs` do not hold. A short Arnoldi process from a fixed start.
fn nearest_outside(op: &mut Operator, m: &Sparse, pairs: &[StatePair]) -> Option<(f64, f64)> {
    let n = op.n;
    let len = 2 * n;
    // The projector in real arithmetic: ψᴴBv = φᵀv with φ = Bᵀψ̄, and each pair removes
    // w·Re(x·φᵀv), w = 2 for a complex pair (itself and its conjugate) and 1 for a real
    // eigenvalue. F = [Re φ, Im φ] and X = w·[Re x, −Im x] per pair: v ← v − X Fᵀv, two
    // matrix–vector products.
    let np = pairs.len();
    let mut f = Mat::<f64>::zeros(len, 2 * np);
    let mut x = Mat::<f64>::zeros(len, 2 * np);
    let mut mt = vec![c64::new(0.0, 0.0); n];
    for (j, p) in pairs.iter().enumerate() {
        let wt = if p.lambda.im > 1e-9 * p.lambda.norm() {
            2.0
        } else {
            1.0
        };
        let conj2: Vec<c64> = p.left[n..].iter().map(|z| z.conj()).collect();
        mt.fill(c64::new(0.0, 0.0));
        spmv_t(m, &conj2, &mut mt, c64::new(1.0, 0.0));
        for i in 0..len {
            let phi = if i < n { p.left[i].conj() } else { mt[i - n] };
            f[(i, 2 * j)] = phi.re;
            f[(i, 2 * j + 1)] = phi.im;
            x[(i, 2 * j)] = wt * p.right[i].re;
            x[(i, 2 * j + 1)] = -wt * p.right[i].im;
        }
    }
    let mut coef = Col::<f64>::zeros(2 * np);
    let mut project = |v: &mut [f64]| {
        use faer::linalg::matmul::matmul;
        use faer::reborrow::{Reborrow, ReborrowMut};
        let mut vm = faer::MatMut::from_column_major_slice_mut(v, len, 1);
        let mut cm = coef.as_mat_mut();
        matmul(
            cm.rb_mut(),
            faer::Accum::Replace,
            f.transpose(),
            vm.rb(),
            1.0,
            faer::Par::Seq,
        );
        matmul(
            vm.rb_mut(),
            faer::Accum::Add,
            x.as_ref(),
            cm.rb(),
            -1.0,
            faer::Par::Seq,
        );
    };
    let dim = CHECK_DIM.min(len - 1);
    let mut v = Mat::<f64>::zeros(len, dim + 1);
    let mut h = Mat::<f64>::zeros(dim + 1, dim);
    let mut w = Col::<f64>::from_fn(len, |i| pseudo(i, 900));
    {
        let ws = w.try_as_col_major_mut().expect("contiguous").as_slice_mut();
        project(ws);
        project(ws);
    }
    let nw = col_norm(&w);
    if !(nw > 0.0 && nw.is_finite()) {
        return None;
    }
    v.col_mut(0).copy_from(&w * faer::Scale(1.0 / nw));
    let mut hcol = Col::<f64>::zeros(dim + 1);
    let mut k = dim;
    for j in 0..dim {
        {
            let x = v.col(j).try_as_col_major().expect("contiguous").as_slice();
            let y = w.try_as_col_major_mut().expect("contiguous").as_slice_mut();
            op.apply(x, y);
            project(y);
        }
        let before = col_norm(&w);
        hcol.fill(0.0);
        let after = orthogonalise(&v, j + 1, &mut w, &mut hcol);
        for i in 0..=j {
            h[(i, j)] = hcol[i];
        }
        h[(j + 1, j)] = after;
        if after <= 1e-12 * before || after.is_nan() {
            k = j + 1;
            h[(j + 1, j)] = 0.0;
            break;
        }
        v.col_mut(j + 1).copy_from(&w * faer::Scale(1.0 / after));
    }
    largest_ritz(&h.submatrix(0, 0, k + 1, k).to_owned(), op.shift, true)
}

/// The largest |θ| among the elastic Ritz values (|σ + 1/θ| > 10⁻⁶) of an Arnoldi process
/// with the (k + 1) × k projected matrix `h`, and its residual estimate |h_{k+1,k}|·|y_k| for
/// the unit Ritz vector y; (0, 0) when there is none. `quick`: the eigenvalues by the
/// Hessenberg QR and only that one vector by inverse iteration, where `h` allows (k ≥ 3),
/// instead of faer's general path, which forms every vector (four times the work here).
fn largest_ritz(h: &Mat<f64>, s: f64, quick: bool) -> Option<(f64, f64)> {
    let k = h.ncols();
    let hk = h.submatrix(0, 0, k, k).to_owned();
    let tail = h[(k, k - 1)].abs();
    let elastic =
        |t: &c64| t.norm() > 0.0 && (c64::new(s, 0.0) + c64::new(1.0, 0.0) / t).norm() > 1e-6;
    if let Some(theta) = (quick && k >= 3).then(|| hessenberg_values(&hk)).flatten() {
        let Some(top) = theta
            .into_iter()
            .filter(elastic)
            .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        else {
            return Some((0.0, 0.0));
        };
        let y = inverse_iteration(&Rows::new(&hk), top, 1, 1, &mut Vec::new());
        return Some((top.norm(), tail * y[(k - 1, 0)].norm()));
    }
    let (theta, y) = small_eigen(&hk, true)?;
    let y = y?;
    let mut best: Option<(f64, f64)> = None;
    for (e, t) in theta.iter().enumerate() {
        if !elastic(t) {
            continue;
        }
        let yn = (0..k).map(|i| y[(i, e)].norm_sqr()).sum::<f64>().sqrt();
        let resid = tail * y[(k - 1, e)].norm() / yn.max(f64::MIN_POSITIVE);
        if best.is_none_or(|b| t.norm() > b.0) {
            best = Some((t.norm(), resid));
        }
    }
    Some(best.unwrap_or((0.0, 0.0)))
}

/// Complex y += s·Aᵀx for a real A.
pub(super) fn spmv_t(a: &Sparse, x: &[c64], out: &mut [c64], s: c64) {
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    for j in 0..a.ncols() {
        let mut acc = c64::new(0.0, 0.0);
        for p in cp[j]..cp[j + 1] {
            acc += x[ri[p]] * v[p];
        }
        out[j] += s * acc;
    }
}

/// Left state vectors ψ for eigenvalues `lambdas` (scaled, converged) of the pencil: inverse
/// iteration on Q(λ̂)ᵀ, one factorisation per distinct eigenvalue. Members of a cluster of
/// equal eigenvalues get different start vectors, so that together they span its left space
/// (biorthonormalisation then pairs them with the right vectors).
fn left_vectors(
    m: &Sparse,
    c: &Sparse,
    k: &Sparse,
    [ks, cs]: [f64; 2],
    lambdas: &[c64],
    pattern: &ShiftPattern,
) -> Result<Vec<Vec<c64>>, EigenError> {
    let n = m.nrows();
    let one = c64::new(1.0, 0.0);
    let mut out: Vec<Vec<c64>> = Vec::with_capacity(lambdas.len());
    let mut start = 0;
    while start < lambdas.len() {
        let lam = lambdas[start];
        let mut end = start + 1;
        while end < lambdas.len() && (lambdas[end] - lam).norm() <= 1e-8 * lam.norm() {
            end += 1;
        }
        // Q(λ̂) at the eigenvalue itself is singular but for rounding, which on a small
        // pencil can leave an exactly zero pivot (the Jeffcott rotor with internal damping at
        // 10 000 rpm): the shift then moves off it by a hair, which two steps still resolve.
        let factor = |mu: c64| pattern.factor_any(&[(k, one * ks), (c, mu * cs), (m, mu * mu)]);
        let f = [0.0, 1e-10, 1e-7]
            .into_iter()
            .map(|d| factor(lam + c64::new(d, d) * lam.norm().max(1.0)))
            .find_map(Result::ok)
            .ok_or(EigenError::Singular)?;
        // Block inverse iteration: the columns are kept orthonormal, so that a cluster's
        // vectors span its whole left space instead of all leaning towards the direction
        // whose eigenvalue happens to lie nearest λ̂.
        let mut z = Mat::<c64>::from_fn(n, end - start, |i, j| {
            c64::new(
                pseudo(i, 400 + 2 * (start + j)),
                pseudo(i, 401 + 2 * (start + j)),
            )
        });
        let mut scratch = Vec::with_capacity(n);
        for _ in 0..2 {
            for j in 0..z.ncols() {
                let col = z
                    .col_mut(j)
                    .try_as_col_major_mut()
                    .expect("contiguous")
                    .as_slice_mut();
                f.solve_in_place(col, true, &mut scratch);
            }
            if !orthonormalise_columns(&mut z) {
                return Err(EigenError::NoConvergence);
            }
        }
        for (j, &lj) in lambdas[start..end].iter().enumerate() {
            let z2: Vec<c64> = z.col(j).iter().copied().collect();
            let mut z1 = vec![c64::new(0.0, 0.0); n];
            spmv_t(m, &z2, &mut z1, lj);
            spmv_t(c, &z2, &mut z1, one * cs);
            z1.extend(z2);
            out.push(z1.into_iter().map(|v| v.conj()).collect());
        }
        start = end;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lateral block of the 340-DOF benchmark rotor at reference speed `omega` (rad/s), and
    /// its frequency scale at rest; `isotropic`: with its bearings made isotropic and without
    /// cross-coupling (every mode at rest is then a repeated pair).
    fn compressor_block(omega: f64, isotropic: bool) -> ([Sparse; 3], f64) {
        use crate::model::document::Coef;
        let mut doc = crate::bench::compressor();
        if isotropic {
            for b in &mut doc.bearings {
                b.kyy = b.kxx.clone();
                b.cyy = b.cxx.clone();
                for c in [&mut b.kxy, &mut b.kyx, &mut b.cxy, &mut b.cyx] {
                    *c = Coef::Constant(0.0);
                }
            }
        }
        let model = crate::model::FeModel::from_document(&doc).unwrap();
        let system = crate::assembly::System::assemble(&model);
        let idx = system
            .blocks
            .iter()
            .max_by_key(|b| b.len())
            .unwrap()
            .clone();
        let mut pos = vec![usize::MAX; system.dofs.n()];
        for (l, &g) in idx.iter().enumerate() {
            pos[g] = l;
        }
        let sm = system.at_speed(omega);
        let mats = [&sm.m, &sm.c, &sm.k].map(|a| crate::assembly::restrict(a, &idx, &pos));
        let rest = system.at_speed(0.0);
        (mats, super::super::sparse_frequency_scale(&rest.m, &rest.k))
    }

    /// ‖(A − λ̂B)x‖ and ‖ψᴴ(A − λ̂B)‖ relative to ‖A‖ + |λ̂|‖B‖, for the dense state pencil.
    fn pencil_residuals(p: &super::super::Pencil, pair: &StatePair) -> (f64, f64) {
        let lam = pair.lambda / p.scale;
        let n2 = p.a.nrows();
        let size = p.a.norm_l2() + lam.norm() * p.b.norm_l2();
        let (mut r, mut l) = (0.0, 0.0);
        for i in 0..n2 {
            let (mut ri, mut li) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0));
            for j in 0..n2 {
                let e = c64::new(p.a[(i, j)], 0.0) - lam * p.b[(i, j)];
                ri += e * pair.right[j];
                let et = c64::new(p.a[(j, i)], 0.0) - lam * p.b[(j, i)];
                li += pair.left[j].conj() * et;
            }
            r += ri.norm_sqr();
            l += li.norm_sqr();
        }
        let (nx, ny) = (
            super::super::vec_norm(&pair.right),
            super::super::vec_norm(&pair.left),
        );
        (r.sqrt() / (size * nx), l.sqrt() / (size * ny))
    }

    /// Along a sweep the pairs are carried from speed to speed ([`carried_pairs`]) instead of a
    /// new Krylov process, and they are the same pairs a cold Krylov solve finds: on the
    /// benchmark rotor's lateral block, in two runs of 200 rpm steps (from rest and from 4000
    /// rpm), the eigenvalues agree to 1e-10, both vectors are eigenvectors of the dense state
    /// pencil, and ψᵢᴴBxⱼ = δᵢⱼ (off the diagonal to 1e-10 over the relative gap). Also with isotropic bearings, whose repeated pairs at rest are
    /// carried as blocks.
    #[test]
    fn carried_pairs_are_the_pairs_a_new_solve_finds() {
        carried_pairs_match(false);
        carried_pairs_match(true);
    }

    fn carried_pairs_match(isotropic: bool) {
        let rpm = std::f64::consts::PI / 30.0;
        let (_, scale) = compressor_block(0.0, isotropic);
        for run in [[0.0, 200.0, 400.0, 600.0], [4000.0, 4200.0, 4400.0, 4600.0]] {
            carried_run(&run, isotropic, scale, rpm);
        }
    }

    fn carried_run(run: &[f64], isotropic: bool, scale: f64, rpm: f64) {
        let mut warm = WarmStart::default();
        for (i, &speed) in run.iter().enumerate() {
            let ([m, c, k], _) = compressor_block(speed * rpm, isotropic);
            let opts = SparseOptions {
                nev: 12,
                at: Some(speed * rpm),
                ..Default::default()
            };
            let pattern = ShiftPattern::new(&m, &c, &k).unwrap();
            let got = sparse_eigenpairs(&m, &c, &k, scale, &opts, Some(&pattern), Some(&mut warm))
                .unwrap();
            // The first speed is a cold solve; the later ones are carried (a carried solve's
            // record keeps the solve before, for the prediction). The one exception: the first
            // step from rest of the rotor on anisotropic bearings, which moves its pairs about
            // as far as they are apart, goes to the Krylov solver (still checked below).
            let exception = i == 1 && run[0] == 0.0 && !isotropic;
            if !exception {
                assert_eq!(warm.before.is_some(), i > 0, "speed {speed} rpm");
            }
            if i == 0 {
                continue;
            }
            let cold = sparse_eigenpairs(&m, &c, &k, scale, &opts, Some(&pattern), None).unwrap();
            assert_eq!(got.len(), 12);
            let mut a: Vec<c64> = got.iter().map(|p| p.lambda).collect();
            let mut b: Vec<c64> = cold.iter().map(|p| p.lambda).collect();
            for v in [&mut a, &mut b] {
                v.sort_by(|x, y| x.im.total_cmp(&y.im));
            }
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).norm() < 1e-10 * y.norm(), "{speed} rpm: {x} vs {y}");
            }
            let pencil =
                super::super::Pencil::new(&m.to_dense(), &c.to_dense(), &k.to_dense(), scale);
            for (i, p) in got.iter().enumerate() {
                let (r, l) = pencil_residuals(&pencil, p);
                assert!(
                    r < 1e-12 && l < 1e-12,
                    "{speed} rpm, pair {i}: {r:.1e} {l:.1e}"
                );
                for (j, q) in got.iter().enumerate() {
                    let d = pencil.b_product(&p.left, &q.right);
                    // Distinct eigenvalues' vectors are B-orthogonal to the accuracy of the
                    // vectors (10 × the solver's tolerance) over the gap between them, which is
                    // small for a pair just splitting from rest; a pair's own product is
                    // normalised to 1.
                    let (want, tol) = if i == j {
                        (1.0, 1e-12)
                    } else {
                        (0.0, 1e-10 * p.lambda.norm() / (p.lambda - q.lambda).norm())
                    };
                    assert!(
                        (d - c64::new(want, 0.0)).norm() < tol,
                        "{speed} rpm: ψ{i}ᴴBx{j} = {d}"
                    );
                }
            }
        }
    }

    /// The quadratic's parts in band storage factorise K̂ + σĈ + σ²M as the scatter of its three
    /// matrices does: on the benchmark rotor's lateral block, at a complex shift within 10⁻³ of
    /// its sixth mode (where the carry factorises), both solve Q(σ)x = b and Q(σ)ᵀx = b with a
    /// backward error ‖b − Qx‖ / (‖Q‖_F‖x‖) below 1e-15, against a dense product.
    #[test]
    fn band_parts_factorise_as_the_matrices_do() {
        let ([m, c, k], scale) = compressor_block(3000.0 * std::f64::consts::PI / 30.0, false);
        let pattern = ShiftPattern::new(&m, &c, &k).unwrap();
        assert!(pattern.band.is_some(), "the rotor's block is banded");
        let (ks, cs) = (1.0 / (scale * scale), 1.0 / scale);
        let parts = pattern.band_parts([&k, &c, &m], [ks, cs]).unwrap();
        let pairs = sparse_eigenpairs(
            &m,
            &c,
            &k,
            scale,
            &SparseOptions::default(),
            Some(&pattern),
            None,
        )
        .unwrap();
        let mut lambdas: Vec<c64> = pairs.iter().map(|p| p.lambda / scale).collect();
        lambdas.sort_by(|a, b| a.im.total_cmp(&b.im));
        let sigma = lambdas[5] * c64::new(1.0, 1e-3);
        let one = c64::new(1.0, 0.0);
        let factors = [
            pattern.factor_quadratic(&parts, sigma).unwrap(),
            pattern
                .factor_any(&[(&k, one * ks), (&c, sigma * cs), (&m, sigma * sigma)])
                .unwrap(),
        ];
        let n = m.nrows();
        let (kd, cd, md) = (k.to_dense(), c.to_dense(), m.to_dense());
        let q = Mat::<c64>::from_fn(n, n, |i, j| {
            one * (ks * kd[(i, j)]) + sigma * (cs * cd[(i, j)]) + sigma * sigma * md[(i, j)]
        });
        let size = q.norm_l2();
        let norm = |v: &[c64]| v.iter().map(|a| a.norm_sqr()).sum::<f64>().sqrt();
        let b: Vec<c64> = (0..n)
            .map(|i| c64::new(pseudo(i, 1), pseudo(i, 2)))
            .collect();
        let mut scratch = Vec::new();
        for transpose in [false, true] {
            for (which, f) in factors.iter().enumerate() {
                let mut x = b.clone();
                f.solve_in_place(&mut x, transpose, &mut scratch);
                let r: Vec<c64> = (0..n)
                    .map(|i| {
                        b[i] - (0..n)
                            .map(|j| if transpose { q[(j, i)] } else { q[(i, j)] } * x[j])
                            .sum::<c64>()
                    })
                    .collect();
                let backward = norm(&r) / (size * norm(&x));
                assert!(
                    backward < 1e-15,
                    "factor {which}, transpose {transpose}: {backward:.1e}"
                );
            }
        }
    }

    /// A warm start holding `pairs`, as if solved at parameter 1.
    fn warm_of(pairs: &[StatePair], scale: f64) -> WarmStart {
        WarmStart {
            right: pairs.iter().map(|p| p.right.clone()).collect(),
            left: pairs.iter().map(|p| p.left.clone()).collect(),
            lambda: pairs.iter().map(|p| p.lambda / scale).collect(),
            at: Some(1.0),
            ..Default::default()
        }
    }

    /// Carried pairs that are exact but not all the nearest the shift are refused: a warm start
    /// holding the thirteen modes nearest the shift less the third gives, for twelve modes, the
    /// twelve nearest (the third among them) as a cold solve does, and the solve records a
    /// Krylov process, not a carried step.
    #[test]
    fn carried_pairs_give_way_to_a_nearer_mode() {
        let ([m, c, k], scale) = compressor_block(3000.0 * std::f64::consts::PI / 30.0, false);
        let pattern = ShiftPattern::new(&m, &c, &k).unwrap();
        let opts = |nev| SparseOptions {
            nev,
            at: Some(1.0),
            ..Default::default()
        };
        let mut thirteen =
            sparse_eigenpairs(&m, &c, &k, scale, &opts(13), Some(&pattern), None).unwrap();
        let s = SparseOptions::default().shift;
        let dist = |p: &StatePair| (p.lambda / scale - c64::new(s, 0.0)).norm();
        thirteen.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        let third = thirteen.remove(2);
        let mut warm = warm_of(&thirteen, scale);
        let solve = |warm: &mut WarmStart| {
            sparse_eigenpairs(&m, &c, &k, scale, &opts(12), Some(&pattern), Some(warm)).unwrap()
        };
        let got = solve(&mut warm);
        assert!(warm.before.is_none(), "the incomplete set was carried");
        let cold = sparse_eigenpairs(&m, &c, &k, scale, &opts(12), Some(&pattern), None).unwrap();
        assert!(
            got.iter()
                .any(|p| (p.lambda - third.lambda).norm() < 1e-10 * third.lambda.norm())
        );
        let mut a: Vec<f64> = got.iter().map(|p| p.lambda.im).collect();
        let mut b: Vec<f64> = cold.iter().map(|p| p.lambda.im).collect();
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-10 * y.abs(), "{x} vs {y}");
        }
        // The control: the complete set of the twelve nearest is carried.
        let mut complete = warm_of(&cold, scale);
        solve(&mut complete);
        assert!(
            complete.before.is_some(),
            "the complete set was not carried"
        );
    }

    /// The Hessenberg QR gives the eigenvalues faer's general eigensolver gives (to rounding
    /// relative to the largest), on a nonsymmetric Hessenberg matrix with real and complex
    /// eigenvalues, a zero subdiagonal entry (a split) and a repeated pair.
    #[test]
    fn hessenberg_qr_matches_general_eigensolver() {
        let n = 40;
        let mut h = Mat::<f64>::from_fn(n, n, |i, j| {
            if i <= j + 1 {
                pseudo(i * n + j, 7) + if i == j { 0.1 * i as f64 } else { 0.0 }
            } else {
                0.0
            }
        });
        h[(20, 19)] = 0.0;
        // A block repeated on the diagonal, decoupled below: a double complex pair.
        for (i, j, v) in [(30, 30, 1.0), (30, 31, 2.0), (31, 30, -2.0), (31, 31, 1.0)] {
            h[(i, j)] = v;
            h[(i + 2, j + 2)] = v;
        }
        h[(32, 31)] = 0.0;
        let (reference, _) = small_eigen(&h, false).expect("faer converges");
        let mut a: Vec<f64> = (0..n * n).map(|p| h[(p / n, p % n)]).collect();
        let ours = hessenberg_eigenvalues(&mut a, n).expect("QR converges");
        assert_eq!(ours.len(), n);
        let big = reference.iter().map(|z| z.norm()).fold(0.0, f64::max);
        // Each value of either list has its counterpart in the other (counting multiplicity:
        // each match is used once).
        let mut used = vec![false; n];
        for r in &reference {
            let (at, d) = ours
                .iter()
                .enumerate()
                .filter(|(i, _)| !used[*i])
                .map(|(i, o)| (i, (r - o).norm()))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .expect("one left");
            used[at] = true;
            assert!(d < 1e-10 * big, "{r}: nearest of ours is {d:.1e} away");
        }
    }

    /// The deflated check's estimate by the quick path (Hessenberg QR, one vector by inverse
    /// iteration) equals faer's general path's: on (k + 1) × k Arnoldi matrices of 16 and 5
    /// columns, with a complex top pair, |θ| agrees to 1e-12 and the residual estimate to 1e-10
    /// of |h_{k+1,k}|; with the largest value rigid (|σ + 1/θ| ≤ 10⁻⁶), both take the next.
    #[test]
    fn quick_largest_ritz_matches_the_general_path() {
        let s = -1e-3;
        for (k, rigid) in [(16, false), (5, false), (16, true)] {
            let mut h = Mat::<f64>::from_fn(k + 1, k, |i, j| {
                if i <= j + 1 {
                    pseudo(i * k + j, 11) + if i == j { 0.2 * i as f64 } else { 0.0 }
                } else {
                    0.0
                }
            });
            // A dominant complex pair in the leading block.
            for (i, j, v) in [(0, 0, 4.0), (0, 1, 3.0), (1, 0, -3.0), (1, 1, 4.0)] {
                h[(i, j)] = v;
            }
            if rigid {
                // An eigenvalue at 1/(−σ) (a rigid-body mode), decoupled at the top.
                h[(0, 0)] = -1.0 / s;
                h[(0, 1)] = 0.0;
                h[(1, 0)] = 0.0;
            }
            h[(k, k - 1)] = 0.3;
            let (t1, r1) = largest_ritz(&h, s, true).unwrap();
            let (t2, r2) = largest_ritz(&h, s, false).unwrap();
            assert!((t1 - t2).abs() < 1e-12 * t2, "k {k}: {t1} vs {t2}");
            assert!((r1 - r2).abs() < 1e-10 * 0.3, "k {k}: {r1:.3e} vs {r2:.3e}");
            if rigid {
                assert!(t1 < 0.5 / -s, "k {k}: the rigid value {t1} was taken");
            } else {
                assert!(t1 > 4.9, "k {k}: {t1} is not the dominant pair's |θ| (5)");
            }
        }
    }
}
