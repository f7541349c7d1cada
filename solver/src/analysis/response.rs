//! Forced response in the frequency domain (SPEC §7): synchronous unbalance response and the
//! asynchronous FRF, solved directly on the sparse dynamic stiffness or on a reduced (modal)
//! basis, with the peak report of API 684 (half-power amplification factor, separation margin).
//!
//! Time dependence is e^{+iωt}: a displacement amplitude q means q(t) = Re(q·e^{iωt}).
//! The unbalance m_u at radius r and phase φ on a rotor spinning at Ω_j > 0 about its axis e
//! with lateral axes (a, b) gives the force amplitude m_u·r·Ω_j²·e^{iφ}·(a − i·b), a force that
//! turns with the rotor. A rotor spinning the other way (Ω_j < 0) turns its force the other way:
//! (a + i·b) at frequency |Ω_j|. Rotors at different speeds excite different frequencies; their
//! responses are solved separately and kept as separate harmonics.

use faer::linalg::solvers::{Solve, SolveCore};
use faer::{Conj, Mat, c64};
use serde::{Deserialize, Serialize};

use super::modes::{Method, ModeOptions, SolveError, Whirl, modes};
use crate::assembly::{Sparse, System};
use crate::eigen::EigenError;
use crate::eigen::ShiftPattern;
use crate::model::FeModel;

/// A response output: a node and a global direction (0 = x, 1 = y, 2 = z).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Probe {
    /// Node index.
    pub node: usize,
    /// Global direction, 0..3.
    pub dir: usize,
}

impl Probe {
    /// Direction letter.
    pub fn dir_name(&self) -> &'static str {
        ["x", "y", "z"][self.dir.min(2)]
    }
}

/// How the forced problem is solved.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ResponseMethod {
    /// The full sparse dynamic stiffness at every frequency (the reference).
    #[default]
    Direct,
    /// A reduced basis: the shapes of the lowest `modes` elastic complex modes at rest that
    /// the applied forces excite (real and imaginary parts; a mode whose shape does no work on
    /// any of the forces, such as a torsional or axial mode under a lateral unbalance, is
    /// passed over and the next one taken) and the static deflections under the applied
    /// forces (when the stiffness at rest is not singular), then a dense solve of the projected
    /// problem at every frequency.
    Modal {
        /// Modes in the basis.
        modes: usize,
    },
}

/// One harmonic of a response: the displacement amplitudes at one excitation frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Harmonic {
    /// Excitation frequency, rad/s (≥ 0).
    pub omega: f64,
    /// Complex amplitude of every full DOF (node·6 + ux..rz).
    pub q: Vec<c64>,
}

/// A forced response over speeds (unbalance) or frequencies (FRF).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Response {
    /// The swept variable: reference speeds (unbalance) or excitation frequencies (FRF), rad/s.
    pub axis: Vec<f64>,
    /// For each entry of `axis`, its harmonics (one per distinct rotor speed for unbalance).
    pub harmonics: Vec<Vec<Harmonic>>,
    /// Bearings whose tables were read outside their range somewhere in the sweep.
    pub clamped_bearings: Vec<String>,
}

impl Response {
    /// Amplitude (sum over harmonics: the peak of the multi-frequency motion) and phase (of the
    /// largest harmonic), rad, of a probe at every entry.
    pub fn probe(&self, p: Probe) -> (Vec<f64>, Vec<f64>) {
        let i = p.node * 6 + p.dir;
        let mut amp = Vec::with_capacity(self.axis.len());
        let mut phase = Vec::with_capacity(self.axis.len());
        for hs in &self.harmonics {
            let mut a = 0.0;
            let mut best = (0.0, 0.0);
            for h in hs {
                let z = h.q.get(i).copied().unwrap_or_default();
                a += z.norm();
                if z.norm() >= best.0 {
                    best = (z.norm(), z.arg());
                }
            }
            amp.push(a);
            phase.push(best.1);
        }
        (amp, phase)
    }
}

/// A resonance peak of a probe's amplitude, as API 684 reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// Speed (or frequency) of the peak, rad/s (parabolic refinement of the sampled maximum,
    /// or the refined maximum with [`peaks_refined`]).
    pub speed: f64,
    /// Amplitude there. For an [`unbounded`](Self::unbounded) peak, the largest amplitude the
    /// refinement evaluated, which is no bound on the response.
    pub amplitude: f64,
    /// Half-power points N₁ < N_c < N₂ where the amplitude is peak/√2; (N_c, N_c) for an
    /// unbounded peak, whose half-power band has no width.
    pub half_power: (f64, f64),
    /// Amplification factor N_c / (N₂ − N₁); +∞ for an unbounded peak.
    pub amplification_factor: f64,
    /// Separation margin from the operating range, % (0 inside it), when one is given. It is
    /// the distance of the peak from the range only and does not depend on the amplification
    /// factor.
    pub separation_margin: Option<f64>,
    /// An undamped resonance: the response grows without bound as the refinement closes in
    /// on N_c (its half-power band shrinks with the search's tolerance, or the dynamic
    /// stiffness is singular there), so there are no half-power points and no amplification
    /// factor.
    /// Only [`peaks_refined`] can tell; [`peaks`] leaves it false.
    #[serde(default)]
    pub unbounded: bool,
}

/// A half-power band narrower than this many times the search's tolerance (10⁻⁹ of the
/// samples' bracket) is searched again on a bracket fitted to it: a real peak keeps its band
/// there, while an undamped resonance's band, which only measures how close the search came to
/// the singular speed, shrinks with the tolerance.
const RESOLVED: f64 = 100.0;

/// Options of [`unbalance_response`] and [`frf`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResponseOptions {
    /// Direct or modal.
    pub method: ResponseMethod,
}

/// Force amplitudes of the model's unbalances, grouped by rotor: (rotor speed Ω_j, force on
/// every full DOF).
pub(crate) fn unbalance_forces_at(
    model: &FeModel,
    system: &System,
    omega_ref: f64,
) -> Vec<(f64, Vec<c64>)> {
    let mut out: Vec<(f64, Vec<c64>)> = Vec::new();
    for (j, rotor) in model.rotors.iter().enumerate() {
        let w = system.rotor_speed(j, omega_ref);
        let mut f = vec![c64::new(0.0, 0.0); system.dofs.n_full];
        let mut any = false;
        for u in model.unbalances.iter().filter(|u| u.rotor == j) {
            any = true;
            let mag = u.mass * u.radius * w * w;
            let e = c64::from_polar(mag, u.phase);
            // Turning with the rotor: a − i·b for positive spin, a + i·b for negative.
            let s = if w < 0.0 { 1.0 } else { -1.0 };
            let (a, b) = (rotor.frame.a, rotor.frame.b);
            for d in 0..3 {
                f[u.node * 6 + d] += e * c64::new(a[d], s * b[d]);
            }
        }
        if any {
            out.push((w, f));
        }
    }
    out
}

/// Restricts a full-DOF load to the free DOFs (the transpose of the DOF expansion).
pub(crate) fn restrict(system: &System, f: &[c64]) -> Vec<c64> {
    let mut out = vec![c64::new(0.0, 0.0); system.dofs.n()];
    for (i, combo) in system.dofs.combos.iter().enumerate() {
        if f[i] == c64::new(0.0, 0.0) {
            continue;
        }
        for &(r, w) in combo {
            out[r] += f[i] * w;
        }
    }
    out
}

/// The solver of Z(ω) q = f with Z = K̃ − ω²M + iωC̃ on the free DOFs.
#[derive(Clone)]
enum Solver {
    Direct(Box<Terms>),
    Modal {
        /// Orthonormal basis, n × r.
        v: Mat<f64>,
    },
}

/// Whether a mode shape (free DOFs) does work on any of `loads` at rest: whether
/// |Re φ · f| + |Im φ · f| exceeds 10⁻⁸·‖φ‖‖f‖. Only an axial or torsional mode that fails this
/// is passed over (a rigid-body torsion or axial mode under lateral unbalance): lateral modes
/// stay even when the load does no work on them at rest, since the gyroscopic, circulatory and
/// speed-dependent bearing terms couple them to the loaded ones at speed (a y-plane mode under
/// an x force on anisotropic bearings).
fn excited(shape: &[c64], loads: &[Vec<c64>]) -> bool {
    let norm = |v: &[c64]| v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let phi = norm(shape);
    loads.iter().any(|f| {
        let (mut re, mut im) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0));
        for (p, q) in shape.iter().zip(f) {
            re += *q * p.re;
            im += *q * p.im;
        }
        re.norm() + im.norm() > 1e-8 * phi * norm(f)
    })
}

fn singular(e: EigenError) -> SolveError {
    SolveError::Eigen(e)
}

impl Solver {
    fn new(
        model: &FeModel,
        system: &System,
        method: ResponseMethod,
        loads: &[Vec<c64>],
    ) -> Result<Self, SolveError> {
        match method {
            ResponseMethod::Direct => Ok(Solver::Direct(Box::new(Terms::new(system)?))),
            ResponseMethod::Modal { modes: count } => {
                let n = system.dofs.n();
                let mut cols: Vec<Vec<f64>> = Vec::new();
                // The dense solver finds every mode anyway; the sparse one is asked for more
                // than `count`, since modes the loads do not excite are passed over.
                let sparse = n > 1500;
                let opts = ModeOptions {
                    count: sparse.then(|| 3 * count.max(1) + 6),
                    method: if sparse {
                        Method::Sparse
                    } else {
                        Method::Dense
                    },
                    ..ModeOptions::default()
                };
                let ms = modes(model, system, 0.0, &opts)?;
                for m in ms
                    .modes
                    .iter()
                    .filter(|m| !m.rigid_body)
                    .map(|m| {
                        let full: Vec<c64> =
                            m.shape.iter().flat_map(|s| s.iter().copied()).collect();
                        let shape = system
                            .dofs
                            .free_to_full
                            .iter()
                            .map(|&i| full[i])
                            .collect::<Vec<c64>>();
                        (m.whirl, shape)
                    })
                    .filter(|(whirl, shape)| {
                        !matches!(whirl, Whirl::Ax | Whirl::Tr) || excited(shape, loads)
                    })
                    .map(|(_, shape)| shape)
                    .take(count)
                {
                    cols.push(m.iter().map(|z| z.re).collect());
                    cols.push(m.iter().map(|z| z.im).collect());
                }
                // Static correction: the deflection under each load at rest.
                let sm = system.at_speed(0.0);
                let pattern = ShiftPattern::new(&sm.m, &sm.c, &sm.k).map_err(singular)?;
                if let Ok(lu) = pattern.factor(&[(&sm.k, c64::new(1.0, 0.0))]) {
                    for f in loads {
                        let mut x = Mat::<c64>::zeros(n, 1);
                        for (i, z) in f.iter().enumerate() {
                            x[(i, 0)] = *z;
                        }
                        lu.solve_in_place_with_conj(Conj::No, x.as_mut());
                        cols.push((0..n).map(|i| x[(i, 0)].re).collect());
                        cols.push((0..n).map(|i| x[(i, 0)].im).collect());
                    }
                }
                let v = orthonormal_basis(n, &cols);
                if v.ncols() == 0 {
                    return Err(SolveError::Unsupported(
                        "the modal basis is empty: no elastic mode at rest is excited by the \
                         load and the static deflection is not defined (free rigid-body \
                         motion); use the direct method"
                            .into(),
                    ));
                }
                Ok(Solver::Modal { v })
            }
        }
    }

    /// Solves Z(ω) x = f at reference speed `omega_ref` for several right-hand sides; also
    /// returns the bearings read outside their tables.
    fn solve(
        &mut self,
        system: &System,
        omega_ref: f64,
        omega: f64,
        rhs: &[Vec<c64>],
    ) -> Result<(Vec<Vec<c64>>, Vec<String>), SolveError> {
        match self {
            Solver::Direct(terms) => {
                let n = system.dofs.n();
                let (parts, clamped) = terms.weights(
                    system,
                    omega_ref,
                    0.0,
                    c64::new(1.0, 0.0),
                    c64::new(0.0, omega),
                    c64::new(-omega * omega, 0.0),
                );
                let refs: Vec<(&Sparse, c64)> =
                    parts.iter().map(|&(i, w)| (&terms.pieces[i], w)).collect();
                let lu = terms.pattern.factor(&refs).map_err(singular)?;
                let mut x = Mat::<c64>::zeros(n, rhs.len());
                for (j, f) in rhs.iter().enumerate() {
                    for (i, z) in f.iter().enumerate() {
                        x[(i, j)] = *z;
                    }
                }
                lu.solve_in_place_with_conj(Conj::No, x.as_mut());
                let out = (0..rhs.len())
                    .map(|j| (0..n).map(|i| x[(i, j)]).collect())
                    .collect();
                Ok((out, clamped))
            }
            Solver::Modal { v } => {
                let sm = system.at_speed(omega_ref);
                let n = sm.m.nrows();
                let one = c64::new(1.0, 0.0);
                let parts = [
                    (&sm.k, one),
                    (&sm.c, c64::new(0.0, omega)),
                    (&sm.m, c64::new(-omega * omega, 0.0)),
                ];
                let r = v.ncols();
                // Projected Z = Vᵀ Z V, dense r × r.
                let mut z = Mat::<c64>::zeros(r, r);
                for (a, w) in parts {
                    let av = sparse_times(a, v);
                    for i in 0..r {
                        for j in 0..r {
                            let mut s = 0.0;
                            for k in 0..n {
                                s += v[(k, i)] * av[(k, j)];
                            }
                            z[(i, j)] += w * s;
                        }
                    }
                }
                let mut b = Mat::<c64>::zeros(r, rhs.len());
                for (j, f) in rhs.iter().enumerate() {
                    for i in 0..r {
                        let mut s = c64::new(0.0, 0.0);
                        for k in 0..n {
                            s += f[k] * v[(k, i)];
                        }
                        b[(i, j)] = s;
                    }
                }
                let lu = z.partial_piv_lu();
                let y = lu.solve(&b);
                let out = (0..rhs.len())
                    .map(|j| {
                        (0..n)
                            .map(|k| {
                                let mut s = c64::new(0.0, 0.0);
                                for i in 0..r {
                                    s += y[(i, j)] * v[(k, i)];
                                }
                                s
                            })
                            .collect()
                    })
                    .collect();
                Ok((out, sm.clamped_bearings))
            }
        }
    }
}

/// The pieces the dynamic stiffness Z(Ω, ω) = K̃ + iωC̃ − ω²M is made of, each a fixed sparse
/// matrix with a weight that depends on the speed: the speed-independent K, C, M, each rotor's
/// G and Kc, and every bearing coefficient's unit stamp. A sweep then combines them straight
/// into the factorisation's pattern, with no assembly per speed.
#[derive(Clone)]
pub(crate) struct Terms {
    pub(crate) pieces: Vec<Sparse>,
    pub(crate) kinds: Vec<Piece>,
    pub(crate) pattern: ShiftPattern,
}

/// What one piece of [`Terms`] is.
#[derive(Clone, Copy)]
pub(crate) enum Piece {
    K,
    C,
    M,
    Gyro(usize),
    Circ(usize),
    Bearing {
        stamp: usize,
        coef: usize,
        target: crate::assembly::Target,
    },
}

impl Terms {
    pub(crate) fn new(system: &System) -> Result<Self, SolveError> {
        let n = system.dofs.n();
        let mut pieces = vec![system.k.clone(), system.c.clone(), system.m.clone()];
        let mut kinds = vec![Piece::K, Piece::C, Piece::M];
        for (j, r) in system.rotors.iter().enumerate() {
            pieces.push(r.g.clone());
            kinds.push(Piece::Gyro(j));
            pieces.push(r.kc.clone());
            kinds.push(Piece::Circ(j));
        }
        for (si, st) in system.bearings.iter().enumerate() {
            for (ci, target, trips) in &st.parts {
                let t: Vec<faer::sparse::Triplet<usize, usize, f64>> = trips
                    .iter()
                    .map(|&(i, j, w)| faer::sparse::Triplet::new(i, j, w))
                    .collect();
                let a = Sparse::try_new_from_triplets(n, n, &t)
                    .map_err(|_| SolveError::Unsupported("bad bearing stamp".into()))?;
                pieces.push(a);
                kinds.push(Piece::Bearing {
                    stamp: si,
                    coef: *ci,
                    target: *target,
                });
            }
        }
        // The union pattern: every piece's entries, counted once with weight 1 so that nothing
        // cancels.
        let mut ones = Vec::new();
        for a in &pieces {
            let (cp, ri) = (a.col_ptr(), a.row_idx());
            for j in 0..n {
                for &i in &ri[cp[j]..cp[j + 1]] {
                    ones.push(faer::sparse::Triplet::new(i, j, 1.0));
                }
            }
        }
        let union = Sparse::try_new_from_triplets(n, n, &ones)
            .map_err(|_| SolveError::Unsupported("bad pattern".into()))?;
        let empty = Sparse::try_new_from_triplets(n, n, &[])
            .map_err(|_| SolveError::Unsupported("bad pattern".into()))?;
        let pattern = ShiftPattern::new(&empty, &empty, &union).map_err(singular)?;
        Ok(Self {
            pieces,
            kinds,
            pattern,
        })
    }

    /// The bearing coefficients of every stamp at reference speed `omega_ref`, and the bearings
    /// read outside their tables.
    pub(crate) fn bearing_coefs(
        system: &System,
        omega_ref: f64,
    ) -> (Vec<crate::model::BearingCoefs>, Vec<String>) {
        let mut coefs = Vec::with_capacity(system.bearings.len());
        let mut clamped = Vec::new();
        for st in &system.bearings {
            let b = &system.bearing_tables[st.bearing];
            let (c, outside) = b.coefs_at(system.rotor_speed(b.rotor, omega_ref).abs());
            if outside && !clamped.contains(&b.name) {
                clamped.push(b.name.clone());
            }
            coefs.push(c);
        }
        (coefs, clamped)
    }

    /// The weight of every piece in Z = wk·K̃(Ω, Ω̇) + wc·C̃(Ω) + wm·M at reference speed
    /// `omega_ref` and acceleration `omega_dot_ref`, and the bearings read outside their tables.
    /// K̃ carries Ω̇·KT with KT = ½G (see [`super::transient`]). The frequency response uses
    /// (1, iω, −ω²) at Ω̇ = 0; the transient's effective matrix (1, a₁, a₀).
    pub(crate) fn weights<T>(
        &self,
        system: &System,
        omega_ref: f64,
        omega_dot_ref: f64,
        wk: T,
        wc: T,
        wm: T,
    ) -> (Vec<(usize, T)>, Vec<String>)
    where
        T: Copy + PartialEq + Default + std::ops::Mul<f64, Output = T>,
    {
        use crate::assembly::Target;
        let (coefs, clamped) = Self::bearing_coefs(system, omega_ref);
        let zero = T::default();
        let mut out = Vec::with_capacity(self.kinds.len() + system.rotors.len());
        for (i, kind) in self.kinds.iter().enumerate() {
            let w = match *kind {
                Piece::K => wk,
                Piece::C => wc,
                Piece::M => wm,
                // G in the damping, and its ½Ω̇ share (KT = ½G) in the stiffness.
                Piece::Gyro(j) => {
                    let accel = system.rotor_speeds[j].0 * omega_dot_ref;
                    if accel != 0.0 && wk != zero {
                        out.push((i, wk * (0.5 * accel)));
                    }
                    wc * system.rotor_speed(j, omega_ref)
                }
                Piece::Circ(j) => wk * system.rotor_speed(j, omega_ref),
                Piece::Bearing {
                    stamp,
                    coef,
                    target,
                } => {
                    let v = coefs[stamp].0[coef];
                    match target {
                        Target::K => wk * v,
                        Target::C => wc * v,
                        Target::M => wm * v,
                    }
                }
            };
            if w != zero {
                out.push((i, w));
            }
        }
        (out, clamped)
    }
}

fn sparse_times(a: &Sparse, v: &Mat<f64>) -> Mat<f64> {
    let (n, r) = (a.nrows(), v.ncols());
    let mut out = Mat::<f64>::zeros(n, r);
    let (cp, ri, val) = (a.col_ptr(), a.row_idx(), a.val());
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            for c in 0..r {
                out[(ri[p], c)] += val[p] * v[(j, c)];
            }
        }
    }
    out
}

/// Modified Gram–Schmidt (twice) on the columns, dropping those that add nothing.
fn orthonormal_basis(n: usize, cols: &[Vec<f64>]) -> Mat<f64> {
    let mut kept: Vec<Vec<f64>> = Vec::new();
    for c in cols {
        let norm0 = c.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm0 == 0.0 {
            continue;
        }
        let mut x = c.clone();
        for _ in 0..2 {
            for q in &kept {
                let d: f64 = x.iter().zip(q).map(|(a, b)| a * b).sum();
                for (xi, qi) in x.iter_mut().zip(q) {
                    *xi -= d * qi;
                }
            }
        }
        let norm = x.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 1e-10 * norm0 {
            x.iter_mut().for_each(|v| *v /= norm);
            kept.push(x);
        }
    }
    let mut v = Mat::<f64>::zeros(n, kept.len());
    for (j, q) in kept.iter().enumerate() {
        for i in 0..n {
            v[(i, j)] = q[i];
        }
    }
    v
}

/// The harmonics of a run of speeds and the bearings read outside their tables there.
type Chunk = (Vec<Vec<Harmonic>>, Vec<String>);

/// Synchronous unbalance response at every reference speed of `speeds` (rad/s).
pub fn unbalance_response(
    model: &FeModel,
    system: &System,
    speeds: &[f64],
    opts: &ResponseOptions,
) -> Result<Response, SolveError> {
    if model.unbalances.is_empty() {
        return Err(SolveError::Unsupported(
            "the model has no unbalances ([[unbalances]] in the file)".into(),
        ));
    }
    // Unit-speed load shapes for the static correction of the modal basis.
    let unit: Vec<Vec<c64>> = unbalance_forces_at(model, system, 1.0)
        .iter()
        .map(|(_, f)| restrict(system, f))
        .collect();
    let solver = Solver::new(model, system, opts.method, &unit)?;
    // Speeds are independent: contiguous chunks on every core, each with its own factorisation
    // state (the symbolic analysis is shared by cloning).
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, speeds.len().max(1));
    let chunk = speeds.len().div_ceil(threads).max(1);
    let solve_part = |part: &[f64], mut solver: Solver| -> Result<Chunk, SolveError> {
        let mut harmonics = Vec::with_capacity(part.len());
        let mut clamped: Vec<String> = Vec::new();
        for &s in part {
            let mut hs: Vec<Harmonic> = Vec::new();
            for (w, f) in unbalance_forces_at(model, system, s) {
                let omega = w.abs();
                // A rotor at rest has no unbalance force and no response (the dynamic
                // stiffness is then the static one, which may leave unsupported axial or
                // torsional motion free).
                let q = if omega == 0.0 {
                    vec![c64::new(0.0, 0.0); system.dofs.n_full]
                } else {
                    let (x, cl) = solver.solve(system, s, omega, &[restrict(system, &f)])?;
                    for c in cl {
                        if !clamped.contains(&c) {
                            clamped.push(c);
                        }
                    }
                    system.dofs.expand(&x[0])
                };
                // Rotors at the same speed add up into one harmonic.
                match hs.iter_mut().find(|h| h.omega == omega) {
                    Some(h) => h.q.iter_mut().zip(&q).for_each(|(a, b)| *a += *b),
                    None => hs.push(Harmonic { omega, q }),
                }
            }
            harmonics.push(hs);
        }
        Ok((harmonics, clamped))
    };
    // One core (or wasm32, which cannot spawn threads): the whole list on this thread.
    let parts: Vec<Result<Chunk, SolveError>> = if threads == 1 {
        vec![solve_part(speeds, solver)]
    } else {
        std::thread::scope(|scope| {
            let handles: Vec<_> = speeds
                .chunks(chunk)
                .map(|part| {
                    let solver = solver.clone();
                    scope.spawn(move || solve_part(part, solver))
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(SolveError::Unsupported("a solver thread stopped".into()))
                    })
                })
                .collect()
        })
    };
    let mut harmonics = Vec::with_capacity(speeds.len());
    let mut clamped: Vec<String> = Vec::new();
    for p in parts {
        let (h, c) = p?;
        harmonics.extend(h);
        for name in c {
            if !clamped.contains(&name) {
                clamped.push(name);
            }
        }
    }
    Ok(Response {
        axis: speeds.to_vec(),
        harmonics,
        clamped_bearings: clamped,
    })
}

/// [`unbalance_response`] at `speeds` (ascending), drawn through the tops of its peaks: around
/// every sampled maximum with a neighbour below 99.9 % of it, [`PEAK_SAMPLES`] more speeds
/// are solved on either side, and inside every step over which the response changes by more
/// than [`FAST_CHANGE`] of its size, and again, [`PEAK_ROUNDS`] times (each round 1/5 of the
/// spacing of the one before). On a 401-speed grid a peak of ζ = 0.005 then reads within
/// 0.1 % of its closed-form top instead of some 10 % below it. The maxima are those of the
/// whole response (the norm of every harmonic over every DOF), which a probe's own peaks share
/// at its resonances. An undamped resonance, whose amplitude only grows as the samples close
/// in on it, is refined no further than a round that triples it; a round whose solve fails (a
/// speed right at such a resonance) ends the refinement with what was solved.
pub fn unbalance_response_resolved(
    model: &FeModel,
    system: &System,
    speeds: &[f64],
    opts: &ResponseOptions,
) -> Result<Response, SolveError> {
    let mut resp = unbalance_response(model, system, speeds, opts)?;
    for _ in 0..PEAK_ROUNDS {
        let size: Vec<f64> = resp.harmonics.iter().map(|hs| size_of(hs)).collect();
        let mut extra = around_sharp_maxima(&resp.axis, &size, PEAK_SAMPLES);
        extra.extend(across_fast_changes(&resp, &size, PEAK_SAMPLES, FAST_CHANGE));
        extra.sort_by(f64::total_cmp);
        extra.dedup();
        extra.retain(|w| resp.axis.binary_search_by(|a| a.total_cmp(w)).is_err());
        if extra.is_empty() {
            break;
        }
        let Ok(more) = unbalance_response(model, system, &extra, opts) else {
            break;
        };
        // An undamped resonance has no top: each round lands nearer the singular speed and
        // its amplitude grows without end (×5 a round), which would squash every other feature
        // of the plot. A round that triples the largest amplitude is left out, and ends it.
        let now = size.iter().copied().fold(0.0, f64::max);
        let next = more
            .harmonics
            .iter()
            .map(|hs| size_of(hs))
            .fold(0.0, f64::max);
        if next > 3.0 * now {
            break;
        }
        for name in more.clamped_bearings {
            if !resp.clamped_bearings.contains(&name) {
                resp.clamped_bearings.push(name);
            }
        }
        let mut all: Vec<(f64, Vec<Harmonic>)> = resp
            .axis
            .into_iter()
            .zip(resp.harmonics)
            .chain(more.axis.into_iter().zip(more.harmonics))
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        (resp.axis, resp.harmonics) = all.into_iter().unzip();
    }
    Ok(resp)
}

/// A step between two speeds over which the response vector changes by more than this
/// fraction of its size (‖q₂ − q₁‖ / max ‖q‖, over every harmonic and DOF) is split by
/// [`unbalance_response_resolved`]: the polar plot's chords then span a few degrees of the
/// resonance circle, not a quarter of it.
pub const FAST_CHANGE: f64 = 0.1;

/// The size of a response at one speed: the norm of every harmonic over every DOF.
fn size_of(hs: &[Harmonic]) -> f64 {
    hs.iter()
        .flat_map(|h| &h.q)
        .map(|z| z.norm_sqr())
        .sum::<f64>()
        .sqrt()
}

/// `per_step` evenly spaced speeds inside every step of `r` over which the response changes by
/// more than `limit` of its size (`size[k]`: [`size_of`] at speed k).
fn across_fast_changes(r: &Response, size: &[f64], per_step: usize, limit: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 1..r.axis.len().min(r.harmonics.len()).min(size.len()) {
        let (a, b) = (&r.harmonics[k - 1], &r.harmonics[k]);
        // (A step from rest, where the response is zero, changes by all of it however short.)
        let (na, nb) = (size[k - 1], size[k]);
        let size = na.max(nb);
        if na.min(nb) <= 0.0 || !size.is_finite() || a.len() != b.len() {
            continue;
        }
        let change = a
            .iter()
            .zip(b)
            .flat_map(|(x, y)| x.q.iter().zip(&y.q))
            .map(|(x, y)| (*y - *x).norm_sqr())
            .sum::<f64>()
            .sqrt();
        if change > limit * size {
            let (lo, hi) = (r.axis[k - 1], r.axis[k]);
            out.extend((1..=per_step).map(|j| lo + (hi - lo) * j as f64 / (per_step + 1) as f64));
        }
    }
    out
}

/// Speeds added on either side of a sharp maximum by [`unbalance_response_resolved`].
pub const PEAK_SAMPLES: usize = 4;
/// Rounds of refinement of [`unbalance_response_resolved`].
pub const PEAK_ROUNDS: usize = 4;

/// `per_side` evenly spaced points strictly between each sharp interior maximum of `y` (sampled
/// at ascending `x`; a maximum with a neighbour below 99.9 % of it) and each of its neighbours.
fn around_sharp_maxima(x: &[f64], y: &[f64], per_side: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 1..x.len().min(y.len()).saturating_sub(1) {
        let top = y[i];
        let is_max = top >= y[i - 1] && top > y[i + 1] && top.is_finite();
        if !is_max || y[i - 1].min(y[i + 1]) >= 0.999 * top {
            continue;
        }
        for (a, b) in [(x[i - 1], x[i]), (x[i], x[i + 1])] {
            out.extend((1..=per_side).map(|k| a + (b - a) * k as f64 / (per_side + 1) as f64));
        }
    }
    out
}

/// Frequency response to a unit harmonic force at `input`, rotor speed fixed at `speed`
/// (rad/s), excitation frequencies `freqs` (rad/s).
pub fn frf(
    model: &FeModel,
    system: &System,
    speed: f64,
    freqs: &[f64],
    input: Probe,
    opts: &ResponseOptions,
) -> Result<Response, SolveError> {
    let mut f = vec![c64::new(0.0, 0.0); system.dofs.n_full];
    f[input.node * 6 + input.dir] = c64::new(1.0, 0.0);
    let load = restrict(system, &f);
    if load.iter().all(|z| z.norm() == 0.0) {
        return Err(SolveError::Unsupported(format!(
            "the input DOF {}:{} is fixed",
            model.nodes[input.node].name,
            input.dir_name()
        )));
    }
    let mut solver = Solver::new(model, system, opts.method, std::slice::from_ref(&load))?;
    let mut harmonics = Vec::with_capacity(freqs.len());
    let mut clamped = Vec::new();
    for &w in freqs {
        let (x, c) = solver.solve(system, speed, w, std::slice::from_ref(&load))?;
        clamped = c;
        harmonics.push(vec![Harmonic {
            omega: w,
            q: system.dofs.expand(&x[0]),
        }]);
    }
    Ok(Response {
        axis: freqs.to_vec(),
        harmonics,
        clamped_bearings: clamped,
    })
}

/// Resonance peaks of `amp` sampled at `x`: interior maxima with both half-power points inside
/// the range. A maximum whose amplitude never falls to 1/√2 of it on both sides (a heavily
/// damped mode, or a maximum at the edge of the range) is not a peak and is not reported.
pub fn peaks(x: &[f64], amp: &[f64], operating: Option<(f64, f64)>) -> Vec<Peak> {
    peaks_with(x, amp, operating, None)
}

/// [`peaks`], then each peak and its half-power points refined by solving again between the
/// samples: `eval(x)` gives the amplitude at any `x` (one more solve), and the maximum is found
/// by golden-section search in the bracket of samples around it and each half-power point by
/// bisection between the last sample above peak/√2 (or the maximum itself) and the first one
/// below, to 1e-9 of the bracket. On a coarse grid the amplification factor then no longer
/// depends on where the samples fell. An `eval` that fails (None) in a half-power search leaves
/// the bracketing sample there.
///
/// An undamped resonance has no finite maximum: the search closes in on the singular speed and
/// finds a band that shrinks as the search is tightened around it (a real peak keeps its band,
/// however narrow), or `eval` fails between two samples that solved. Such a peak is reported with [`Peak::unbounded`] set, at the speed found, with no
/// half-power band and an infinite amplification factor, on any grid.
pub fn peaks_refined(
    x: &[f64],
    amp: &[f64],
    operating: Option<(f64, f64)>,
    eval: &dyn Fn(f64) -> Option<f64>,
) -> Vec<Peak> {
    peaks_with(x, amp, operating, Some(eval))
}

fn golden_max(f: &dyn Fn(f64) -> Option<f64>, mut lo: f64, mut hi: f64) -> Option<(f64, f64)> {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = hi - g * (hi - lo);
    let mut d = lo + g * (hi - lo);
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    let tol = 1e-9 * (hi - lo).abs();
    for _ in 0..200 {
        if (hi - lo).abs() <= tol {
            break;
        }
        if fc > fd {
            hi = d;
            d = c;
            fd = fc;
            c = hi - g * (hi - lo);
            fc = f(c)?;
        } else {
            lo = c;
            c = d;
            fc = fd;
            d = lo + g * (hi - lo);
            fd = f(d)?;
        }
    }
    Some(if fc > fd { (c, fc) } else { (d, fd) })
}

/// The x in [a, b] where f crosses `level`, by bisection (f(a) and f(b) on either side).
fn bisect_level(f: &dyn Fn(f64) -> Option<f64>, mut a: f64, mut b: f64, level: f64) -> Option<f64> {
    let mut fa = f(a)? - level;
    let tol = 1e-9 * (b - a).abs();
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        let m = 0.5 * (a + b);
        let fm = f(m)? - level;
        if (fm > 0.0) == (fa > 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    Some(0.5 * (a + b))
}

fn peaks_with(
    x: &[f64],
    amp: &[f64],
    operating: Option<(f64, f64)>,
    eval: Option<&dyn Fn(f64) -> Option<f64>>,
) -> Vec<Peak> {
    let n = x.len().min(amp.len());
    let mut out = Vec::new();
    for i in 1..n.saturating_sub(1) {
        if !(amp[i] >= amp[i - 1] && amp[i] > amp[i + 1]) {
            continue;
        }
        // Parabola through the three samples.
        let (x0, x1, x2) = (x[i - 1], x[i], x[i + 1]);
        let (y0, y1, y2) = (amp[i - 1], amp[i], amp[i + 1]);
        let denom = (x0 - x1) * (x0 - x2) * (x1 - x2);
        let (mut xc, mut yc) = (x1, y1);
        if denom != 0.0 {
            let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom;
            let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denom;
            let c =
                (x1 * x2 * (x1 - x2) * y0 + x2 * x0 * (x2 - x0) * y1 + x0 * x1 * (x0 - x1) * y2)
                    / denom;
            if a < 0.0 {
                let v = -b / (2.0 * a);
                if v > x0 && v < x2 {
                    xc = v;
                    yc = a * v * v + b * v + c;
                }
            }
        }
        // The samples solved but a point between them did not: the dynamic stiffness is
        // singular there, an undamped resonance.
        let mut singular = false;
        if let Some(f) = eval {
            match golden_max(f, x0, x2) {
                Some((xr, yr)) if yr >= yc.min(y1) => {
                    xc = xr;
                    yc = yr;
                }
                Some(_) => {}
                None => singular = true,
            }
        }
        let sm = operating.map(|(lo, hi)| {
            if xc < lo {
                100.0 * (lo - xc) / lo
            } else if xc > hi {
                100.0 * (xc - hi) / hi
            } else {
                0.0
            }
        });
        let unbounded_peak = Peak {
            speed: xc,
            amplitude: yc,
            half_power: (xc, xc),
            amplification_factor: f64::INFINITY,
            separation_margin: sm,
            unbounded: true,
        };
        if singular {
            out.push(unbounded_peak);
            continue;
        }
        let level = yc / std::f64::consts::SQRT_2;
        // Walking out from the peak over the samples on one side (`step` −1 or +1), the first
        // one at or below `level` and the point before it, nearer the peak, that is above it
        // (the refined maximum itself when no sample is): the bracket of the half-power point.
        // None when the amplitude rises again first (another peak) or the range ends.
        let bracket = |step: isize| -> Option<(usize, f64, f64)> {
            let inside = |j: isize| j >= 0 && (j as usize) < n;
            // The first sample beyond the maximum on this side.
            let mut j = i as isize;
            while inside(j) && (x[j as usize] - xc) * step as f64 <= 0.0 {
                j += step;
            }
            let mut above = (xc, yc);
            let mut prev = f64::INFINITY;
            while inside(j) {
                let (xj, aj) = (x[j as usize], amp[j as usize]);
                if aj > prev {
                    return None; // another peak before the half-power point
                }
                if aj <= level {
                    return Some((j as usize, xj, above.0));
                }
                above = (xj, aj);
                prev = aj;
                j += step;
            }
            None
        };
        let (Some((jl, out_l, in_l)), Some((kr, out_r, in_r))) = (bracket(-1), bracket(1)) else {
            continue;
        };
        let (mut n1, mut n2);
        match eval {
            Some(f) => {
                // Between the sample below the level and the point above it.
                n1 = bisect_level(f, out_l, in_l, level).unwrap_or(out_l);
                n2 = bisect_level(f, in_r, out_r, level).unwrap_or(out_r);
            }
            None => {
                // Linear interpolation between the two samples the level falls between.
                let cross = |j: usize, k: usize| {
                    let t = (level - amp[j]) / (amp[k] - amp[j]);
                    x[j] + t * (x[k] - x[j])
                };
                n1 = cross(jl, jl + 1);
                n2 = cross(kr - 1, kr);
            }
        }
        if n2 < n1 {
            std::mem::swap(&mut n1, &mut n2);
        }
        if let Some(f) = eval {
            let tol = 1e-9 * (x2 - x0).abs();
            let w = n2 - n1;
            if w <= RESOLVED * tol {
                // Too narrow to tell from the search's resolution: again, on a bracket ten band
                // widths either side, to 10⁻⁹ of that.
                let (lo, hi) = (xc - 10.0 * w.max(tol), xc + 10.0 * w.max(tol));
                let again = golden_max(f, lo, hi).and_then(|(xr, yr)| {
                    let level = yr / std::f64::consts::SQRT_2;
                    let a = bisect_level(f, lo, xr, level)?;
                    let b = bisect_level(f, xr, hi, level)?;
                    Some((xr, yr, a, b))
                });
                match again {
                    Some((xr, yr, a, b)) if b - a >= 0.5 * w && b > a => {
                        (xc, yc, n1, n2) = (xr, yr, a, b);
                    }
                    _ => {
                        out.push(Peak {
                            speed: again.map_or(xc, |g| g.0),
                            amplitude: again.map_or(yc, |g| g.1),
                            ..unbounded_peak
                        });
                        continue;
                    }
                }
            }
        }
        let af = xc / (n2 - n1);
        if !af.is_finite() {
            out.push(unbounded_peak);
            continue;
        }
        out.push(Peak {
            speed: xc,
            amplitude: yc,
            half_power: (n1, n2),
            amplification_factor: af,
            separation_margin: sm,
            unbounded: false,
        });
    }
    out
}

/// The orbit of a node in a harmonic: semi-major and semi-minor axes of the ellipse traced by
/// its lateral motion in the rotor's (a, b) plane, and whether it turns forward (with a
/// positive spin about e).
pub fn orbit(q: &[c64], node: usize, frame: &crate::model::RotorFrame) -> (f64, f64, bool) {
    let at = |v: [f64; 3]| (0..3).fold(c64::new(0.0, 0.0), |s, d| s + q[node * 6 + d] * v[d]);
    let (za, zb) = (at(frame.a), at(frame.b));
    let i = c64::new(0.0, 1.0);
    let rf = 0.5 * (za + i * zb).norm();
    let rb = 0.5 * (za - i * zb).norm();
    (rf + rb, (rf - rb).abs(), rf >= rb)
}

/// Force amplitudes |F_a|, |F_b| (N) that each bearing transmits in a harmonic at reference
/// speed `omega_ref`: F = (K + iωC)·d with d the rotor node's motion relative to the other end,
/// in the rotor's lateral axes.
pub fn bearing_forces(model: &FeModel, h: &Harmonic, omega_ref: f64) -> Vec<(String, [f64; 2])> {
    model
        .bearings
        .iter()
        .map(|b| {
            let frame = &model.rotors[b.rotor].frame;
            let speed = model.rotors[b.rotor].speed(omega_ref).abs();
            let (k, _) = b.coefs_at(speed);
            let rel = |v: [f64; 3]| {
                (0..3).fold(c64::new(0.0, 0.0), |s, d| {
                    let other = b.to.map_or(c64::new(0.0, 0.0), |t| h.q[t * 6 + d]);
                    s + (h.q[b.node * 6 + d] - other) * v[d]
                })
            };
            let (da, db) = (rel(frame.a), rel(frame.b));
            let iw = c64::new(0.0, h.omega);
            let c = &k.0;
            let fa = (c[0] + iw * c[4]) * da + (c[1] + iw * c[5]) * db;
            let fb = (c[2] + iw * c[6]) * da + (c[3] + iw * c[7]) * db;
            (b.name.clone(), [fa.norm(), fb.norm()])
        })
        .collect()
}
