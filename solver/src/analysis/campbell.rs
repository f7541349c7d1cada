//! Campbell diagram (SPEC §5): complex modes over a list of reference speeds, connected into
//! curves by their eigenvectors with the NC2O matrix, never by sorting frequencies.
//!
//! Between consecutive speeds k and k+1, with right φ and left ψ eigenvectors,
//! N_ij = |ψᵢᴴBφ′ⱼ|·|ψ′ⱼᴴB′φᵢ| / (|ψᵢᴴBφᵢ|·|ψ′ⱼᴴB′φ′ⱼ|). Pairs above a threshold are matched
//! one-to-one (largest first). A step whose tracked modes fail to match is bisected (up to
//! `max_depth` times); shapes mixing between two close curves are reported as veering. Repeated eigenvalues (an
//! isotropic rotor at rest) have no unique eigenvectors: such a cluster is matched as a
//! subspace, its basis rotated onto the next speed's vectors before N is formed.

use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use faer::c64;

use super::modes::{
    Method, Mode, ModeOptions, SolveError, SparseCache, Whirl, classify, modes_with_matrices,
};
use crate::assembly::{Sparse, System};
use crate::model::FeModel;

/// Options of a Campbell sweep.
#[derive(Debug, Clone)]
pub struct CampbellOptions {
    /// Number of curves to track: the lowest modes by ω_d, and with any of them the other
    /// modes of its repeated eigenvalue (an isotropic rotor's pair at rest), which have no
    /// order between them.
    pub modes: usize,
    /// NC2O value above which two modes may be matched, in (0, 1].
    pub threshold: f64,
    /// How many times a step may be halved when tracking fails.
    pub max_depth: usize,
    /// Extra modes solved above the tracked ones, so that curves entering from above are seen.
    pub margin: usize,
    /// Eigensolver: dense QZ (every mode) or sparse shift-invert (the lowest modes + margin).
    pub method: Method,
    /// Worker threads for the speeds of the list (0: all cores; 1: none, the tracking thread
    /// solves each speed when it reaches it, as it always does on wasm32, which has no threads).
    pub threads: usize,
    /// Progress and cancel flag shared with whoever waits for the sweep (a UI).
    pub control: Option<SweepControl>,
}

/// Progress of a running sweep and a flag that stops it, shared between threads.
#[derive(Clone, Default)]
pub struct SweepControl {
    cancel: Arc<AtomicBool>,
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    hook: Option<ProgressHook>,
}

/// Called with (speeds done, speeds in the list) after each speed is tracked.
type ProgressHook = Arc<dyn Fn(usize, usize) + Send + Sync>;

impl std::fmt::Debug for SweepControl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SweepControl")
            .field("cancelled", &self.is_cancelled())
            .field("progress", &self.progress())
            .field("hook", &self.hook.is_some())
            .finish()
    }
}

impl SweepControl {
    /// Asks the sweep to stop; it returns [`CampbellError::Cancelled`] soon after.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whether [`SweepControl::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Speeds of the list tracked so far, and their number.
    pub fn progress(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }

    /// Also calls `f(done, total)` each time a speed is tracked, on the thread that tracked it
    /// (with one thread, and on wasm32, the sweep's own; a split sweep's segments report from
    /// theirs, and two of them may report out of order): for a waiter that cannot poll
    /// [`SweepControl::progress`] while the sweep runs, such as a browser's Web Worker, which
    /// posts the progress to its page.
    pub fn on_progress(mut self, f: impl Fn(usize, usize) + Send + Sync + 'static) -> Self {
        self.hook = Some(Arc::new(f));
        self
    }

    fn finished(&self, done: usize) {
        // Segments of a split sweep report from their own threads, not always in order.
        self.done.fetch_max(done, Ordering::Relaxed);
        if let Some(f) = &self.hook {
            f(done, self.total.load(Ordering::Relaxed));
        }
    }
}

impl Default for CampbellOptions {
    fn default() -> Self {
        Self {
            modes: 12,
            threshold: 0.7,
            max_depth: 4,
            margin: 4,
            method: Method::Dense,
            threads: 0,
            control: None,
        }
    }
}

/// One point of a tracked curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Index into [`Campbell::speeds`].
    pub step: usize,
    /// Reference speed, rad/s.
    pub speed: f64,
    /// Damped natural frequency, rad/s.
    pub wd: f64,
    /// Real part of the eigenvalue, 1/s.
    pub sigma: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Logarithmic decrement.
    pub log_dec: f64,
    /// Whirl label at this speed.
    pub whirl: Whirl,
}

/// A tracked curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Curve id (index into [`Campbell::curves`]).
    pub id: usize,
    /// Points in speed order.
    pub points: Vec<CurvePoint>,
}

/// What happened at a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum EventKind {
    /// Two curves exchanged their frequency order (a crossing followed by shape).
    Switched,
    /// A tracked mode found no match even after subdivision; its curve ends.
    Failed,
    /// Two close curves exchanged shape content (veering).
    Veering,
    /// A curve starts (came into the computed window).
    Entered,
    /// A curve ends (left the computed window).
    Ended,
}

impl EventKind {
    /// Lower-case name, as in the CLI's JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::Switched => "switched",
            EventKind::Failed => "failed",
            EventKind::Veering => "veering",
            EventKind::Entered => "entered",
            EventKind::Ended => "ended",
        }
    }
}

/// A tracking event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Index into [`Campbell::speeds`] of the speed at the end of the step.
    pub step: usize,
    /// Kind.
    pub kind: EventKind,
    /// Curves involved.
    pub curves: Vec<usize>,
}

/// The NC2O matrix of one step, rows at the step's start, columns at its end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Nc2oStep {
    /// Index into [`Campbell::speeds`] of the step's end.
    pub step: usize,
    /// Curve of each row (`None`: not tracked).
    pub row_curves: Vec<Option<usize>>,
    /// Curve of each column.
    pub col_curves: Vec<Option<usize>>,
    /// N, rows × columns.
    pub matrix: Vec<Vec<f64>>,
}

/// A Campbell diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Campbell {
    /// Reference speeds solved, including those inserted by subdivision, rad/s.
    pub speeds: Vec<f64>,
    /// Tracked curves.
    pub curves: Vec<Curve>,
    /// Events.
    pub events: Vec<Event>,
    /// NC2O matrix of every step.
    pub nc2o: Vec<Nc2oStep>,
}

/// Where a curve's damping first crosses zero.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Onset {
    /// Curve id.
    pub curve: usize,
    /// Reference speed, rad/s.
    pub speed: f64,
}

/// Reasons a sweep cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CampbellError {
    /// Empty or unsorted speeds.
    #[error("{0}")]
    Speeds(String),
    /// An option out of range.
    #[error("{0}")]
    Option(String),
    /// Stopped through [`SweepControl::cancel`].
    #[error("the sweep was cancelled")]
    Cancelled,
    /// From the solver.
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// Modes of one speed with their curve assignment.
#[derive(Clone)]
struct Step {
    speed: f64,
    m: Sparse,
    modes: Vec<Mode>,
    curve: Vec<Option<usize>>,
    /// B·φ and |ψᴴBφ| of the modes with this speed's mass matrix, once formed (for the NC2O
    /// of the step that ends here, kept for the one that starts here).
    own: Option<Own>,
}

/// B·φ of each mode with its own speed's B, |ψᴴBφ|, and each mode's DOF block when every
/// mode lies in one (see [`block_of`]).
#[derive(Clone)]
struct Own {
    bphi: Vec<Vec<c64>>,
    norm: Vec<f64>,
    block: Option<Vec<usize>>,
}

/// [`Own`] of `modes`, with `block_of_dof` from [`block_map`] where the system has blocks.
fn own_of(modes: &[&Mode], m: &Sparse, block_of_dof: Option<&[usize]>) -> Own {
    let bphi: Vec<Vec<c64>> = modes.iter().map(|md| apply_b(m, &md.right)).collect();
    let norm = modes
        .iter()
        .zip(&bphi)
        .map(|(md, bp)| inner(&md.left, bp).norm())
        .collect();
    let block = block_of_dof.and_then(|d| {
        let n = d.len();
        modes
            .iter()
            .map(|md| {
                (md.right.len() == 2 * n && md.left.len() == 2 * n)
                    .then(|| block_of(md, d))
                    .flatten()
            })
            .collect()
    });
    Own { bphi, norm, block }
}

impl Step {
    /// Drops the eigenvectors and shapes, keeping what the curves are made of.
    fn strip(&mut self) {
        for md in &mut self.modes {
            md.right = Vec::new();
            md.left = Vec::new();
        }
        self.strip_shapes();
        self.m = Sparse::try_new_from_triplets(0, 0, &[]).expect("empty matrix");
    }

    /// Drops the shapes, orbits and B·φ, keeping the eigenvectors.
    fn strip_shapes(&mut self) {
        for md in &mut self.modes {
            md.shape = Vec::new();
            md.orbits = Vec::new();
        }
        self.own = None;
    }
}

/// The NC2O matrix of a step, its modes' vectors split by the system's DOF blocks; forms (and
/// keeps) each end's B·φ where it is missing.
fn nc2o(a: &mut Step, b: &mut Step, blocks: &[Vec<usize>]) -> Vec<Vec<f64>> {
    let n = a.modes.first().map_or(0, |m| m.right.len() / 2);
    let map = block_map(blocks, n);
    for st in [&mut *a, &mut *b] {
        if st.own.is_none() {
            let refs: Vec<&Mode> = st.modes.iter().collect();
            st.own = Some(own_of(&refs, &st.m, map.as_deref()));
        }
    }
    let (am, bm): (Vec<&Mode>, Vec<&Mode>) = (a.modes.iter().collect(), b.modes.iter().collect());
    nc2o_of(
        (&am, &a.m, a.own.as_ref()),
        (&bm, &b.m, b.own.as_ref()),
        blocks,
    )
}

/// Whether two sparse matrices are equal (same pattern and values).
fn same_sparse(a: &Sparse, b: &Sparse) -> bool {
    a.col_ptr() == b.col_ptr() && a.row_idx() == b.row_idx() && a.val() == b.val()
}

/// The NC2O matrix (SPEC §5) between modes `a` (mass matrix `ma`) and modes `b` (`mb`), all
/// solved with the same pencil scale.
pub fn nc2o_matrix(a: &[Mode], ma: &Sparse, b: &[Mode], mb: &Sparse) -> Vec<Vec<f64>> {
    let (a, b): (Vec<&Mode>, Vec<&Mode>) = (a.iter().collect(), b.iter().collect());
    nc2o_of((&a, ma, None), (&b, mb, None), &[])
}

/// The block of `blocks` (DOF groups that no matrix couples, [`System::blocks`]) that holds
/// every nonzero entry of a mode's state vectors, or None (entries in two blocks, or none).
fn block_of(md: &Mode, block_of_dof: &[usize]) -> Option<usize> {
    let n = block_of_dof.len();
    let zero = c64::new(0.0, 0.0);
    let (r, l) = (&md.right, &md.left);
    let mut found = None;
    for (i, &k) in block_of_dof.iter().enumerate() {
        if r[i] != zero || r[n + i] != zero || l[i] != zero || l[n + i] != zero {
            if found.is_some_and(|f| f != k) {
                return None;
            }
            found = Some(k);
        }
    }
    found
}

/// The block of each of `n` DOFs, when the system has two blocks or more.
fn block_map(blocks: &[Vec<usize>], n: usize) -> Option<Vec<usize>> {
    if blocks.len() < 2 || blocks.iter().map(Vec::len).sum::<usize>() != n {
        return None;
    }
    let mut block_of_dof = vec![0; n];
    for (k, idx) in blocks.iter().enumerate() {
        for &d in idx {
            *block_of_dof.get_mut(d)? = k;
        }
    }
    Some(block_of_dof)
}

/// The state-vector rows of each block (displacements, then velocities).
fn block_rows(blocks: &[Vec<usize>], n: usize) -> Vec<Vec<usize>> {
    blocks
        .iter()
        .map(|idx| {
            idx.iter()
                .copied()
                .chain(idx.iter().map(|d| n + d))
                .collect()
        })
        .collect()
}

/// [`cross`] of vectors that each lie in one block: zero across blocks, and inside a block
/// taken over its rows only (the lateral block of the 2000-node benchmark holds two thirds
/// of the rows, and most of the modes).
fn cross_split(
    psi: &[&[c64]],
    of_psi: &[usize],
    x: &[Vec<c64>],
    of_x: &[usize],
    rows: &[Vec<usize>],
) -> Vec<Vec<c64>> {
    let mut out = vec![vec![c64::new(0.0, 0.0); x.len()]; psi.len()];
    for (k, r) in rows.iter().enumerate() {
        let is: Vec<usize> = (0..psi.len()).filter(|&i| of_psi[i] == k).collect();
        let js: Vec<usize> = (0..x.len()).filter(|&j| of_x[j] == k).collect();
        if is.is_empty() || js.is_empty() {
            continue;
        }
        let p: Vec<&[c64]> = is.iter().map(|&i| psi[i]).collect();
        let q: Vec<&[c64]> = js.iter().map(|&j| &x[j][..]).collect();
        let g = cross_on(&p, &q, Some(r));
        for (ii, &i) in is.iter().enumerate() {
            for (jj, &j) in js.iter().enumerate() {
                out[i][j] = g[ii][jj];
            }
        }
    }
    out
}

/// One end of an NC2O step: its modes, mass matrix, and their [`Own`] where formed already.
type End<'a> = (&'a [&'a Mode], &'a Sparse, Option<&'a Own>);

/// [`nc2o_matrix`] of modes held anywhere, split by `blocks` where the modes allow.
fn nc2o_of((a, ma, oa): End, (b, mb, ob): End, blocks: &[Vec<usize>]) -> Vec<Vec<f64>> {
    // B·φ once per vector and mass matrix: when the mass matrix is the same at both speeds
    // (unless a bearing adds speed-dependent mass), each end's own B·φ, which the step before
    // or after shares. Every entry is then an inner product, all of them taken as one real
    // matrix product.
    let same_m = same_sparse(ma, mb);
    let n = a.first().map_or(0, |m| m.right.len() / 2);
    let map = block_map(blocks, n);
    let (oa_new, ob_new);
    let oa = match oa {
        Some(o) => o,
        None => {
            oa_new = own_of(a, ma, map.as_deref());
            &oa_new
        }
    };
    let ob = match ob {
        Some(o) => o,
        None => {
            ob_new = own_of(b, mb, map.as_deref());
            &ob_new
        }
    };
    let bphi = |m: &Sparse, modes: &[&Mode]| -> Vec<Vec<c64>> {
        modes.iter().map(|md| apply_b(m, &md.right)).collect()
    };
    let (ba_b_new, bb_a_new);
    // B at a's speed times b's vectors, and B at b's speed times a's.
    let (ba_b, bb_a) = if same_m {
        (&ob.bphi, &oa.bphi)
    } else {
        ba_b_new = bphi(ma, b);
        bb_a_new = bphi(mb, a);
        (&ba_b_new, &bb_a_new)
    };
    let (a_left, b_left): (Vec<&[c64]>, Vec<&[c64]>) = (
        a.iter().map(|m| &m.left[..]).collect(),
        b.iter().map(|m| &m.left[..]).collect(),
    );
    let (ab, ba) = match (&oa.block, &ob.block) {
        (Some(of_a), Some(of_b)) if map.is_some() => {
            let rows = block_rows(blocks, n);
            (
                cross_split(&a_left, of_a, ba_b, of_b, &rows),
                cross_split(&b_left, of_b, bb_a, of_a, &rows),
            )
        }
        _ => (cross(&a_left, ba_b), cross(&b_left, bb_a)),
    };
    let (da, db) = (&oa.norm, &ob.norm);
    (0..a.len())
        .map(|i| {
            (0..b.len())
                .map(|j| ab[i][j].norm() * ba[j][i].norm() / (da[i] * db[j]))
                .collect()
        })
        .collect()
}

/// ψᵢᴴxⱼ for all i, j, as one real matrix product of the stacked real and imaginary parts.
fn cross(psi: &[&[c64]], x: &[Vec<c64>]) -> Vec<Vec<c64>> {
    let xs: Vec<&[c64]> = x.iter().map(|v| &v[..]).collect();
    cross_on(psi, &xs, None)
}

/// [`cross`] over the entries `rows` only (all when None).
fn cross_on(psi: &[&[c64]], x: &[&[c64]], rows: Option<&[usize]>) -> Vec<Vec<c64>> {
    let len = rows.map_or(psi.first().map_or(0, |p| p.len()), <[usize]>::len);
    let (np, nx) = (psi.len(), x.len());
    if len == 0 {
        // No vectors on one side (a model without modes), or no entries: all products are 0.
        return vec![vec![c64::new(0.0, 0.0); nx]; np];
    }
    // Real parts in the first columns, imaginary parts in the next: one pass per vector.
    let split = |v: &[&[c64]]| {
        let mut buf = vec![0.0; len * 2 * v.len()];
        let (re, im) = buf.split_at_mut(len * v.len());
        for ((src, re), im) in v.iter().zip(re.chunks_mut(len)).zip(im.chunks_mut(len)) {
            let mut put = |k: usize, z: c64| {
                re[k] = z.re;
                im[k] = z.im;
            };
            match rows {
                Some(t) => t.iter().enumerate().for_each(|(k, &r)| put(k, src[r])),
                None => src.iter().enumerate().for_each(|(k, &z)| put(k, z)),
            }
        }
        buf
    };
    let (pb, qb) = (split(psi), split(x));
    let p = faer::MatRef::from_column_major_slice(&pb, len, 2 * np);
    let q = faer::MatRef::from_column_major_slice(&qb, len, 2 * nx);
    let g = p.transpose() * q;
    (0..np)
        .map(|i| {
            (0..nx)
                .map(|j| {
                    c64::new(
                        g[(i, j)] + g[(np + i, nx + j)],
                        g[(i, nx + j)] - g[(np + i, j)],
                    )
                })
                .collect()
        })
        .collect()
}

/// B·φ with B = blockdiag(I, M).
fn apply_b(m: &Sparse, phi: &[c64]) -> Vec<c64> {
    let n = phi.len() / 2;
    let mut out = phi.to_vec();
    out[n..].fill(c64::new(0.0, 0.0));
    let (cp, ri, v) = (m.col_ptr(), m.row_idx(), m.val());
    for j in 0..n {
        let pj = phi[n + j];
        if pj == c64::new(0.0, 0.0) {
            continue;
        }
        for p in cp[j]..cp[j + 1] {
            out[n + ri[p]] += pj * v[p];
        }
    }
    out
}

/// ψᴴx, with four independent accumulators (a single running sum waits on each addition and
/// made the NC2O matrices 9 % of a sweep).
fn inner(psi: &[c64], x: &[c64]) -> c64 {
    let (mut re, mut im) = ([0.0f64; 4], [0.0f64; 4]);
    let (pc, xc) = (psi.chunks_exact(4), x.chunks_exact(4));
    let (pr, xr) = (pc.remainder(), xc.remainder());
    for (p, v) in pc.zip(xc) {
        for l in 0..4 {
            re[l] += p[l].re * v[l].re + p[l].im * v[l].im;
            im[l] += p[l].re * v[l].im - p[l].im * v[l].re;
        }
    }
    let mut s = c64::new(re[0] + re[1] + re[2] + re[3], im[0] + im[1] + im[2] + im[3]);
    for (p, v) in pr.iter().zip(xr) {
        s += p.conj() * v;
    }
    s
}

/// Groups of nearly equal eigenvalues (within 1 % of each other): pairs whose eigenvectors may
/// rotate freely into each other from one speed to the next.
fn near_clusters(modes: &[Mode]) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut seen = vec![false; modes.len()];
    for i in 0..modes.len() {
        if seen[i] {
            continue;
        }
        let g: Vec<usize> = (i..modes.len())
            .filter(|&j| {
                !seen[j]
                    && (modes[j].lambda - modes[i].lambda).norm() <= 1e-2 * modes[i].lambda.norm()
            })
            .collect();
        for &j in &g {
            seen[j] = true;
        }
        out.push(g);
    }
    out
}

/// [`assign`], then clusters matched as subspaces: a group of near-equal modes at the step's
/// start whose members failed, and a group of the same size at its end whose total NC2O
/// overlap (per mode) passes the threshold, are matched one-to-one inside the pair of groups.
/// Groups are formed greedily and need not come out the same at both ends (four modes within
/// 1 % at rest, two pairs of two a step later): the failed members of a group then go to as
/// many unmatched modes at the end that lie near them, on the same overlap test.
fn assign_with_clusters(a: &Step, b: &Step, n: &[Vec<f64>], threshold: f64) -> Vec<Option<usize>> {
    let mut m = assign(n, threshold);
    let ca = near_clusters(&a.modes);
    let cb = near_clusters(&b.modes);
    let todo: Vec<&Vec<usize>> = ca
        .iter()
        .filter(|g| g.len() > 1 && g.iter().any(|&i| m[i].is_none()))
        .collect();
    // Mean overlap per mode of rows `ga` with columns `gb`, and the one-to-one match inside.
    let inside = |ga: &[usize], gb: &[usize]| -> (f64, Vec<Option<usize>>) {
        let sub: Vec<Vec<f64>> = ga
            .iter()
            .map(|&i| gb.iter().map(|&j| n[i][j]).collect())
            .collect();
        let overlap = sub.iter().flatten().sum::<f64>() / ga.len() as f64;
        let matched = assign(&sub, 0.0)
            .into_iter()
            .map(|j| j.map(|j| gb[j]))
            .collect();
        (overlap, matched)
    };
    for ga in todo {
        let taken: Vec<usize> = m.iter().flatten().copied().collect();
        let cur = m.clone();
        let best = cb
            .iter()
            .filter(|gb| {
                gb.len() == ga.len()
                    && gb
                        .iter()
                        .all(|j| !taken.contains(j) || ga.iter().any(|&i| cur[i] == Some(*j)))
            })
            .map(|gb| (inside(ga, gb), gb))
            .max_by(|x, y| x.0.0.total_cmp(&y.0.0));
        if let Some(((overlap, matched), _)) = best
            && overlap >= threshold
        {
            for (&i, j) in ga.iter().zip(matched) {
                m[i] = j;
            }
            continue;
        }
        let failed: Vec<usize> = ga.iter().copied().filter(|&i| m[i].is_none()).collect();
        let near: Vec<usize> = (0..b.modes.len())
            .filter(|j| !taken.contains(j))
            .filter(|&j| {
                failed.iter().any(|&i| {
                    let li = a.modes[i].lambda;
                    (b.modes[j].lambda - li).norm() <= 1e-2 * li.norm()
                })
            })
            .collect();
        if failed.len() < 2 || near.len() != failed.len() {
            continue;
        }
        let (overlap, matched) = inside(&failed, &near);
        if overlap >= threshold {
            for (&i, j) in failed.iter().zip(matched) {
                m[i] = j;
            }
        }
    }
    m
}

/// One-to-one matching, largest N first, above the threshold.
fn assign(n: &[Vec<f64>], threshold: f64) -> Vec<Option<usize>> {
    let mut cand: Vec<(f64, usize, usize)> = Vec::new();
    for (i, row) in n.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            if v >= threshold {
                cand.push((v, i, j));
            }
        }
    }
    cand.sort_by(|x, y| y.0.total_cmp(&x.0));
    let cols = n.first().map_or(0, Vec::len);
    let mut row_of = vec![None; n.len()];
    let mut used = vec![false; cols];
    for (_, i, j) in cand {
        if row_of[i].is_none() && !used[j] {
            row_of[i] = Some(j);
            used[j] = true;
        }
    }
    row_of
}

struct Sweep<'a> {
    model: &'a FeModel,
    system: &'a System,
    opts: &'a CampbellOptions,
    mode_opts: ModeOptions,
    steps: Vec<Step>,
    events: Vec<Event>,
    nc2o: Vec<Nc2oStep>,
    next_curve: usize,
    /// Steps of the speed list solved ahead, in parallel, by speed (bit pattern).
    solved: std::collections::HashMap<u64, Step>,
    /// Sparse-solver state for the speeds solved in order (subdivision).
    cache: SparseCache,
    /// Per curve in a veering: its mode from before the veering began.
    veer_ref: std::collections::HashMap<usize, VeerRef>,
    /// Per pair of close curves (lower id first), since they came close: how far their shapes
    /// have turned into each other, Σ√(cross NC2O) over the steps, in radians, and the widest
    /// gap between their frequencies, rad/s.
    mixing: std::collections::HashMap<(usize, usize), (f64, f64)>,
    /// Where set, what a later segment of a split sweep keeps for a replay of its tracking
    /// (its steps then keep their vectors too).
    record: Option<Replay>,
    /// NC2O matrices of steps to track, by the speeds of their ends (a replay's).
    memo: Nc2oMemo,
}

/// The mode a curve had before the veering it is in began, with its mass matrix, its
/// partner curve in the veering, and its [`Own`] (formed once: on the 2000-node benchmark
/// five to seven veerings from rest last the whole sweep).
struct VeerRef {
    mode: Mode,
    m: Sparse,
    partner: usize,
    own: Own,
    /// Whether the veering's first step of much mixing has been reported (once while the
    /// veering lasts; each trade of places is reported too).
    reported: bool,
    /// Whether the pair's shapes mixed by more than [`VEER_MIX`] in one step (a veering
    /// resolved by few steps).
    sharp: bool,
}

/// The [`Own`] of a few modes, from those of the modes it is made of.
fn own_of_parts(parts: &[(&Own, usize)]) -> Own {
    Own {
        bphi: parts.iter().map(|(o, k)| o.bphi[*k].clone()).collect(),
        norm: parts.iter().map(|(o, k)| o.norm[*k]).collect(),
        block: parts
            .iter()
            .map(|(o, k)| o.block.as_ref().map(|b| b[*k]))
            .collect(),
    }
}

/// NC2O matrices by the speeds (bit patterns) of their steps' ends.
type Nc2oMemo = std::collections::HashMap<(u64, u64), Vec<Vec<f64>>>;

/// What a segment of a [`split_sweep`] keeps for a replay of its tracking onto the segment
/// before: with the steps themselves, which keep their vectors, this is what a replay needs
/// to track them again as they came from the solver.
#[derive(Default)]
struct Replay {
    /// The NC2O matrix of each step tracked.
    nc2o: Nc2oMemo,
    /// Steps as solved, by speed, where the tracking rotated a cluster of their modes.
    raw: std::collections::HashMap<u64, Step>,
}

/// Clusters (two or more) of repeated eigenvalues among `modes`, equal to 1e-6 relative.
fn repeated(modes: &[Mode]) -> Vec<Vec<usize>> {
    let n = modes.len();
    let mut done = vec![false; n];
    let mut out = Vec::new();
    for i in 0..n {
        if done[i] {
            continue;
        }
        let li = modes[i].lambda;
        let cl: Vec<usize> = (i..n)
            .filter(|&j| (modes[j].lambda - li).norm() <= 1e-6 * li.norm().max(1e-12))
            .collect();
        for &j in &cl {
            done[j] = true;
        }
        if cl.len() > 1 {
            out.push(cl);
        }
    }
    out
}

/// Consecutive speeds a solver thread takes at a time: a warm start from the neighbouring speed
/// needs a smaller Krylov space than one from T speeds back.
const RUN: usize = 8;

/// Solves one speed of a sweep: the lowest `window` elastic modes.
fn solve_step(
    model: &FeModel,
    system: &System,
    mode_opts: &ModeOptions,
    window: usize,
    speed: f64,
    cache: &mut SparseCache,
) -> Result<Step, SolveError> {
    let sm = system.at_speed(speed);
    // An overdamped root that decays (a real λ < 0) does not vibrate: no curve of a Campbell
    // diagram, and neither does a decaying pair at critical damping to within NEAR_CRITICAL
    // (a real root is one to rounding). A growing one (static divergence) stays, at ω_d = 0.
    let vibrates = |m: &Mode| {
        let critical = m.lambda.im.abs() <= NEAR_CRITICAL * m.lambda.norm();
        !(m.rigid_body || critical && m.lambda.re < 0.0)
    };
    // As many more as did not vibrate at the last speed, so that a sweep solves each speed
    // once where their number stays the same.
    let mut opts = std::borrow::Cow::Borrowed(mode_opts);
    if let Some(c) = mode_opts.count
        && cache.extra > 0
    {
        opts.to_mut().count = Some(c + cache.extra);
    }
    let modes: Vec<Mode> = loop {
        let r = modes_with_matrices(model, system, &sm, &opts, cache)?;
        let elastic = r.modes.iter().filter(|m| !m.rigid_body).count();
        let modes: Vec<Mode> = r.modes.into_iter().filter(|m| vibrates(m)).collect();
        // The sparse solver's lowest modes include those that do not vibrate: ask again for
        // as many more (a repeated pair at the top of the window would be cut in two).
        let dropped = elastic - modes.len();
        if mode_opts.count.is_some() {
            cache.extra = dropped;
        }
        match opts.count {
            Some(c)
                if dropped > 0
                    && modes.len() < window
                    && elastic == c
                    && c < window + dropped
                    && c < system.dofs.n() =>
            {
                opts.to_mut().count = Some(window + dropped);
            }
            _ => break modes.into_iter().take(window).collect(),
        }
    };
    let curve = vec![None; modes.len()];
    Ok(Step {
        speed,
        m: sm.m,
        modes,
        curve,
        own: None,
    })
}

impl<'a> Sweep<'a> {
    fn new(
        model: &'a FeModel,
        system: &'a System,
        opts: &'a CampbellOptions,
        mode_opts: ModeOptions,
    ) -> Self {
        Sweep {
            model,
            system,
            opts,
            mode_opts,
            steps: Vec::new(),
            events: Vec::new(),
            nc2o: Vec::new(),
            next_curve: 0,
            solved: Default::default(),
            cache: SparseCache::default(),
            veer_ref: Default::default(),
            mixing: Default::default(),
            record: None,
            memo: Default::default(),
        }
    }

    /// Tracks speed `s`, the `i`-th of the list, onto the curves so far.
    fn track(&mut self, i: usize, s: f64) -> Result<(), SolveError> {
        if i > 0 {
            return self.advance(s, 0);
        }
        let mut first = self.solve(s)?;
        for (i, c) in first.curve.iter_mut().enumerate() {
            *c = Some(i);
        }
        self.next_curve = first.modes.len();
        self.steps.push(first);
        Ok(())
    }

    fn solve(&mut self, speed: f64) -> Result<Step, SolveError> {
        if let Some(s) = self.solved.remove(&speed.to_bits()) {
            return Ok(s);
        }
        let window = self.opts.modes + self.opts.margin;
        solve_step(
            self.model,
            self.system,
            &self.mode_opts,
            window,
            speed,
            &mut self.cache,
        )
    }

    /// Rotates each cluster of repeated eigenvalues of `a` onto the vectors of `b` that its
    /// eigenspace contains, keeping ψᴴBφ = I inside the cluster, and relabels those modes.
    fn align_clusters(&mut self, a: &mut Step, b: &Step) {
        let clusters = repeated(&a.modes);
        if let (Some(r), false) = (&mut self.record, clusters.is_empty()) {
            r.raw.entry(a.speed.to_bits()).or_insert_with(|| a.clone());
        }
        for cl in clusters {
            let c = cl.len();
            // Coefficients of each b-vector in the cluster basis, and how much of it they hold.
            let coef = |j: usize| -> Vec<c64> {
                cl.iter()
                    .map(|&k| crate::eigen::b_product(&a.m, &a.modes[k].left, &b.modes[j].right))
                    .collect()
            };
            let overlap = |j: usize| -> f64 {
                let cf = coef(j);
                let proj: f64 = (0..a.modes[cl[0]].right.len())
                    .map(|t| {
                        cl.iter()
                            .zip(&cf)
                            .fold(c64::new(0.0, 0.0), |s, (&k, w)| {
                                s + a.modes[k].right[t] * *w
                            })
                            .norm_sqr()
                    })
                    .sum::<f64>()
                    .sqrt();
                let own = b.modes[j]
                    .right
                    .iter()
                    .map(|x| x.norm_sqr())
                    .sum::<f64>()
                    .sqrt();
                proj / own
            };
            let mut cands: Vec<(f64, usize)> =
                (0..b.modes.len()).map(|j| (overlap(j), j)).collect();
            cands.sort_by(|x, y| y.0.total_cmp(&x.0));
            if cands.len() < c || cands[c - 1].0 < 0.5 {
                continue;
            }
            let picked: Vec<usize> = cands[..c].iter().map(|x| x.1).collect();
            let p = faer::Mat::<c64>::from_fn(c, c, |r, col| coef(picked[col])[r]);
            use faer::linalg::solvers::DenseSolveCore;
            let inv = p.partial_piv_lu().inverse();
            if !inv.norm_max().is_finite() {
                continue;
            }
            let old_r: Vec<Vec<c64>> = cl.iter().map(|&k| a.modes[k].right.clone()).collect();
            let old_l: Vec<Vec<c64>> = cl.iter().map(|&k| a.modes[k].left.clone()).collect();
            let len = old_r[0].len();
            for (col, &k) in cl.iter().enumerate() {
                // φ_new = Φ·P e_col, ψ_new = Ψ·P⁻ᴴ e_col.
                let mut r = vec![c64::new(0.0, 0.0); len];
                let mut l = vec![c64::new(0.0, 0.0); len];
                for row in 0..c {
                    let wr = p[(row, col)];
                    let wl = inv[(col, row)].conj();
                    for t in 0..len {
                        r[t] += old_r[row][t] * wr;
                        l[t] += old_l[row][t] * wl;
                    }
                }
                let nd = self.system.dofs.n();
                let full = self.system.dofs.expand(&r[..nd]);
                let (whirl, energy, orbits) = classify(
                    self.model,
                    self.system,
                    &full,
                    self.mode_opts.orbit_fraction,
                    a.speed,
                );
                // The rotated vectors' B·φ are formed anew.
                a.own = None;
                let md = &mut a.modes[k];
                md.right = r;
                md.left = l;
                md.whirl = whirl;
                md.energy = energy;
                md.orbits = orbits;
                md.shape = full
                    .chunks(6)
                    .map(|q| [q[0], q[1], q[2], q[3], q[4], q[5]])
                    .collect();
            }
        }
    }

    /// Reports a veering of `curves` at `step`, unless that step reported it already (the joint
    /// of a split sweep's segments is a step of both).
    fn push_veering(&mut self, step: usize, curves: Vec<usize>) {
        let repeat = self
            .events
            .iter()
            .rev()
            .take(8)
            .any(|e| e.kind == EventKind::Veering && e.curves == curves && e.step == step);
        if !repeat {
            self.events.push(Event {
                step,
                kind: EventKind::Veering,
                curves,
            });
        }
    }

    /// Whether `next`, a sweep that started from this one's last step (the same [`Step`],
    /// solved once), can be appended as it was tracked ([`Sweep::splice`]): where no veering
    /// is active at the joint, nothing of this sweep's history bears on how the tracking goes
    /// on (see [`split_sweep`]).
    fn splice_ready(&self, next: &Sweep) -> bool {
        let (Some(joint), Some(first)) = (self.steps.last(), next.steps.first()) else {
            return false;
        };
        self.veer_ref.is_empty()
            && self.mixing.is_empty()
            && joint.modes.len() == first.modes.len()
            && joint.curve.iter().all(Option::is_some)
    }

    /// See [`Sweep::splice_ready`], which must hold.
    fn splice(&mut self, next: Sweep<'a>) {
        // `next` numbered the modes of its first step 0, 1, …; here they are on the curves
        // this sweep gave them, and the curves `next` started later get numbers after this
        // sweep's last.
        let at_joint: Vec<usize> = self
            .steps
            .last()
            .map(|j| j.curve.iter().flatten().copied().collect())
            .unwrap_or_default();
        let base = at_joint.len();
        let fresh = self.next_curve;
        let id = |c: usize| {
            if c < base {
                at_joint[c]
            } else {
                fresh + c - base
            }
        };
        self.next_curve += next.next_curve.saturating_sub(base);
        self.steps.pop();
        let offset = self.steps.len();
        let last = next.steps.len().saturating_sub(1);
        for (k, mut st) in next.steps.into_iter().enumerate() {
            st.curve = st.curve.iter().map(|c| c.map(id)).collect();
            if k < last && next.record.is_some() {
                st.strip();
            }
            self.steps.push(st);
        }
        for e in next.events {
            let curves: Vec<usize> = e.curves.iter().map(|&c| id(c)).collect();
            let step = e.step + offset;
            if e.kind == EventKind::Veering {
                self.push_veering(step, curves);
            } else {
                self.events.push(Event {
                    step,
                    kind: e.kind,
                    curves,
                });
            }
        }
        for n in next.nc2o {
            self.nc2o.push(Nc2oStep {
                step: n.step + offset,
                row_curves: n.row_curves.iter().map(|c| c.map(id)).collect(),
                col_curves: n.col_curves.iter().map(|c| c.map(id)).collect(),
                matrix: n.matrix,
            });
        }
        self.mixing = next
            .mixing
            .into_iter()
            .map(|((c1, c2), v)| {
                let (x, y) = (id(c1), id(c2));
                ((x.min(y), x.max(y)), v)
            })
            .collect();
        self.veer_ref = next
            .veer_ref
            .into_iter()
            .map(|(c, r)| {
                let partner = id(r.partner);
                (id(c), VeerRef { partner, ..r })
            })
            .collect();
        self.cache = next.cache;
    }

    /// Tracks from the last accepted step to `target`, bisecting when needed.
    fn advance(&mut self, target: f64, depth: usize) -> Result<(), SolveError> {
        let mut b = self.solve(target)?;
        let mut a = self.steps.pop().expect("a first step");
        self.align_clusters(&mut a, &b);
        let key = (a.speed.to_bits(), b.speed.to_bits());
        let n = match self.memo.remove(&key) {
            Some(n) => n,
            None => nc2o(&mut a, &mut b, &self.system.blocks),
        };
        if let Some(r) = &mut self.record {
            r.nc2o.insert(key, n.clone());
        }
        let mut m = assign_with_clusters(&a, &b, &n, self.opts.threshold);
        let tracked = self.opts.modes;
        let failed: Vec<usize> = (0..a.modes.len())
            .filter(|&i| i < tracked && m[i].is_none())
            .collect();
        // Subdivide where tracking fails. Veering (shapes mixing between two close curves) is
        // reported but not subdivided: pairs split only by bearing anisotropy mix at every step,
        // and halving would not resolve them, only multiply the work.
        if !failed.is_empty() && depth < self.opts.max_depth {
            self.steps.push(a);
            // The target's solution stays valid for when the halves have reached it (solved
            // again, it cost a second eigensolution: on the 2000-node benchmark, two of them
            // near rest, on the tracking thread).
            self.solved.insert(target.to_bits(), b);
            let mid = 0.5 * (self.steps.last().map_or(target, |s| s.speed) + target);
            self.advance(mid, depth + 1)?;
            return self.advance(target, depth + 1);
        }
        // Through a veering the two shapes rotate into each other. Each curve keeps the shape
        // it had before the veering began (frozen as its reference while the veering lasts):
        // the pair's two modes go to whichever curve's reference they resemble more, so a curve
        // jumps the gap at mid-veering instead of turning into its partner's shape.
        let mut veering_curves: Vec<usize> = Vec::new();
        let mut report: Vec<Vec<usize>> = Vec::new();
        let close = |i1: usize, i2: usize| {
            let (w1, w2) = (a.modes[i1].wd, a.modes[i2].wd);
            (w1 - w2).abs() < VEER_BAND * 0.5 * (w1 + w2)
        };
        // A close pair is watched once its shapes have turned into each other by
        // VEER_WATCH_ANGLE since they came close: summed over the steps as angles (√ of the
        // cross NC2O), which a veering reaches at the same speed whatever the step (N steps
        // of a turn θ mix by about (θ/N)² each). It lasts while its pair stays close, even at
        // steps where the shapes happen not to mix much. A step that mixes a close pair by
        // more than VEER_MIX makes it a veering at once (`veer`).
        let mut still = std::collections::HashMap::new();
        let mut watched: Vec<(usize, usize)> = Vec::new();
        let mut veer: Vec<(usize, usize)> = Vec::new();
        let top = a.modes.len().min(tracked);
        for i1 in 0..top {
            let (Some(j1), Some(c1)) = (m[i1], a.curve[i1]) else {
                continue;
            };
            for i2 in i1 + 1..top {
                let (Some(j2), Some(c2)) = (m[i2], a.curve[i2]) else {
                    continue;
                };
                let (w1, w2) = (b.modes[j1].wd, b.modes[j2].wd);
                if (w1 - w2).abs() >= VEER_BAND * 0.5 * (w1 + w2) {
                    continue;
                }
                let key = (c1.min(c2), c1.max(c2));
                let cross = n[i1][j2].max(n[i2][j1]);
                let (before, widest) = self.mixing.get(&key).copied().unwrap_or((0.0, 0.0));
                let turned = before
                    + if cross > VEER_NOISE {
                        cross.sqrt()
                    } else {
                        0.0
                    };
                if turned > 0.0 {
                    still.insert(key, (turned, widest.max((w1 - w2).abs())));
                }
                if cross > VEER_MIX {
                    veer.push((i1, i2));
                }
                if turned > VEER_WATCH_ANGLE {
                    watched.push((i1, i2));
                }
            }
        }
        self.mixing = still;
        let mut veering_now: Vec<(usize, usize)> = Vec::new();
        // Veerings going on: both curves each other's partner, still close.
        let mut going_on: Vec<(usize, usize)> = Vec::new();
        for (i1, c1) in a.curve.iter().enumerate() {
            let Some(c1) = *c1 else { continue };
            let Some(partner) = self.veer_ref.get(&c1).map(|r| r.partner) else {
                continue;
            };
            let mutual = self.veer_ref.get(&partner).is_some_and(|r| r.partner == c1);
            if let Some(i2) = a.curve.iter().position(|c| *c == Some(partner))
                && mutual
                && i1 < i2
                && close(i1, i2)
            {
                going_on.push((i1, i2));
            }
        }
        // Each mode in one pair at most: a step that mixes a pair by much (new evidence) first,
        // then the veerings going on, then the newly watched pairs.
        let mut active: Vec<(usize, usize)> = Vec::new();
        for pair in veer.iter().chain(&going_on).chain(&watched) {
            let taken = active
                .iter()
                .any(|q| [q.0, q.1].contains(&pair.0) || [q.0, q.1].contains(&pair.1));
            if !taken {
                active.push(*pair);
            }
        }
        for &(i1, i2) in &active {
            let (Some(j1), Some(j2), Some(c1), Some(c2)) = (m[i1], m[i2], a.curve[i1], a.curve[i2])
            else {
                continue;
            };
            let sharp_now = veer.contains(&(i1, i2));
            for (c, i, partner) in [(c1, i1, c2), (c2, i2, c1)] {
                // A curve that veered with another curve before starts afresh with this one.
                if self.veer_ref.get(&c).is_some_and(|r| r.partner != partner) {
                    self.veer_ref.remove(&c);
                }
                let r = self.veer_ref.entry(c).or_insert_with(|| {
                    let n = a.modes[i].right.len() / 2;
                    let map = block_map(&self.system.blocks, n);
                    VeerRef {
                        mode: a.modes[i].clone(),
                        m: a.m.clone(),
                        partner,
                        own: own_of(&[&a.modes[i]], &a.m, map.as_deref()),
                        reported: false,
                        sharp: false,
                    }
                });
                r.sharp |= sharp_now;
                veering_curves.push(c);
            }
            let (v1, v2) = (&self.veer_ref[&c1], &self.veer_ref[&c2]);
            let (r1, m1, r2, m2) = (&v1.mode, &v1.m, &v2.mode, &v2.m);
            // s[x][y]: NC2O of curve x's reference with mode j_y. One 2×2 product when both
            // references share a mass matrix (no speed-dependent mass), else entry by entry.
            let s = if same_sparse(m1, m2) {
                let own_r = own_of_parts(&[(&v1.own, 0), (&v2.own, 0)]);
                let own_b = b.own.as_ref().map(|o| own_of_parts(&[(o, j1), (o, j2)]));
                nc2o_of(
                    (&[r1, r2], m1, Some(&own_r)),
                    (&[&b.modes[j1], &b.modes[j2]], &b.m, own_b.as_ref()),
                    &self.system.blocks,
                )
            } else {
                let one = |r: &Mode, mr: &Sparse, j: usize| {
                    nc2o_matrix(std::slice::from_ref(r), mr, &b.modes[j..=j], &b.m)[0][0]
                };
                vec![
                    vec![one(r1, m1, j1), one(r1, m1, j2)],
                    vec![one(r2, m2, j1), one(r2, m2, j2)],
                ]
            };
            // A pair watched over many steps trades places only where the curves have come
            // nearer than they were since they came close (two modes veering rotate into each
            // other as their gap closes: the shapes are half and half at the narrowest gap).
            // Close curves whose shapes drift into each other at a steady gap (two of the
            // output shaft's modes on the gearbox, 5 % apart from 9000 to 12 000 rpm) keep
            // their own branches.
            let narrowed = {
                let (v1, v2) = (&self.veer_ref[&c1], &self.veer_ref[&c2]);
                let gap_b = (b.modes[j1].wd - b.modes[j2].wd).abs();
                let widest = self
                    .mixing
                    .get(&(c1.min(c2), c1.max(c2)))
                    .map_or(gap_b, |m| m.1);
                v1.sharp || v2.sharp || gap_b <= VEER_NARROW * widest
            };
            let exchanged = narrowed && s[0][1] + s[1][0] > s[0][0] + s[1][1];
            if exchanged {
                m[i1] = Some(j2);
                m[i2] = Some(j1);
            }
            // A veering is reported at the first step that mixes its shapes by much, and at
            // the step where they trade places (where the two curves cross).
            let reported = self.veer_ref[&c1].reported || self.veer_ref[&c2].reported;
            if exchanged || (sharp_now && !reported) {
                for c in [c1, c2] {
                    if let Some(r) = self.veer_ref.get_mut(&c) {
                        r.reported = true;
                    }
                }
                report.push(vec![c1.min(c2), c1.max(c2)]);
            }
            if reported || exchanged || veer.contains(&(i1, i2)) {
                veering_now.push((i1, i2));
            }
        }
        self.veer_ref.retain(|c, _| veering_curves.contains(c));
        let step = self.steps.len() + 1;
        // Carry curves over matches; start curves for new modes.
        for (i, j) in m.iter().enumerate() {
            if let Some(j) = *j {
                b.curve[j] = a.curve[i];
            }
        }
        for j in 0..b.modes.len() {
            if b.curve[j].is_none() {
                b.curve[j] = Some(self.next_curve);
                self.next_curve += 1;
                self.events.push(Event {
                    step,
                    kind: EventKind::Entered,
                    curves: vec![self.next_curve - 1],
                });
            }
        }
        for (i, j) in m.iter().enumerate() {
            if j.is_none() {
                let kind = if failed.contains(&i) {
                    EventKind::Failed
                } else {
                    EventKind::Ended
                };
                self.events.push(Event {
                    step,
                    kind,
                    curves: a.curve[i].into_iter().collect(),
                });
            }
        }
        // A match that reverses the frequency order of two curves is a switch (a crossing).
        // Equal frequencies (a degenerate pair, or no gyroscopic split) have no order to reverse.
        let pairs: Vec<(usize, usize)> = m
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.map(|j| (i, j)))
            .collect();
        let apart = |x: f64, y: f64| (x - y).abs() > 1e-7 * (x.abs() + y.abs());
        for (x, &(i1, j1)) in pairs.iter().enumerate() {
            for &(i2, j2) in &pairs[x + 1..] {
                let (wa1, wa2, wb1, wb2) = (
                    a.modes[i1].wd,
                    a.modes[i2].wd,
                    b.modes[j1].wd,
                    b.modes[j2].wd,
                );
                let reversed = apart(wa1, wa2) && apart(wb1, wb2) && (wa1 < wa2) != (wb1 < wb2);
                // A reversal inside a veering is the veering's, not a crossing; a watched pair
                // whose shapes have not traded places crosses.
                let veering = veering_now.contains(&(i1.min(i2), i1.max(i2)));
                if reversed && !veering && (i1 < tracked || i2 < tracked) {
                    self.events.push(Event {
                        step,
                        kind: EventKind::Switched,
                        curves: [a.curve[i1], a.curve[i2]].into_iter().flatten().collect(),
                    });
                }
            }
        }
        for curves in report {
            self.push_veering(step, curves);
        }
        self.nc2o.push(Nc2oStep {
            step,
            row_curves: a.curve.clone(),
            col_curves: b.curve.clone(),
            matrix: n,
        });
        // Only the newest step's vectors are needed from here on; a replay needs the
        // eigenvectors of them all, but neither shapes nor orbits, nor B·φ (of two modes a
        // step at most, where a veering is active).
        if self.record.is_none() {
            a.strip();
        } else {
            a.strip_shapes();
        }
        self.steps.push(a);
        self.steps.push(b);
        Ok(())
    }
}

/// A decaying pair whose ω_d is below this fraction of |λ| = ω_n (ζ > 0.99995, log dec > 628:
/// its amplitude falls by e⁻⁶²⁸ in one period) is damped critically as far as a Campbell
/// diagram can tell, and takes no curve, as a real root takes none. On 5.9.5 with bearing
/// dampers 100 times stronger (3·10⁵ N·s/m) such pairs, nearly repeated real roots, are
/// split by 10⁻⁷ to 10⁻³ of their size (ω_n 3.3 and 9·10⁵ rad/s): numerically a complex
/// pair, physically none, and their nearly parallel eigenvectors failed the tracking.
const NEAR_CRITICAL: f64 = 0.01;

/// Relative frequency band within which two curves whose shapes mix are veering.
const VEER_BAND: f64 = 0.1;

/// How far (radians, [`Sweep::mixing`]) the shapes of two close curves must have turned into
/// each other for the pair to be watched as a possible veering (their shapes of that step kept
/// as references). On the pedestal rotor in 50 rpm steps the veering pair mixes by 10⁻³ a step
/// at 5900 rpm and by 0.014 at the narrowest gap (6300 rpm); no step reaches the 0.1 that alone
/// used to start a veering, so it went unseen and each curve followed its branch. A turn of
/// 0.05 rad leaves the references within 0.25 % of the shapes before.
const VEER_WATCH_ANGLE: f64 = 0.05;

/// How much nearer than at their widest since they came close (within [`VEER_BAND`]) two
/// watched curves must have come for their shapes to trade places. On the flexible-pedestal
/// rotor a forward and a backward curve come within the band 35 rad/s apart and veer at
/// 17.4 rad/s (0.50 of it), at 18 000 rpm.
const VEER_NARROW: f64 = 0.7;

/// Cross NC2O below which a step adds nothing to a pair's turn (10⁻³ rad): rounding, and the
/// slow drift of close curves' shapes (on the 340-DOF benchmark rotor, pairs that would keep a
/// split sweep from joining its segments without a replay). A veering turns its pair faster
/// near its narrowest gap: on the pedestal rotor in 2001 steps to 12 000 rpm it is still seen,
/// and the curves pass each other at 1.08 times the narrowest gap.
const VEER_NOISE: f64 = 1e-6;

/// Cross NC2O of one step that makes a watched pair a veering at once (it is one also once its
/// shapes have traded places against the references).
const VEER_MIX: f64 = 0.1;

/// Checks a speed list: at least two speeds, finite and strictly increasing.
pub fn check_speeds(speeds: &[f64]) -> Result<(), CampbellError> {
    if speeds.len() < 2 {
        return Err(CampbellError::Speeds(
            "a Campbell sweep needs at least two speeds".into(),
        ));
    }
    if let Some(s) = speeds.iter().find(|s| !s.is_finite()) {
        return Err(CampbellError::Speeds(format!("speed {s} is not finite")));
    }
    if let Some(w) = speeds.windows(2).find(|w| w[1] <= w[0]) {
        return Err(CampbellError::Speeds(format!(
            "speeds must increase (got {} after {})",
            w[1], w[0]
        )));
    }
    Ok(())
}

/// A sweep whose steps' eigenvectors would take more than this, kept for every speed, is
/// solved by [`interleaved_sweep`] instead of [`split_sweep`], which may keep them for most of
/// the list (the 340-DOF benchmark sweep about 43 MB by [`kept_bytes`]; the 2000-node one,
/// 1.2 GB, goes the interleaved way).
const SPLIT_BUDGET: usize = 128 << 20;

/// About what [`split_sweep`] may keep of a sweep: for every speed, `window` modes, each with
/// its right and left state vectors (2n complex numbers each) and its shape on the n DOFs.
fn kept_bytes(system: &System, window: usize, speeds: usize) -> usize {
    let per_mode = 5 * system.dofs.n() * std::mem::size_of::<c64>();
    speeds.saturating_mul(window).saturating_mul(per_mode)
}

/// Speeds by which the first segment of a split sweep from rest is shorter than the others.
/// Its first steps cost more: the repeated pairs of an isotropic rotor split there, which
/// takes two Krylov solves more (about 10 ms on the 340-DOF benchmark rotor, five speeds'
/// carry), while a later segment spends about 5 ms keeping its eigenvectors for a replay. On
/// that rotor, run alternately, 0.111–0.114 s at best against 0.117–0.118 s for equal halves.
const REST_HEAD: usize = 4;

/// The first speed of each segment of a [`split_sweep`], and the last speed of the list:
/// `segments` + 1 indices, cutting the list into runs as long as each other to within one,
/// except that a sweep from rest starts with a shorter one ([`REST_HEAD`]).
fn segment_cuts(speeds: &[f64], segments: usize) -> Vec<usize> {
    let rest = speeds.len() - 1;
    let t = segments.clamp(1, rest.max(1));
    let mut cuts: Vec<usize> = (0..=t).map(|k| k * rest / t).collect();
    if t > 1 && speeds[0] == 0.0 {
        cuts[1] = cuts[1].saturating_sub(REST_HEAD).max(1);
    }
    cuts
}

/// Error of a thread whose neighbour stopped (the neighbour's own error is the one to report).
const STOPPED: &str = "a solver thread stopped";

/// Solves and tracks `speeds`, one segment of a split sweep: its first step also goes to the
/// segment before (`ship`), and its last is the first step of the segment after (`take`).
fn run_segment<'a>(
    mut sw: Sweep<'a>,
    speeds: &[f64],
    window: usize,
    ship: Option<std::sync::mpsc::SyncSender<Step>>,
    take: Option<std::sync::mpsc::Receiver<Step>>,
    control: &SweepControl,
    done: &AtomicUsize,
) -> Result<Sweep<'a>, CampbellError> {
    let last = speeds.len() - 1;
    for (k, &s) in speeds.iter().enumerate() {
        if control.is_cancelled() {
            return Err(CampbellError::Cancelled);
        }
        let step = match &take {
            Some(rx) if k == last => rx
                .recv()
                .map_err(|_| SolveError::Unsupported(STOPPED.into()))?,
            _ => solve_step(sw.model, sw.system, &sw.mode_opts, window, s, &mut sw.cache)?,
        };
        if let (Some(tx), 0) = (&ship, k) {
            // The segment before may have stopped already; its error is reported.
            let _ = tx.send(step.clone());
        }
        sw.solved.insert(s.to_bits(), step);
        sw.track(k, s)?;
        // The first speed of a later segment is the last of the one before, counted there.
        if k > 0 || ship.is_none() {
            control.finished(done.fetch_add(1, Ordering::Relaxed) + 1);
        }
    }
    Ok(sw)
}

/// The sweep cut into one segment of consecutive speeds per thread ([`segment_cuts`]), each
/// solved and tracked on its own thread, warm-starting from its own previous speed; the
/// segments are then joined in order. Neighbouring segments share their joint speed, solved
/// once by the later one, so that the two sweeps meet on the same modes.
///
/// Where no veering is active at a joint, nothing of the earlier sweep's history bears on the
/// tracking after it, and the later segment is spliced on as it was tracked. Where one is
/// active, the curves through it keep shapes from before the joint, which the later segment
/// never saw: its steps are then tracked again after the earlier segment's last, from the
/// solutions it kept, as a single sweep would have tracked them. Either way the curves are
/// those of one sweep through the list, to the rounding of solves warm-started from other
/// speeds. (On the 340-DOF benchmark rotor three veerings from rest are still active at the
/// joint, and its second half is tracked again in 4–6 ms; `whirl bench` gave 0.119–0.125 s for the sweep against 0.136–0.142 s with runs of speeds
/// solved by two threads and tracked in order by a third, whose steps' memory passed from
/// thread to thread.)
///
/// `cuts` are the indices of [`segment_cuts`]; the number of joints tracked again comes back
/// with the sweep.
fn split_sweep<'a>(
    model: &'a FeModel,
    system: &'a System,
    opts: &'a CampbellOptions,
    mode_opts: &ModeOptions,
    speeds: &[f64],
    cuts: &[usize],
    control: &SweepControl,
) -> Result<(Sweep<'a>, usize), CampbellError> {
    let window = opts.modes + opts.margin;
    let segments = cuts.len() - 1;
    let done = AtomicUsize::new(0);
    let mut links: Vec<_> = (1..segments)
        .map(|_| std::sync::mpsc::sync_channel::<Step>(1))
        .map(|(tx, rx)| (Some(tx), Some(rx)))
        .collect();
    let done = &done;
    let mut runs = (0..segments).map(|t| {
        let part = &speeds[cuts[t]..=cuts[t + 1]];
        let ship = t.checked_sub(1).and_then(|p| links[p].0.take());
        let take = links.get_mut(t).and_then(|l| l.1.take());
        let mut sw = Sweep::new(model, system, opts, mode_opts.clone());
        if t > 0 {
            sw.record = Some(Replay::default());
        }
        move || run_segment(sw, part, window, ship, take, control, done)
    });
    let first = runs.next().expect("a first segment");
    let results: Vec<Result<Sweep, CampbellError>> = std::thread::scope(|scope| {
        let later: Vec<_> = runs.map(|run| scope.spawn(run)).collect();
        // The first segment runs on this thread.
        std::iter::once(first())
            .chain(later.into_iter().map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(SolveError::Unsupported("a solver thread panicked".into()).into())
                })
            }))
            .collect()
    });
    let mut parts = Vec::with_capacity(segments);
    let mut first_error = None;
    for r in results {
        match r {
            Ok(p) => parts.push(p),
            Err(CampbellError::Solve(SolveError::Unsupported(m))) if m == STOPPED => {
                first_error.get_or_insert(CampbellError::Solve(SolveError::Unsupported(m)));
            }
            Err(e) => return Err(e),
        }
    }
    if let Some(e) = first_error {
        return Err(e);
    }
    let mut parts = parts.into_iter();
    let mut sw = parts.next().expect("a first segment");
    let mut replayed = 0;
    for (t, mut next) in (1..).zip(parts) {
        if sw.splice_ready(&next) {
            sw.splice(next);
            continue;
        }
        replayed += 1;
        // Tracked again from the end of `sw`, as one sweep would have tracked them: the
        // steps as they were solved (the joint is `sw`'s own last), with their NC2O matrices.
        let record = next.record.take().unwrap_or_default();
        let mut raw = record.raw;
        sw.memo = record.nc2o;
        for st in next.steps.into_iter().skip(1) {
            let mut st = raw.remove(&st.speed.to_bits()).unwrap_or(st);
            st.curve = vec![None; st.modes.len()];
            sw.solved.insert(st.speed.to_bits(), st);
        }
        for &s in &speeds[cuts[t] + 1..=cuts[t + 1]] {
            sw.advance(s, 0)?;
        }
        sw.memo.clear();
        sw.solved.clear();
        sw.cache = next.cache;
    }
    Ok((sw, replayed))
}

/// The speeds solved by worker threads (thread t takes every T-th run of about [`RUN`]
/// consecutive speeds, warm-starting from its own previous one, which is the neighbouring speed
/// but at the start of a run) while this thread tracks them in order. Bounded channels keep
/// only a few steps' eigenvectors alive at a time, whatever the length of the sweep.
fn interleaved_sweep<'a>(
    model: &'a FeModel,
    system: &'a System,
    opts: &'a CampbellOptions,
    mode_opts: ModeOptions,
    speeds: &[f64],
    threads: usize,
    control: &SweepControl,
) -> Result<Sweep<'a>, CampbellError> {
    let window = opts.modes + opts.margin;
    let mut sw = Sweep::new(model, system, opts, mode_opts.clone());
    // Runs of about RUN speeds after the first, as many for every thread and of lengths within
    // one of each other, so that no thread is left solving the last run alone; `owner[i]`:
    // who solves i (the first speed goes with the first run).
    let rest = speeds.len() - 1;
    let runs = threads * rest.div_ceil(threads * RUN).max(1);
    let owner: Vec<usize> = (0..speeds.len())
        .map(|i| (i.saturating_sub(1) * runs / rest.max(1)) % threads)
        .collect();
    std::thread::scope(|scope| -> Result<(), CampbellError> {
        // Every thread starts on its own (its symbolic analyses, and the blocks that no
        // speed term touches, which it then solves only once), all at the same time; the
        // first speed's solver state also comes back, for the solves of this thread (when
        // a step is halved).
        type Solved = Result<(Step, Option<SparseCache>), SolveError>;
        let mut inbox = Vec::with_capacity(threads);
        for t in 0..threads {
            let (tx, rx) = std::sync::mpsc::sync_channel::<Solved>(RUN + 2);
            inbox.push(rx);
            let mo = &mode_opts;
            let owner = &owner;
            scope.spawn(move || {
                let mut cache = SparseCache::default();
                let mine = speeds.iter().enumerate().filter(|(i, _)| owner[*i] == t);
                for (i, &s) in mine {
                    if control.is_cancelled() {
                        break;
                    }
                    let r = solve_step(model, system, mo, window, s, &mut cache)
                        .map(|st| (st, (i == 0).then(|| cache.clone())));
                    let failed = r.is_err();
                    if tx.send(r).is_err() || failed {
                        break;
                    }
                }
            });
        }
        for (i, &s) in speeds.iter().enumerate() {
            if control.is_cancelled() {
                return Err(CampbellError::Cancelled);
            }
            let (st, cache) = inbox[owner[i]]
                .recv()
                .unwrap_or_else(|_| Err(SolveError::Unsupported(STOPPED.into())))?;
            if let Some(c) = cache {
                sw.cache = c;
            }
            sw.solved.insert(s.to_bits(), st);
            sw.track(i, s)?;
            control.finished(i + 1);
        }
        Ok(())
    })?;
    Ok(sw)
}

/// The Campbell diagram over `speeds` (rad/s, increasing), dense eigensolver.
pub fn campbell(
    model: &FeModel,
    system: &System,
    speeds: &[f64],
    opts: &CampbellOptions,
) -> Result<Campbell, CampbellError> {
    check_speeds(speeds)?;
    if opts.modes == 0 {
        return Err(CampbellError::Option(
            "the number of tracked modes must be at least 1".into(),
        ));
    }
    if !(opts.threshold > 0.0 && opts.threshold <= 1.0) {
        return Err(CampbellError::Option(format!(
            "the NC2O threshold must lie in (0, 1] (got {})",
            opts.threshold
        )));
    }
    let mode_opts = sweep_mode_options(system, speeds[0], opts);
    let threads = if opts.threads > 0 {
        opts.threads
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
    .clamp(1, speeds.len());
    let window = opts.modes + opts.margin;
    let control = opts.control.clone().unwrap_or_default();
    control.total.store(speeds.len(), Ordering::Relaxed);
    control.done.store(0, Ordering::Relaxed);
    let sw = if opts.threads == 1 || threads == 1 || cfg!(target_arch = "wasm32") {
        // One thread (wasm32 cannot spawn one): the tracking solves each speed itself.
        let mut sw = Sweep::new(model, system, opts, mode_opts);
        for (i, &s) in speeds.iter().enumerate() {
            if control.is_cancelled() {
                return Err(CampbellError::Cancelled);
            }
            sw.track(i, s)?;
            control.finished(i + 1);
        }
        sw
    } else if kept_bytes(system, window, speeds.len()) <= SPLIT_BUDGET {
        let cuts = segment_cuts(speeds, threads);
        split_sweep(model, system, opts, &mode_opts, speeds, &cuts, &control)?.0
    } else {
        interleaved_sweep(model, system, opts, mode_opts, speeds, threads, &control)?
    };

    Ok(finish(sw, opts))
}

/// The options of every solve of a sweep starting at `first` (rad/s): one frequency scale for
/// the whole sweep, so that state vectors compare across speeds.
fn sweep_mode_options(system: &System, first: f64, opts: &CampbellOptions) -> ModeOptions {
    let sm = system.at_speed(first);
    ModeOptions {
        scale: Some(crate::eigen::sparse_frequency_scale(&sm.m, &sm.k)),
        method: opts.method,
        count: (opts.method == Method::Sparse).then_some(opts.modes + opts.margin),
        ..ModeOptions::default()
    }
}

/// The Campbell diagram of a tracked sweep: curves from the per-step assignments, those that
/// are ever among the tracked lowest, renumbered in order.
/// Eigenvalues closer than this (relative) are one repeated eigenvalue when the tracked curves
/// are chosen.
const REPEATED: f64 = 1e-6;

fn finish(sw: Sweep, opts: &CampbellOptions) -> Campbell {
    let mut points: Vec<Vec<CurvePoint>> = vec![Vec::new(); sw.next_curve];
    let mut keep = vec![false; sw.next_curve];
    for (k, st) in sw.steps.iter().enumerate() {
        for (j, (md, c)) in st.modes.iter().zip(&st.curve).enumerate() {
            let Some(c) = *c else { continue };
            keep[c] |= j < opts.modes;
            points[c].push(CurvePoint {
                step: k,
                speed: st.speed,
                wd: md.wd,
                sigma: md.lambda.re,
                zeta: md.zeta,
                log_dec: md.log_dec,
                whirl: md.whirl,
            });
        }
    }
    // The modes of a repeated eigenvalue (an isotropic rotor's pairs at rest) have no order
    // between them: where one is among the lowest `modes`, so are the others. Else the cut
    // would keep one half of a pair (its backward curve, say, but not the forward one) by how
    // the solver happened to order equal values.
    loop {
        let mut grew = false;
        for st in &sw.steps {
            let members: Vec<(c64, usize)> = st
                .modes
                .iter()
                .zip(&st.curve)
                .filter_map(|(md, c)| c.map(|c| (md.lambda, c)))
                .collect();
            for &(li, ci) in &members {
                for &(lj, cj) in &members {
                    if keep[ci] && !keep[cj] && (lj - li).norm() <= REPEATED * li.norm() {
                        keep[cj] = true;
                        grew = true;
                    }
                }
            }
        }
        if !grew {
            break;
        }
    }
    let mut new_id = vec![None; sw.next_curve];
    let mut curves = Vec::new();
    for (c, pts) in points.into_iter().enumerate() {
        if keep[c] {
            new_id[c] = Some(curves.len());
            curves.push(Curve {
                id: curves.len(),
                points: pts,
            });
        }
    }
    let remap = |v: &[usize]| -> Vec<usize> { v.iter().filter_map(|&c| new_id[c]).collect() };
    let events = sw
        .events
        .iter()
        .filter_map(|e| {
            let curves = remap(&e.curves);
            (!curves.is_empty()).then_some(Event {
                step: e.step,
                kind: e.kind,
                curves,
            })
        })
        .collect();
    let nc2o = sw
        .nc2o
        .into_iter()
        .map(|s| Nc2oStep {
            row_curves: s
                .row_curves
                .iter()
                .map(|c| c.and_then(|c| new_id[c]))
                .collect(),
            col_curves: s
                .col_curves
                .iter()
                .map(|c| c.and_then(|c| new_id[c]))
                .collect(),
            ..s
        })
        .collect();
    Campbell {
        speeds: sw.steps.iter().map(|s| s.speed).collect(),
        curves,
        events,
        nc2o,
    }
}

/// |ζ| at or below which a point is neither stable nor unstable (the onsets, the ranges and
/// the curves unstable from the start all read it so).
const MARGINAL: f64 = 1e-9;

/// For every curve whose damping changes from positive to negative, the first such speed: the
/// zero of σ on the cubic through the points around the two neighbours where it changes sign
/// ([`bracketed_zero`]), linear between the last stable and the first unstable point where
/// marginal points lie between them. Damping
/// ratios within ±1e-9 count as neither (undamped modes carry round-off in σ).
pub fn instability_onsets(c: &Campbell) -> Vec<Onset> {
    let mut out = Vec::new();
    for curve in &c.curves {
        let pts = &curve.points;
        let mut last_stable: Option<usize> = None;
        for (k, q) in pts.iter().enumerate() {
            if q.zeta > MARGINAL {
                last_stable = Some(k);
            } else if q.zeta < -MARGINAL
                && let Some(j) = last_stable
            {
                let p = &pts[j];
                let speed = if j + 1 == k {
                    // Neighbours: the zero of σ on the cubic through the points around them.
                    let x: Vec<f64> = pts.iter().map(|p| p.speed).collect();
                    let g: Vec<f64> = pts.iter().map(|p| p.sigma).collect();
                    bracketed_zero(&x, &g, j)
                } else {
                    let t = -p.sigma / (q.sigma - p.sigma);
                    p.speed + t * (q.speed - p.speed)
                };
                out.push(Onset {
                    curve: curve.id,
                    speed,
                });
                break;
            }
        }
    }
    out.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    out
}

/// The curves already unstable at their first point (the sweep's first speed, or where the
/// curve enters the window): no onset lies in the range for them, yet the machine is unstable
/// there. Each as an [`Onset`] at that first speed, lowest first.
pub fn unstable_from_start(c: &Campbell) -> Vec<Onset> {
    let mut out: Vec<Onset> = c
        .curves
        .iter()
        .filter_map(|cv| {
            let p = cv.points.first()?;
            (p.zeta < -MARGINAL).then_some(Onset {
                curve: cv.id,
                speed: p.speed,
            })
        })
        .collect();
    out.sort_by(|a, b| a.speed.total_cmp(&b.speed).then(a.curve.cmp(&b.curve)));
    out
}

/// The speed ranges (rad/s, ascending, merged) where some tracked curve has negative damping:
/// each from the speed where its σ crosses zero (interpolated between the steps, as
/// [`instability_onsets`]) to where it crosses back, or to the last speed. A steady forced
/// response there is not what the machine does: any disturbance grows.
pub fn unstable_ranges(c: &Campbell) -> Vec<(f64, f64)> {
    let mut spans: Vec<(f64, f64)> = Vec::new();
    let zero = |p: &CurvePoint, q: &CurvePoint| {
        let t = -p.sigma / (q.sigma - p.sigma);
        p.speed + t.clamp(0.0, 1.0) * (q.speed - p.speed)
    };
    for curve in &c.curves {
        let pts = &curve.points;
        let mut start: Option<f64> = None;
        for (k, q) in pts.iter().enumerate() {
            let unstable = q.zeta < -MARGINAL;
            match (start, unstable) {
                (None, true) => {
                    start = Some(if k == 0 {
                        q.speed
                    } else {
                        zero(&pts[k - 1], q)
                    });
                }
                (Some(s0), false) if q.zeta > MARGINAL => {
                    spans.push((s0, zero(&pts[k - 1], q)));
                    start = None;
                }
                _ => {}
            }
        }
        if let (Some(s0), Some(last)) = (start, pts.last()) {
            spans.push((s0, last.speed));
        }
    }
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Vec<(f64, f64)> = Vec::new();
    for (a, b) in spans {
        match merged.last_mut() {
            Some(m) if a <= m.1 => m.1 = m.1.max(b),
            _ => merged.push((a, b)),
        }
    }
    merged
}

/// The zero of g between samples `i` and `i + 1` (where it changes sign) on the cubic through
/// the samples i − 1 ..= i + 2 that exist, rather than on the straight line through the two:
/// the crossing of a curve, or the onset of instability, to O(h⁴) instead of O(h²) in the step
/// h. (A 51-speed sweep to 30 000 rpm put the first crossings of a soft rotor 0.14 % off the
/// synchronous critical speeds.) Samples closer together than round-off fall back to the line.
fn bracketed_zero(x: &[f64], g: &[f64], i: usize) -> f64 {
    let (a0, b0) = (x[i], x[i + 1]);
    let line = a0 + g[i] / (g[i] - g[i + 1]) * (b0 - a0);
    if g[i] == 0.0 {
        return a0;
    }
    let idx: Vec<usize> = (i.saturating_sub(1)..=(i + 2).min(x.len() - 1)).collect();
    let span = (x[idx[idx.len() - 1]] - x[idx[0]]).abs();
    let distinct = idx.iter().enumerate().all(|(k, &u)| {
        idx[k + 1..]
            .iter()
            .all(|&v| (x[u] - x[v]).abs() > 1e-9 * span)
    });
    if !distinct || !line.is_finite() {
        return line;
    }
    let poly = |t: f64| -> f64 {
        idx.iter()
            .map(|&u| {
                let w: f64 = idx
                    .iter()
                    .filter(|&&v| v != u)
                    .map(|&v| (t - x[v]) / (x[u] - x[v]))
                    .product();
                g[u] * w
            })
            .sum()
    };
    let (mut a, mut b, mut fa) = (a0, b0, g[i]);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        let fm = poly(m);
        if fm == 0.0 || (b - a).abs() <= 1e-15 * a.abs().max(b.abs()).max(1.0) {
            return m;
        }
        if (fm > 0.0) == (fa > 0.0) {
            (a, fa) = (m, fm);
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Where a tracked curve meets an excitation order line ω = n·Ω.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrderCrossing {
    /// Excitation order n.
    pub order: f64,
    /// Reference speed, rad/s.
    pub speed: f64,
    /// Curve id.
    pub curve: usize,
    /// Whirl label of the curve there.
    pub whirl: Whirl,
}

/// Intersections of every curve with the order lines: the zero of ω_d − nΩ between the
/// bracketing points, on the cubic through the points around them ([`bracketed_zero`]).
pub fn order_crossings(c: &Campbell, orders: &[f64]) -> Vec<OrderCrossing> {
    let mut out = Vec::new();
    for &n in orders {
        for curve in &c.curves {
            let x: Vec<f64> = curve.points.iter().map(|p| p.speed).collect();
            let g: Vec<f64> = curve.points.iter().map(|p| p.wd - n * p.speed).collect();
            for i in 0..g.len().saturating_sub(1) {
                if g[i] > 0.0 && g[i + 1] <= 0.0 {
                    let (p, q) = (&curve.points[i], &curve.points[i + 1]);
                    let speed = bracketed_zero(&x, &g, i);
                    let t = (speed - p.speed) / (q.speed - p.speed);
                    out.push(OrderCrossing {
                        order: n,
                        speed,
                        curve: curve.id,
                        whirl: if t < 0.5 { p.whirl } else { q.whirl },
                    });
                }
            }
        }
    }
    out.sort_by(|a, b| {
        a.order
            .total_cmp(&b.order)
            .then(a.speed.total_cmp(&b.speed))
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::modes::EnergyShares;

    fn step(lambdas: &[c64]) -> Step {
        let modes = lambdas
            .iter()
            .map(|&lambda| Mode {
                lambda,
                wd: lambda.im,
                wn: lambda.norm(),
                zeta: -lambda.re / lambda.norm(),
                log_dec: 0.0,
                rigid_body: false,
                whirl: Whirl::Fw,
                orbits: Vec::new(),
                energy: EnergyShares {
                    rotors: Vec::new(),
                    stator: 0.0,
                    lateral: 1.0,
                    axial: 0.0,
                    torsional: 0.0,
                },
                residual: 0.0,
                shape: Vec::new(),
                right: Vec::new(),
                left: Vec::new(),
            })
            .collect::<Vec<_>>();
        let curve = vec![None; modes.len()];
        Step {
            speed: 0.0,
            m: Sparse::try_new_from_triplets(0, 0, &[]).expect("empty"),
            modes,
            curve,
            own: None,
        }
    }

    /// The 2000-node benchmark's first step from rest: four modes within 1 % at rest (one
    /// group), two pairs a step later; the lower pair's shapes mix (NC2O 0.6 and 0.5, below
    /// the threshold), the upper pair's match. The mixing pair is matched as a subspace, by
    /// its larger entries, instead of failing (which halved the step twice).
    /// A sweep split in two at every speed of the list (the pedestal model of
    /// `tests/campbell.rs`, whose conical and pedestal modes veer) gives the one-thread
    /// sweep's speeds, curves, whirl labels and events, whichever speed the joint lies at; some
    /// of the joints lie inside a veering and are tracked again. (Spliced as tracked instead,
    /// the joints inside the veering give other curves.)
    #[test]
    fn a_split_sweep_joined_anywhere_is_one_sweep() {
        let text = include_str!("../../../assets/models/pedestal_veering.toml");
        let (_, model) = crate::model::load_str(text, "pedestal_veering.toml").unwrap();
        let system = System::assemble(&model);
        let top = 20000.0 * std::f64::consts::PI / 30.0;
        let speeds: Vec<f64> = (0..41).map(|i| top * i as f64 / 40.0).collect();
        let opts = CampbellOptions {
            modes: 8,
            method: Method::Sparse,
            threads: 1,
            ..Default::default()
        };
        let one = campbell(&model, &system, &speeds, &opts).unwrap();
        let mode_opts = sweep_mode_options(&system, speeds[0], &opts);
        let control = SweepControl::default();
        let events = |c: &Campbell| -> Vec<(usize, EventKind, Vec<usize>)> {
            c.events
                .iter()
                .map(|e| (e.step, e.kind, e.curves.clone()))
                .collect()
        };
        let mut replayed = 0;
        for c in 1..speeds.len() - 1 {
            let cuts = [0, c, speeds.len() - 1];
            let (sw, r) =
                split_sweep(&model, &system, &opts, &mode_opts, &speeds, &cuts, &control).unwrap();
            replayed += r;
            let split = finish(sw, &opts);
            assert_eq!(split.speeds, one.speeds, "joint {c}");
            assert_eq!(split.curves.len(), one.curves.len(), "joint {c}");
            for (a, b) in split.curves.iter().zip(&one.curves) {
                assert_eq!(a.points.len(), b.points.len(), "joint {c}, curve {}", a.id);
                for (p, q) in a.points.iter().zip(&b.points) {
                    assert_eq!((p.step, p.whirl), (q.step, q.whirl), "joint {c}");
                    assert!(
                        (p.wd - q.wd).abs() <= 1e-9 * q.wd.abs().max(1.0),
                        "joint {c}, curve {} at step {}: {} vs {}",
                        a.id,
                        p.step,
                        p.wd,
                        q.wd
                    );
                }
            }
            assert_eq!(events(&split), events(&one), "joint {c}");
        }
        assert!(replayed > 0, "no joint lay inside a veering");
    }

    #[test]
    fn a_group_that_splits_is_matched_by_its_failed_members() {
        let c = |re: f64, im: f64| c64::new(re, im);
        let a = step(&[
            c(-14.45, 2559.5),
            c(-22.73, 2565.6),
            c(-5.0, 2578.0),
            c(-5.1, 2578.3),
        ]);
        let b = step(&[
            c(-23.90, 2556.5),
            c(-13.37, 2568.5),
            c(-5.0, 2578.1),
            c(-5.1, 2578.4),
        ]);
        assert_eq!(near_clusters(&a.modes), vec![vec![0, 1, 2, 3]]);
        assert_eq!(near_clusters(&b.modes), vec![vec![0, 1], vec![2, 3]]);
        let n = vec![
            vec![0.49, 0.60, 0.0, 0.0],
            vec![0.60, 0.49, 0.0, 0.0],
            vec![0.0, 0.0, 0.99, 0.01],
            vec![0.0, 0.0, 0.01, 0.99],
        ];
        assert_eq!(assign(&n, 0.7), vec![None, None, Some(2), Some(3)]);
        let m = assign_with_clusters(&a, &b, &n, 0.7);
        assert_eq!(m, vec![Some(1), Some(0), Some(2), Some(3)]);
        // The subspace must hold the failed modes: with their shapes gone elsewhere (overlap
        // 0.3 per mode), they still fail.
        let weak = vec![
            vec![0.15, 0.15, 0.0, 0.0],
            vec![0.15, 0.15, 0.0, 0.0],
            vec![0.0, 0.0, 0.99, 0.01],
            vec![0.0, 0.0, 0.01, 0.99],
        ];
        let m = assign_with_clusters(&a, &b, &weak, 0.7);
        assert_eq!(m, vec![None, None, Some(2), Some(3)]);
    }
}
