//! Rotor mass properties, as Nastran prints them: mass, centre of gravity, Ip and Id.

use crate::assembly::System;
use crate::geom::{cross, sub};
use crate::model::FeModel;

/// Mass properties of one rotor, from its assembled mass matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct RotorSummary {
    /// Rotor name.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of gravity, m.
    pub cg: [f64; 3],
    /// Polar moment of inertia about the spin axis, kg·m².
    pub ip: f64,
    /// Diametral moment of inertia about a transverse axis through the CG, kg·m².
    pub id: f64,
    /// Axial length from the first to the last node, m.
    pub length: f64,
    /// Node count.
    pub nodes: usize,
    /// Shaft element count.
    pub elements: usize,
    /// Speed ratio and offset (rad/s).
    pub speed: (f64, f64),
}

fn quad(system: &System, f: &[f64]) -> f64 {
    let a = &system.m_full;
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    let mut s = 0.0;
    for j in 0..f.len() {
        if f[j] == 0.0 {
            continue;
        }
        for p in cp[j]..cp[j + 1] {
            s += f[ri[p]] * v[p] * f[j];
        }
    }
    s
}

/// Mass properties of every rotor. Rigid motions of the rotor's nodes are weighed with the
/// consistent mass matrix, so shaft rotary inertia and disks are both counted exactly.
pub fn rotor_summaries(model: &FeModel, system: &System) -> Vec<RotorSummary> {
    let nf = system.dofs.n_full;
    model
        .rotors
        .iter()
        .enumerate()
        .map(|(ri, r)| {
            let (a, e) = (r.frame.a, r.frame.e);
            let origin = model.nodes[r.nodes[0]].pos;
            // Rigid field: translation t plus rotation w about an axis through point p.
            let field = |t: [f64; 3], w: [f64; 3], p: [f64; 3]| -> Vec<f64> {
                let mut f = vec![0.0; nf];
                for &ni in &r.nodes {
                    let x = model.nodes[ni].pos;
                    let c = cross(w, sub(x, p));
                    for k in 0..3 {
                        f[ni * 6 + k] = t[k] + c[k];
                        f[ni * 6 + 3 + k] = w[k];
                    }
                }
                f
            };
            let zero = [0.0; 3];
            let mass = quad(system, &field(a, zero, origin));
            let at = |s: f64| {
                [
                    origin[0] + e[0] * s,
                    origin[1] + e[1] * s,
                    origin[2] + e[2] * s,
                ]
            };
            // I(s) about the transverse axis a through origin + s·e is I0 − 2sS1 + s²m.
            let i0 = quad(system, &field(zero, a, at(0.0)));
            let i1 = quad(system, &field(zero, a, at(1.0)));
            let s1 = 0.5 * (i0 + mass - i1);
            let s_cg = if mass > 0.0 { s1 / mass } else { 0.0 };
            let id = if mass > 0.0 { i0 - s1 * s1 / mass } else { 0.0 };
            let ip = quad(system, &field(zero, e, origin));
            let last = model.nodes[*r.nodes.last().unwrap_or(&r.nodes[0])].pos;
            let length = (0..3)
                .map(|k| (last[k] - origin[k]) * e[k])
                .sum::<f64>()
                .abs();
            RotorSummary {
                name: r.name.clone(),
                mass,
                cg: at(s_cg),
                ip,
                id,
                length,
                nodes: r.nodes.len(),
                elements: model.shafts.iter().filter(|s| s.rotor == ri).count(),
                speed: (r.speed_ratio, r.speed_offset),
            }
        })
        .collect()
}
