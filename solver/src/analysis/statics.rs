//! Static deflection under gravity, with bearing reactions.

use faer::Mat;

use super::modes::SolveError;
use crate::assembly::{System, Target, bearing_local, dense, rotation};
use crate::model::FeModel;

/// The force and moment a bearing exerts on its rotor node, global axes.
#[derive(Debug, Clone, PartialEq)]
pub struct BearingReaction {
    /// Bearing name.
    pub name: String,
    /// Force on the rotor, N.
    pub force: [f64; 3],
    /// Moment on the rotor, N·m.
    pub moment: [f64; 3],
}

/// Static result.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticResult {
    /// Displacement of every node (ux uy uz rx ry rz), m and rad.
    pub displacement: Vec<[f64; 6]>,
    /// Bearing reactions, in model order.
    pub reactions: Vec<BearingReaction>,
}

/// The gravity load on the free DOFs: f = Tᵀ·M_full·g.
pub(crate) fn gravity_load(model: &FeModel, system: &System) -> Vec<f64> {
    let nf = system.dofs.n_full;
    let g_full: Vec<f64> = (0..nf)
        .map(|i| if i % 6 < 3 { model.gravity[i % 6] } else { 0.0 })
        .collect();
    let mut f_full = vec![0.0; nf];
    let a = &system.m_full;
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    for j in 0..nf {
        for p in cp[j]..cp[j + 1] {
            f_full[ri[p]] += v[p] * g_full[j];
        }
    }
    let mut f = vec![0.0; system.dofs.n()];
    for (fi, combo) in system.dofs.combos.iter().enumerate() {
        for &(r, w) in combo {
            f[r] += w * f_full[fi];
        }
    }
    f
}

/// Solves K q = f_g at zero speed, where f_g = M·g on every node's translations.
///
/// A model that is free in some direction (e.g. axially) is fine as long as gravity has no
/// component along that freedom; the solve uses the pseudo-inverse and checks equilibrium.
pub fn static_gravity(model: &FeModel, system: &System) -> Result<StaticResult, SolveError> {
    let n = system.dofs.n();
    if n == 0 {
        return Err(SolveError::NoDofs);
    }
    if n > crate::eigen::MAX_DENSE_DOFS {
        return Err(crate::eigen::EigenError::TooLarge(n).into());
    }
    let load = gravity_load(model, system);
    let mut f = Mat::<f64>::zeros(n, 1);
    for (r, v) in load.iter().enumerate() {
        f[(r, 0)] = *v;
    }
    let sm = system.at_speed(0.0);
    let k = dense(&sm.k);
    let svd = k
        .svd()
        .map_err(|_| SolveError::Unsupported("the static solve did not converge".into()))?;
    let (u, s, v) = (svd.U(), svd.S().column_vector(), svd.V());
    let smax = (0..n).map(|i| s[i]).fold(0.0, f64::max);
    let utf = u.transpose() * &f;
    let mut y = Mat::<f64>::zeros(n, 1);
    for i in 0..n {
        if s[i] > 1e-10 * smax {
            y[(i, 0)] = utf[(i, 0)] / s[i];
        }
    }
    // Gravity must have no component along a free (null-space) direction of K.
    let along_free = (0..n)
        .filter(|&i| s[i] <= 1e-10 * smax)
        .map(|i| utf[(i, 0)].abs())
        .fold(0.0, f64::max);
    if along_free > 1e-8 * f.norm_l2().max(f64::MIN_POSITIVE) {
        return Err(SolveError::Unsupported(
            "gravity pushes the model along a direction nothing supports (a rigid-body freedom); add a support or change `gravity`".into(),
        ));
    }
    let q = v * &y;
    let qv: Vec<f64> = (0..n).map(|i| q[(i, 0)]).collect();
    let full = system.dofs.expand(&qv);
    let displacement: Vec<[f64; 6]> = full
        .chunks(6)
        .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]])
        .collect();

    let reactions = model
        .bearings
        .iter()
        .map(|b| {
            let (coefs, _) = b.coefs_at(model.rotors[b.rotor].speed(0.0).abs());
            let t = rotation(&model.rotors[b.rotor].frame.rotation(), 1);
            let kl = bearing_local(&coefs, Target::K);
            let kg = t.transpose() * &kl * &t;
            let d = Mat::<f64>::from_fn(6, 1, |i, _| {
                displacement[b.node][i] - b.to.map_or(0.0, |o| displacement[o][i])
            });
            let r = -(&kg * &d);
            BearingReaction {
                name: b.name.clone(),
                force: [r[(0, 0)], r[(1, 0)], r[(2, 0)]],
                moment: [r[(3, 0)], r[(4, 0)], r[(5, 0)]],
            }
        })
        .collect();
    Ok(StaticResult {
        displacement,
        reactions,
    })
}
