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

use super::modes::{SolveError, Whirl, classify};
use crate::assembly::{Sparse, System, dense};
use crate::eigen::{self, EigenError};
use crate::model::FeModel;

/// One critical speed.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalSpeed {
    /// Excitation order n.
    pub order: f64,
    /// Critical (reference) speed Re Ω, rad/s.
    pub speed: f64,
    /// Damping ratio Im Ω / |Ω| of the synchronous root.
    pub zeta: f64,
    /// Whirl label of the critical mode shape.
    pub whirl: Whirl,
}

fn add_scaled(dst: &mut Mat<c64>, a: &Sparse, s: c64) {
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            dst[(ri[p], j)] += s * v[p];
        }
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
    // Companion pencil in Ω̂ = Ω/s: [[0, I], [−A0/s², −A1/s]] x = Ω̂ [[I, 0], [0, A2]] x.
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

/// Critical speeds for each order (1 = unbalance) up to `max_speed` (rad/s), lowest first.
/// Roots with ζ ≥ 1 (not a resonance) are left out.
pub fn critical_speeds(
    model: &FeModel,
    system: &System,
    orders: &[f64],
    max_speed: f64,
) -> Result<Vec<CriticalSpeed>, SolveError> {
    let mut out = Vec::new();
    let has_tables = system.bearing_tables.iter().any(|b| b.speeds.len() > 1);
    for &order in orders {
        let roots = synchronous_roots(system, order, 0.0)?;
        for (mut w, mut q) in roots {
            if w.re <= 1e-9 || w.re.is_nan() {
                continue;
            }
            if has_tables {
                // Fixed point: bearings read at the root's own speed.
                for _ in 0..30 {
                    let again = synchronous_roots(system, order, w.re)?;
                    let Some((w2, q2)) = again
                        .into_iter()
                        .filter(|r| r.0.re > 0.0)
                        .min_by(|x, y| (x.0 - w).norm().total_cmp(&(y.0 - w).norm()))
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
            let full = system.dofs.expand(&q);
            let (whirl, _, _) = classify(model, system, &full, 1e-6);
            out.push(CriticalSpeed {
                order,
                speed: w.re,
                zeta,
                whirl,
            });
        }
    }
    out.sort_by(|a, b| {
        a.order
            .total_cmp(&b.order)
            .then(a.speed.total_cmp(&b.speed))
    });
    Ok(out)
}
