//! Complex modes at one speed (SPEC §3) with whirl labels and energy shares (SPEC §4).

use faer::{Mat, c64};
use serde::{Deserialize, Serialize};

use crate::assembly::{Sparse, SpeedMatrices, System, dense};
use crate::eigen::{self, EigenError, Pencil, StatePair};
use crate::model::FeModel;

/// Whirl / mode-type label (SPEC §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Whirl {
    /// Backward whirl at every significant rotor node.
    Bw,
    /// Partly backward.
    Bp,
    /// Forward whirl at every significant rotor node.
    Fw,
    /// Partly forward.
    Fp,
    /// Mixed: some nodes forward, some backward.
    Mx,
    /// Axial.
    Ax,
    /// Torsional.
    Tr,
    /// Planar lateral.
    Ln,
}

impl Whirl {
    /// The two-letter label.
    pub fn as_str(self) -> &'static str {
        match self {
            Whirl::Bw => "BW",
            Whirl::Bp => "BP",
            Whirl::Fw => "FW",
            Whirl::Fp => "FP",
            Whirl::Mx => "MX",
            Whirl::Ax => "AX",
            Whirl::Tr => "TR",
            Whirl::Ln => "LN",
        }
    }

    /// Whether the label is a lateral one (not AX or TR).
    pub fn is_lateral(self) -> bool {
        !matches!(self, Whirl::Ax | Whirl::Tr)
    }
}

impl std::fmt::Display for Whirl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Kinetic-energy shares of a mode (each set sums to 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnergyShares {
    /// Share in each rotor, in model order.
    pub rotors: Vec<f64>,
    /// Share in the stator.
    pub stator: f64,
    /// Share in rotor lateral motion and all stator motion.
    pub lateral: f64,
    /// Share in rotor axial motion (along each rotor's axis).
    pub axial: f64,
    /// Share in rotor torsion (rotation about each rotor's axis).
    pub torsional: f64,
}

/// Orbit of one rotor node in a mode (SPEC §4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Orbit {
    /// Node index.
    pub node: usize,
    /// Forward radius: ½|a + ib| for a rotor spinning positively about its axis (½|a − ib| when
    /// it spins the other way).
    pub r_forward: f64,
    /// Backward radius, the other one of the two.
    pub r_backward: f64,
}

impl Orbit {
    /// Whirl ratio w = (r_b − r_f)/(r_b + r_f): negative forward, positive backward.
    pub fn ratio(&self) -> f64 {
        let s = self.r_backward + self.r_forward;
        if s > 0.0 {
            (self.r_backward - self.r_forward) / s
        } else {
            0.0
        }
    }

    /// Semi-major axis.
    pub fn major(&self) -> f64 {
        self.r_forward + self.r_backward
    }

    /// Semi-minor axis.
    pub fn minor(&self) -> f64 {
        (self.r_forward - self.r_backward).abs()
    }
}

/// One complex mode.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Mode {
    /// Eigenvalue λ = σ + iω_d, 1/s.
    pub lambda: c64,
    /// Damped natural frequency ω_d, rad/s.
    pub wd: f64,
    /// Natural frequency |λ|, rad/s.
    pub wn: f64,
    /// Damping ratio −σ/|λ|.
    pub zeta: f64,
    /// Logarithmic decrement −2πσ/ω_d (0 when ω_d = 0).
    pub log_dec: f64,
    /// A rigid-body mode (λ = 0).
    pub rigid_body: bool,
    /// Whirl / type label.
    pub whirl: Whirl,
    /// Orbits of the rotor nodes.
    pub orbits: Vec<Orbit>,
    /// Kinetic-energy shares.
    pub energy: EnergyShares,
    /// ‖(λ²M + λC̃ + K̃)φ‖ / (‖K̃‖_F·‖φ‖).
    pub residual: f64,
    /// Mode shape on every node (ux uy uz rx ry rz), largest translation 1 (largest component
    /// 1 where every translation is below 1e-8 of it: a torsional mode).
    pub shape: Vec<[c64; 6]>,
    /// Right eigenvector of the scaled state pencil (for tracking and modal response).
    pub right: Vec<c64>,
    /// Left eigenvector of the scaled state pencil, ψᴴBφ = 1.
    pub left: Vec<c64>,
}

/// Options of [`modes`].
#[derive(Debug, Clone)]
pub struct ModeOptions {
    /// Keep only the lowest `count` modes (by ω_d), or all.
    pub count: Option<usize>,
    /// Orbits smaller than this fraction of the largest are ignored for labels (SPEC §4).
    pub orbit_fraction: f64,
    /// A residual above this is reported as poor.
    pub residual_warning: f64,
    /// Frequency scale of the state pencil (rad/s); by default √(‖K‖/‖M‖) at this speed.
    /// A sweep fixes it so that state vectors of different speeds compare (NC2O).
    pub scale: Option<f64>,
    /// Which eigensolver to use.
    pub method: Method,
}

/// Eigensolver choice.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Method {
    /// Dense QZ on the full state pencil: every mode, rigid-body modes included (the reference).
    #[default]
    Dense,
    /// Sparse shift-invert Arnoldi: the `count` lowest elastic modes only (rigid-body modes,
    /// λ = 0, are skipped). Needs `count`.
    Sparse,
}

impl Default for ModeOptions {
    fn default() -> Self {
        Self {
            count: None,
            orbit_fraction: 1e-6,
            residual_warning: 1e-8,
            scale: None,
            method: Method::Dense,
        }
    }
}

/// The complex modes at one speed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Modes {
    /// Reference speed, rad/s.
    pub omega_ref: f64,
    /// Modes sorted by ω_d (rigid-body first).
    pub modes: Vec<Mode>,
    /// Bearings read outside their speed table.
    pub clamped_bearings: Vec<String>,
    /// The frequency scale of the state pencil, rad/s.
    pub scale: f64,
}

impl Mode {
    /// A real root that is not a rigid-body mode: the motion decays (or, for Re λ > 0, grows)
    /// without oscillating — a damper on a massless node, or damping above critical. It has no
    /// whirl (its motion is a straight line), ω_d = 0 and an infinite log dec.
    pub fn overdamped(&self) -> bool {
        !self.rigid_body && is_real_root(self.lambda)
    }
}

/// Whether λ is real to the solvers' rounding (relative to |λ|).
fn is_real_root(lambda: c64) -> bool {
    lambda.im.abs() <= eigen::CLUSTER * lambda.norm()
}

impl Modes {
    /// The largest residual of any mode.
    pub fn max_residual(&self) -> f64 {
        self.modes.iter().map(|m| m.residual).fold(0.0, f64::max)
    }
}

/// Analysis errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// From the eigensolver.
    #[error(transparent)]
    Eigen(#[from] EigenError),
    /// Nothing to solve.
    #[error("the model has no free degrees of freedom")]
    NoDofs,
    /// A speed that is not finite.
    #[error("speed {0} rad/s is not a finite number")]
    BadSpeed(f64),
    /// Static analysis with a load the supports cannot carry.
    #[error("{0}")]
    Unsupported(String),
    /// Stopped by its caller (a newer job superseded it).
    #[error("cancelled")]
    Cancelled,
}

/// State kept between the sparse solves of a sweep, per DOF block of the system: the
/// symbolic factorisation, the warm start, and the last result with the matrices it came from
/// (a block that no speed term touches — axial or torsional motion on constant bearings — is
/// then solved once for the whole sweep).
#[derive(Debug, Clone, Default)]
pub struct SparseCache {
    blocks: Vec<BlockState>,
    /// Modes a Campbell sweep asks for beyond its window, because that many of the lowest did
    /// not vibrate at the last speed (see `campbell::solve_step`).
    pub(crate) extra: usize,
}

#[derive(Debug, Clone, Default)]
struct BlockState {
    pattern: Option<eigen::ShiftPattern>,
    warm: eigen::WarmStart,
    last: Option<LastSolve>,
    /// How many of the overall nearest modes this block supplied last time.
    hint: Option<usize>,
}

#[derive(Debug, Clone)]
struct LastSolve {
    mats: [Sparse; 3],
    scale: f64,
    nev: usize,
    pairs: Vec<StatePair>,
}

fn same(a: &Sparse, b: &Sparse) -> bool {
    a.nrows() == b.nrows()
        && a.col_ptr() == b.col_ptr()
        && a.row_idx() == b.row_idx()
        && a.val() == b.val()
}

/// Solves one block (or reuses its last result when its matrices have not changed).
fn solve_block(
    st: &mut BlockState,
    mats: &[Sparse; 3],
    scale: f64,
    nev: usize,
    at: f64,
) -> Result<Vec<StatePair>, SolveError> {
    if let Some(l) = st
        .last
        .as_ref()
        .filter(|l| l.scale == scale && l.nev == nev && (0..3).all(|i| same(&l.mats[i], &mats[i])))
    {
        return Ok(l.pairs.clone());
    }
    let [m, c, k] = mats;
    // A small undamped block (axial or torsional motion, or a rotor at rest on undamped
    // bearings) is a symmetric problem, solved densely in a fraction of a Krylov process's time.
    if let Some(pairs) = eigen::undamped_eigenpairs(m, c, k, scale, nev) {
        st.warm.seed(&pairs, scale);
        st.last = Some(LastSolve {
            mats: mats.clone(),
            scale,
            nev,
            pairs: pairs.clone(),
        });
        return Ok(pairs);
    }
    if !st
        .pattern
        .as_ref()
        .is_some_and(|p| p.covers(m) && p.covers(c) && p.covers(k))
    {
        st.pattern = Some(eigen::ShiftPattern::new(m, c, k)?);
    }
    let opts = eigen::SparseOptions {
        nev,
        at: Some(at),
        ..Default::default()
    };
    let pairs = eigen::sparse_eigenpairs(
        m,
        c,
        k,
        scale,
        &opts,
        st.pattern.as_ref(),
        Some(&mut st.warm),
    )?;
    st.last = Some(LastSolve {
        mats: mats.clone(),
        scale,
        nev,
        pairs: pairs.clone(),
    });
    Ok(pairs)
}

/// The `nev` modes nearest the shift of the sparse solver, block by block. Every block could
/// supply all `nev`; a block whose matrices change with speed is asked for fewer — as many as
/// it supplied at the previous speed, plus two — and asked again for all `nev` when the
/// overall cut falls beyond the farthest mode it returned (so none of the nearest can be
/// missing).
fn sparse_pairs(
    system: &System,
    sm: &SpeedMatrices,
    scale: f64,
    nev: usize,
    cache: &mut SparseCache,
) -> Result<Vec<StatePair>, SolveError> {
    let n = system.dofs.n();
    let blocks = &system.blocks;
    if cache.blocks.len() != blocks.len() {
        cache.blocks = vec![BlockState::default(); blocks.len()];
    }
    let shift = eigen::SparseOptions::default().shift;
    let dist = |p: &StatePair| (p.lambda / scale - c64::new(shift, 0.0)).norm();
    let mut pos = vec![usize::MAX; n];
    struct Solved {
        block: usize,
        mats: [Sparse; 3],
        pairs: Vec<StatePair>,
        asked: usize,
        full: usize,
    }
    let mut solved: Vec<Solved> = Vec::new();
    for (b, idx) in blocks.iter().enumerate() {
        let mats = if blocks.len() == 1 {
            [sm.m.clone(), sm.c.clone(), sm.k.clone()]
        } else {
            for (l, &g) in idx.iter().enumerate() {
                pos[g] = l;
            }
            let r = [&sm.m, &sm.c, &sm.k].map(|a| crate::assembly::restrict(a, idx, &pos));
            for &g in idx {
                pos[g] = usize::MAX;
            }
            r
        };
        // A block without mass has no finite eigenvalues.
        if mats[0].val().iter().all(|v| *v == 0.0) {
            continue;
        }
        let full = nev.min(idx.len());
        let st = &mut cache.blocks[b];
        let unchanged = st
            .last
            .as_ref()
            .is_some_and(|l| l.scale == scale && (0..3).all(|i| same(&l.mats[i], &mats[i])));
        let ask = match (unchanged, st.hint) {
            (false, Some(h)) if blocks.len() > 1 => (h + 2).clamp(1, full),
            _ => full,
        };
        let pairs = solve_block(st, &mats, scale, ask, sm.omega_ref)?;
        solved.push(Solved {
            block: b,
            mats,
            pairs,
            asked: ask,
            full,
        });
    }
    loop {
        let mut d: Vec<f64> = solved
            .iter()
            .flat_map(|s| s.pairs.iter().map(dist))
            .collect();
        d.sort_by(f64::total_cmp);
        let cut = d
            .get(nev.saturating_sub(1))
            .copied()
            .unwrap_or(f64::INFINITY);
        // A block asked for fewer than all must reach past the cut.
        let short = solved.iter_mut().find(|s| {
            s.asked < s.full
                && s.pairs.len() == s.asked
                && s.pairs.iter().map(dist).fold(0.0, f64::max) < cut
        });
        match short {
            Some(s) => {
                s.pairs = solve_block(
                    &mut cache.blocks[s.block],
                    &s.mats,
                    scale,
                    s.full,
                    sm.omega_ref,
                )?;
                s.asked = s.full;
            }
            None => {
                for s in &solved {
                    let supplied = s.pairs.iter().filter(|p| dist(p) <= cut).count();
                    cache.blocks[s.block].hint = Some(supplied);
                }
                break;
            }
        }
    }
    let mut all: Vec<StatePair> = Vec::new();
    for Solved { block, pairs, .. } in solved {
        if blocks.len() == 1 {
            all.extend(pairs);
            continue;
        }
        let idx = &blocks[block];
        let nb = idx.len();
        let embed = |v: &[c64]| -> Vec<c64> {
            let mut out = vec![c64::new(0.0, 0.0); 2 * n];
            for (l, &g) in idx.iter().enumerate() {
                out[g] = v[l];
                out[n + g] = v[nb + l];
            }
            out
        };
        all.extend(pairs.into_iter().map(|p| StatePair {
            lambda: p.lambda,
            right: embed(&p.right),
            left: embed(&p.left),
        }));
    }
    all.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
    all.truncate(nev);
    Ok(all)
}

/// Complex modes of an assembled model at reference speed `omega_ref` (rad/s).
pub fn modes(
    model: &FeModel,
    system: &System,
    omega_ref: f64,
    opts: &ModeOptions,
) -> Result<Modes, SolveError> {
    modes_cached(model, system, omega_ref, opts, &mut SparseCache::default())
}

/// [`modes`] with the state of a sweep's previous sparse solves (see [`SparseCache`]).
pub fn modes_cached(
    model: &FeModel,
    system: &System,
    omega_ref: f64,
    opts: &ModeOptions,
    cache: &mut SparseCache,
) -> Result<Modes, SolveError> {
    if !omega_ref.is_finite() {
        return Err(SolveError::BadSpeed(omega_ref));
    }
    modes_with_matrices(model, system, &system.at_speed(omega_ref), opts, cache)
}

/// [`modes_cached`] with the system matrices already assembled at the speed (a sweep keeps
/// them for the NC2O of the step).
pub(crate) fn modes_with_matrices(
    model: &FeModel,
    system: &System,
    sm: &SpeedMatrices,
    opts: &ModeOptions,
    cache: &mut SparseCache,
) -> Result<Modes, SolveError> {
    let n = system.dofs.n();
    if n == 0 {
        return Err(SolveError::NoDofs);
    }
    let omega_ref = sm.omega_ref;
    let mut out: Vec<Mode> = Vec::new();
    let k_norm = sparse_norm(&sm.k).max(f64::MIN_POSITIVE);
    let scale = opts
        .scale
        .unwrap_or_else(|| eigen::sparse_frequency_scale(&sm.m, &sm.k));
    if opts.method == Method::Sparse {
        let nev = opts.count.unwrap_or(12).min(n);
        let mut pairs = sparse_pairs(system, sm, scale, nev, cache)?;
        circular_pairs(model, system, n, &mut pairs);
        for p in pairs {
            let q: Vec<c64> = p.right[..n].to_vec();
            out.push(make_mode(model, system, sm, p, q, k_norm, opts));
        }
    } else {
        if n > eigen::MAX_DENSE_DOFS {
            return Err(EigenError::TooLarge(n).into());
        }
        let (m, c, k) = (dense(&sm.m), dense(&sm.c), dense(&sm.k));
        let pencil = Pencil::new(&m, &c, &k, scale);
        let rigid_tol = 1e-6 * scale;
        let mut pairs: Vec<StatePair> = eigen::dense_eigenpairs(&pencil)?
            .into_iter()
            .filter(|p| p.lambda.norm() > rigid_tol)
            .collect();
        circular_pairs(model, system, n, &mut pairs);
        for p in pairs {
            let q: Vec<c64> = p.right[..n].to_vec();
            out.push(make_mode(model, system, sm, p, q, k_norm, opts));
        }
        for (q, right, left) in rigid_body_modes(&m, &k, rigid_tol) {
            let p = StatePair {
                lambda: c64::new(0.0, 0.0),
                right,
                left,
            };
            let mut mode = make_mode(model, system, sm, p, q, k_norm, opts);
            mode.rigid_body = true;
            out.push(mode);
        }
    }
    out.sort_by(|a, b| a.wd.total_cmp(&b.wd).then(a.wn.total_cmp(&b.wn)));
    if let Some(cn) = opts.count {
        out.truncate(cn);
    }
    Ok(Modes {
        omega_ref,
        modes: out,
        clamped_bearings: sm.clamped_bearings.clone(),
        scale,
    })
}

/// The eigenvectors of an eigenvalue repeated twice (an isotropic rotor at rest, or one without
/// gyroscopic terms at any speed) are any two independent combinations of one plane: the
/// solver's pick is arbitrary, and usually two planar (LN) shapes. Where the plane holds a
/// forward and a backward circular orbit, the pair is turned into those two (right vectors
/// by T, left vectors by T⁻ᴴ, so that ψᴴBφ is unchanged), as the Campbell sweep and every
/// rotordynamics tool label such a pair. Pairs whose plane holds no such two are kept.
pub(crate) fn circular_pairs(model: &FeModel, system: &System, n: usize, pairs: &mut [StatePair]) {
    let mut order: Vec<usize> = (0..pairs.len()).collect();
    order.sort_by(|&a, &b| {
        let (x, y) = (pairs[a].lambda, pairs[b].lambda);
        x.im.total_cmp(&y.im).then(x.re.total_cmp(&y.re))
    });
    let lambdas: Vec<c64> = pairs.iter().map(|p| p.lambda).collect();
    // Only eigenvalues the solver biorthonormalised as one (closer than that, a combination of
    // two distinct eigenvalues' vectors would be an eigenvector of neither: a rotor anisotropic
    // by 1e-7 has planar modes).
    let near = |a: usize, b: usize| {
        let (x, y) = (lambdas[a], lambdas[b]);
        (x - y).norm() <= eigen::CLUSTER * x.norm()
    };
    let mut k = 0;
    while k + 1 < order.len() {
        let (i, j) = (order[k], order[k + 1]);
        let third =
            (k + 2 < order.len() && near(j, order[k + 2])) || (k > 0 && near(order[k - 1], i));
        // A repeated real root does not whirl: no forward and backward orbits to turn it into.
        if !near(i, j) || third || is_real_root(lambdas[i]) {
            k += 1;
            continue;
        }
        let (qi, qj) = (&pairs[i].right[..n], &pairs[j].right[..n]);
        if let Some(t) = circular_combination(model, system, qi, qj) {
            // T⁻ᴴ for the left vectors.
            let det = t[0][0] * t[1][1] - t[0][1] * t[1][0];
            let inv = [
                [t[1][1] / det, -t[0][1] / det],
                [-t[1][0] / det, t[0][0] / det],
            ];
            let inv_h = [
                [inv[0][0].conj(), inv[1][0].conj()],
                [inv[0][1].conj(), inv[1][1].conj()],
            ];
            let [ri, rj] = combine(&pairs[i].right, &pairs[j].right, t);
            let [li, lj] = combine(&pairs[i].left, &pairs[j].left, inv_h);
            (pairs[i].right, pairs[j].right) = (ri, rj);
            (pairs[i].left, pairs[j].left) = (li, lj);
        }
        k += 2;
    }
}

/// The two vectors Σ_r v_r·m[r][c] (c = 0, 1) of the pair (v₀, v₁) = (`a`, `b`).
pub(crate) fn combine(a: &[c64], b: &[c64], m: [[c64; 2]; 2]) -> [Vec<c64>; 2] {
    [0, 1].map(|c| {
        a.iter()
            .zip(b)
            .map(|(x, y)| *x * m[0][c] + *y * m[1][c])
            .collect()
    })
}

/// For two shapes `q1`, `q2` (reduced DOFs) of one repeated eigenvalue, the combination
/// T (new shape c = Σ_r q_r·T[r][c]) whose first column is the forward and second the backward
/// circular orbit at the rotor node where the pair moves most sideways; None when the pair's
/// plane holds no such two (its shapes then whirl alike there) or no rotor node moves.
pub(crate) fn circular_combination(
    model: &FeModel,
    system: &System,
    q1: &[c64],
    q2: &[c64],
) -> Option<[[c64; 2]; 2]> {
    let (f1, f2) = (system.dofs.expand(q1), system.dofs.expand(q2));
    let i = c64::new(0.0, 1.0);
    // (za, zb) of a shape at a node in its rotor's lateral axes.
    let lateral = |f: &[c64], node: usize, fr: &crate::model::RotorFrame| {
        let at = |v: [f64; 3]| (0..3).fold(c64::new(0.0, 0.0), |s, d| s + f[node * 6 + d] * v[d]);
        (at(fr.a), at(fr.b))
    };
    let mut best: Option<(f64, usize, usize)> = None;
    for (r, rotor) in model.rotors.iter().enumerate() {
        for &node in &rotor.nodes {
            let (a1, b1) = lateral(&f1, node, &rotor.frame);
            let (a2, b2) = lateral(&f2, node, &rotor.frame);
            let size = a1.norm_sqr() + b1.norm_sqr() + a2.norm_sqr() + b2.norm_sqr();
            if best.is_none_or(|b| size > b.0) {
                best = Some((size, r, node));
            }
        }
    }
    let (size, r, node) = best?;
    if size <= 0.0 {
        return None;
    }
    let frame = &model.rotors[r].frame;
    let (a1, b1) = lateral(&f1, node, frame);
    let (a2, b2) = lateral(&f2, node, frame);
    // Forward about e (a → b): zb = −i·za, so zb + i·za vanishes; backward: zb − i·za.
    let (fw1, fw2) = (b1 + i * a1, b2 + i * a2);
    let (bw1, bw2) = (b1 - i * a1, b2 - i * a2);
    let t = [[fw2, bw2], [-fw1, -bw1]];
    let det = t[0][0] * t[1][1] - t[0][1] * t[1][0];
    let scale = (fw1.norm() + fw2.norm()) * (bw1.norm() + bw2.norm());
    if det.norm() <= 1e-6 * scale || scale == 0.0 {
        return None;
    }
    Some(t)
}

/// Rigid-body modes: the null space of K̃ (λ = 0 ⇔ K̃q = 0), in the basis that diagonalises
/// the mass so that axial, torsional and lateral rigid motions come out separately.
///
/// λ = 0 is a defective eigenvalue of the state pencil (a Jordan block), so there is no left
/// eigenvector with ψᴴBφ ≠ 0; the returned left vector is the dual [q/|q|²; 0], which is what
/// mode tracking needs to recognise the same rigid motion at the next speed.
fn rigid_body_modes(
    m: &Mat<f64>,
    k: &Mat<f64>,
    rigid_tol: f64,
) -> Vec<(Vec<c64>, Vec<c64>, Vec<c64>)> {
    let n = k.nrows();
    let Ok(svd) = k.svd() else { return Vec::new() };
    let s = svd.S().column_vector();
    let smax = (0..n).map(|i| s[i]).fold(0.0, f64::max);
    // Candidates from the smallest singular values; a soft but elastic mode (a very flexible
    // support) can sit below the cut, so each must also have |λ|² = qᵀKq/qᵀMq within the
    // rigid-body tolerance, or it is left to the eigensolver.
    let v0 = svd.V();
    let null: Vec<usize> = (0..n)
        .filter(|&i| s[i] <= 1e-10 * smax)
        .filter(|&i| {
            let q = Mat::<f64>::from_fn(n, 1, |r, _| v0[(r, i)]);
            let kq = (q.transpose() * k * &q)[(0, 0)].abs();
            let mq = (q.transpose() * m * &q)[(0, 0)].abs();
            mq > 0.0 && kq <= rigid_tol * rigid_tol * mq
        })
        .collect();
    if null.is_empty() {
        return Vec::new();
    }
    let v = svd.V();
    let basis = Mat::<f64>::from_fn(n, null.len(), |i, j| v[(i, null[j])]);
    let mr = basis.transpose() * m * &basis;
    let Ok(eig) = mr.self_adjoint_eigen(faer::Side::Lower) else {
        return Vec::new();
    };
    let shapes = &basis * eig.U();
    let state = |q: &[f64]| -> Vec<c64> {
        let mut v = vec![c64::new(0.0, 0.0); 2 * n];
        for i in 0..n {
            v[i] = c64::new(q[i], 0.0);
        }
        v
    };
    (0..null.len())
        .map(|j| {
            let q: Vec<f64> = (0..n).map(|i| shapes[(i, j)]).collect();
            let norm2: f64 = q.iter().map(|x| x * x).sum();
            let right = state(&q);
            let left = right.iter().map(|x| *x / norm2).collect();
            (q.iter().map(|&x| c64::new(x, 0.0)).collect(), right, left)
        })
        .collect()
}

fn make_mode(
    model: &FeModel,
    system: &System,
    sm: &SpeedMatrices,
    p: StatePair,
    q: Vec<c64>,
    k_norm: f64,
    opts: &ModeOptions,
) -> Mode {
    let lambda = p.lambda;
    let residual = quadratic_residual(sm, lambda, &q, k_norm);
    let mut full = system.dofs.expand(&q);
    // Normalise: largest translation (or, if none, largest component) real and equal to 1.
    // A translation below 1e-8 of the largest component is none: a torsional mode's lateral
    // round-off (1e-17 of its twist) would otherwise be scaled to 1, and its twist to 1e17.
    // (Compared by squared modulus: a modulus costs a `hypot` per component.)
    let pick = |only_trans: bool| {
        full.iter()
            .enumerate()
            .filter(|(i, _)| !only_trans || i % 6 < 3)
            .max_by(|a, b| a.1.norm_sqr().total_cmp(&b.1.norm_sqr()))
            .map(|(i, v)| (i, *v))
    };
    let any = pick(false).map_or(0.0, |(_, v)| v.norm_sqr());
    let (_, big) = pick(true)
        .filter(|(_, v)| v.norm_sqr() > 1e-16 * any && v.norm_sqr() > 0.0)
        .or_else(|| pick(false))
        .unwrap_or((0, c64::new(1.0, 0.0)));
    let factor = if big.norm() > 0.0 {
        c64::new(1.0, 0.0) / big
    } else {
        c64::new(1.0, 0.0)
    };
    for v in &mut full {
        *v *= factor;
    }
    let right: Vec<c64> = p.right.iter().map(|v| *v * factor).collect();
    let left: Vec<c64> = p.left.iter().map(|v| *v / factor.conj()).collect();

    let (whirl, energy, orbits) = classify(model, system, &full, opts.orbit_fraction, sm.omega_ref);
    // A real root does not oscillate: its motion is the real part of the shape times e^{λt}, a
    // straight line whatever the phases of a repeated root's basis.
    let real = is_real_root(lambda) && lambda.norm() > 0.0;
    let whirl = if real { Whirl::Ln } else { whirl };

    let wd = if real { 0.0 } else { lambda.im.max(0.0) };
    let wn = lambda.norm();
    let zeta = if wn > 0.0 { -lambda.re / wn } else { 0.0 };
    let log_dec = if wd > 0.0 {
        -2.0 * std::f64::consts::PI * lambda.re / wd
    } else if real {
        // No period to decay over: infinitely damped (or, growing, infinitely unstable).
        -lambda.re.signum() * f64::INFINITY
    } else {
        0.0
    };
    let shape = full
        .chunks(6)
        .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]])
        .collect();
    Mode {
        lambda,
        wd,
        wn,
        zeta,
        log_dec,
        rigid_body: false,
        whirl,
        orbits,
        energy,
        residual,
        shape,
        right,
        left,
    }
}

/// Whirl label, energy shares and orbits of a mode shape given on all full DOFs, at reference
/// speed `omega_ref`. Forward means whirling the way the rotor spins: for a rotor turning
/// backwards about its axis e (negative speed) the forward and backward radii of SPEC §4
/// trade places. At rest the axis e gives the sense.
pub fn classify(
    model: &FeModel,
    system: &System,
    full: &[c64],
    orbit_fraction: f64,
    omega_ref: f64,
) -> (Whirl, EnergyShares, Vec<Orbit>) {
    let energy = energy_shares(model, system, full);
    let orbits = orbits(model, full, omega_ref);
    (label(&orbits, &energy, orbit_fraction), energy, orbits)
}

/// Frobenius norm of a sparse matrix.
fn sparse_norm(a: &Sparse) -> f64 {
    a.val().iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// ‖(λ²M + λC̃ + K̃)q‖ / (‖K̃‖_F·‖q‖).
pub fn quadratic_residual(sm: &SpeedMatrices, lambda: c64, q: &[c64], k_norm: f64) -> f64 {
    let n = q.len();
    let mut r = vec![c64::new(0.0, 0.0); n];
    let l2 = lambda * lambda;
    for (mat, w) in [(&sm.m, l2), (&sm.c, lambda), (&sm.k, c64::new(1.0, 0.0))] {
        let (cp, ri, v) = (mat.col_ptr(), mat.row_idx(), mat.val());
        for j in 0..n {
            let qj = q[j] * w;
            for p in cp[j]..cp[j + 1] {
                r[ri[p]] += qj * v[p];
            }
        }
    }
    let rn = r.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
    let qn = q.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
    if qn == 0.0 {
        f64::INFINITY
    } else {
        rn / (k_norm * qn)
    }
}

fn dot(a: [f64; 3], b: [c64; 3]) -> c64 {
    b[0] * a[0] + b[1] * a[1] + b[2] * a[2]
}

/// Kinetic-energy shares from Re(q̄ᵢ (M q)ᵢ) on the full DOFs.
fn energy_shares(model: &FeModel, system: &System, full: &[c64]) -> EnergyShares {
    let mq = {
        let mut out = vec![c64::new(0.0, 0.0); full.len()];
        let a = &system.m_full;
        let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
        for j in 0..full.len() {
            for p in cp[j]..cp[j + 1] {
                out[ri[p]] += full[j] * v[p];
            }
        }
        out
    };
    let mut rotors = vec![0.0; model.rotors.len()];
    let (mut stator, mut axial, mut torsional, mut lateral) = (0.0, 0.0, 0.0, 0.0);
    for (ni, node) in model.nodes.iter().enumerate() {
        let q = &full[ni * 6..ni * 6 + 6];
        let f = &mq[ni * 6..ni * 6 + 6];
        let e_of =
            |x: &[c64], y: &[c64]| -> f64 { x.iter().zip(y).map(|(a, b)| (a.conj() * b).re).sum() };
        let total = e_of(q, f);
        match node.rotor {
            Some(r) => {
                rotors[r] += total;
                // Split the node's motion into axial, torsional and lateral parts along e.
                // The axial part of the motion is (e·t)e, whose energy with f is
                // Re(conj(e·t)·(e·f)) for the real e; the same for torsion with the rotations.
                let e = model.rotors[r].frame.e;
                let t = [q[0], q[1], q[2]];
                let w = [q[3], q[4], q[5]];
                let (ta, wa) = (dot(e, t), dot(e, w));
                let ea = (ta.conj() * dot(e, [f[0], f[1], f[2]])).re;
                let et = (wa.conj() * dot(e, [f[3], f[4], f[5]])).re;
                axial += ea;
                torsional += et;
                lateral += total - ea - et;
            }
            None => {
                stator += total;
                lateral += total;
            }
        }
    }
    let sum = rotors.iter().sum::<f64>() + stator;
    let norm = if sum.abs() > 0.0 { 1.0 / sum } else { 0.0 };
    EnergyShares {
        rotors: rotors.iter().map(|v| v * norm).collect(),
        stator: stator * norm,
        lateral: lateral * norm,
        axial: axial * norm,
        torsional: torsional * norm,
    }
}

/// Orbits at every rotor node, from the translation in the rotor's lateral axes (a, b).
fn orbits(model: &FeModel, full: &[c64], omega_ref: f64) -> Vec<Orbit> {
    let mut out = Vec::new();
    for (ri, r) in model.rotors.iter().enumerate() {
        let reversed = r.speed(omega_ref) < 0.0;
        for &ni in &r.nodes {
            debug_assert_eq!(model.nodes[ni].rotor, Some(ri));
            let t = [full[ni * 6], full[ni * 6 + 1], full[ni * 6 + 2]];
            let a = dot(r.frame.a, t);
            let b = dot(r.frame.b, t);
            let i = c64::new(0.0, 1.0);
            let (plus, minus) = (0.5 * (a + i * b).norm(), 0.5 * (a - i * b).norm());
            let (r_forward, r_backward) = if reversed {
                (minus, plus)
            } else {
                (plus, minus)
            };
            out.push(Orbit {
                node: ni,
                r_forward,
                r_backward,
            });
        }
    }
    out
}

/// The SPEC §4 label. Lateral orbits of a mode with (numerically) no lateral energy are
/// round-off, so such modes are labelled by energy alone.
fn label(orbits: &[Orbit], energy: &EnergyShares, fraction: f64) -> Whirl {
    let rotor_lateral = energy.lateral - energy.stator;
    let biggest = orbits.iter().map(Orbit::major).fold(0.0, f64::max);
    if rotor_lateral > 1e-6 && biggest > 0.0 {
        let (mut wp, mut wm) = (0.0f64, 0.0f64);
        for o in orbits.iter().filter(|o| o.major() > fraction * biggest) {
            let w = o.ratio();
            wp = wp.max(w);
            wm = wm.max(-w);
        }
        let small = 0.005;
        if wp > 0.8 && wm < small {
            return Whirl::Bw;
        }
        if wp > 0.1 && wm < small {
            return Whirl::Bp;
        }
        if wm > 0.8 && wp < small {
            return Whirl::Fw;
        }
        if wm > 0.1 && wp < small {
            return Whirl::Fp;
        }
        if wp > small && wm > small && (wp > 0.1 || wm > 0.1) {
            return Whirl::Mx;
        }
    }
    if energy.axial >= energy.torsional && energy.axial >= energy.lateral {
        Whirl::Ax
    } else if energy.torsional >= energy.lateral {
        Whirl::Tr
    } else {
        Whirl::Ln
    }
}
