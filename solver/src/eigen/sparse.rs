//! Shift-invert Arnoldi on the sparse state pencil: the modes nearest a (real) shift, with left
//! eigenvectors from the adjoint operator.
//!
//! With the scaled pencil A x = λ̂ B x of [`super::Pencil`] and a real shift σ, the operator
//! T = (A − σB)⁻¹B is applied without forming A: for y = T x,
//! Q(σ) y₁ = −M x₂ − (Ĉ + σM) x₁, y₂ = x₁ + σ y₁, with Q(σ) = K̂ + σĈ + σ²M factorised once
//! (sparse LU). Its eigenvalues θ = 1/(λ̂ − σ) are largest for the λ̂ nearest σ, i.e. the
//! lowest modes for σ just below 0. The adjoint T' = (Aᵀ − σBᵀ)⁻¹Bᵀ uses the same factors
//! (Qᵀ y₂ = −x₁ − σ M ᵀx₂, y₁ = Mᵀx₂ + (Ĉᵀ + σMᵀ) y₂); its eigenvectors are the conjugated
//! left eigenvectors ψ̄ of the pencil.

use faer::linalg::solvers::SolveCore;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, c64};

use super::{EigenError, StatePair, biorthonormalise_with};
use crate::assembly::{Sparse, triplets};

/// Options of the sparse eigensolver.
#[derive(Debug, Clone)]
pub struct SparseOptions {
    /// Modes wanted (eigenvalues with Im λ ≥ 0 nearest the shift, rigid-body ones excluded).
    pub nev: usize,
    /// Real shift in units of the pencil's frequency scale (just below 0: the lowest modes).
    pub shift: f64,
    /// Relative Ritz residual for convergence.
    pub tol: f64,
}

impl Default for SparseOptions {
    fn default() -> Self {
        Self {
            nev: 12,
            shift: -1e-2,
            tol: 1e-12,
        }
    }
}

fn spmv(a: &Sparse, x: &[c64], transpose: bool, out: &mut [c64], scale: f64) {
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            let (r, w) = (ri[p], v[p] * scale);
            if transpose {
                out[j] += x[r] * w;
            } else {
                out[r] += x[j] * w;
            }
        }
    }
}

struct Operator<'a> {
    m: &'a Sparse,
    c: &'a Sparse,
    lu: faer::sparse::linalg::solvers::Lu<usize, f64>,
    n: usize,
    shift: f64,
    c_scale: f64,
}

impl Operator<'_> {
    fn solve(&self, rhs: &[c64], transpose: bool) -> Vec<c64> {
        let n = self.n;
        let mut b = Mat::<f64>::from_fn(n, 2, |i, j| if j == 0 { rhs[i].re } else { rhs[i].im });
        if transpose {
            self.lu
                .solve_transpose_in_place_with_conj(Conj::No, b.as_mut());
        } else {
            self.lu.solve_in_place_with_conj(Conj::No, b.as_mut());
        }
        (0..n).map(|i| c64::new(b[(i, 0)], b[(i, 1)])).collect()
    }

    /// y = T x (or T' x for the adjoint).
    fn apply(&self, x: &[c64], adjoint: bool) -> Vec<c64> {
        let n = self.n;
        let s = self.shift;
        let (x1, x2) = x.split_at(n);
        let zero = c64::new(0.0, 0.0);
        if !adjoint {
            let mut rhs = vec![zero; n];
            spmv(self.m, x2, false, &mut rhs, -1.0);
            spmv(self.c, x1, false, &mut rhs, -self.c_scale);
            spmv(self.m, x1, false, &mut rhs, -s);
            let y1 = self.solve(&rhs, false);
            let mut y = y1.clone();
            y.extend(x1.iter().zip(&y1).map(|(a, b)| *a + *b * s));
            y
        } else {
            let mut rhs: Vec<c64> = x1.iter().map(|v| -*v).collect();
            spmv(self.m, x2, true, &mut rhs, -s);
            let y2 = self.solve(&rhs, true);
            let mut y1 = vec![zero; n];
            spmv(self.m, x2, true, &mut y1, 1.0);
            spmv(self.c, &y2, true, &mut y1, self.c_scale);
            spmv(self.m, &y2, true, &mut y1, s);
            y1.extend(y2);
            y1
        }
    }
}

fn dot(a: &[c64], b: &[c64]) -> c64 {
    a.iter()
        .zip(b)
        .fold(c64::new(0.0, 0.0), |s, (x, y)| s + x.conj() * y)
}

/// Ritz pairs (θ, vector, residual ‖Tx − θx‖) of T on a block Krylov space of dimension up to
/// `m` grown from `starts`. A block (rather than a single vector) is needed because an isotropic
/// rotor has every eigenvalue twice, and a single-vector Krylov space holds only one vector of
/// each eigenspace.
fn block_krylov(
    op: &Operator,
    starts: &[Vec<c64>],
    m: usize,
    adjoint: bool,
    keep: usize,
) -> Vec<(c64, Vec<c64>, f64)> {
    let len = starts[0].len();
    let cap = m + starts.len();
    // Basis V and images W = T·V as matrix columns, so projections run as matrix products.
    let mut v = Mat::<c64>::zeros(len, cap);
    let mut w = Mat::<c64>::zeros(len, m);
    let mut nv = 0;
    let orth = |v: &Mat<c64>, nv: usize, x: &mut Mat<c64>| -> f64 {
        let before = x.norm_l2();
        for _ in 0..2 {
            let basis = v.subcols(0, nv);
            let h = basis.adjoint() * &*x;
            *x -= basis * h;
        }
        let after = x.norm_l2();
        if after > 1e-10 * before.max(1e-300) {
            after
        } else {
            0.0
        }
    };
    for st in starts {
        let mut x = Mat::<c64>::from_fn(len, 1, |i, _| st[i]);
        let nx = orth(&v, nv, &mut x);
        if nx > 0.0 {
            v.col_mut(nv)
                .copy_from(x.col(0) * faer::Scale(c64::new(1.0 / nx, 0.0)));
            nv += 1;
        }
    }
    let mut p = 0;
    while p < nv && p < m {
        let col: Vec<c64> = v.col(p).iter().copied().collect();
        let tv = op.apply(&col, adjoint);
        let mut x = Mat::<c64>::from_fn(len, 1, |i, _| tv[i]);
        w.col_mut(p).copy_from(x.col(0));
        if nv < cap {
            let nx = orth(&v, nv, &mut x);
            if nx > 0.0 {
                v.col_mut(nv)
                    .copy_from(x.col(0) * faer::Scale(c64::new(1.0 / nx, 0.0)));
                nv += 1;
            }
        }
        p += 1;
    }
    let (vp, wp) = (v.subcols(0, p), w.subcols(0, p));
    let h = vp.adjoint() * wp;
    let Ok(eig) = h.eigen() else {
        return Vec::new();
    };
    let (s, u) = (eig.S(), eig.U());
    // Only the Ritz pairs nearest the shift (largest |θ|) are assembled.
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&a, &b| s[b].norm().total_cmp(&s[a].norm()));
    order.truncate(keep.min(p));
    let uk = Mat::<c64>::from_fn(p, order.len(), |r, c| u[(r, order[c])]);
    let x = vp * &uk;
    let tx = wp * &uk;
    order
        .iter()
        .enumerate()
        .map(|(c, &k)| {
            let theta = s[k];
            let xn = x.col(c).norm_l2();
            let r = (tx.col(c) - x.col(c) * faer::Scale(theta)).norm_l2() / xn.max(1e-300);
            (theta, x.col(c).iter().map(|z| *z / xn).collect(), r)
        })
        .collect()
}

/// The `nev` modes nearest the shift (Im λ ≥ 0), with left eigenvectors, biorthonormalised.
/// `start`, if given, seeds the Krylov space (e.g. the previous speed's right vectors).
pub fn sparse_eigenpairs(
    m: &Sparse,
    c: &Sparse,
    k: &Sparse,
    scale: f64,
    opts: &SparseOptions,
    start: Option<&[Vec<c64>]>,
) -> Result<Vec<StatePair>, EigenError> {
    let n = m.nrows();
    let s = opts.shift;
    let (ks, cs) = (1.0 / (scale * scale), 1.0 / scale);
    let mut q = triplets(k, ks);
    q.extend(triplets(c, s * cs));
    q.extend(triplets(m, s * s));
    let q: Vec<Triplet<usize, usize, f64>> = q;
    let qm =
        SparseColMat::try_new_from_triplets(n, n, &q).map_err(|_| EigenError::NoConvergence)?;
    let lu = qm.sp_lu().map_err(|_| EigenError::Singular)?;
    let op = Operator {
        m,
        c,
        lu,
        n,
        shift: s,
        c_scale: cs,
    };
    let rigid = 1e-6;
    let mut dim = (4 * opts.nev + 20).min(2 * n);
    // Two fixed pseudo-random start vectors (deterministic results), plus any warm start.
    let seed = |adjoint: bool| -> Vec<Vec<c64>> {
        let mut block: Vec<Vec<c64>> = (0..2)
            .map(|b| {
                (0..2 * n)
                    .map(|i| {
                        c64::new(
                            (1.0 + i as f64 * (0.618 + b as f64)).sin(),
                            (0.3 + i as f64 * (1.7 + b as f64)).cos(),
                        )
                    })
                    .collect()
            })
            .collect();
        if let (Some(st), false) = (start, adjoint) {
            block.extend(st.iter().cloned());
        }
        block
    };
    loop {
        let ritz = block_krylov(&op, &seed(false), dim, false, 2 * opts.nev + 16);
        // Candidates: finite λ̂ = σ + 1/θ in the upper half plane, not rigid-body.
        let mut cands: Vec<(c64, Vec<c64>, f64, f64)> = ritz
            .into_iter()
            .filter(|(t, _, _)| t.norm() > 0.0)
            .map(|(t, x, r)| (c64::new(s, 0.0) + c64::new(1.0, 0.0) / t, x, r, t.norm()))
            .filter(|(l, _, _, _)| l.im >= -1e-9 * l.norm() && l.norm() > rigid)
            .collect();
        cands.sort_by(|a, b| b.3.total_cmp(&a.3));
        let enough =
            cands.len() >= opts.nev && cands[..opts.nev].iter().all(|c| c.2 <= opts.tol * c.3);
        if enough || dim >= 2 * n {
            let wanted: Vec<(c64, Vec<c64>)> = cands
                .into_iter()
                .take(opts.nev)
                .map(|c| (c.0, c.1))
                .collect();
            if !enough && wanted.len() < opts.nev.min(n) {
                return Err(EigenError::NoConvergence);
            }
            // Left vectors from the adjoint operator, matched by eigenvalue.
            let adj = block_krylov(&op, &seed(true), dim, true, 2 * opts.nev + 16);
            let adj: Vec<(c64, Vec<c64>)> = adj
                .into_iter()
                .filter(|(t, _, _)| t.norm() > 0.0)
                .map(|(t, x, _)| (c64::new(s, 0.0) + c64::new(1.0, 0.0) / t, x))
                .collect();
            let mut used = vec![false; adj.len()];
            let mut pairs = Vec::with_capacity(wanted.len());
            for (lam, right) in wanted {
                let best = (0..adj.len())
                    .filter(|&i| !used[i])
                    .min_by(|&a, &b| (adj[a].0 - lam).norm().total_cmp(&(adj[b].0 - lam).norm()));
                let left = match best {
                    Some(i) => {
                        used[i] = true;
                        adj[i].1.iter().map(|z| z.conj()).collect()
                    }
                    None => right.clone(),
                };
                pairs.push(StatePair {
                    lambda: lam * scale,
                    right,
                    left,
                });
            }
            let bprod = |psi: &[c64], phi: &[c64]| -> c64 {
                let mut bphi: Vec<c64> = phi[..n].to_vec();
                let mut tail = vec![c64::new(0.0, 0.0); n];
                spmv(m, &phi[n..], false, &mut tail, 1.0);
                bphi.extend(tail);
                dot(psi, &bphi)
            };
            biorthonormalise_with(scale, &bprod, &mut pairs);
            return Ok(pairs);
        }
        dim = (dim + dim / 2 + 10).min(2 * n);
    }
}
