//! Sparse LU refactorisation for the shifted matrices of the eigensolver: the numeric LU of a
//! matrix on a fixed column order, row pivots and L, U structure (the scheme of KLU's
//! refactorisation).
//!
//! faer's simplicial LU (Gilbert–Peierls) finds the reach of every column by a depth-first
//! search at each numeric factorisation; a sweep factorises Q(σ) = K̂ + σĈ + σ²M with the same
//! pattern some twenty times per speed, and on the 2000-node benchmark that search was a third
//! of the factorisation time. Here a [`Template`] fixes the structure, and a factorisation runs
//! only the numeric left-looking updates over it. Two kinds of template: diagonal pivots in the
//! AMD order of A + Aᵀ ([`Template::diagonal`]: without row exchanges L has the Cholesky
//! pattern of A + Aᵀ and U its transpose), and the pivots and structure a pivoting
//! factorisation chose (faer's, with partial pivoting, in a COLAMD column order). A kept pivot
//! must stay within [`PIVOT_TOLERANCE`] of the largest entry of its column (threshold partial
//! pivoting), or the refactorisation gives way: from the diagonal template to the last
//! pivoting one, and from that to a new pivoting factorisation, whose template then serves the
//! next ones.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::simplicial;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

use super::band::{Rhs, Scalar};

/// A kept pivot may be this much smaller than the largest entry below it in its column, so
/// L's entries stay below 1000. (The usual 0.1 of threshold partial pivoting kept the pivots
/// of only 394 of 1082 complex refactorisations on the 2000-node benchmark, 0.01 of 911 of
/// 1085, this one of 1108 of 1134, with curves within 6·10⁻⁹ of faer's pivoting LU apart from
/// one nearly defective pair. The diagonal pivots hold in 1026 of 1136 factorisations.)
const PIVOT_TOLERANCE: f64 = 0.001;

/// The structure of an LU factorisation P·A·Q = L·U: the column order, the row pivots and the
/// strictly lower (L) and strictly upper (U) patterns, in pivot order.
#[derive(Debug)]
pub(crate) struct Template {
    n: usize,
    /// Column `j` of the factors is column `q[j]` of A.
    q: Vec<usize>,
    /// Row `i` of A is pivot row `pinv[i]`.
    pinv: Vec<usize>,
    l_ptr: Vec<usize>,
    l_idx: Vec<usize>,
    /// Rows of each column of U above the diagonal, ascending (an order in which the left-
    /// looking updates may run).
    u_ptr: Vec<usize>,
    u_idx: Vec<usize>,
}

/// Numeric LU factors on a [`Template`].
#[derive(Debug)]
pub(crate) struct Relu<T> {
    t: std::sync::Arc<Template>,
    l: Vec<T>,
    u: Vec<T>,
    d: Vec<T>,
}

/// The pattern and values of a square sparse matrix (compressed columns, rows sorted).
pub(crate) struct Csc<'a, T> {
    pub col_ptr: &'a [usize],
    pub row_idx: &'a [usize],
    pub val: &'a [T],
}

impl Template {
    /// The structure of an LU with diagonal pivots in a fill-reducing symmetric order (AMD on
    /// the pattern of A + Aᵀ): L is the Cholesky pattern of the permuted A + Aᵀ, U its
    /// transpose. The pattern is given by its compressed columns; None when the analysis fails.
    pub(crate) fn diagonal(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Option<Self> {
        use faer::sparse::linalg::SupernodalThreshold;
        use faer::sparse::linalg::cholesky::{
            CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering,
            factorize_symbolic_cholesky,
        };
        // The upper triangle of A + Aᵀ, diagonal included.
        let mut cols: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for j in 0..n {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                let (r, c) = (i.min(j), i.max(j));
                if r != c {
                    cols[c].push(r);
                }
            }
        }
        let (mut sp, mut si) = (vec![0], Vec::new());
        for c in &mut cols {
            c.sort_unstable();
            c.dedup();
            si.extend_from_slice(c);
            sp.push(si.len());
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &sp, None, &si);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        };
        let ch =
            factorize_symbolic_cholesky(sym, faer::Side::Upper, SymmetricOrdering::Amd, params)
                .ok()?;
        let SymbolicCholeskyRaw::Simplicial(l) = ch.raw() else {
            return None;
        };
        let (q, pinv) = match ch.perm() {
            Some(p) => (p.arrays().0.to_vec(), p.arrays().1.to_vec()),
            None => ((0..n).collect(), (0..n).collect()),
        };
        // L's columns (rows ascending, the diagonal first), strictly lower part; U(:, j) holds
        // the k < j with L(j, k) ≠ 0, ascending as the columns k are visited in order.
        let (lp, li) = (l.col_ptr(), l.row_idx());
        let (mut l_ptr, mut l_idx) = (vec![0], Vec::with_capacity(li.len()));
        let mut u_cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for k in 0..n {
            for &r in &li[lp[k]..lp[k + 1]] {
                if r > k {
                    l_idx.push(r);
                    u_cols[r].push(k);
                }
            }
            l_ptr.push(l_idx.len());
        }
        let (mut u_ptr, mut u_idx) = (vec![0], Vec::with_capacity(l_idx.len()));
        for c in u_cols {
            u_idx.extend(c);
            u_ptr.push(u_idx.len());
        }
        Some(Self {
            n,
            q,
            pinv,
            l_ptr,
            l_idx,
            u_ptr,
            u_idx,
        })
    }
}

impl<T> Relu<T>
where
    T: Scalar + faer::traits::ComplexField,
{
    /// A pivoting factorisation of `a` (faer's simplicial LU, columns in the order `q`), which
    /// also gives the template for later refactorisations; None when `a` is singular.
    pub(crate) fn factor(a: &Csc<T>, q: &[usize]) -> Option<Self> {
        let n = q.len();
        let sym = SymbolicSparseColMatRef::new_checked(n, n, a.col_ptr, None, a.row_idx);
        let mat = SparseColMatRef::new(sym, a.val);
        let q_inv = {
            let mut v = vec![0; n];
            for (j, &c) in q.iter().enumerate() {
                v[c] = j;
            }
            v
        };
        let perm = faer::perm::PermRef::new_checked(q, &q_inv, n);
        let (mut fwd, mut inv) = (vec![0usize; n], vec![0usize; n]);
        let mut lu = simplicial::SimplicialLu::<usize, T>::new();
        let mut mem = MemBuffer::new(simplicial::factorize_simplicial_numeric_lu_scratch::<
            usize,
            T,
        >(n, n));
        simplicial::factorize_simplicial_numeric_lu(
            &mut fwd,
            &mut inv,
            &mut lu,
            mat,
            perm,
            MemStack::new(&mut mem),
        )
        .ok()?;
        // faer's L holds its unit diagonal first in each column, its U the diagonal last; both
        // with rows in pivot order.
        let (lf, uf) = (lu.l_factor_unsorted(), lu.u_factor_unsorted());
        let (mut l_ptr, mut l_idx, mut l) = (vec![0], Vec::new(), Vec::new());
        let (mut u_ptr, mut u_idx, mut u, mut d) = (vec![0], Vec::new(), Vec::new(), Vec::new());
        let mut col: Vec<(usize, T)> = Vec::new();
        for j in 0..n {
            for (&r, &v) in lf.row_idx_of_col_raw(j).iter().zip(lf.val_of_col(j)) {
                if r != j {
                    l_idx.push(r);
                    l.push(v);
                }
            }
            l_ptr.push(l_idx.len());
            col.clear();
            let mut diag = None;
            for (&r, &v) in uf.row_idx_of_col_raw(j).iter().zip(uf.val_of_col(j)) {
                if r == j {
                    diag = Some(v);
                } else {
                    col.push((r, v));
                }
            }
            col.sort_unstable_by_key(|e| e.0);
            u_idx.extend(col.iter().map(|e| e.0));
            u.extend(col.iter().map(|e| e.1));
            u_ptr.push(u_idx.len());
            d.push(diag?);
        }
        let t = Template {
            n,
            q: q.to_vec(),
            pinv: inv,
            l_ptr,
            l_idx,
            u_ptr,
            u_idx,
        };
        Some(Self {
            t: std::sync::Arc::new(t),
            l,
            u,
            d,
        })
    }

    /// The template these factors run on (for [`Relu::refactor`]).
    pub(crate) fn template(&self) -> std::sync::Arc<Template> {
        self.t.clone()
    }

    /// The factors of `a` (the pattern of the template's matrix) on the template's structure
    /// and pivots; None when a pivot falls below [`PIVOT_TOLERANCE`] of its column (or is 0).
    pub(crate) fn refactor(t: &std::sync::Arc<Template>, a: &Csc<T>) -> Option<Self> {
        let n = t.n;
        if a.col_ptr.len() != n + 1 {
            return None;
        }
        let zero = T::default();
        let mut x = vec![zero; n];
        // Both factors are written in storage order, column after column (no zero fill).
        let mut l = Vec::with_capacity(t.l_idx.len());
        let mut u = Vec::with_capacity(t.u_idx.len());
        let mut d = Vec::with_capacity(n);
        for j in 0..n {
            let c = t.q[j];
            for p in a.col_ptr[c]..a.col_ptr[c + 1] {
                x[t.pinv[a.row_idx[p]]] = a.val[p];
            }
            for e in t.u_ptr[j]..t.u_ptr[j + 1] {
                let k = t.u_idx[e];
                let ukj = x[k];
                x[k] = zero;
                u.push(ukj);
                if ukj != zero {
                    let (lo, hi) = (t.l_ptr[k], t.l_ptr[k + 1]);
                    for (&r, &lv) in t.l_idx[lo..hi].iter().zip(&l[lo..hi]) {
                        x[r] -= lv * ukj;
                    }
                }
            }
            let dj = x[j];
            x[j] = zero;
            let (lo, hi) = (t.l_ptr[j], t.l_ptr[j + 1]);
            let below = t.l_idx[lo..hi]
                .iter()
                .map(|&r| x[r].mag())
                .fold(0.0, f64::max);
            if !(dj.mag() > 0.0 && dj.mag() >= PIVOT_TOLERANCE * below) {
                return None;
            }
            for &r in &t.l_idx[lo..hi] {
                l.push(x[r] / dj);
                x[r] = zero;
            }
            d.push(dj);
        }
        Some(Self {
            t: t.clone(),
            l,
            u,
            d,
        })
    }

    /// x ← A⁻¹x (`transpose`: A⁻ᵀx), x in A's numbering; `w` is scratch.
    pub(crate) fn solve<R: Rhs<T>>(&self, x: &mut [R], transpose: bool, w: &mut Vec<R>) {
        let t = &*self.t;
        let n = t.n;
        w.clear();
        w.resize(n, R::default());
        if !transpose {
            // P·A·Q = L·U: y = P x, L z = y, U v = z, x = Q v.
            for (i, &p) in t.pinv.iter().enumerate() {
                w[p] = x[i];
            }
            for k in 0..n {
                let zk = w[k];
                if zk != R::default() {
                    for f in t.l_ptr[k]..t.l_ptr[k + 1] {
                        w[t.l_idx[f]] -= zk * self.l[f];
                    }
                }
            }
            for k in (0..n).rev() {
                let vk = w[k] / self.d[k];
                w[k] = vk;
                if vk != R::default() {
                    for e in t.u_ptr[k]..t.u_ptr[k + 1] {
                        w[t.u_idx[e]] -= vk * self.u[e];
                    }
                }
            }
            for (k, &c) in t.q.iter().enumerate() {
                x[c] = w[k];
            }
        } else {
            // Aᵀ = Q·Uᵀ·Lᵀ·P: c = Qᵀ x, Uᵀ v = c, Lᵀ s = v, x = Pᵀ s.
            for (k, &c) in t.q.iter().enumerate() {
                w[k] = x[c];
            }
            for k in 0..n {
                let mut acc = w[k];
                for e in t.u_ptr[k]..t.u_ptr[k + 1] {
                    acc -= w[t.u_idx[e]] * self.u[e];
                }
                w[k] = acc / self.d[k];
            }
            for k in (0..n).rev() {
                let mut acc = w[k];
                for f in t.l_ptr[k]..t.l_ptr[k + 1] {
                    acc -= w[t.l_idx[f]] * self.l[f];
                }
                w[k] = acc;
            }
            for (i, &p) in t.pinv.iter().enumerate() {
                x[i] = w[p];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::c64;

    /// A nonsymmetric pattern with long-range couplings (the shape of a rotor on a casing),
    /// values `f(i, j)`, in compressed columns.
    fn matrix<T: Copy>(
        n: usize,
        f: impl Fn(usize, usize) -> T,
    ) -> (Vec<usize>, Vec<usize>, Vec<T>) {
        let (mut cp, mut ri, mut v) = (vec![0], Vec::new(), Vec::new());
        for j in 0..n {
            for i in 0..n {
                let near = i.abs_diff(j) <= 2;
                let link = (i, j) == (1, n - 2) || (i, j) == (n - 3, 0) || (i + j) % 7 == 3;
                if near || link {
                    ri.push(i);
                    v.push(f(i, j));
                }
            }
            cp.push(ri.len());
        }
        (cp, ri, v)
    }

    fn dense_apply(cp: &[usize], ri: &[usize], v: &[c64], x: &[c64], transpose: bool) -> Vec<c64> {
        let mut out = vec![c64::new(0.0, 0.0); x.len()];
        for j in 0..x.len() {
            for p in cp[j]..cp[j + 1] {
                if transpose {
                    out[j] += v[p] * x[ri[p]];
                } else {
                    out[ri[p]] += v[p] * x[j];
                }
            }
        }
        out
    }

    fn distance(a: &[c64], b: &[c64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q).norm_sqr())
            .sum::<f64>()
            .sqrt()
    }

    /// Factorised, then refactorised with other values of the same pattern: both solve
    /// A x = b and Aᵀ x = b to rounding; a refactorisation whose kept pivot would vanish gives
    /// way (None).
    #[test]
    fn refactorised_lu_solves_both_ways() {
        let n = 30;
        let val = |s: f64| {
            move |i: usize, j: usize| {
                let d = if i == j { 4.0 + s } else { 0.0 };
                c64::new(
                    d + ((i * 7 + j * 3) % 11) as f64 * 0.1 - 0.5,
                    s * ((i + 2 * j) % 5) as f64 * 0.1,
                )
            }
        };
        let q: Vec<usize> = (0..n).rev().collect();
        let (cp, ri, v0) = matrix(n, val(0.0));
        let a0 = Csc {
            col_ptr: &cp,
            row_idx: &ri,
            val: &v0,
        };
        let first = Relu::factor(&a0, &q).expect("regular");
        let (_, _, v1) = matrix(n, val(0.7));
        let a1 = Csc {
            col_ptr: &cp,
            row_idx: &ri,
            val: &v1,
        };
        let again = Relu::refactor(&first.template(), &a1).expect("pivots hold");
        let b: Vec<c64> = (0..n)
            .map(|i| c64::new(1.0 + i as f64, 0.5 - i as f64 * 0.1))
            .collect();
        let bn = b.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        for (lu, v) in [(&first, &v0), (&again, &v1)] {
            for transpose in [false, true] {
                let mut x = b.clone();
                lu.solve(&mut x, transpose, &mut Vec::new());
                let r = dense_apply(&cp, &ri, v, &x, transpose);
                let err = distance(&r, &b);
                assert!(err < 1e-12 * bn, "residual {err} (transpose {transpose})");
            }
        }
        // A real right-hand side through complex factors is not needed; a complex one through
        // real factors is (the Krylov operator's residual checks).
        let (_, _, vr) = matrix(n, |i, j| val(0.0)(i, j).re);
        let ar = Csc {
            col_ptr: &cp,
            row_idx: &ri,
            val: &vr,
        };
        let real = Relu::<f64>::factor(&ar, &q).expect("regular");
        let again = Relu::refactor(&real.template(), &ar).expect("same values");
        let mut x = b.clone();
        again.solve(&mut x, false, &mut Vec::new());
        let vc: Vec<c64> = vr.iter().map(|&r| c64::new(r, 0.0)).collect();
        let r = dense_apply(&cp, &ri, &vc, &x, false);
        let err = distance(&r, &b);
        assert!(err < 1e-12 * bn, "complex right-hand side: residual {err}");
        // The first pivot (column q[0], row pinv⁻¹[0]) made zero: the kept pivots cannot
        // hold, and the refactorisation says so.
        let t = real.template();
        let row0 = t.pinv.iter().position(|&p| p == 0).expect("a first pivot");
        let mut vz = vr.clone();
        for p in cp[t.q[0]]..cp[t.q[0] + 1] {
            if ri[p] == row0 {
                vz[p] = 0.0;
            }
        }
        let az = Csc {
            col_ptr: &cp,
            row_idx: &ri,
            val: &vz,
        };
        assert!(Relu::refactor(&t, &az).is_none());
        assert!(
            Relu::<f64>::factor(&az, &q).is_some(),
            "pivoting still factorises it"
        );
    }

    /// Diagonal pivots in the AMD order, on a pattern that is not symmetric: they solve
    /// A x = b and Aᵀ x = b to rounding; a first pivot of zero is refused, and the pivoting
    /// factorisation still succeeds.
    #[test]
    fn diagonal_pivots_solve_or_give_way() {
        let n = 30;
        let val = |i: usize, j: usize| {
            let d = if i == j { 5.0 } else { 0.0 };
            c64::new(
                d + ((i * 5 + j * 3) % 13) as f64 * 0.1 - 0.6,
                ((i + j) % 4) as f64 * 0.2,
            )
        };
        let (cp, ri, v) = matrix(n, val);
        let t = std::sync::Arc::new(Template::diagonal(n, &cp, &ri).expect("an AMD analysis"));
        assert!((0..n).all(|i| t.q[t.pinv[i]] == i), "diagonal pivots");
        let a = Csc {
            col_ptr: &cp,
            row_idx: &ri,
            val: &v,
        };
        let lu = Relu::refactor(&t, &a).expect("a diagonally dominant matrix");
        let b: Vec<c64> = (0..n)
            .map(|i| c64::new(0.3 * i as f64 - 2.0, 1.0 + (i % 3) as f64))
            .collect();
        let bn = b.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        for transpose in [false, true] {
            let mut x = b.clone();
            lu.solve(&mut x, transpose, &mut Vec::new());
            let err = distance(&dense_apply(&cp, &ri, &v, &x, transpose), &b);
            assert!(err < 1e-12 * bn, "residual {err} (transpose {transpose})");
        }
        let first = t.q[0];
        let mut vz = v.clone();
        for p in cp[first]..cp[first + 1] {
            if ri[p] == first {
                vz[p] = c64::new(0.0, 0.0);
            }
        }
        let az = Csc { val: &vz, ..a };
        assert!(Relu::refactor(&t, &az).is_none());
        let q: Vec<usize> = (0..n).collect();
        assert!(
            Relu::factor(&az, &q).is_some(),
            "pivoting still factorises it"
        );
    }
}
