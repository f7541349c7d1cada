//! Transient response (SPEC §7): the equations of motion integrated in time with a speed
//! profile Ω(t), by Newmark's average-acceleration rule (γ = ½, β = ¼: unconditionally stable,
//! no numerical damping, energy-conserving for a linear undamped system).
//!
//! M q̈ + (C + Σ Ω_j G_j) q̇ + (K + Σ Ω_j Kc_j + Σ Ω̇_j KT_j) q = f(t), with KT_j = ½·G_j (the
//! symmetric small-angle form of the disk's kinetic energy) and bearings read at |Ω_j(t)|.
//! Unbalance forces follow SPEC §7: F_a = m r (Ω² cos θ + Ω̇ sin θ), F_b = m r (Ω² sin θ − Ω̇ cos θ),
//! θ = ∫Ω dt + φ (for a rotor turning the other way the b component changes sign).
//!
//! The effective matrix K̃ + a₁C̃ + a₀M changes with the speed. It is factorised at one speed and
//! each step is iterated to the exact matrices of its own time (a modified Newton iteration on
//! a linear residual): refactorised when the speed has moved or the iteration is slow.

use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::Lu;
use faer::{Conj, Mat};

use super::modes::SolveError;
use super::response::Terms;
use crate::assembly::{Sparse, System};
use crate::model::FeModel;

/// Ω_ref(t): piecewise linear through (time, speed) points, constant beyond the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedProfile {
    /// Times, s, increasing.
    pub times: Vec<f64>,
    /// Reference speeds there, rad/s.
    pub speeds: Vec<f64>,
}

impl SpeedProfile {
    /// A linear ramp from `from` to `to` over `duration` s.
    pub fn ramp(from: f64, to: f64, duration: f64) -> Self {
        Self {
            times: vec![0.0, duration],
            speeds: vec![from, to],
        }
    }

    /// A constant speed for `duration` s.
    pub fn constant(speed: f64, duration: f64) -> Self {
        Self::ramp(speed, speed, duration)
    }

    /// Checks the points.
    pub fn check(&self) -> Result<(), String> {
        if self.times.len() != self.speeds.len() || self.times.len() < 2 {
            return Err("a speed profile needs at least two (time, speed) points".into());
        }
        if self
            .times
            .iter()
            .chain(&self.speeds)
            .any(|v| !v.is_finite())
        {
            return Err("speed profile values must be finite".into());
        }
        if self.times.windows(2).any(|w| w[1] <= w[0]) {
            return Err("speed profile times must increase".into());
        }
        Ok(())
    }

    /// Duration, s.
    pub fn end(&self) -> f64 {
        *self.times.last().unwrap_or(&0.0)
    }

    /// (Ω, Ω̇, ∫₀ᵗ Ω dt) at `t`.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let (ts, ws) = (&self.times, &self.speeds);
        let mut angle = 0.0;
        if t <= ts[0] {
            return (ws[0], 0.0, ws[0] * (t - ts[0]));
        }
        for k in 1..ts.len() {
            let (t0, t1, w0, w1) = (ts[k - 1], ts[k], ws[k - 1], ws[k]);
            let slope = (w1 - w0) / (t1 - t0);
            if t <= t1 {
                let dt = t - t0;
                return (
                    w0 + slope * dt,
                    slope,
                    angle + w0 * dt + 0.5 * slope * dt * dt,
                );
            }
            angle += 0.5 * (w0 + w1) * (t1 - t0);
        }
        let w = *ws.last().expect("two points");
        (w, 0.0, angle + w * (t - ts[ts.len() - 1]))
    }
}

/// Options of [`transient`].
#[derive(Debug, Clone, PartialEq)]
pub struct TransientOptions {
    /// Time step, s.
    pub dt: f64,
    /// Add gravity as a constant load.
    pub gravity: bool,
    /// Initial displacement of the free DOFs (default zero).
    pub initial: Option<Vec<f64>>,
    /// Keep every `every`-th step in the output (1: all).
    pub every: usize,
}

impl Default for TransientOptions {
    fn default() -> Self {
        Self {
            dt: 1e-4,
            gravity: false,
            initial: None,
            every: 1,
        }
    }
}

/// A time history.
#[derive(Debug, Clone, PartialEq)]
pub struct TransientResult {
    /// Times, s.
    pub t: Vec<f64>,
    /// Reference speed at those times, rad/s.
    pub speed: Vec<f64>,
    /// Full-DOF displacement at those times (node·6 + ux..rz).
    pub q: Vec<Vec<f64>>,
    /// Velocities of the free DOFs at the last step.
    pub final_velocity: Vec<f64>,
    /// Factorisations done.
    pub factorisations: usize,
    /// Steps taken.
    pub steps: usize,
}

impl TransientResult {
    /// The history of one full DOF.
    pub fn history(&self, dof: usize) -> Vec<f64> {
        self.q.iter().map(|q| q[dof]).collect()
    }
}

/// Weights of every piece in  K̃(Ω, Ω̇)·wk + C̃(Ω)·wc + M·wm.
fn weights(
    terms: &Terms,
    system: &System,
    w_ref: f64,
    wdot_ref: f64,
    wk: f64,
    wc: f64,
    wm: f64,
) -> Vec<(usize, f64)> {
    terms.weights(system, w_ref, wdot_ref, wk, wc, wm).0
}

/// Every piece's entries as (row, column, value): a product then costs its nonzeros only (most
/// pieces are bearing stamps of a few entries in a matrix of the model's size).
struct Coo(Vec<Vec<(usize, usize, f64)>>);

impl Coo {
    fn new(terms: &Terms) -> Self {
        Coo(terms
            .pieces
            .iter()
            .map(|a| {
                let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
                let mut e = Vec::with_capacity(v.len());
                for j in 0..a.ncols() {
                    for p in cp[j]..cp[j + 1] {
                        if v[p] != 0.0 {
                            e.push((ri[p], j, v[p]));
                        }
                    }
                }
                e
            })
            .collect())
    }

    /// y += Σ wᵢ Aᵢ x.
    fn apply(&self, parts: &[(usize, f64)], x: &[f64], y: &mut [f64]) {
        for &(i, w) in parts {
            for &(r, c, v) in &self.0[i] {
                y[r] += w * v * x[c];
            }
        }
    }
}

/// Unbalance and gravity load on the free DOFs at time `t`.
fn load(
    model: &FeModel,
    system: &System,
    profile: &SpeedProfile,
    t: f64,
    gravity: &[f64],
    out: &mut [f64],
) {
    out.copy_from_slice(gravity);
    let (w_ref, wdot_ref, angle_ref) = profile.at(t);
    for u in &model.unbalances {
        let (ratio, offset) = system.rotor_speeds[u.rotor];
        let w = offset + ratio * w_ref;
        let wdot = ratio * wdot_ref;
        let theta = offset * t + ratio * angle_ref + u.phase;
        let mr = u.mass * u.radius;
        let (s, c) = theta.sin_cos();
        let fa = mr * (w * w * c + wdot * s);
        // θ decreases for a rotor turning backwards, which flips the b component by itself.
        let fb = mr * (w * w * s - wdot * c);
        let frame = &model.rotors[u.rotor].frame;
        for d in 0..3 {
            let f = fa * frame.a[d] + fb * frame.b[d];
            if f == 0.0 {
                continue;
            }
            for &(r, wgt) in &system.dofs.combos[u.node * 6 + d] {
                out[r] += wgt * f;
            }
        }
    }
}

/// A factorisation of K_eff at one speed, with the weights it was made from.
struct Frozen {
    speed: f64,
    lu: Lu<usize, f64>,
    weights: Vec<(usize, f64)>,
}

/// a − b, piece by piece (both lists ordered by piece index).
fn difference(a: &[(usize, f64)], b: &[(usize, f64)]) -> Vec<(usize, f64)> {
    let mut out: Vec<(usize, f64)> = Vec::new();
    let mut push = |i: usize, w: f64| {
        if w != 0.0 {
            match out.last_mut() {
                Some((j, v)) if *j == i => *v += w,
                _ => out.push((i, w)),
            }
        }
    };
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(&(pa, wa)), Some(&(pb, wb))) if pa == pb => {
                push(pa, wa - wb);
                i += 1;
                j += 1;
            }
            (Some(&(pa, wa)), Some(&(pb, _))) if pa < pb => {
                push(pa, wa);
                i += 1;
            }
            (Some(_), Some(&(pb, wb))) => {
                push(pb, -wb);
                j += 1;
            }
            (Some(&(pa, wa)), None) => {
                push(pa, wa);
                i += 1;
            }
            (None, Some(&(pb, wb))) => {
                push(pb, -wb);
                j += 1;
            }
            (None, None) => break,
        }
    }
    out.retain(|&(_, w)| w != 0.0);
    out
}

fn factor(terms: &Terms, parts: &[(usize, f64)]) -> Result<Lu<usize, f64>, SolveError> {
    let refs: Vec<(&Sparse, f64)> = parts.iter().map(|&(i, w)| (&terms.pieces[i], w)).collect();
    Ok(terms.pattern.factor(&refs)?)
}

fn solve(lu: &Lu<usize, f64>, rhs: &[f64]) -> Vec<f64> {
    let mut x = Mat::<f64>::zeros(rhs.len(), 1);
    for (i, v) in rhs.iter().enumerate() {
        x[(i, 0)] = *v;
    }
    lu.solve_in_place_with_conj(Conj::No, x.as_mut());
    (0..rhs.len()).map(|i| x[(i, 0)]).collect()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Integrates from rest (or `opts.initial`) over the profile's duration.
pub fn transient(
    model: &FeModel,
    system: &System,
    profile: &SpeedProfile,
    opts: &TransientOptions,
) -> Result<TransientResult, SolveError> {
    profile.check().map_err(SolveError::Unsupported)?;
    let dt = opts.dt;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(SolveError::Unsupported(format!(
            "time step {dt} s must be positive"
        )));
    }
    let steps = (profile.end() / dt).round() as usize;
    if steps == 0 || steps > 50_000_000 {
        return Err(SolveError::Unsupported(format!(
            "{} s at a step of {dt} s gives {steps} steps (1 to 5e7 allowed)",
            profile.end()
        )));
    }
    let n = system.dofs.n();
    if n == 0 {
        return Err(SolveError::NoDofs);
    }
    let terms = Terms::new(system)?;
    let coo = Coo::new(&terms);
    let (beta, gamma) = (0.25, 0.5);
    let a0 = 1.0 / (beta * dt * dt);
    let a1 = gamma / (beta * dt);
    let a2 = 1.0 / (beta * dt);
    let a3 = 1.0 / (2.0 * beta) - 1.0;
    let a4 = gamma / beta - 1.0;
    let a5 = dt * (gamma / (2.0 * beta) - 1.0);
    let gravity = if opts.gravity {
        super::statics::gravity_load(model, system)
    } else {
        vec![0.0; n]
    };

    let mut q = opts.initial.clone().unwrap_or_else(|| vec![0.0; n]);
    if q.len() != n {
        return Err(SolveError::Unsupported(format!(
            "the initial displacement has {} entries, the model {n} free DOFs",
            q.len()
        )));
    }
    let mut v = vec![0.0; n];
    // Initial acceleration: M a = f − C̃ v − K̃ q (zero when M is singular and nothing moves).
    let mut f = vec![0.0; n];
    load(model, system, profile, 0.0, &gravity, &mut f);
    let (w0, wd0, _) = profile.at(0.0);
    let mut r = f.clone();
    let kq = weights(&terms, system, w0, wd0, -1.0, 0.0, 0.0);
    coo.apply(&kq, &q, &mut r);
    let mut a = if norm(&r) > 0.0 {
        let m_only = weights(&terms, system, w0, wd0, 0.0, 0.0, 1.0);
        match factor(&terms, &m_only) {
            Ok(lu) => solve(&lu, &r),
            Err(_) => vec![0.0; n],
        }
    } else {
        vec![0.0; n]
    };

    let every = opts.every.max(1);
    let mut out = TransientResult {
        t: vec![0.0],
        speed: vec![w0],
        q: vec![system.dofs.expand(&q)],
        final_velocity: Vec::new(),
        factorisations: 0,
        steps,
    };
    let speed_scale = profile
        .speeds
        .iter()
        .fold(0.0f64, |m, s| m.max(s.abs()))
        .max(1.0);
    let mut frozen: Option<Frozen> = None;
    let mut rhs = vec![0.0; n];
    let mut tmp = vec![0.0; n];
    for k in 1..=steps {
        let t = k as f64 * dt;
        let (w, wd, _) = profile.at(t);
        load(model, system, profile, t, &gravity, &mut f);
        // rhs = f + M(a0 q + a2 v + a3 a) + C̃(a1 q + a4 v + a5 a)
        rhs.copy_from_slice(&f);
        for (c, (wc, wm)) in [([a0, a2, a3], (0.0, 1.0)), ([a1, a4, a5], (1.0, 0.0))] {
            for i in 0..n {
                tmp[i] = c[0] * q[i] + c[1] * v[i] + c[2] * a[i];
            }
            coo.apply(&weights(&terms, system, w, wd, 0.0, wc, wm), &tmp, &mut rhs);
        }
        let exact = weights(&terms, system, w, wd, 1.0, a1, a0);
        if frozen
            .as_ref()
            .is_none_or(|f| (f.speed - w).abs() > 1e-2 * speed_scale)
        {
            frozen = Some(Frozen {
                speed: w,
                lu: factor(&terms, &exact)?,
                weights: exact.clone(),
            });
            out.factorisations += 1;
        }
        // K_eff(t) = K_eff(t*) + ΔK: iterate x ← F⁻¹(rhs − ΔK·x), where F factors K_eff(t*).
        // The residual of the true equation after a pass is ΔK·(x_prev − x).
        let fz = frozen.as_ref().expect("set above");
        let delta = difference(&exact, &fz.weights);
        let mut x = solve(&fz.lu, &rhs);
        let scale = norm(&rhs).max(1e-300);
        let mut converged = delta.is_empty();
        let mut dx_prev = x.clone();
        for _ in 0..20 {
            if converged {
                break;
            }
            // r = ΔK (x_prev − x) with x_prev = 0 on the first pass, i.e. −ΔK x.
            let mut r = vec![0.0; n];
            coo.apply(&delta, &dx_prev, &mut r);
            if norm(&r) <= 1e-12 * scale {
                converged = true;
                break;
            }
            // x_new − x = −F⁻¹ r.
            let step = solve(&fz.lu, &r);
            for i in 0..n {
                x[i] -= step[i];
                dx_prev[i] = -step[i];
            }
        }
        if !converged {
            // Slow: refactorise at this step's matrices and solve exactly.
            let lu = factor(&terms, &exact)?;
            x = solve(&lu, &rhs);
            frozen = Some(Frozen {
                speed: w,
                lu,
                weights: exact,
            });
            out.factorisations += 1;
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::Unsupported(format!(
                "the integration diverged at t = {t} s (speed {w} rad/s)"
            )));
        }
        for i in 0..n {
            let a_new = a0 * (x[i] - q[i]) - a2 * v[i] - a3 * a[i];
            v[i] += dt * ((1.0 - gamma) * a[i] + gamma * a_new);
            a[i] = a_new;
            q[i] = x[i];
        }
        if k % every == 0 || k == steps {
            out.t.push(t);
            out.speed.push(w);
            out.q.push(system.dofs.expand(&q));
        }
    }
    out.final_velocity = v;
    Ok(out)
}
