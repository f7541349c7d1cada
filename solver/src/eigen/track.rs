//! Eigenpair continuation along a sweep: the previous speed's eigenpairs carried to this speed
//! by two-sided inverse iteration on the quadratic problem, with a complex shift at each
//! (predicted) eigenvalue, instead of a new Krylov process.
//!
//! With Q(μ) = K̂ + μĈ + μ²M and a shift σ next to an eigenvalue λ, one step maps a right vector
//! u (with its current estimate μ) to Q(σ)⁻¹(Ĉ + (μ + σ)M)u, which an eigenvector leaves
//! unchanged up to its scale (Q(μ) − Q(σ) = (μ − σ)(Ĉ + (μ + σ)M)), and the left vector w to
//! Q(σ)⁻ᵀ(Ĉ + (μ + σ)M)ᵀw. The other eigen-directions shrink by |λ − σ|/|λⱼ − σ| per step, so a
//! good shift converges in a few solves with one factorisation. The shift is the Rayleigh–Ritz
//! value of the previous vectors, and those vectors (and eigenvalues) are first extrapolated
//! along the sweep from the two solves before, which on the benchmark rotors leaves one or two
//! steps per pair. Eigenvalues closer to each other than [`GROUP`] (a repeated pair of an
//! isotropic rotor at rest, a forward and backward pair just splitting) are iterated together
//! as a block of state vectors, and the two-sided Rayleigh–Ritz projection Wᵀ Q(μ) U a = 0
//! separates them; its value is accurate to the product of the left and right errors.
//!
//! A pair is accepted by the Krylov solver's own criterion, ‖(A − sB)⁻¹(A − μB)x‖ ≤ tol‖x‖
//! for the state vector x = [u; μu] and the solver's real shift s, which reads
//! ‖Q(s)⁻¹Q(μ)u‖·√(1 + s²) ≤ tol·‖u‖·√(1 + |μ|²), applied to the true residual (the Krylov
//! solver tests its Ritz estimate), or when the residual lies below the rounding floor of its
//! vector, where no further step could show progress. On the 2000-node benchmark the Krylov
//! solver's own accepted pairs have true residuals of up to 1.3·10⁵ tol (a nearly defective
//! pair of casing modes, whose carried residual stops near 10⁴ tol, below its floor of
//! 4·10⁵ tol); on the 340-DOF rotor every carried pair meets the tolerance. A floor costs a
//! solve and three sparse products; one formed for the same pair at the last speed (or step)
//! stands in for a new one while the residual lies well below it (on the 2000-node sweep two
//! floors in three).
//! Whether the carried pairs are still the ones nearest the shift (no other mode has come
//! closer) is checked by the caller ([`super::sparse`]).

use faer::{Mat, c64};

use super::sparse::{Factor, ShiftPattern, spmv_t};
use super::{companion_pencil, dense_complex_gevd};
use crate::assembly::Sparse;

/// Predicted eigenvalues closer than this (relative to their size) are iterated as one block.
const GROUP: f64 = 1e-4;

/// Inverse-iteration steps allowed with one factorisation.
const STEPS: usize = 6;

/// Factorisations allowed per group (after the first, each at the current Ritz values: a
/// Rayleigh-quotient step).
const FACTORS: usize = 3;

/// A residual must fall by this factor per step, or the shift is moved to the current values.
const CONTRACTION: f64 = 0.05;

/// The scaled quadratic problem Q(μ) = ks·K + μ·cs·C + μ²M.
pub(super) struct Quadratic<'a> {
    pub m: &'a Sparse,
    pub c: &'a Sparse,
    pub k: &'a Sparse,
    pub ks: f64,
    pub cs: f64,
    /// The same matrices in band storage, where the pattern is banded (each factorisation then
    /// fills its band in one pass).
    pub band: Option<&'a super::sparse::BandParts>,
}

/// y += s·A x (complex x, y, s).
fn spmv(a: &Sparse, x: &[c64], out: &mut [c64], s: c64) {
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    for j in 0..a.ncols() {
        let xj = s * x[j];
        for p in cp[j]..cp[j + 1] {
            out[ri[p]] += xj * v[p];
        }
    }
}

fn norm(x: &[c64]) -> f64 {
    x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

/// xᵀy (no conjugation: the left vectors of Q solve Q(λ)ᵀw = 0).
fn dot(x: &[c64], y: &[c64]) -> c64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

impl Quadratic<'_> {
    fn n(&self) -> usize {
        self.m.nrows()
    }

    /// (K̂, Ĉ, M) x, or their transposes applied.
    fn parts(&self, x: &[c64], transpose: bool) -> [Vec<c64>; 3] {
        let one = c64::new(1.0, 0.0);
        let mv = if transpose { spmv_t } else { spmv };
        let mut out = [(); 3].map(|_| vec![c64::new(0.0, 0.0); self.n()]);
        mv(self.k, x, &mut out[0], one * self.ks);
        mv(self.c, x, &mut out[1], one * self.cs);
        mv(self.m, x, &mut out[2], one);
        out
    }

    /// (Ĉ + (μ + σ)M)ᵀw for a carried pair's left vector w, from its transposed parts where
    /// the left residual formed them (a right vector has Ĉu and Mu at hand always).
    fn slope_t(&self, c: &Carried, sigma: c64) -> Vec<c64> {
        let s = c.lambda + sigma;
        if let Some([_, cw, mw]) = &c.left_parts {
            return cw.iter().zip(mw).map(|(a, b)| a + s * b).collect();
        }
        let mut out = vec![c64::new(0.0, 0.0); self.n()];
        spmv_t(self.c, &c.w, &mut out, c64::new(self.cs, 0.0));
        spmv_t(self.m, &c.w, &mut out, s);
        out
    }
}

/// Modified Gram–Schmidt (twice) on complex vectors; false if one vanishes or is not finite.
fn orthonormalise(vs: &mut [Vec<c64>]) -> bool {
    for j in 0..vs.len() {
        let (done, rest) = vs.split_at_mut(j);
        let v = &mut rest[0];
        for _ in 0..2 {
            for p in done.iter() {
                let h: c64 = p.iter().zip(v.iter()).map(|(a, b)| a.conj() * b).sum();
                for (x, y) in v.iter_mut().zip(p) {
                    *x -= h * y;
                }
            }
        }
        let nv = norm(v);
        if !(nv.is_finite() && nv > 0.0) {
            return false;
        }
        for x in v.iter_mut() {
            *x /= nv;
        }
    }
    true
}

/// One carried eigenpair: the eigenvalue of the scaled problem and the right and left
/// displacement vectors (Q(λ)u = 0, Q(λ)ᵀw = 0).
pub(super) struct Carried {
    pub lambda: c64,
    pub u: Vec<c64>,
    pub w: Vec<c64>,
    /// K̂u, Ĉu and Mu, which the residual and the next step need.
    parts: [Vec<c64>; 3],
    /// K̂ᵀw, Ĉᵀw and Mᵀw once the left residual has formed them (the next step and the state
    /// vector need the last two).
    left_parts: Option<[Vec<c64>; 3]>,
    /// The rounding floors of the right and the left residual last formed for this pair
    /// ([`Floor`]), for the next speed.
    pub floor: Floors,
}

/// A rounding floor ([`rounding_floor`]) of a pair's residual, and for how many acceptances
/// it has stood in for a new one.
#[derive(Debug, Clone, Copy)]
pub(super) struct Floor {
    pub value: f64,
    pub age: u8,
}

/// The floors of a pair's right and left residuals, where formed.
pub(super) type Floors = [Option<Floor>; 2];

/// Acceptances a floor may stand in for before it is formed again.
const FLOOR_AGE: u8 = 4;

/// A floor formed for the same pair (at the speed before, or a step before) stands in for a
/// new one when the residual lies below this fraction of it. Between two formations on the
/// 2000-node sweep a floor moved by a factor of 0.42 to 1.73 (99 % of them within 0.77–1.16),
/// so a residual accepted on an old floor lies below the current one.
const FLOOR_MARGIN: f64 = 0.4;

/// Σ aᵢvᵢ for equal-length vectors.
fn combine(vs: &[&[c64]], a: &[c64]) -> Vec<c64> {
    let mut out = vec![c64::new(0.0, 0.0); vs[0].len()];
    for (v, &ai) in vs.iter().zip(a) {
        for (o, x) in out.iter_mut().zip(v.iter()) {
            *o += ai * x;
        }
    }
    out
}

/// The two-sided Rayleigh–Ritz values of Q on (U, W) nearest the predictions, with their
/// vectors: Wᵀ Q(μ) U a = 0 and Uᵀ Q(μ)ᵀ W b = 0, one value per prediction. U and W are
/// orthonormal.
fn rayleigh_ritz(
    q: &Quadratic,
    us: &[Vec<c64>],
    ws: &[Vec<c64>],
    preds: &[c64],
) -> Option<Vec<Carried>> {
    let g = us.len();
    let pu: Vec<[Vec<c64>; 3]> = us.iter().map(|u| q.parts(u, false)).collect();
    // Projected K̂, Ĉ, M: entry (i, j) = wᵢᵀ A uⱼ.
    let proj = |t: usize| Mat::<c64>::from_fn(g, g, |i, j| dot(&ws[i], &pu[j][t]));
    let (kg, cg, mg) = (proj(0), proj(1), proj(2));
    if g == 1 {
        // a μ² + b μ + c = 0, the root nearest the prediction (the stable pair of formulas).
        let (a, b, c) = (mg[(0, 0)], cg[(0, 0)], kg[(0, 0)]);
        let d = (b * b - a * c * 4.0).sqrt();
        let qq = if (b.conj() * d).re >= 0.0 {
            -(b + d) * 0.5
        } else {
            -(b - d) * 0.5
        };
        let roots = [qq / a, c / qq];
        let lambda = roots
            .into_iter()
            .filter(|r| r.re.is_finite() && r.im.is_finite())
            .min_by(|x, y| (x - preds[0]).norm().total_cmp(&(y - preds[0]).norm()))?;
        let [p0, p1, p2] = pu.into_iter().next()?;
        return Some(vec![Carried {
            lambda,
            u: us[0].clone(),
            w: ws[0].clone(),
            parts: [p0, p1, p2],
            left_parts: None,
            floor: [None; 2],
        }]);
    }
    // The linearisation [[0, I], [−K, −C]] z = μ [[I, 0], [0, M]] z, and the same for the
    // transposed matrices (whose right vectors are the left vectors b).
    let small = |kt: &Mat<c64>, ct: &Mat<c64>, mt: &Mat<c64>| {
        let (a, b) = companion_pencil(kt, ct, mt, 1.0);
        let (alpha, beta, v) = dense_complex_gevd(a, b).ok()?;
        let vals: Vec<(c64, Vec<c64>)> = (0..2 * g)
            .filter(|&e| beta[e].norm() > 1e-12 * alpha[e].norm())
            .map(|e| (alpha[e] / beta[e], (0..g).map(|i| v[(i, e)]).collect()))
            .filter(|(l, _): &(c64, Vec<c64>)| l.re.is_finite() && l.im.is_finite())
            .collect();
        Some(vals)
    };
    let right = small(&kg, &cg, &mg)?;
    let left = small(
        &kg.transpose().to_owned(),
        &cg.transpose().to_owned(),
        &mg.transpose().to_owned(),
    )?;
    // Each prediction takes its nearest value, closest pairs first.
    let pick = |vals: &[(c64, Vec<c64>)], targets: &[c64]| -> Option<Vec<usize>> {
        let mut d: Vec<(f64, usize, usize)> = Vec::new();
        for (j, t) in targets.iter().enumerate() {
            for (e, (l, _)) in vals.iter().enumerate() {
                d.push(((l - t).norm(), j, e));
            }
        }
        d.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut of = vec![usize::MAX; targets.len()];
        let mut used = vec![false; vals.len()];
        for (_, j, e) in d {
            if of[j] == usize::MAX && !used[e] {
                of[j] = e;
                used[e] = true;
            }
        }
        of.iter().all(|&e| e != usize::MAX).then_some(of)
    };
    let r_of = pick(&right, preds)?;
    let lambdas: Vec<c64> = r_of.iter().map(|&e| right[e].0).collect();
    let l_of = pick(&left, &lambdas)?;
    let u_refs: Vec<&[c64]> = us.iter().map(Vec::as_slice).collect();
    let w_refs: Vec<&[c64]> = ws.iter().map(Vec::as_slice).collect();
    let part_refs: [Vec<&[c64]>; 3] =
        [0, 1, 2].map(|t| pu.iter().map(|p| p[t].as_slice()).collect());
    (0..g)
        .map(|j| {
            let a = &right[r_of[j]].1;
            let u = combine(&u_refs, a);
            let w = combine(&w_refs, &left[l_of[j]].1);
            let (nu, nw) = (norm(&u), norm(&w));
            if !(nu > 0.0 && nw > 0.0) {
                return None;
            }
            let a: Vec<c64> = a.iter().map(|x| x / nu).collect();
            Some(Carried {
                lambda: lambdas[j],
                u: u.into_iter().map(|x| x / nu).collect(),
                w: w.into_iter().map(|x| x / nw).collect(),
                parts: [0, 1, 2].map(|t| combine(&part_refs[t], &a)),
                left_parts: None,
                floor: [None; 2],
            })
        })
        .collect()
}

/// ‖Q(s)⁻¹r‖·√(1 + s²) / (‖x‖·√(1 + |μ|²)) for r = Q(μ)x (Q(s)⁻ᵀ for the left vectors): the
/// Krylov solver's residual of the state vector.
fn preconditioned(
    lu_s: &Factor<f64>,
    s: f64,
    (mut r, x, mu): (Vec<c64>, &[c64], c64),
    transpose: bool,
    scratch: &mut Vec<c64>,
) -> f64 {
    lu_s.solve_complex(&mut r, transpose, scratch);
    norm(&r) * (1.0 + s * s).sqrt() / (norm(x) * (1.0 + mu.norm_sqr()).sqrt())
}

/// The right residual of a carried pair relative to the tolerance.
fn right_residual(lu_s: &Factor<f64>, s: f64, c: &Carried, scratch: &mut Vec<c64>) -> f64 {
    let mu = c.lambda;
    let [kx, cx, mx] = &c.parts;
    let r: Vec<c64> = (0..c.u.len())
        .map(|i| kx[i] + mu * cx[i] + mu * mu * mx[i])
        .collect();
    preconditioned(lu_s, s, (r, &c.u, mu), false, scratch)
}

/// What rounding leaves of the residual of x with eigenvalue μ (as [`preconditioned`]
/// measures it): ε‖Q(s)⁻¹(|K̂| + |μ||Ĉ| + |μ|²|M|)|x|‖, the size of the terms that cancel
/// (transposed for a left vector).
fn rounding_floor(
    q: &Quadratic,
    lu_s: &Factor<f64>,
    s: f64,
    (x, mu): (&[c64], c64),
    transpose: bool,
    scratch: &mut Vec<f64>,
) -> f64 {
    let a = mu.norm();
    let mag: Vec<f64> = x.iter().map(|z| z.norm()).collect();
    let mut t = vec![0.0; mag.len()];
    for (mat, w) in [(q.k, q.ks), (q.c, q.cs * a), (q.m, a * a)] {
        let (cp, ri, v) = (mat.col_ptr(), mat.row_idx(), mat.val());
        for j in 0..mat.ncols() {
            for p in cp[j]..cp[j + 1] {
                if transpose {
                    t[j] += w * v[p].abs() * mag[ri[p]];
                } else {
                    t[ri[p]] += w * v[p].abs() * mag[j];
                }
            }
        }
    }
    lu_s.solve_in_place(&mut t, transpose, scratch);
    let y = t.iter().map(|v| v * v).sum::<f64>().sqrt();
    f64::EPSILON * y * (1.0 + s * s).sqrt() / (norm(x) * (1.0 + a * a).sqrt())
}

/// A stalled residual within this factor of the tolerance counts as converged.
const FLOOR: f64 = 10.0;

/// Residual (relative to the tolerance) below which a slow step is taken as the approach to the
/// rounding floor rather than a poor shift, and the iteration goes on with the same factors
/// (casing modes of the 2000-node benchmark have floors of up to 800).
const NEAR: f64 = 1e3;

/// The displacement parts (the first or the second half) of state vectors, orthonormalised.
fn halves(zs: &[Vec<c64>], n: usize, second: bool) -> Option<Vec<Vec<c64>>> {
    let mut out: Vec<Vec<c64>> = zs
        .iter()
        .map(|z| {
            if second {
                z[n..].to_vec()
            } else {
                z[..n].to_vec()
            }
        })
        .collect();
    orthonormalise(&mut out).then_some(out)
}

/// One step of state-space inverse iteration on a basis: right vectors x ← (A − σB)⁻¹Bx, that
/// is Q(σ)y₁ = −M(x₂ + σx₁) − Ĉx₁, y₂ = x₁ + σy₁; left vectors (conjugated, ẑᵀ(A − λB) = 0)
/// ẑ ← (A − σB)⁻ᵀBᵀẑ, that is Q(σ)ᵀb = −ẑ₁ − σMᵀẑ₂, a = Mᵀẑ₂ + (Ĉᵀ + σMᵀ)b. Unlike the
/// step on Ritz vectors, the basis keeps its rank when the eigenvectors of a close pair are
/// nearly parallel (a pair near a defective eigenvalue).
fn state_step(
    q: &Quadratic,
    lu: &Factor<c64>,
    sigma: c64,
    (zr, zl): (&mut [Vec<c64>], &mut [Vec<c64>]),
    scratch: &mut Vec<c64>,
) {
    let n = q.n();
    let one = c64::new(1.0, 0.0);
    for x in zr.iter_mut() {
        let (x1, x2) = x.split_at_mut(n);
        let sum: Vec<c64> = x2
            .iter()
            .zip(x1.iter())
            .map(|(b, a)| b + sigma * a)
            .collect();
        let mut y = vec![c64::new(0.0, 0.0); n];
        spmv(q.m, &sum, &mut y, -one);
        spmv(q.c, x1, &mut y, -one * q.cs);
        lu.solve_in_place(&mut y, false, scratch);
        for i in 0..n {
            x2[i] = x1[i] + sigma * y[i];
        }
        x1.copy_from_slice(&y);
    }
    for z in zl.iter_mut() {
        let (z1, z2) = z.split_at_mut(n);
        let mut b: Vec<c64> = z1.iter().map(|v| -v).collect();
        spmv_t(q.m, z2, &mut b, -sigma);
        lu.solve_in_place(&mut b, true, scratch);
        let mut a = vec![c64::new(0.0, 0.0); n];
        spmv_t(q.m, z2, &mut a, one);
        spmv_t(q.c, &b, &mut a, one * q.cs);
        spmv_t(q.m, &b, &mut a, sigma);
        z1.copy_from_slice(&a);
        z2.copy_from_slice(&b);
    }
}

/// Carries one group of close eigenpairs (predicted eigenvalues `preds`, with the floors last
/// formed for them, previous right state vectors `zr` and conjugated left ones `zl`) to the
/// current problem, or None if the iteration does not converge. A single pair steps its Ritz
/// vector with its Ritz value (the state vector [u; μu], which after the first step is closer
/// to the eigenvector than the iterated state); a group steps its state bases
/// ([`state_step`]).
fn carry_group(
    q: &Quadratic,
    pattern: &ShiftPattern,
    (lu_s, s, tol): (&Factor<f64>, f64, f64),
    (preds, mut floors): (&[c64], Vec<Floors>),
    mut zr: Vec<Vec<c64>>,
    mut zl: Vec<Vec<c64>>,
) -> Option<Vec<Carried>> {
    let n = q.n();
    let mut scratch_r = Vec::new();
    let mut scratch_c = Vec::new();
    let block = preds.len() > 1;
    if block && (!orthonormalise(&mut zr) || !orthonormalise(&mut zl)) {
        return None;
    }
    let mut us = halves(&zr, n, false)?;
    let mut ws = halves(&zl, n, true)?;
    // The previous vectors' Ritz values on this problem: the first shift (the previous
    // vectors themselves are never accepted, so their residual is not formed).
    let mut cur = rayleigh_ritz(q, &us, &ws, preds)?;
    let g = cur.len();
    let mut worst = f64::INFINITY;
    let mut before = f64::INFINITY;
    let one = c64::new(1.0, 0.0);
    for _ in 0..FACTORS {
        let sigma = cur.iter().map(|c| c.lambda).sum::<c64>() / g as f64;
        let lu = match q.band {
            Some(b) => pattern.factor_quadratic(b, sigma),
            None => {
                pattern.factor_any(&[(q.k, one * q.ks), (q.c, sigma * q.cs), (q.m, sigma * sigma)])
            }
        }
        .ok()?;
        for step in 0..STEPS {
            // Too slow a contraction far from convergence, or none near it: move the shift to
            // the current values.
            if step > 0 && worst > CONTRACTION * before && (worst > NEAR || worst > 0.5 * before) {
                break;
            }
            let targets: Vec<c64> = cur.iter().map(|c| c.lambda).collect();
            if block {
                state_step(q, &lu, sigma, (&mut zr, &mut zl), &mut scratch_c);
                if !orthonormalise(&mut zr) || !orthonormalise(&mut zl) {
                    return None;
                }
                us = halves(&zr, n, false)?;
                ws = halves(&zl, n, true)?;
            } else {
                us = cur
                    .iter()
                    .map(|c| {
                        let [_, cx, mx] = &c.parts;
                        let mut y: Vec<c64> = (0..cx.len())
                            .map(|i| cx[i] + (c.lambda + sigma) * mx[i])
                            .collect();
                        lu.solve_in_place(&mut y, false, &mut scratch_c);
                        y
                    })
                    .collect();
                ws = cur
                    .iter()
                    .map(|c| {
                        let mut y = q.slope_t(c, sigma);
                        lu.solve_in_place(&mut y, true, &mut scratch_c);
                        y
                    })
                    .collect();
                if !orthonormalise(&mut us) || !orthonormalise(&mut ws) {
                    return None;
                }
            }
            cur = rayleigh_ritz(q, &us, &ws, &targets)?;
            before = worst;
            let res: Vec<f64> = cur
                .iter()
                .map(|c| right_residual(lu_s, s, c, &mut scratch_c) / tol)
                .collect();
            worst = res.iter().copied().fold(0.0, f64::max);
            if !worst.is_finite() {
                return None;
            }
            // Converged: within the tolerance; or stalled (the last step made less than its
            // share of progress) within a decade of it; or below what rounding can leave of the
            // residual of this vector, where no further step could show progress. On large
            // models that floor lies above the tolerance for most modes (on the 2000-node
            // benchmark, up to 800 times; the first step usually lands below it), and the
            // Krylov solver stops at its own floor too.
            let stalled = worst > CONTRACTION * before;
            // Each side's floor is formed only where the residual needs it and no recent floor
            // of the same pair lies well above the residual.
            let done = |r: f64,
                        (x, mu): (&[c64], c64),
                        transpose: bool,
                        floor: &mut Option<Floor>,
                        scratch: &mut Vec<f64>| {
                if r <= 1.0 || (stalled && r <= FLOOR) {
                    return true;
                }
                if let Some(f) = floor
                    .as_mut()
                    .filter(|f| f.age < FLOOR_AGE && r * tol <= FLOOR_MARGIN * f.value)
                {
                    f.age += 1;
                    return true;
                }
                let value = rounding_floor(q, lu_s, s, (x, mu), transpose, scratch);
                *floor = Some(Floor { value, age: 0 });
                r * tol <= value
            };
            let right_ok = res
                .iter()
                .zip(&cur)
                .zip(floors.iter_mut())
                .all(|((&r, c), f)| done(r, (&c.u, c.lambda), false, &mut f[0], &mut scratch_r));
            if right_ok {
                let left_ok = cur.iter_mut().zip(floors.iter_mut()).all(|(c, f)| {
                    let mu = c.lambda;
                    let [kw, cw, mw] = c.left_parts.insert(q.parts(&c.w, true));
                    let r = (0..n)
                        .map(|i| kw[i] + mu * cw[i] + mu * mu * mw[i])
                        .collect();
                    let left = preconditioned(lu_s, s, (r, &c.w, mu), true, &mut scratch_c) / tol;
                    done(left, (&c.w, mu), true, &mut f[1], &mut scratch_r)
                });
                if left_ok {
                    for (c, f) in cur.iter_mut().zip(floors) {
                        c.floor = f;
                    }
                    return Some(cur);
                }
            }
        }
    }
    None
}

/// Carries every previous pair (eigenvalues predicted at `preds`, each within about `radius`
/// of it, state vectors `right` and `left` of the previous problem, and the floors of their
/// residuals there where known) to the current one; None if some group does not converge.
/// The result keeps the order of the predictions.
pub(super) fn carry(
    q: &Quadratic,
    pattern: &ShiftPattern,
    (lu_s, s, tol): (&Factor<f64>, f64, f64),
    (preds, radius): (&[c64], &[f64]),
    (right, left): (&[Vec<c64>], &[Vec<c64>]),
    floors: &[Floors],
) -> Option<Vec<Carried>> {
    let count = preds.len();
    if right.len() != count || left.len() != count || radius.len() != count {
        return None;
    }
    // Groups: predictions linked when their uncertainty discs overlap, or when closer than
    // GROUP relative to their size. Two singletons that could each converge to the other's
    // eigenvalue would contract slowly, if at all; as a block they separate.
    let mut group = (0..count).collect::<Vec<usize>>();
    let find = |g: &mut Vec<usize>, mut i: usize| {
        while g[i] != i {
            g[i] = g[g[i]];
            i = g[i];
        }
        i
    };
    for i in 0..count {
        for j in i + 1..count {
            let size = preds[i].norm().max(preds[j].norm());
            if (preds[i] - preds[j]).norm() <= radius[i] + radius[j] + GROUP * size {
                let (a, b) = (find(&mut group, i), find(&mut group, j));
                group[a.max(b)] = a.min(b);
            }
        }
    }
    let mut out: Vec<Option<Carried>> = (0..count).map(|_| None).collect();
    for root in 0..count {
        let members: Vec<usize> = (0..count)
            .filter(|&i| find(&mut group, i) == root)
            .collect();
        if members.is_empty() {
            continue;
        }
        let us: Vec<Vec<c64>> = members.iter().map(|&i| right[i].clone()).collect();
        // ψ̄ = [(λ̂Mᵀ + Ĉᵀ)w; w]: the displacement left vector is the conjugated lower half.
        let ws: Vec<Vec<c64>> = members
            .iter()
            .map(|&i| left[i].iter().map(|z| z.conj()).collect())
            .collect();
        let p: Vec<c64> = members.iter().map(|&i| preds[i]).collect();
        let f = members
            .iter()
            .map(|&i| floors.get(i).copied().unwrap_or([None; 2]))
            .collect();
        let got = carry_group(q, pattern, (lu_s, s, tol), (&p, f), us, ws)?;
        for (&i, c) in members.iter().zip(got) {
            out[i] = Some(c);
        }
    }
    out.into_iter().collect()
}

/// The right and left state vectors of a carried pair: x = [u; λu] of unit norm and
/// ψ = conj([(λMᵀ + Ĉᵀ)w; w]) (normalised later against x).
pub(super) fn state_vectors(q: &Quadratic, c: &Carried) -> (Vec<c64>, Vec<c64>) {
    let mut x: Vec<c64> = c.u.clone();
    x.extend(c.u.iter().map(|z| z * c.lambda));
    let nx = norm(&x).max(f64::MIN_POSITIVE);
    x.iter_mut().for_each(|z| *z /= nx);
    let mut z1 = q.slope_t(c, c64::new(0.0, 0.0));
    z1.extend(c.w.iter().copied());
    let psi = z1.into_iter().map(|z| z.conj()).collect();
    (x, psi)
}
