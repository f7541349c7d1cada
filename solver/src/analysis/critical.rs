//! Critical speeds from the synchronous eigenproblem (SPEC §6).
//!
//! For excitation order n, put λ = i·n·Ω into the equations of motion with every rotor at
//! Ω_j = α_j + β_jΩ. This is a quadratic eigenproblem in Ω,
//! [Ω²(−n²M + i·n·ΣβG) + Ω(i·n(C + ΣαG) + ΣβKc) + (K + ΣαKc)] q = 0,
//! solved through its companion pencil. Real positive roots are the undamped critical
//! speeds; with damping a root Ω = Ω_r + iΩ_i gives the critical speed Ω_r and damping ratio
//! ζ = Ω_i/|Ω| (the mode then decays as e^{−nΩ_i t}). Speed-dependent bearings are handled by
//! re-reading the tables at each root's speed until the root stops moving.

use faer::{Mat, c64};
use serde::{Deserialize, Serialize};

use super::modes::{Method, SolveError, Whirl, classify};
use crate::assembly::{Sparse, System, dense, restrict, triplets};
use crate::eigen::{self, EigenError};
use crate::model::FeModel;

/// One critical speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CriticalSpeed {
    /// Excitation order n.
    pub order: f64,
    /// Critical (reference) speed Re Ω, rad/s.
    pub speed: f64,
    /// Damping ratio Im Ω / |Ω| of the synchronous root.
    pub zeta: f64,
    /// Whirl label of the critical mode shape.
    pub whirl: Whirl,
    /// The rotor holding most of the mode's energy (None when the stator holds more than any
    /// rotor): an unbalance excites order n there only if n is that rotor's own speed ratio
    /// (or a multiple of it), as [`shaft_orders`] lists them.
    #[serde(default)]
    pub rotor: Option<usize>,
    /// Bearings whose speed tables were read outside their range at this speed (end values
    /// used).
    pub clamped_bearings: Vec<String>,
}

/// The highest excitation order taken (blade-passing and gear-mesh orders stay far below it);
/// [`shaft_orders`] leaves out a shaft faster than this against the reference.
pub const MAX_ORDER: f64 = 1000.0;

/// The synchronous (1X) excitation order of every shaft, for rotors given as
/// (speed ratio, speed offset): 1, the reference speed's own, then |ratio| of each rotor that
/// turns at a fixed ratio to the reference and not at 1, each once, in the rotors' order. An
/// unbalance on a shaft geared at ratio β to the reference excites β·Ω: in a two-shaft gearbox
/// the output shaft's 1X critical speeds lie on the order-β line. A rotor with a speed offset
/// (its 1X is no line through the origin) or at rest adds none.
pub fn shaft_orders(rotors: impl IntoIterator<Item = (f64, f64)>) -> Vec<f64> {
    let mut out = vec![1.0];
    for (ratio, offset) in rotors {
        if let Some(r) = shaft_order(ratio, offset).filter(|r| !out.contains(r)) {
            out.push(r);
        }
    }
    out
}

/// The 1X of a rotor at (speed ratio, speed offset) as an order of the reference speed, |ratio|;
/// None for a rotor at rest, at a speed offset (no line through the origin) or faster than
/// [`MAX_ORDER`].
fn shaft_order(ratio: f64, offset: f64) -> Option<f64> {
    let r = ratio.abs();
    (offset == 0.0 && r.is_finite() && r > 0.0 && r <= MAX_ORDER).then_some(r)
}

impl FeModel {
    /// Each shaft's 1X excitation order ([`shaft_orders`]).
    pub fn shaft_orders(&self) -> Vec<f64> {
        shaft_orders(self.rotors.iter().map(|r| (r.speed_ratio, r.speed_offset)))
    }
}

impl crate::model::document::Document {
    /// Each shaft's 1X excitation order ([`shaft_orders`]).
    pub fn shaft_orders(&self) -> Vec<f64> {
        shaft_orders(self.rotors.iter().map(|r| (r.speed_ratio, r.speed_offset)))
    }
}

fn add_scaled(dst: &mut Mat<c64>, a: &Sparse, s: c64) {
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            dst[(ri[p], j)] += s * v[p];
        }
    }
}

/// A synchronous root repeated twice (an isotropic rotor without gyroscopic terms, whose
/// forward and backward roots coincide) has any two shapes of one plane: they are turned into
/// the forward and the backward circular shapes where the plane holds both (as `modes` does).
fn circular_roots(model: &FeModel, system: &System, roots: &mut [(c64, Vec<c64>)]) {
    let close = |x: c64, y: c64| (x - y).norm() <= eigen::CLUSTER * x.norm();
    for k in 0..roots.len() {
        for l in k + 1..roots.len() {
            let (w, v) = (roots[k].0, roots[l].0);
            if !close(w, v) {
                continue;
            }
            let others = roots
                .iter()
                .enumerate()
                .filter(|(m, r)| *m != k && *m != l && close(w, r.0))
                .count();
            if others > 0 {
                continue;
            }
            if let Some(t) =
                super::modes::circular_combination(model, system, &roots[k].1, &roots[l].1)
            {
                let [a, b] = super::modes::combine(&roots[k].1, &roots[l].1, t);
                roots[k].1 = a;
                roots[l].1 = b;
            }
        }
    }
}

/// The modal assurance criterion |aᴴb|² / (|a|²|b|²) of two shapes: 1 for the same shape.
fn mac(a: &[c64], b: &[c64]) -> f64 {
    let dot = a
        .iter()
        .zip(b)
        .fold(c64::new(0.0, 0.0), |s, (x, y)| s + x.conj() * y);
    let na: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let nb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    if na > 0.0 && nb > 0.0 {
        dot.norm_sqr() / (na * nb)
    } else {
        0.0
    }
}

/// Roots Ω (complex) and shapes of the synchronous problem with the bearings of `bearing_speed`.
fn synchronous_roots(
    system: &System,
    order: f64,
    bearing_speed: f64,
) -> Result<Vec<(c64, Vec<c64>)>, SolveError> {
    let n = system.dofs.n();
    if n > eigen::MAX_DENSE_DOFS {
        return Err(EigenError::TooLarge(n).into());
    }
    // The bearings at `bearing_speed`, without the speed terms of the rotors.
    let base = system.at_speed_bearings_only(bearing_speed);
    let i = c64::new(0.0, 1.0);
    let nn = c64::new(order, 0.0);
    let mut a2 = Mat::<c64>::zeros(n, n);
    let mut a1 = Mat::<c64>::zeros(n, n);
    let mut a0 = Mat::<c64>::zeros(n, n);
    add_scaled(&mut a2, &base.m, -nn * nn);
    add_scaled(&mut a1, &base.c, i * nn);
    add_scaled(&mut a0, &base.k, c64::new(1.0, 0.0));
    for (j, r) in system.rotors.iter().enumerate() {
        let (beta, alpha) = system.rotor_speeds[j];
        add_scaled(&mut a2, &r.g, i * nn * beta);
        add_scaled(&mut a1, &r.g, i * nn * alpha);
        add_scaled(&mut a1, &r.kc, c64::new(beta, 0.0));
        add_scaled(&mut a0, &r.kc, c64::new(alpha, 0.0));
    }
    let s = eigen::frequency_scale(&dense(&base.m), &dense(&base.k)) / order.max(1e-12);
    // Companion pencil in Ω̂ = Ω/s.
    let (a, b) = eigen::companion_pencil(&a0, &a1, &a2, s);
    let (sa, sb, u) = eigen::dense_complex_gevd(a, b)?;
    let mut out = Vec::new();
    for k in 0..2 * n {
        let (al, be) = (sa[k], sb[k]);
        if be.norm() <= 1e-13 * al.norm() || be.norm() == 0.0 {
            continue;
        }
        let w = al / be * s;
        out.push((w, (0..n).map(|r| u[(r, k)]).collect()));
    }
    Ok(out)
}

type Parts = Vec<(Sparse, f64)>;

/// Roots of Ω²A₂ + ΩA₁ + A₀ (complex coefficients given as weighted real parts) nearest 0,
/// through the real form, until `count` positive ones are found or the space is exhausted.
fn real_form_roots(
    nb: usize,
    [a2r, a2i, a1r, a1i, a0r]: [&Parts; 5],
    count: usize,
) -> Result<Vec<(c64, Vec<c64>)>, SolveError> {
    let real_form = |re: &Parts, im: &Parts| -> Sparse {
        let mut t: Vec<faer::sparse::Triplet<usize, usize, f64>> = Vec::new();
        for (a, w) in re {
            for e in triplets(a, *w) {
                t.push(faer::sparse::Triplet::new(e.row, e.col, e.val));
                t.push(faer::sparse::Triplet::new(e.row + nb, e.col + nb, e.val));
            }
        }
        for (a, w) in im {
            for e in triplets(a, *w) {
                t.push(faer::sparse::Triplet::new(e.row, e.col + nb, -e.val));
                t.push(faer::sparse::Triplet::new(e.row + nb, e.col, e.val));
            }
        }
        faer::sparse::SparseColMat::try_new_from_triplets(2 * nb, 2 * nb, &t)
            .expect("real-form triplets lie inside the matrix")
    };
    let (m2, c2, k2) = (
        real_form(a2r, a2i),
        real_form(a1r, a1i),
        real_form(a0r, &Vec::new()),
    );
    let scale = eigen::sparse_frequency_scale(&m2, &k2);
    let pattern = eigen::ShiftPattern::new(&m2, &c2, &k2)?;
    // Each root of P shows once (complex) or twice (real, a double root of the real form), and
    // negative roots come too: start with twice the count and double until enough.
    let mut nev = (2 * count + 4).min(2 * nb);
    loop {
        // One start vector: the real form repeats every real root, and one vector of each
        // such pair is all that is wanted (the loop below drops dependent copies anyway); a
        // single-vector Krylov space converges in fewer dimensions and keeps the projected
        // matrix Hessenberg, whose eigenvalues are cheaper.
        let opts = eigen::SparseOptions {
            nev,
            left: false,
            block: 1,
            ..Default::default()
        };
        let pairs = eigen::sparse_eigenpairs(&m2, &c2, &k2, scale, &opts, Some(&pattern), None)?;
        let got = pairs.len();
        let mut found: Vec<(c64, Vec<c64>)> = Vec::new();
        for p in pairs {
            let i = c64::new(0.0, 1.0);
            let a: Vec<c64> = (0..nb).map(|r| p.right[r] + i * p.right[nb + r]).collect();
            let b: Vec<c64> = (0..nb).map(|r| p.right[r] - i * p.right[nb + r]).collect();
            let norm = eigen::vec_norm;
            let (root, q) = if norm(&a) >= norm(&b) {
                (p.lambda, a)
            } else {
                (p.lambda.conj(), b.iter().map(|z| z.conj()).collect())
            };
            // A second copy of a root (a double real root of the real form) adds nothing new
            // unless its shape is independent of those already kept.
            let mut rest = q.clone();
            for (w, kept) in &found {
                if (*w - root).norm() <= 1e-8 * root.norm().max(1e-300) {
                    let kn2: f64 = kept.iter().map(|z| z.norm_sqr()).sum();
                    let h = kept
                        .iter()
                        .zip(&rest)
                        .fold(c64::new(0.0, 0.0), |s, (x, y)| s + x.conj() * y)
                        / kn2;
                    for (r, x) in rest.iter_mut().zip(kept) {
                        *r -= h * x;
                    }
                }
            }
            if norm(&rest) > 1e-3 * norm(&q) {
                found.push((root, rest));
            }
        }
        let positive = found.iter().filter(|r| r.0.re > 0.0).count();
        if positive >= count || got < nev || nev >= 2 * nb {
            return Ok(found);
        }
        nev = (2 * nev).min(2 * nb);
    }
}

/// Above this many DOFs [`critical_speeds`] uses the sparse solver unless told otherwise.
pub const AUTO_SPARSE_DOFS: usize = 300;

/// How to search for critical speeds.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalOptions {
    /// Highest (reference) speed reported, rad/s.
    pub max_speed: f64,
    /// Eigensolver; `None` picks the dense one up to [`AUTO_SPARSE_DOFS`] DOFs.
    pub method: Option<Method>,
    /// With the sparse solver: the lowest this many critical speeds per order (the dense
    /// solver finds them all).
    pub count: usize,
}

impl Default for CriticalOptions {
    fn default() -> Self {
        Self {
            max_speed: f64::INFINITY,
            method: None,
            count: 12,
        }
    }
}

/// The roots Ω = −iλ/n of a block that no rotor term reaches, from its own `count` lowest modes
/// (those with Im λ ≥ 0 are the positive roots): an undamped block of a few hundred DOFs (a
/// shaft's axial or torsional chain) by [`eigen::undamped_eigenpairs`], any other by the
/// Krylov solver.
fn own_mode_roots(
    m: &Sparse,
    c: &Sparse,
    k: &Sparse,
    order: f64,
    count: usize,
) -> Result<Vec<(c64, Vec<c64>)>, SolveError> {
    let nb = m.nrows();
    let scale = eigen::sparse_frequency_scale(m, k);
    let nev = count.min(nb);
    let pairs = match eigen::undamped_eigenpairs(m, c, k, scale, nev) {
        Some(p) => p,
        None => {
            let opts = eigen::SparseOptions {
                nev,
                left: false,
                ..Default::default()
            };
            eigen::sparse_eigenpairs(m, c, k, scale, &opts, None, None)?
        }
    };
    let i = c64::new(0.0, 1.0);
    Ok(pairs
        .into_iter()
        .map(|p| (-i * p.lambda / order, p.right[..nb].to_vec()))
        .collect())
}

/// The synchronous roots nearest Ω = 0, sparse, block by block. The problem has complex
/// coefficients; its real form R(P) = [[Re P, −Im P], [Im P, Re P]] (2n real DOFs) has the roots
/// of P and their conjugates. An eigenvector z = [z₁; z₂] of R(P) belongs to a root of P when
/// z₁ + iz₂ dominates z₁ − iz₂ (then q = z₁ + iz₂), and to the conjugate of one otherwise
/// (then q = conj(z₁ − iz₂)), since R(P)[q; −iq] = [Pq; −iPq].
fn synchronous_roots_sparse(
    system: &System,
    order: f64,
    bearing_speed: f64,
    count: usize,
) -> Result<Vec<(c64, Vec<c64>)>, SolveError> {
    let n = system.dofs.n();
    let base = system.at_speed_bearings_only(bearing_speed);
    let mut pos = vec![usize::MAX; n];
    let mut out: Vec<(c64, Vec<c64>)> = Vec::new();
    for idx in &system.blocks {
        let nb = idx.len();
        for (l, &g) in idx.iter().enumerate() {
            pos[g] = l;
        }
        let sub = |a: &Sparse| restrict(a, idx, &pos);
        let (m, c, k) = (sub(&base.m), sub(&base.c), sub(&base.k));
        if m.val().iter().all(|v| *v == 0.0) {
            for &g in idx {
                pos[g] = usize::MAX;
            }
            continue;
        }
        // Real and imaginary parts of the coefficients A₂ (of Ω²), A₁ and A₀.
        let (a2r, mut a2i): (Parts, Parts) = (vec![(m.clone(), -order * order)], vec![]);
        let (mut a1r, mut a1i): (Parts, Parts) = (vec![], vec![(c.clone(), order)]);
        let mut a0r: Parts = vec![(k.clone(), 1.0)];
        for (j, r) in system.rotors.iter().enumerate() {
            let (beta, alpha) = system.rotor_speeds[j];
            let (g, kc) = (sub(&r.g), sub(&r.kc));
            a2i.push((g.clone(), order * beta));
            a1i.push((g, order * alpha));
            a1r.push((kc.clone(), beta));
            a0r.push((kc, alpha));
        }
        for &g in idx {
            pos[g] = usize::MAX;
        }
        let speed_terms = a2i
            .iter()
            .chain(&a1r)
            .chain(a1i.iter().skip(1))
            .chain(a0r.iter().skip(1))
            .any(|(a, w)| *w != 0.0 && a.val().iter().any(|v| *v != 0.0));
        let found: Vec<(c64, Vec<c64>)> = if !speed_terms {
            // No rotor term reaches this block: P(Ω) = Q(inΩ), so the roots are the block's
            // own modes, Ω = −iλ/n, those with Im λ ≥ 0 the positive ones.
            own_mode_roots(&m, &c, &k, order, count)?
        } else {
            real_form_roots(nb, [&a2r, &a2i, &a1r, &a1i, &a0r], count)?
        };
        for (w, q) in found {
            let mut full = vec![c64::new(0.0, 0.0); n];
            for (l, &g) in idx.iter().enumerate() {
                full[g] = q[l];
            }
            out.push((w, full));
        }
    }
    Ok(out)
}

/// Critical speeds for each order (1 = unbalance) up to `max_speed` (rad/s), lowest first.
/// Roots with ζ ≥ 1 (not a resonance) are left out.
pub fn critical_speeds(
    model: &FeModel,
    system: &System,
    orders: &[f64],
    max_speed: f64,
) -> Result<Vec<CriticalSpeed>, SolveError> {
    let opts = CriticalOptions {
        max_speed,
        ..Default::default()
    };
    critical_speeds_with(model, system, orders, &opts)
}

/// [`critical_speeds`] with the solver and the count chosen.
pub fn critical_speeds_with(
    model: &FeModel,
    system: &System,
    orders: &[f64],
    opts: &CriticalOptions,
) -> Result<Vec<CriticalSpeed>, SolveError> {
    let max_speed = opts.max_speed;
    let sparse = match opts.method {
        Some(m) => m == Method::Sparse,
        None => system.dofs.n() > AUTO_SPARSE_DOFS,
    };
    let roots_at = |order: f64, speed: f64| {
        if sparse {
            synchronous_roots_sparse(system, order, speed, opts.count)
        } else {
            synchronous_roots(system, order, speed)
        }
    };
    let mut out: Vec<CriticalSpeed> = Vec::new();
    let base = system.at_speed_bearings_only(0.0);
    // Roots this close to Ω = 0 are rigid-body motions, not resonances.
    let rigid = 1e-6 * eigen::sparse_frequency_scale(&base.m, &base.k);
    let has_tables = system.bearing_tables.iter().any(|b| b.speeds.len() > 1);
    let mut found: Vec<(f64, c64, Vec<c64>)> = Vec::new();
    // The fixed points are sought from the roots at rest and, with tables, also from the roots
    // at every tabled speed in range: where two roots coincide at one speed (a bearing isotropic
    // at its first row only) both starts may settle on one fixed point, and the other is found
    // from a speed where they have parted.
    let mut starts = vec![0.0];
    if has_tables {
        for b in &system.bearing_tables {
            for &s in &b.speeds {
                if s > 0.0
                    && s <= max_speed
                    && starts.iter().all(|&t: &f64| (t - s).abs() > 1e-9 * s)
                {
                    starts.push(s);
                }
            }
        }
        starts.sort_by(f64::total_cmp);
    }
    let mut seeds = Vec::new();
    for &order in orders {
        for &start in &starts {
            let mut roots = roots_at(order, start)?;
            circular_roots(model, system, &mut roots);
            seeds.extend(roots.into_iter().map(|r| (order, r)));
        }
    }
    for (order, (mut w, mut q)) in seeds {
        {
            if w.re <= rigid || w.re.is_nan() {
                continue;
            }
            if has_tables {
                // Fixed point: bearings read at the root's own speed. The root followed is the
                // one of the same shape (a forward and a backward root of an isotropic rotor
                // lie a few rpm apart, and the nearer of them may be the other one's), the
                // nearer of two equally alike.
                for _ in 0..30 {
                    let mut again = roots_at(order, w.re)?;
                    circular_roots(model, system, &mut again);
                    let score = |r: &(c64, Vec<c64>)| {
                        let alike = (mac(&q, &r.1) * 20.0).round();
                        (alike, -(r.0 - w).norm())
                    };
                    let Some((w2, q2)) =
                        again.into_iter().filter(|r| r.0.re > 0.0).max_by(|x, y| {
                            let (a, b) = (score(x), score(y));
                            a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1))
                        })
                    else {
                        break;
                    };
                    let moved = (w2 - w).norm();
                    w = w2;
                    q = q2;
                    if moved <= 1e-12 * w.norm() {
                        break;
                    }
                }
            }
            let zeta = w.im / w.norm();
            if w.re > max_speed || zeta >= 1.0 || zeta <= -1.0 {
                continue;
            }
            // Two starting roots that settled on one fixed point give it once.
            if has_tables
                && found.iter().any(|(o, r, s): &(f64, c64, Vec<c64>)| {
                    *o == order && (*r - w).norm() <= 1e-9 * w.norm() && mac(s, &q) > 0.99
                })
            {
                continue;
            }
            found.push((order, w, q.clone()));
            let full = system.dofs.expand(&q);
            let (whirl, energy, _) = classify(model, system, &full, 1e-6, w.re);
            let rotor = energy
                .rotors
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .filter(|(_, e)| **e >= energy.stator)
                .map(|(i, _)| i);
            let clamped_bearings = if has_tables {
                system.at_speed_bearings_only(w.re).clamped_bearings
            } else {
                Vec::new()
            };
            out.push(CriticalSpeed {
                order,
                speed: w.re,
                zeta,
                whirl,
                rotor,
                clamped_bearings,
            });
        }
    }
    out.sort_by(|a, b| {
        a.order
            .total_cmp(&b.order)
            .then(a.speed.total_cmp(&b.speed))
    });
    if sparse {
        // The sparse search promises the lowest `count` of each order.
        let mut seen: Vec<(f64, usize)> = Vec::new();
        out.retain(|c| {
            let k = match seen.iter_mut().find(|s| s.0 == c.order) {
                Some(s) => {
                    s.1 += 1;
                    s.1
                }
                None => {
                    seen.push((c.order, 1));
                    1
                }
            };
            k <= opts.count
        });
    }
    Ok(out)
}

/// An undamped critical speed map: critical speeds against a common bearing stiffness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UcsMap {
    /// Bearing stiffness values, N/m.
    pub stiffness: Vec<f64>,
    /// For each stiffness, the lowest 1X critical speeds of every shaft together (each shaft's
    /// own, [`UcsShaft`]), in increasing order, rad/s (reference speed).
    pub critical_speeds: Vec<Vec<f64>>,
    /// The same for each shaft alone.
    #[serde(default)]
    pub shafts: Vec<UcsShaft>,
    /// The real bearings' direct stiffnesses against speed, for overlay.
    pub bearings: Vec<BearingCurve>,
}

impl UcsMap {
    /// Whether the map is drawn and printed shaft by shaft: it has several, or its one shaft's
    /// 1X is not the reference speed's, or bearings of a rotor with no 1X are drawn on it.
    pub fn per_shaft(&self) -> bool {
        let one = self.shafts.first().map(|s| s.rotor);
        self.shafts.len() > 1
            || self.shafts.iter().any(|s| s.order != 1.0)
            || self.bearings.iter().any(|b| Some(b.rotor) != one)
    }
}

/// One shaft's part of an undamped critical speed map: the critical speeds of the modes that
/// shaft holds most of the energy of, at its own 1X (order |speed ratio| of the reference
/// speed: an unbalance on that shaft excites no other order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UcsShaft {
    /// Rotor index.
    pub rotor: usize,
    /// Rotor name.
    pub name: String,
    /// The shaft's 1X as an order of the reference speed.
    pub order: f64,
    /// For each stiffness, the shaft's lowest 1X critical speeds, rad/s (reference speed).
    pub critical_speeds: Vec<Vec<f64>>,
}

/// A bearing's direct stiffness against rotor speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BearingCurve {
    /// Bearing name.
    pub name: String,
    /// Index of the rotor it carries.
    #[serde(default)]
    pub rotor: usize,
    /// Reference speeds, rad/s (one point, speed 0, for a constant bearing).
    pub speeds: Vec<f64>,
    /// k_xx at those speeds, N/m.
    pub kxx: Vec<f64>,
    /// k_yy at those speeds, N/m.
    pub kyy: Vec<f64>,
}

/// The undamped critical speed map: every bearing replaced by an isotropic spring of stiffness
/// k (no cross-coupling, no damping), all other damping removed, and the lowest `count`
/// forward and backward 1X critical speeds of each shaft found for each k. With several shafts
/// each mode goes to the shaft holding most of its energy and is taken at that shaft's own 1X
/// (on a gearbox the output shaft's at 2.5X); a mode mostly in the stator goes to every shaft
/// (listed once in [`UcsMap::critical_speeds`]), one mostly in a shaft at rest or at a speed
/// offset to none. A single shaft keeps every lateral mode.
pub fn ucs_map(model: &FeModel, stiffness: &[f64], count: usize) -> Result<UcsMap, SolveError> {
    let mut undamped = model.clone();
    for r in &mut undamped.rotors {
        r.rayleigh = Default::default();
        r.internal_beta = 0.0;
    }
    undamped.internal_dampers.clear();
    undamped.stator_rayleigh = Default::default();
    for s in &mut undamped.springs {
        s.c = [0.0; 6];
    }
    let single = model.rotors.len() == 1;
    let shafts: Vec<(usize, f64)> = model
        .rotors
        .iter()
        .enumerate()
        .filter_map(|(i, r)| shaft_order(r.speed_ratio, r.speed_offset).map(|o| (i, o)))
        .collect();
    let mut orders: Vec<f64> = Vec::new();
    for &(_, o) in &shafts {
        if !orders.contains(&o) {
            orders.push(o);
        }
    }
    let mut critical = Vec::with_capacity(stiffness.len());
    let mut per_shaft: Vec<Vec<Vec<f64>>> = vec![Vec::with_capacity(stiffness.len()); shafts.len()];
    for &k in stiffness {
        let mut m = undamped.clone();
        for b in &mut m.bearings {
            let keep = b.rows[0].0;
            let mut row = [0.0; 14];
            row[0] = k;
            row[3] = k;
            // Axial, tilt and torsional supports stay as they are (constant at speed 0).
            row[10] = keep[10];
            row[12] = keep[12];
            row[13] = keep[13];
            b.speeds.clear();
            b.rows = vec![crate::model::BearingCoefs(row)];
        }
        let system = System::assemble(&m);
        let cs = if orders.is_empty() {
            Vec::new()
        } else {
            critical_speeds(&m, &system, &orders, f64::INFINITY)?
        };
        // Each root once in the whole map, though a stator mode is on every shaft's list.
        let mut all: Vec<usize> = Vec::new();
        for (&(r, o), out) in shafts.iter().zip(per_shaft.iter_mut()) {
            let mut v: Vec<usize> = (0..cs.len())
                .filter(|&i| cs[i].whirl.is_lateral() && cs[i].order == o)
                // A mode mostly in the stator is excited through the bearings by every shaft.
                .filter(|&i| single || cs[i].rotor == Some(r) || cs[i].rotor.is_none())
                .collect();
            v.sort_by(|&x, &y| cs[x].speed.total_cmp(&cs[y].speed));
            v.truncate(count);
            for &i in &v {
                if !all.contains(&i) {
                    all.push(i);
                }
            }
            out.push(v.iter().map(|&i| cs[i].speed).collect());
        }
        let mut all: Vec<f64> = all.iter().map(|&i| cs[i].speed).collect();
        all.sort_by(f64::total_cmp);
        critical.push(all);
    }
    let bearings = model
        .bearings
        .iter()
        .map(|b| {
            let r = &model.rotors[b.rotor];
            // Table speeds are rotor speeds; plot against the reference speed.
            let speeds: Vec<f64> = if b.speeds.is_empty() {
                vec![0.0]
            } else if r.speed_ratio != 0.0 {
                b.speeds
                    .iter()
                    .map(|s| (s - r.speed_offset) / r.speed_ratio)
                    .collect()
            } else {
                b.speeds.clone()
            };
            BearingCurve {
                name: b.name.clone(),
                rotor: b.rotor,
                speeds,
                kxx: b.rows.iter().map(|r| r.0[0]).collect(),
                kyy: b.rows.iter().map(|r| r.0[3]).collect(),
            }
        })
        .collect();
    let shafts = shafts
        .iter()
        .zip(per_shaft)
        .map(|(&(r, order), critical_speeds)| UcsShaft {
            rotor: r,
            name: model.rotors[r].name.clone(),
            order,
            critical_speeds,
        })
        .collect();
    Ok(UcsMap {
        stiffness: stiffness.to_vec(),
        critical_speeds: critical,
        shafts,
        bearings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sparse(n: usize, entries: &[(usize, usize, f64)]) -> Sparse {
        let t: Vec<_> = entries
            .iter()
            .map(|&(i, j, v)| faer::sparse::Triplet::new(i, j, v))
            .collect();
        faer::sparse::SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    /// Two masses on two springs (ground–m₁–m₂): ω² are the roots of
    /// m₁m₂ω⁴ − (m₁k₂ + m₂(k₁ + k₂))ω² + k₁k₂ = 0, and the shapes satisfy K φ = ω²Mφ. With a
    /// consistent (non-diagonal) mass the Cholesky reduction is exercised too; order 2 halves the
    /// speeds. A damped or unsymmetric block is refused.
    #[test]
    fn undamped_roots_match_the_two_mass_chain() {
        let (m1, m2, k1, k2) = (2.0, 1.0, 3.0e4, 1.0e4);
        let k = sparse(2, &[(0, 0, k1 + k2), (0, 1, -k2), (1, 0, -k2), (1, 1, k2)]);
        let m = sparse(2, &[(0, 0, m1), (1, 1, m2)]);
        let c = sparse(2, &[]);
        let (a, b, cc) = (m1 * m2, -(m1 * k2 + m2 * (k1 + k2)), k1 * k2);
        let disc = (b * b - 4.0 * a * cc).sqrt();
        let want = [
            ((-b - disc) / (2.0 * a)).sqrt(),
            ((-b + disc) / (2.0 * a)).sqrt(),
        ];
        let roots = own_mode_roots(&m, &c, &k, 2.0, 5).unwrap();
        assert_eq!(roots.len(), 2);
        for ((w, q), w0) in roots.iter().zip(want) {
            assert!(
                (w.re - w0 / 2.0).abs() <= 1e-12 * w0,
                "{} vs {}",
                w.re,
                w0 / 2.0
            );
            assert_eq!(w.im, 0.0);
            let w2 = w0 * w0;
            let r0 = (k1 + k2) * q[0].re - k2 * q[1].re - w2 * m1 * q[0].re;
            let r1 = -k2 * q[0].re + k2 * q[1].re - w2 * m2 * q[1].re;
            let scale = k1 * (q[0].norm() + q[1].norm());
            assert!(r0.abs().max(r1.abs()) <= 1e-10 * scale);
        }
        // Consistent mass: ω² from det(K − ω²M) = 0 by the same quadratic.
        let (ma, mb) = (2.0, 0.5);
        let mc = sparse(2, &[(0, 0, ma), (0, 1, mb), (1, 0, mb), (1, 1, ma)]);
        let kd = sparse(2, &[(0, 0, 2.0), (0, 1, -1.0), (1, 0, -1.0), (1, 1, 2.0)]);
        // det = (2 − aω²)² − (1 + bω²)² = 0 ⇒ ω² = 1/(a + b) or 3/(a − b).
        let roots = own_mode_roots(&mc, &c, &kd, 1.0, 5).unwrap();
        let got: Vec<f64> = roots.iter().map(|r| r.0.re * r.0.re).collect();
        assert!((got[0] - 1.0 / (ma + mb)).abs() <= 1e-13);
        assert!((got[1] - 3.0 / (ma - mb)).abs() <= 1e-13);
        // Only the lowest `count` elastic roots.
        assert_eq!(own_mode_roots(&mc, &c, &kd, 1.0, 1).unwrap().len(), 1);
        let damped = sparse(2, &[(0, 0, 1.0)]);
        assert!(eigen::undamped_eigenpairs(&m, &damped, &k, 1.0, 5).is_none());
        let skew = sparse(2, &[(0, 0, 1.0), (0, 1, 0.5), (1, 1, 1.0)]);
        assert!(eigen::undamped_eigenpairs(&m, &c, &skew, 1.0, 5).is_none());
    }
}
