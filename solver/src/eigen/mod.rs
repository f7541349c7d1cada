//! Eigensolvers for the quadratic problem (λ²M + λC + K)q = 0 through its state-space pencil.
//!
//! The pencil is A x = λ̂ B x with x = [q; λ̂q], λ = s·λ̂,
//! A = [[0, I], [−K/s², −C/s]], B = [[I, 0], [0, M]]. The frequency scale s balances the
//! blocks (s² ≈ ‖K‖/‖M‖); M is never inverted, so a singular M only adds infinite
//! eigenvalues, which are dropped.

mod band;
mod relu;
mod sparse;
mod track;

pub(crate) use sparse::b_product;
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
    #[error(
        "the shifted system matrix is singular: a degree of freedom with no stiffness, damping or mass to hold it? (the dense solver, --method dense, needs no shift)"
    )]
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

/// Largest block solved densely by [`undamped_modes`]: its cost grows as n³. Measured on a
/// torsional chain for the 12 lowest modes it is 0.35 ms at 56 DOF and 5.5 ms at 200, against
/// 5.8–6.6 ms for the Krylov solver from a cold start; at 300 DOF it takes twice as long.
pub const DENSE_UNDAMPED_DOFS: usize = 200;

/// K φ = ω²M φ for symmetric K and symmetric positive definite M, densely: a Cholesky factor
/// M = LLᵀ and the symmetric eigenproblem of L⁻¹KL⁻ᵀ. Returns ω² ascending (rounding can leave
/// a rigid one slightly negative) and the shapes as M-orthonormal columns. None when the block
/// has more than [`DENSE_UNDAMPED_DOFS`] DOFs, K or M is not symmetric, or M is not positive
/// definite.
pub(crate) fn undamped_modes(
    m: &crate::assembly::Sparse,
    k: &crate::assembly::Sparse,
) -> Option<(Vec<f64>, Mat<f64>)> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let n = m.nrows();
    if n == 0 || n > DENSE_UNDAMPED_DOFS {
        return None;
    }
    let (md, mut kd) = (m.to_dense(), k.to_dense());
    let symmetric = |a: &Mat<f64>| {
        let big = a.norm_max();
        (0..n).all(|j| (0..j).all(|i| (a[(i, j)] - a[(j, i)]).abs() <= 1e-13 * big))
    };
    if !symmetric(&md) || !symmetric(&kd) {
        return None;
    }
    let llt = md.llt(faer::Side::Lower).ok()?;
    let l = llt.L();
    // L⁻¹K, transposed (K is symmetric), then L⁻¹ again: L⁻¹KL⁻ᵀ.
    solve_lower_triangular_in_place(l, kd.as_mut(), Par::Seq);
    let mut a = kd.transpose().to_owned();
    solve_lower_triangular_in_place(l, a.as_mut(), Par::Seq);
    let a = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let eig = a.self_adjoint_eigen(faer::Side::Lower).ok()?;
    let mut shapes = eig.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), shapes.as_mut(), Par::Seq);
    let w2 = eig.S().column_vector();
    Some(((0..n).map(|i| w2[i]).collect(), shapes))
}

/// The `nev` lowest elastic modes of an undamped block (C = 0, K and M symmetric, M positive
/// definite, at most [`DENSE_UNDAMPED_DOFS`] DOFs) from [`undamped_modes`], as the sparse
/// solver gives them: λ = iω with ω > 0 (|λ̂| ≤ 1e-6 counts as rigid and is left out), the
/// right vector x = [φ; λ̂φ] and the left vector ψ = [Mφ; φ/λ̂̄]/2, for which
/// ψᴴBx = (φᵀMφ + φᵀMφ)/2 = 1 with M-orthonormal φ (x is then scaled to unit norm and ψ by
/// the inverse). Other modes, the conjugate partner and the other shapes of a repeated ω
/// included, are B-orthogonal to it through the M-orthogonality of the shapes. None when the
/// block is not of that kind.
pub fn undamped_eigenpairs(
    m: &crate::assembly::Sparse,
    c: &crate::assembly::Sparse,
    k: &crate::assembly::Sparse,
    scale: f64,
    nev: usize,
) -> Option<Vec<StatePair>> {
    if c.val().iter().any(|v| *v != 0.0) {
        return None;
    }
    let (w2, shapes) = undamped_modes(m, k)?;
    let n = m.nrows();
    let mut out = Vec::new();
    for (j, &w2) in w2.iter().enumerate() {
        if out.len() == nev {
            break;
        }
        let lam = c64::new(0.0, w2.max(0.0).sqrt() / scale);
        if lam.norm() <= 1e-6 {
            continue;
        }
        let phi: Vec<f64> = (0..n).map(|i| shapes[(i, j)]).collect();
        let mut right: Vec<c64> = phi.iter().map(|&v| c64::new(v, 0.0)).collect();
        right.extend(phi.iter().map(|&v| lam * v));
        let norm = vec_norm(&right);
        let mut mphi = vec![0.0; n];
        let (cp, ri, v) = (m.col_ptr(), m.row_idx(), m.val());
        for col in 0..n {
            for p in cp[col]..cp[col + 1] {
                mphi[ri[p]] += v[p] * phi[col];
            }
        }
        // With x scaled by 1/norm, ψ scales by norm to keep ψᴴBx = 1.
        let mut left: Vec<c64> = mphi
            .iter()
            .map(|&v| c64::new(0.5 * v * norm, 0.0))
            .collect();
        left.extend(
            phi.iter()
                .map(|&v| c64::new(0.5 * v * norm, 0.0) / lam.conj()),
        );
        for x in &mut right {
            *x /= norm;
        }
        out.push(StatePair {
            lambda: lam * scale,
            right,
            left,
        });
    }
    Some(out)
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

/// The companion pencil of a complex quadratic (μ²A₂ + μA₁ + A₀)x = 0 in μ̂ = μ/s:
/// [[0, I], [−A₀/s², −A₁/s]] z = μ̂ [[I, 0], [0, A₂]] z with z = [x; μ̂x].
pub(crate) fn companion_pencil(
    a0: &Mat<c64>,
    a1: &Mat<c64>,
    a2: &Mat<c64>,
    s: f64,
) -> (Mat<c64>, Mat<c64>) {
    let n = a0.nrows();
    let mut a = Mat::<c64>::zeros(2 * n, 2 * n);
    let mut b = Mat::<c64>::zeros(2 * n, 2 * n);
    for r in 0..n {
        a[(r, n + r)] = c64::new(1.0, 0.0);
        b[(r, r)] = c64::new(1.0, 0.0);
        for c in 0..n {
            a[(n + r, c)] = -a0[(r, c)] / (s * s);
            a[(n + r, n + c)] = -a1[(r, c)] / s;
            b[(n + r, n + c)] = a2[(r, c)];
        }
    }
    (a, b)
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

    // A complex eigenvalue of a real pencil comes with its conjugate, which the real QZ stores
    // next to it. On some pencils faer's 2×2 blocks come back as two unrelated imaginary
    // values (Friswell 5.9.1 on 10 kN/m bearings at 534.07 rad/s: 11 of 42 modes were lost,
    // each block read as one mode and its conjugate); the complex QZ then solves the pencil.
    let lam = |j: usize| c64::new(s_re[j], s_im[j]) / beta[j];
    let mut paired = true;
    let mut j = 0;
    while j < n2 {
        if s_im[j] != 0.0 {
            let finite = beta[j] != 0.0 && (j + 1 >= n2 || beta[j + 1] != 0.0);
            if j + 1 >= n2 || (finite && (lam(j + 1) - lam(j).conj()).norm() > 1e-8 * lam(j).norm())
            {
                paired = false;
                break;
            }
            j += 2;
        } else {
            j += 1;
        }
    }
    if !paired {
        return dense_eigenpairs_complex(p);
    }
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
    repair_right_vectors(p, &mut pairs);
    biorthonormalise(p, &mut pairs);
    Ok(pairs)
}

/// [`dense_eigenpairs`] by the complex QZ of the pencil and of its transpose (whose right
/// vectors at λ̄ are the left vectors at λ), for where the real QZ's pairs do not hold.
fn dense_eigenpairs_complex(p: &Pencil) -> Result<Vec<StatePair>, EigenError> {
    let n2 = p.a.nrows();
    let a = Mat::<c64>::from_fn(n2, n2, |i, j| c64::new(p.a[(i, j)], 0.0));
    let b = Mat::<c64>::from_fn(n2, n2, |i, j| c64::new(p.b[(i, j)], 0.0));
    let (alpha, beta, ur) = dense_complex_gevd(a.clone(), b.clone())?;
    let (alpha_t, beta_t, ul) =
        dense_complex_gevd(a.transpose().to_owned(), b.transpose().to_owned())?;
    let finite = |al: c64, be: c64| be.norm() > 1e-13 * al.norm() && be.norm() != 0.0;
    let mut left_free: Vec<(c64, usize)> = (0..n2)
        .filter(|&e| finite(alpha_t[e], beta_t[e]))
        .map(|e| (alpha_t[e] / beta_t[e], e))
        .collect();
    let col = |u: &Mat<c64>, e: usize| -> Vec<c64> { (0..n2).map(|i| u[(i, e)]).collect() };
    let mut pairs = Vec::new();
    for e in 0..n2 {
        if !finite(alpha[e], beta[e]) {
            continue;
        }
        let l = alpha[e] / beta[e];
        // One of each conjugate pair (a real eigenvalue has a rounding-size imaginary part).
        if l.im < -1e-10 * l.norm() {
            continue;
        }
        let want = l.conj();
        let Some(k) = (0..left_free.len()).min_by(|&x, &y| {
            (left_free[x].0 - want)
                .norm()
                .total_cmp(&(left_free[y].0 - want).norm())
        }) else {
            continue;
        };
        let (_, el) = left_free.swap_remove(k);
        let lam = if l.im < 0.0 { c64::new(l.re, 0.0) } else { l };
        pairs.push(StatePair {
            lambda: lam * p.scale,
            right: col(&ur, e),
            left: col(&ul, el),
        });
    }
    repair_right_vectors(p, &mut pairs);
    biorthonormalise(p, &mut pairs);
    Ok(pairs)
}

fn finite(v: &[c64]) -> bool {
    v.iter().all(|z| z.re.is_finite() && z.im.is_finite())
}

/// QZ's back-substitution can leave the second vector of a repeated real eigenvalue NaN (a
/// damper to a massless node, whose overdamped root −k/c comes twice, once per direction):
/// such a vector is found again by inverse iteration next to the eigenvalue, kept apart from
/// the vectors of the same eigenvalue found already. Its left vector is rebuilt with the
/// cluster's ([`biorthonormalise`]).
fn repair_right_vectors(p: &Pencil, pairs: &mut [StatePair]) {
    let n2 = p.a.nrows();
    for k in 0..pairs.len() {
        if finite(&pairs[k].right) {
            continue;
        }
        let lam = pairs[k].lambda;
        let others: Vec<Vec<c64>> = pairs
            .iter()
            .enumerate()
            .filter(|(j, q)| {
                *j != k
                    && (q.lambda - lam).norm() <= CLUSTER * lam.norm().max(p.scale)
                    && finite(&q.right)
            })
            .map(|(_, q)| {
                let nq = q.right.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
                q.right.iter().map(|z| z / nq).collect()
            })
            .collect();
        let l = lam / p.scale;
        let mu = l + c64::new(1e-9, 1e-9) * l.norm().max(1.0);
        let lu = Mat::<c64>::from_fn(n2, n2, |i, j| c64::new(p.a[(i, j)], 0.0) - mu * p.b[(i, j)])
            .partial_piv_lu();
        let mut x: Vec<c64> = (0..n2)
            .map(|i| c64::new(1.0 + (i as f64 * 0.618_034).fract(), 0.0))
            .collect();
        for _ in 0..3 {
            for o in &others {
                let h: c64 = o.iter().zip(&x).map(|(a, b)| a.conj() * b).sum();
                for (xi, oi) in x.iter_mut().zip(o) {
                    *xi -= h * oi;
                }
            }
            let rhs = Mat::<c64>::from_fn(n2, 1, |i, _| {
                (0..n2).fold(c64::new(0.0, 0.0), |s, j| s + p.b[(i, j)] * x[j])
            });
            use faer::linalg::solvers::Solve;
            let y = lu.solve(&rhs);
            let ny = (0..n2).map(|i| y[(i, 0)].norm_sqr()).sum::<f64>().sqrt();
            if !(ny.is_finite() && ny > 0.0) {
                break;
            }
            x = (0..n2).map(|i| y[(i, 0)] / ny).collect();
        }
        if finite(&x) {
            pairs[k].right = x;
        }
    }
}

/// P = Yᴴ B X for one cluster; Y ← Y P⁻ᴴ gives Yᴴ B X = I. Returns false (and leaves the
/// vectors alone) when P is numerically singular.
fn biorthonormalise_cluster(
    bprod: &dyn Fn(&[c64], &[c64]) -> c64,
    pairs: &mut [StatePair],
    idx: &[usize],
) -> bool {
    let k = idx.len();
    if k == 1 {
        // A single eigenvalue: ψ ← ψ / conj(ψᴴBφ) (what the general case does for a 1×1
        // matrix, without its decompositions).
        let p = &mut pairs[idx[0]];
        let d = bprod(&p.left, &p.right);
        if !(d.norm() > 0.0 && d.re.is_finite() && d.im.is_finite()) {
            return false;
        }
        let w = c64::new(1.0, 0.0) / d.conj();
        for z in &mut p.left {
            *z *= w;
        }
        return true;
    }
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

/// Eigenvalues this close (relative to the larger of the pencil's frequency scale and |λ|)
/// are one eigenvalue: their eigenvectors are biorthonormalised together.
pub(crate) const CLUSTER: f64 = 1e-8;

/// Biorthonormalises every cluster of (numerically) equal eigenvalues with the B-product
/// `bprod`; returns the clusters whose left basis was degenerate and left unchanged.
pub(crate) fn biorthonormalise_with(
    scale: f64,
    bprod: &dyn Fn(&[c64], &[c64]) -> c64,
    pairs: &mut [StatePair],
) -> Vec<Vec<usize>> {
    let tol = CLUSTER;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The dense undamped path gives eigenpairs of the state pencil itself: A x = λ̂Bx,
    /// ψᴴA = λ̂ψᴴB, ψᴴBx = 1 and ψᵢᴴBxⱼ = 0 between different modes and conjugate partners, on
    /// a fixed–free chain with a consistent (non-diagonal) mass; a damped block is refused.
    #[test]
    fn undamped_pairs_are_eigenpairs_of_the_pencil() {
        let n = 6;
        let mut tk = Vec::new();
        let mut tm = Vec::new();
        for i in 0..n {
            let kd = if i + 1 == n { 1.0e6 } else { 2.0e6 };
            tk.push(faer::sparse::Triplet::new(
                i,
                i,
                kd * (1.0 + 0.1 * i as f64),
            ));
            tm.push(faer::sparse::Triplet::new(i, i, 0.7 + 0.05 * i as f64));
            if i + 1 < n {
                for (r, c) in [(i, i + 1), (i + 1, i)] {
                    tk.push(faer::sparse::Triplet::new(r, c, -1.0e6));
                    tm.push(faer::sparse::Triplet::new(r, c, 0.15));
                }
            }
        }
        let sp = |t: &[faer::sparse::Triplet<usize, usize, f64>]| {
            faer::sparse::SparseColMat::try_new_from_triplets(n, n, t).unwrap()
        };
        let (k, m, c) = (sp(&tk), sp(&tm), sp(&[]));
        let scale = sparse_frequency_scale(&m, &k);
        let pairs = undamped_eigenpairs(&m, &c, &k, scale, 4).unwrap();
        assert_eq!(pairs.len(), 4);
        let pencil = Pencil::new(&m.to_dense(), &c.to_dense(), &k.to_dense(), scale);
        let apply = |a: &Mat<f64>, x: &[c64], t: bool| -> Vec<c64> {
            (0..2 * n)
                .map(|i| {
                    (0..2 * n).fold(c64::new(0.0, 0.0), |s, j| {
                        s + x[j] * if t { a[(j, i)] } else { a[(i, j)] }
                    })
                })
                .collect()
        };
        let big = pencil.a.norm_max().max(1.0);
        let mut all = Vec::new();
        for p in &pairs {
            let l = p.lambda / scale;
            assert!(l.re == 0.0 && l.im > 0.0);
            let (ax, bx) = (
                apply(&pencil.a, &p.right, false),
                apply(&pencil.b, &p.right, false),
            );
            let r = ax
                .iter()
                .zip(&bx)
                .map(|(a, b)| (*a - l * *b).norm())
                .fold(0.0, f64::max);
            assert!(r <= 1e-12 * big, "right residual {r}");
            // ψᴴA = λ̂ψᴴB ⇔ Aᵀψ̄ = λ̂Bᵀψ̄.
            let psib: Vec<c64> = p.left.iter().map(|z| z.conj()).collect();
            let (at, bt) = (apply(&pencil.a, &psib, true), apply(&pencil.b, &psib, true));
            let nl = vec_norm(&p.left);
            let r = at
                .iter()
                .zip(&bt)
                .map(|(a, b)| (*a - l * *b).norm())
                .fold(0.0, f64::max);
            assert!(r <= 1e-12 * big * nl, "left residual {r}");
            all.push((p.left.clone(), p.right.clone()));
            // The conjugate partner (λ̂̄): conjugated vectors.
            let conj = |v: &[c64]| v.iter().map(|z| z.conj()).collect::<Vec<_>>();
            all.push((conj(&p.left), conj(&p.right)));
        }
        for (i, (psi, _)) in all.iter().enumerate() {
            for (j, (_, x)) in all.iter().enumerate() {
                let v = pencil.b_product(psi, x);
                let want = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (v - c64::new(want, 0.0)).norm() <= 1e-12,
                    "ψ{i}ᴴBx{j} = {v}"
                );
            }
        }
        // Ascending frequencies, the lowest first.
        assert!(pairs.windows(2).all(|w| w[0].lambda.im < w[1].lambda.im));
        let damped = sp(&[faer::sparse::Triplet::new(0, 0, 1.0)]);
        assert!(undamped_eigenpairs(&m, &damped, &k, scale, 4).is_none());
    }
}
