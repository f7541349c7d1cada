//! Harmonic balance (SPEC §7): the periodic unbalance response of a model with cubic bearing
//! springs, with N harmonics of the rotor speed, nonlinear forces evaluated by alternating
//! frequency–time (AFT) transforms, Newton's method, and continuation up or down the speed
//! range so that jumps and their hysteresis show.
//!
//! The linear part is condensed onto the nonlinear coordinates: with the receptance
//! H_h = Z_h⁻¹ of harmonic h (Z_h = K̃ − (hω)²M + i·hω·C̃) and P the map from the free DOFs to
//! the bearings' relative displacements, the unknowns are the complex amplitudes y_h of those
//! coordinates and the equations are y_h = PᵀH_h F_h − PᵀH_h P·F̂_h(y), F̂_h the h-th harmonic
//! of the cubic forces k₃·d(t)³. Harmonics 1..N are kept (no constant term: the forcing is
//! synchronous and cubic springs are odd, so no static offset arises without gravity).

use faer::linalg::solvers::{Solve, SolveCore};
use faer::{Conj, Mat, c64};

use super::modes::SolveError;
use super::response::{Harmonic, Response, Terms};
use crate::assembly::{Sparse, System};
use crate::model::FeModel;

/// Sweep direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Increasing speed.
    Up,
    /// Decreasing speed.
    Down,
}

/// Options of [`harmonic_balance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicOptions {
    /// Harmonics of the rotor speed kept, 1..=N.
    pub harmonics: usize,
    /// Sweep direction (the continuation starts at that end).
    pub direction: Direction,
    /// Relative tolerance on the residual.
    pub tol: f64,
    /// Newton iterations per speed.
    pub max_iter: usize,
}

impl Default for HarmonicOptions {
    fn default() -> Self {
        Self {
            harmonics: 3,
            direction: Direction::Up,
            tol: 1e-10,
            max_iter: 60,
        }
    }
}

/// The result: the response at the speeds solved (in sweep order), and where Newton failed.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicResult {
    /// Harmonics 1..N at every speed that converged, as a frequency-domain response.
    pub response: Response,
    /// Newton iterations per speed.
    pub iterations: Vec<usize>,
    /// The first speed (rad/s) at which Newton did not converge; the sweep stops there.
    pub failed_at: Option<f64>,
}

/// One nonlinear coordinate: weights on the free DOFs and its cubic stiffness.
struct Coordinate {
    w: Vec<(usize, f64)>,
    k3: f64,
}

fn coordinates(model: &FeModel, system: &System) -> Vec<Coordinate> {
    let mut out = Vec::new();
    for b in &model.bearings {
        let Some(k3) = b.cubic else { continue };
        let frame = &model.rotors[b.rotor].frame;
        for (k, axis) in [frame.a, frame.b].iter().enumerate() {
            let mut w: Vec<(usize, f64)> = Vec::new();
            let mut add = |node: usize, sign: f64| {
                for (d, &e) in axis.iter().enumerate() {
                    if e == 0.0 {
                        continue;
                    }
                    for &(r, c) in &system.dofs.combos[node * 6 + d] {
                        match w.iter_mut().find(|(i, _)| *i == r) {
                            Some((_, v)) => *v += sign * e * c,
                            None => w.push((r, sign * e * c)),
                        }
                    }
                }
            };
            add(b.node, 1.0);
            if let Some(t) = b.to {
                add(t, -1.0);
            }
            w.retain(|(_, v)| *v != 0.0);
            if !w.is_empty() {
                out.push(Coordinate { w, k3: k3[k] });
            }
        }
    }
    out
}

/// The linear data of one speed: for each harmonic, Z_h⁻¹P and Z_h⁻¹F (n × (m+1)), and the
/// condensed PᵀZ_h⁻¹P, PᵀZ_h⁻¹F.
struct Linear {
    /// Per harmonic: n × (m + 1), columns Z⁻¹p_k then Z⁻¹F.
    x: Vec<Mat<c64>>,
    /// Per harmonic: m × m.
    hnn: Vec<Mat<c64>>,
    /// Per harmonic: m.
    lin: Vec<Vec<c64>>,
}

fn linear_at(
    terms: &Terms,
    system: &System,
    coords: &[Coordinate],
    omega_ref: f64,
    omega: f64,
    force: &[c64],
    harmonics: usize,
) -> Result<Linear, SolveError> {
    let n = system.dofs.n();
    let m = coords.len();
    let mut out = Linear {
        x: Vec::new(),
        hnn: Vec::new(),
        lin: Vec::new(),
    };
    for h in 1..=harmonics {
        let wh = h as f64 * omega;
        let (parts, _) = terms.weights(
            system,
            omega_ref,
            0.0,
            c64::new(1.0, 0.0),
            c64::new(0.0, wh),
            c64::new(-wh * wh, 0.0),
        );
        let refs: Vec<(&Sparse, c64)> = parts.iter().map(|&(i, w)| (&terms.pieces[i], w)).collect();
        let lu = terms.pattern.factor(&refs)?;
        let mut x = Mat::<c64>::zeros(n, m + 1);
        for (k, c) in coords.iter().enumerate() {
            for &(r, v) in &c.w {
                x[(r, k)] = c64::new(v, 0.0);
            }
        }
        if h == 1 {
            for (i, f) in force.iter().enumerate() {
                x[(i, m)] = *f;
            }
        }
        lu.solve_in_place_with_conj(Conj::No, x.as_mut());
        let mut hnn = Mat::<c64>::zeros(m, m);
        let mut lin = vec![c64::new(0.0, 0.0); m];
        for (k, c) in coords.iter().enumerate() {
            for &(r, v) in &c.w {
                for j in 0..m {
                    hnn[(k, j)] += x[(r, j)] * v;
                }
                lin[k] += x[(r, m)] * v;
            }
        }
        out.x.push(x);
        out.hnn.push(hnn);
        out.lin.push(lin);
    }
    Ok(out)
}

/// Harmonics 1..N of the cubic forces for coordinate amplitudes y[h][k] (AFT).
fn nonlinear_harmonics(coords: &[Coordinate], y: &[Vec<c64>], nt: usize, ks: f64) -> Vec<Vec<c64>> {
    let nh = y.len();
    let m = coords.len();
    let mut out = vec![vec![c64::new(0.0, 0.0); m]; nh];
    for s in 0..nt {
        let th = std::f64::consts::TAU * s as f64 / nt as f64;
        for (k, c) in coords.iter().enumerate() {
            let mut d = 0.0;
            for (h, yh) in y.iter().enumerate() {
                let e = c64::from_polar(1.0, (h + 1) as f64 * th);
                d += (yh[k] * e).re;
            }
            let f = ks * c.k3 * d * d * d;
            for (h, oh) in out.iter_mut().enumerate() {
                let e = c64::from_polar(1.0, -((h + 1) as f64) * th);
                oh[k] += e * (2.0 * f / nt as f64);
            }
        }
    }
    out
}

/// The residual g_h = y_h − lin_h + Hnn_h·F̂_h(y), flattened to reals.
fn residual(lin: &Linear, coords: &[Coordinate], y: &[Vec<c64>], nt: usize, ks: f64) -> Vec<f64> {
    let fh = nonlinear_harmonics(coords, y, nt, ks);
    let m = coords.len();
    let mut g = Vec::with_capacity(2 * m * y.len());
    for (h, (yh, fhh)) in y.iter().zip(&fh).enumerate() {
        for (k, yk) in yh.iter().enumerate() {
            let mut v = *yk - lin.lin[h][k];
            for (j, f) in fhh.iter().enumerate() {
                v += lin.hnn[h][(k, j)] * f;
            }
            g.push(v.re);
            g.push(v.im);
        }
    }
    g
}

fn unflatten(v: &[f64], nh: usize, m: usize) -> Vec<Vec<c64>> {
    (0..nh)
        .map(|h| {
            (0..m)
                .map(|k| c64::new(v[2 * (h * m + k)], v[2 * (h * m + k) + 1]))
                .collect()
        })
        .collect()
}

fn flatten(y: &[Vec<c64>]) -> Vec<f64> {
    y.iter()
        .flat_map(|yh| yh.iter().flat_map(|z| [z.re, z.im]))
        .collect()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Newton on the condensed equations from `x`; the iterations taken when it converges.
#[allow(clippy::too_many_arguments)]
fn newton(
    lin: &Linear,
    coords: &[Coordinate],
    x: &mut Vec<f64>,
    nh: usize,
    m: usize,
    nt: usize,
    scale: f64,
    ks: f64,
    opts: &HarmonicOptions,
) -> Option<usize> {
    let mut it = 0;
    while it <= opts.max_iter {
        let g = residual(lin, coords, &unflatten(x, nh, m), nt, ks);
        if norm(&g) <= opts.tol * scale * (1.0 + (m * nh) as f64).sqrt() {
            return Some(it);
        }
        it += 1;
        // Finite-difference Jacobian of the small condensed system.
        let dim = x.len();
        let mut jac = Mat::<f64>::zeros(dim, dim);
        for j in 0..dim {
            let h = 1e-7 * x[j].abs().max(scale);
            let mut xp = x.clone();
            xp[j] += h;
            let gp = residual(lin, coords, &unflatten(&xp, nh, m), nt, ks);
            for i in 0..dim {
                jac[(i, j)] = (gp[i] - g[i]) / h;
            }
        }
        let mut rhs = Mat::<f64>::zeros(dim, 1);
        for i in 0..dim {
            rhs[(i, 0)] = -g[i];
        }
        let dx = jac.partial_piv_lu().solve(&rhs);
        // Damped step: halve until the residual falls.
        let mut t = 1.0;
        let g0 = norm(&g);
        loop {
            let xt: Vec<f64> = (0..dim).map(|i| x[i] + t * dx[(i, 0)]).collect();
            let gt = norm(&residual(lin, coords, &unflatten(&xt, nh, m), nt, ks));
            if gt < g0 {
                *x = xt;
                break;
            }
            if t < 1e-6 {
                return None;
            }
            t *= 0.5;
        }
        if x.iter().any(|v| !v.is_finite()) {
            return None;
        }
    }
    None
}

/// What every speed's solve needs.
struct Ctx<'a> {
    model: &'a FeModel,
    system: &'a System,
    terms: &'a Terms,
    coords: &'a [Coordinate],
    nh: usize,
    nt: usize,
    opts: &'a HarmonicOptions,
}

impl Ctx<'_> {
    fn linear(&self, s: f64) -> Result<Linear, SolveError> {
        let forces = super::response::unbalance_forces_at(self.model, self.system, s);
        let (w, f_full) = forces
            .into_iter()
            .reduce(|(w, mut a), (_, b)| {
                a.iter_mut().zip(&b).for_each(|(x, y)| *x += *y);
                (w, a)
            })
            .expect("unbalances exist");
        let f = super::response::restrict(self.system, &f_full);
        linear_at(
            self.terms,
            self.system,
            self.coords,
            s,
            w.abs(),
            &f,
            self.nh,
        )
    }

    /// Newton from `prev` (continuation), then from scaled starts on both sides of it and of
    /// the linear solution, then by a homotopy in k₃ from the linear solution.
    fn solve(&self, lin: &Linear, prev: &[f64]) -> Option<(Vec<f64>, usize)> {
        let (nh, m, nt, opts) = (self.nh, self.coords.len(), self.nt, self.opts);
        let coords = self.coords;
        let scale = lin
            .lin
            .iter()
            .flatten()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
            .max(1e-300);
        let linear = flatten(&lin.lin);
        let mut starts = vec![prev.to_vec()];
        for f in [0.7, 1.5, 0.5, 2.0, 0.3, 3.0] {
            starts.push(prev.iter().map(|v| f * v).collect());
        }
        for f in [1.0, 0.5, 2.0, 0.25] {
            starts.push(linear.iter().map(|v| f * v).collect());
        }
        for mut x in starts {
            if let Some(k) = newton(lin, coords, &mut x, nh, m, nt, scale, 1.0, opts) {
                return Some((x, k));
            }
        }
        let mut x = linear;
        let mut it = 0;
        let mut ks: f64 = 0.0;
        let mut step: f64 = 0.05;
        while ks < 1.0 && step > 1e-4 {
            let target = (ks + step).min(1.0);
            let mut xt = x.clone();
            match newton(lin, coords, &mut xt, nh, m, nt, scale, target, opts) {
                Some(k) => {
                    it += k;
                    x = xt;
                    ks = target;
                    step *= 1.5;
                }
                None => step *= 0.5,
            }
        }
        (ks >= 1.0).then_some((x, it))
    }
}

/// Periodic unbalance response of the model with its cubic bearings at every speed of
/// `speeds` (rad/s, increasing), swept in `opts.direction`.
pub fn harmonic_balance(
    model: &FeModel,
    system: &System,
    speeds: &[f64],
    opts: &HarmonicOptions,
) -> Result<HarmonicResult, SolveError> {
    if opts.harmonics == 0 || opts.harmonics > 50 {
        return Err(SolveError::Unsupported(format!(
            "the number of harmonics must be 1 to 50 (got {})",
            opts.harmonics
        )));
    }
    if model.unbalances.is_empty() {
        return Err(SolveError::Unsupported(
            "the model has no unbalances ([[unbalances]] in the file)".into(),
        ));
    }
    let ratios: Vec<f64> = model
        .unbalances
        .iter()
        .map(|u| system.rotor_speeds[u.rotor].0)
        .collect();
    if ratios
        .iter()
        .any(|r| (r.abs() - ratios[0].abs()).abs() > 1e-12)
        || model
            .unbalances
            .iter()
            .any(|u| system.rotor_speeds[u.rotor].1 != 0.0)
    {
        return Err(SolveError::Unsupported(
            "harmonic balance needs every unbalanced rotor at the same speed".into(),
        ));
    }
    let coords = coordinates(model, system);
    let terms = Terms::new(system)?;
    let m = coords.len();
    let nh = opts.harmonics;
    // Enough samples for the third power of N harmonics without aliasing.
    let nt = 6 * nh + 2;
    let mut order: Vec<f64> = speeds.to_vec();
    if opts.direction == Direction::Down {
        order.reverse();
    }
    let mut axis = Vec::new();
    let mut harmonics = Vec::new();
    let mut iterations = Vec::new();
    let mut failed_at = None;
    let mut clamped: Vec<String> = Vec::new();
    let mut y = vec![vec![c64::new(0.0, 0.0); m]; nh];
    let ctx = Ctx {
        model,
        system,
        terms: &terms,
        coords: &coords,
        nh,
        nt,
        opts,
    };
    for (idx, &s) in order.iter().enumerate() {
        let lin = ctx.linear(s)?;
        for c in Terms::bearing_coefs(system, s).1 {
            if !clamped.contains(&c) {
                clamped.push(c);
            }
        }
        let mut found = ctx.solve(&lin, &flatten(&y));
        if found.is_none() && idx > 0 {
            // Past a fold of the branch followed so far there is no nearby solution: the
            // response jumps. The branch it jumps to is the one a sweep from the other end of
            // the range arrives on, so run that sweep up to this speed.
            let mut yy = flatten(&vec![vec![c64::new(0.0, 0.0); m]; nh]);
            let mut ok = true;
            for &t in order
                .iter()
                .rev()
                .take_while(|&&t| t != s)
                .chain(std::iter::once(&s))
            {
                let l = ctx.linear(t)?;
                match ctx.solve(&l, &yy) {
                    Some((x, _)) => yy = x,
                    None => {
                        ok = false;
                        break;
                    }
                }
            }
            if ok {
                found = ctx.solve(&lin, &yy);
            }
        }
        let Some((x, it)) = found else {
            failed_at = Some(s);
            break;
        };
        let omega = system.rotor_speed(model.unbalances[0].rotor, s).abs();
        y = unflatten(&x, nh, m);
        // Full response: q_h = Z_h⁻¹F_h − Z_h⁻¹P·F̂_h.
        let fh = nonlinear_harmonics(&coords, &y, nt, 1.0);
        let n = system.dofs.n();
        let mut hs = Vec::with_capacity(nh);
        for (h, (xm, fhh)) in lin.x.iter().zip(&fh).enumerate() {
            let q: Vec<c64> = (0..n)
                .map(|i| {
                    let mut v = if h == 0 {
                        xm[(i, m)]
                    } else {
                        c64::new(0.0, 0.0)
                    };
                    for (j, f) in fhh.iter().enumerate() {
                        v -= xm[(i, j)] * f;
                    }
                    v
                })
                .collect();
            hs.push(Harmonic {
                omega: (h + 1) as f64 * omega,
                q: system.dofs.expand(&q),
            });
        }
        axis.push(s);
        harmonics.push(hs);
        iterations.push(it);
    }
    Ok(HarmonicResult {
        response: Response {
            axis,
            harmonics,
            clamped_bearings: clamped,
        },
        iterations,
        failed_at,
    })
}

/// The largest |q(t)| of one full DOF over a period of a harmonic response.
pub fn peak_over_period(harmonics: &[Harmonic], dof: usize) -> f64 {
    let nt = 64 * harmonics.len().max(1);
    let w1 = harmonics.first().map_or(1.0, |h| h.omega).max(1e-300);
    (0..nt)
        .map(|s| {
            let th = std::f64::consts::TAU * s as f64 / nt as f64;
            harmonics
                .iter()
                .map(|h| (h.q[dof] * c64::from_polar(1.0, h.omega / w1 * th)).re)
                .sum::<f64>()
                .abs()
        })
        .fold(0.0, f64::max)
}
