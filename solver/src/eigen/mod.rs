//! Eigensolvers for the quadratic problem (λ²M + λC + K)q = 0 through its state-space pencil.
//!
//! The pencil is A x = λ̂ B x with x = [q; λ̂q], λ = s·λ̂,
//! A = [[0, I], [−K/s², −C/s]], B = [[I, 0], [0, M]]. The frequency scale s balances the
//! blocks (s² ≈ ‖K‖/‖M‖); M is never inverted, so a singular M only adds infinite
//! eigenvalues, which are dropped.

mod band;
mod sparse;

pub use sparse::{ShiftPattern, SparseOptions, WarmStart, sparse_eigenpairs};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::gevd;
use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, Par, c64};

/// Errors of the eigensolvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EigenError {
    /// The QZ iteration did not converge.
    #[error("the eigenvalue iteration did not converge")]
    NoConvergence,
    /// The shifted matrix could not be factorised (the shift is an eigenvalue).
    #[error("the shifted system matrix is singular; try another shift")]
    Singular,
    /// The problem is larger than the dense path accepts.
    #[error(
        "{0} DOFs is too many for the dense eigensolver (at most {MAX_DENSE_DOFS}); use the sparse one (--method sparse)"
    )]
    TooLarge(usize),
}

/// The dense path refuses larger problems: its time grows with (2n)³ (about 10 minutes at
/// 1500 DOF on a 2-core machine) and its memory with (2n)².
pub const MAX_DENSE_DOFS: usize = 1500;

/// One eigenpair of the state pencil.
#[derive(Debug, Clone)]
pub struct StatePair {
    /// Eigenvalue λ (unscaled, 1/s).
    pub lambda: c64,
    /// Right eigenvector of the scaled pencil (length 2n).
    pub right: Vec<c64>,
    /// Left eigenvector of the scaled pencil, ψᴴA = λ̂ψᴴB, normalised so that ψᴴBφ = 1.
    pub left: Vec<c64>,
}

/// The state pencil of a quadratic problem.
pub struct Pencil {
    /// A.
    pub a: Mat<f64>,
    /// B.
    pub b: Mat<f64>,
    /// Frequency scale s, rad/s.
    pub scale: f64,
}

/// A frequency scale s with s² = ‖K‖_F/‖M‖_F (1 if either vanishes).
pub fn frequency_scale(m: &Mat<f64>, k: &Mat<f64>) -> f64 {
    let (nm, nk) = (m.norm_l2(), k.norm_l2());
    if nm > 0.0 && nk > 0.0 {
        (nk / nm).sqrt()
    } else {
        1.0
    }
}

/// The 2-norm of a complex vector.
pub fn vec_norm(v: &[c64]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

/// [`frequency_scale`] of sparse matrices: s² = ‖K‖_F/‖M‖_F (1 if either vanishes).
pub fn sparse_frequency_scale(m: &crate::assembly::Sparse, k: &crate::assembly::Sparse) -> f64 {
    let fro = |a: &crate::assembly::Sparse| a.val().iter().map(|v| v * v).sum::<f64>().sqrt();
    let (nm, nk) = (fro(m), fro(k));
    if nm > 0.0 && nk > 0.0 {
        (nk / nm).sqrt()
    } else {
        1.0
    }
}

impl Pencil {
    /// Builds the pencil with frequency scale `scale`.
    pub fn new(m: &Mat<f64>, c: &Mat<f64>, k: &Mat<f64>, scale: f64) -> Self {
        let n = m.nrows();
        let mut a = Mat::zeros(2 * n, 2 * n);
        let mut b = Mat::zeros(2 * n, 2 * n);
        let (s1, s2) = (1.0 / scale, 1.0 / (scale * scale));
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            b[(i, i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -k[(i, j)] * s2;
                a[(n + i, n + j)] = -c[(i, j)] * s1;
                b[(n + i, n + j)] = m[(i, j)];
            }
        }
        Self { a, b, scale }
    }

    /// ψᴴ B φ.
    pub fn b_product(&self, psi: &[c64], phi: &[c64]) -> c64 {
        let mut s = c64::new(0.0, 0.0);
        for (i, p) in psi.iter().enumerate() {
            let bp = phi
                .iter()
                .enumerate()
                .filter(|(j, _)| self.b[(i, *j)] != 0.0)
                .fold(c64::new(0.0, 0.0), |acc, (j, f)| acc + *f * self.b[(i, j)]);
            s += p.conj() * bp;
        }
        s
    }
}

/// QZ parameters: the unblocked (classic double-shift) QZ. faer 0.24's blocked QZ with
/// aggressive early deflation overflows an index on pencils with many repeated eigenvalues
/// (isotropic rotors at rest), so it is switched off; for the dense sizes accepted here the
/// unblocked sweep costs the same order of work.
fn qz_params<T: faer::traits::ComplexField>() -> gevd::GevdParams {
    let mut p = <gevd::GevdParams as faer::Auto<T>>::auto();
    p.schur.blocking_threshold = usize::MAX;
    p
}

/// Eigenvalues (α, β) and right eigenvectors of a complex pencil (A, B), with the same QZ
/// parameters as the real path.
#[allow(clippy::type_complexity)]
pub fn dense_complex_gevd(
    mut a: Mat<c64>,
    mut b: Mat<c64>,
) -> Result<(Vec<c64>, Vec<c64>, Mat<c64>), EigenError> {
    let n = a.nrows();
    let mut s = faer::diag::Diag::<c64>::zeros(n);
    let mut beta = faer::diag::Diag::<c64>::zeros(n);
    let mut ur = Mat::<c64>::zeros(n, n);
    let par = Par::Seq;
    let scratch = gevd::gevd_scratch::<c64>(
        n,
        faer::linalg::evd::ComputeEigenvectors::No,
        faer::linalg::evd::ComputeEigenvectors::Yes,
        par,
        Default::default(),
    )
    .or(faer::linalg::temp_mat_scratch::<c64>(n + 8, 8));
    let mut mem = MemBuffer::new(scratch);
    gevd::gevd_cplx(
        a.as_mut(),
        b.as_mut(),
        s.as_mut(),
        beta.as_mut(),
        None,
        Some(ur.as_mut()),
        par,
        MemStack::new(&mut mem),
        qz_params::<c64>().into(),
    )
    .map_err(|_| EigenError::NoConvergence)?;
    Ok((
        (0..n).map(|i| s[i]).collect(),
        (0..n).map(|i| beta[i]).collect(),
        ur,
    ))
}

/// All finite eigenpairs of the pencil with Im λ ≥ 0 (one of each conjugate pair), with
/// left eigenvectors biorthonormalised within clusters of repeated eigenvalues.
pub fn dense_eigenpairs(p: &Pencil) -> Result<Vec<StatePair>, EigenError> {
    let n2 = p.a.nrows();
    if n2 / 2 > MAX_DENSE_DOFS {
        return Err(EigenError::TooLarge(n2 / 2));
    }
    let mut a = p.a.clone();
    let mut b = p.b.clone();
    let mut s_re = faer::diag::Diag::<f64>::zeros(n2);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n2);
    let mut beta = faer::diag::Diag::<f64>::zeros(n2);
    let mut ul = Mat::<f64>::zeros(n2, n2);
    let mut ur = Mat::<f64>::zeros(n2, n2);
    let par = Par::Seq;
    let scratch = gevd::gevd_scratch::<f64>(
        n2,
        faer::linalg::evd::ComputeEigenvectors::Yes,
        faer::linalg::evd::ComputeEigenvectors::Yes,
        par,
        Default::default(),
    )
    // faer 0.24 under-reports the eigenvector back-substitution workspace for small pencils
    // (n < 8 panics inside `solve_complex_shifted_2x2`); a few extra columns cover it.
    .or(faer::linalg::temp_mat_scratch::<c64>(n2 + 8, 8));
    let mut mem = MemBuffer::new(scratch);
    gevd::gevd_real(
        a.as_mut(),
        b.as_mut(),
        s_re.as_mut(),
        s_im.as_mut(),
        beta.as_mut(),
        Some(ul.as_mut()),
        Some(ur.as_mut()),
        par,
        MemStack::new(&mut mem),
        qz_params::<f64>().into(),
    )
    .map_err(|_| EigenError::NoConvergence)?;

    let mut pairs = Vec::new();
    let mut j = 0;
    while j < n2 {
        let (re, im, be) = (s_re[j], s_im[j], beta[j]);
        let complex = im != 0.0 && j + 1 < n2;
        let finite = be.abs() > 1e-13 * (re.abs() + im.abs()) && be != 0.0;
        if finite {
            let lam_hat = c64::new(re / be, im / be);
            let col = |u: &Mat<f64>, conj: bool| -> Vec<c64> {
                (0..n2)
                    .map(|i| {
                        if complex {
                            let v = c64::new(u[(i, j)], u[(i, j + 1)]);
                            if conj { v.conj() } else { v }
                        } else {
                            c64::new(u[(i, j)], 0.0)
                        }
                    })
                    .collect()
            };
            // The pair stored at (j, j+1) holds λ̂ and its conjugate; keep the one with Im > 0.
            let flip = lam_hat.im < 0.0;
            let lam_hat = if flip { lam_hat.conj() } else { lam_hat };
            pairs.push(StatePair {
                lambda: lam_hat * p.scale,
                right: col(&ur, flip),
                // faer stores the left vector of λ̂ as the conjugate of the right-vector convention.
                left: col(&ul, !flip),
            });
        }
        j += if complex { 2 } else { 1 };
    }
    biorthonormalise(p, &mut pairs);
    Ok(pairs)
}

/// P = Yᴴ B X for one cluster; Y ← Y P⁻ᴴ gives Yᴴ B X = I. Returns false (and leaves the
/// vectors alone) when P is numerically singular.
fn biorthonormalise_cluster(
    bprod: &dyn Fn(&[c64], &[c64]) -> c64,
    pairs: &mut [StatePair],
    idx: &[usize],
) -> bool {
    let k = idx.len();
    let pm = Mat::<c64>::from_fn(k, k, |i, j| {
        bprod(&pairs[idx[i]].left, &pairs[idx[j]].right)
    });
    let Ok(sv) = pm.singular_values() else {
        return false;
    };
    let (smax, smin) = (sv[0], sv[k - 1]);
    if !(smin.is_finite() && smax.is_finite() && smin > 1e-10 * smax && smin > 0.0) {
        return false;
    }
    let inv_h = pm.partial_piv_lu().inverse().adjoint().to_owned();
    let old: Vec<Vec<c64>> = idx.iter().map(|&i| pairs[i].left.clone()).collect();
    let n2 = old[0].len();
    for (c, &pi) in idx.iter().enumerate() {
        let mut v = vec![c64::new(0.0, 0.0); n2];
        for (r, o) in old.iter().enumerate() {
            let w = inv_h[(r, c)];
            for t in 0..n2 {
                v[t] += o[t] * w;
            }
        }
        pairs[pi].left = v;
    }
    true
}

/// Left vectors of a cluster from (A − μB)ᴴ ψ = Bᴴ φᵢ with μ next to the cluster's
/// eigenvalue: the solutions are dominated by the left eigenspace, one per right vector.
fn left_by_inverse_iteration(p: &Pencil, pairs: &mut [StatePair], idx: &[usize]) {
    let n2 = p.a.nrows();
    let lam = pairs[idx[0]].lambda / p.scale;
    let mu = lam + c64::new(1e-9, 1e-9) * lam.norm().max(1.0);
    let shifted = Mat::<c64>::from_fn(n2, n2, |i, j| {
        c64::new(p.a[(j, i)], 0.0) - mu.conj() * p.b[(j, i)]
    });
    let lu = shifted.partial_piv_lu();
    for &pi in idx {
        let rhs = Mat::<c64>::from_fn(n2, 1, |i, _| {
            (0..n2).fold(c64::new(0.0, 0.0), |s, j| {
                s + pairs[pi].right[j] * p.b[(j, i)]
            })
        });
        use faer::linalg::solvers::Solve;
        let x = lu.solve(&rhs);
        let norm = (0..n2).map(|i| x[(i, 0)].norm_sqr()).sum::<f64>().sqrt();
        if norm.is_finite() && norm > 0.0 {
            pairs[pi].left = (0..n2).map(|i| x[(i, 0)] / norm).collect();
        }
    }
}

/// Makes ψᵢᴴBφⱼ = δᵢⱼ within each cluster of (numerically) equal eigenvalues, where QZ
/// returns an arbitrary basis of the left and right eigenspaces.
fn biorthonormalise(p: &Pencil, pairs: &mut [StatePair]) {
    let bprod = |psi: &[c64], phi: &[c64]| p.b_product(psi, phi);
    for idx in biorthonormalise_with(p.scale, &bprod, pairs) {
        // QZ can return a degenerate left basis for a repeated eigenvalue (the same vector
        // twice); rebuild it by one step of inverse iteration on the adjoint pencil.
        left_by_inverse_iteration(p, pairs, &idx);
        biorthonormalise_cluster(&bprod, pairs, &idx);
    }
}

/// Biorthonormalises every cluster of (numerically) equal eigenvalues with the B-product
/// `bprod`; returns the clusters whose left basis was degenerate and left unchanged.
pub(crate) fn biorthonormalise_with(
    scale: f64,
    bprod: &dyn Fn(&[c64], &[c64]) -> c64,
    pairs: &mut [StatePair],
) -> Vec<Vec<usize>> {
    let tol = 1e-8;
    let mut order: Vec<usize> = (0..pairs.len()).collect();
    order.sort_by(|&x, &y| {
        pairs[x]
            .lambda
            .im
            .total_cmp(&pairs[y].lambda.im)
            .then(pairs[x].lambda.re.total_cmp(&pairs[y].lambda.re))
    });
    let mut failed = Vec::new();
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        let l0 = pairs[order[start]].lambda;
        let size = scale.max(l0.norm());
        while end < order.len() && (pairs[order[end]].lambda - l0).norm() <= tol * size {
            end += 1;
        }
        let idx: Vec<usize> = order[start..end].to_vec();
        if !biorthonormalise_cluster(bprod, pairs, &idx) {
            failed.push(idx);
        }
        start = end;
    }
    failed
}
