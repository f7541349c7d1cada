//! Assembly: DOF numbering (fixed DOFs removed, rigid-link slaves expressed through their
//! masters) and the sparse system matrices.
//!
//! Everything that does not depend on speed is integrated once here; a speed only scales the
//! per-rotor gyroscopic and circulatory matrices and re-reads the bearing tables
//! ([`System::at_speed`]).

use faer::Mat;
use faer::sparse::{SparseColMat, Triplet};

use crate::elements::{self, BeamProps};
use crate::geom::{distance, sub};
use crate::model::{Bearing, FeModel, RotorFrame};

/// A sparse real matrix on reduced DOFs.
pub type Sparse = SparseColMat<usize, f64>;

/// How full DOFs (6 per node) map onto the reduced (independent) DOFs.
#[derive(Debug, Clone)]
pub struct DofMap {
    /// Full DOF count.
    pub n_full: usize,
    /// For each full DOF, the reduced DOFs and weights it is made of (empty when fixed).
    pub combos: Vec<Vec<(usize, f64)>>,
    /// For each reduced DOF, the full DOF it is.
    pub free_to_full: Vec<usize>,
}

impl DofMap {
    /// Numbers the DOFs of a model.
    pub fn new(model: &FeModel) -> Self {
        let n_full = model.full_dofs();
        let mut slave_of = vec![None; model.nodes.len()];
        for l in &model.links {
            slave_of[l.slave] = Some(l.master);
        }
        let mut combos = vec![Vec::new(); n_full];
        let mut free_to_full = Vec::new();
        for (ni, node) in model.nodes.iter().enumerate() {
            if slave_of[ni].is_some() {
                continue;
            }
            for d in 0..6 {
                if !node.fixed[d] {
                    combos[ni * 6 + d] = vec![(free_to_full.len(), 1.0)];
                    free_to_full.push(ni * 6 + d);
                }
            }
        }
        // Rigid link: u_s = u_m + θ_m × (x_s − x_m), θ_s = θ_m.
        for l in &model.links {
            let d = sub(model.nodes[l.slave].pos, model.nodes[l.master].pos);
            let m = |k: usize| l.master * 6 + k;
            let terms: [Vec<(usize, f64)>; 6] = [
                vec![(m(0), 1.0), (m(4), d[2]), (m(5), -d[1])],
                vec![(m(1), 1.0), (m(5), d[0]), (m(3), -d[2])],
                vec![(m(2), 1.0), (m(3), d[1]), (m(4), -d[0])],
                vec![(m(3), 1.0)],
                vec![(m(4), 1.0)],
                vec![(m(5), 1.0)],
            ];
            for (k, t) in terms.iter().enumerate() {
                let mut c: Vec<(usize, f64)> = Vec::new();
                for &(full, w) in t {
                    if w != 0.0 {
                        c.extend(combos[full].iter().map(|&(r, v)| (r, v * w)));
                    }
                }
                combos[l.slave * 6 + k] = c;
            }
        }
        Self {
            n_full,
            combos,
            free_to_full,
        }
    }

    /// Reduced DOF count.
    pub fn n(&self) -> usize {
        self.free_to_full.len()
    }

    /// Expands a reduced vector to all full DOFs.
    pub fn expand<
        T: Copy + Default + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
    >(
        &self,
        q: &[T],
    ) -> Vec<T> {
        self.combos
            .iter()
            .map(|c| c.iter().fold(T::default(), |acc, &(r, w)| acc + q[r] * w))
            .collect()
    }
}

/// Triplets on reduced DOFs.
#[derive(Default, Clone)]
struct Accum(Vec<Triplet<usize, usize, f64>>);

impl Accum {
    /// Adds `s·mat` acting on the listed full DOFs.
    fn add(&mut self, map: &DofMap, full: &[usize], mat: &Mat<f64>, s: f64) {
        for (i, &fi) in full.iter().enumerate() {
            for (j, &fj) in full.iter().enumerate() {
                let v = mat[(i, j)] * s;
                if v == 0.0 {
                    continue;
                }
                for &(ri, wi) in &map.combos[fi] {
                    for &(rj, wj) in &map.combos[fj] {
                        self.0.push(Triplet::new(ri, rj, v * wi * wj));
                    }
                }
            }
        }
    }

    fn build(&self, n: usize) -> Sparse {
        // Triplets always lie inside n×n, so construction cannot fail.
        SparseColMat::try_new_from_triplets(n, n, &self.0).unwrap_or_else(|_| {
            SparseColMat::try_new_from_triplets(n, n, &[]).expect("empty matrix")
        })
    }
}

/// Full-DOF triplets (for the unreduced mass matrix used by energy shares).
fn add_full(acc: &mut Vec<Triplet<usize, usize, f64>>, full: &[usize], mat: &Mat<f64>) {
    for (i, &fi) in full.iter().enumerate() {
        for (j, &fj) in full.iter().enumerate() {
            if mat[(i, j)] != 0.0 {
                acc.push(Triplet::new(fi, fj, mat[(i, j)]));
            }
        }
    }
}

/// The speed-dependent matrices of one rotor, per rad/s of its own speed.
#[derive(Debug, Clone)]
pub struct RotorMatrices {
    /// Gyroscopic matrix G_j (skew-symmetric).
    pub g: Sparse,
    /// Circulatory matrix Kc_j of internal damping.
    pub kc: Sparse,
}

/// Which system matrix a bearing coefficient stamps into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Mass.
    M,
    /// Damping.
    C,
    /// Stiffness.
    K,
}

/// Reduced (row, column, weight) entries of one unit bearing coefficient.
pub type UnitStamp = Vec<(usize, usize, f64)>;

/// One bearing's contribution: for each coefficient, the reduced triplets of a unit value.
#[derive(Debug, Clone)]
pub struct BearingStamp {
    /// Index into the model's bearings.
    pub bearing: usize,
    /// (coefficient index, target, reduced triplets per unit coefficient).
    pub parts: Vec<(usize, Target, UnitStamp)>,
}

/// System matrices at one speed.
#[derive(Debug, Clone)]
pub struct SpeedMatrices {
    /// Reference speed, rad/s.
    pub omega_ref: f64,
    /// Mass.
    pub m: Sparse,
    /// C + Σ Ω_j G_j + bearing damping.
    pub c: Sparse,
    /// K + Σ Ω_j Kc_j + bearing stiffness.
    pub k: Sparse,
    /// Names of bearings whose tables were read outside their speed range.
    pub clamped_bearings: Vec<String>,
}

/// An assembled model.
#[derive(Debug, Clone)]
pub struct System {
    /// DOF numbering.
    pub dofs: DofMap,
    /// Mass without bearings (reduced).
    pub m: Sparse,
    /// Stationary damping without bearings (incl. Rayleigh and the C_r of internal damping).
    pub c: Sparse,
    /// Stiffness without bearings.
    pub k: Sparse,
    /// Per rotor G_j and Kc_j.
    pub rotors: Vec<RotorMatrices>,
    /// Bearing stamps.
    pub bearings: Vec<BearingStamp>,
    /// Mass on full DOFs, for energy shares.
    pub m_full: Sparse,
    /// Bearings copied from the model (tables are read at every speed).
    pub bearing_tables: Vec<Bearing>,
    /// Per rotor (ratio, offset).
    pub rotor_speeds: Vec<(f64, f64)>,
    /// Groups of reduced DOFs that no matrix term couples at any speed (typically the lateral,
    /// the axial and the torsional motion of rotors on ordinary bearings), each sorted, in
    /// order of their first DOF. The eigenproblem splits into one problem per group.
    pub blocks: Vec<Vec<usize>>,
    /// Full DOFs (node·6 + ux..rz) that no mass, damping, stiffness, gyroscopic or bearing
    /// term reaches, held fixed as Nastran's AUTOSPC does (the rotations of a pedestal node
    /// with translational springs only): left free they make the pencil singular at every λ,
    /// and every eigenvalue meaningless.
    pub auto_fixed: Vec<usize>,
}

/// Connected components of the coupling graph of the given terms (entries of exact zero do
/// not couple).
fn dof_blocks(n: usize, mats: &[&Sparse], stamps: &[&UnitStamp]) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let join = |p: &mut Vec<usize>, a: usize, b: usize| {
        let (ra, rb) = (root(p, a), root(p, b));
        if ra != rb {
            p[ra.max(rb)] = ra.min(rb);
        }
    };
    for a in mats {
        let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
        for j in 0..a.ncols() {
            for p in cp[j]..cp[j + 1] {
                if v[p] != 0.0 {
                    join(&mut parent, ri[p], j);
                }
            }
        }
    }
    for st in stamps {
        for &(i, j, w) in st.iter() {
            if w != 0.0 {
                join(&mut parent, i, j);
            }
        }
    }
    let mut index = vec![usize::MAX; n];
    let mut blocks: Vec<Vec<usize>> = Vec::new();
    for i in 0..n {
        let r = root(&mut parent, i);
        if index[r] == usize::MAX {
            index[r] = blocks.len();
            blocks.push(Vec::new());
        }
        blocks[index[r]].push(i);
    }
    blocks
}

/// Reduced DOFs that no term of `mats` or `stamps` reaches (every entry of their row and
/// column exactly zero), ascending.
fn untouched(n: usize, mats: &[&Sparse], stamps: &[&UnitStamp]) -> Vec<usize> {
    let mut touched = vec![false; n];
    for a in mats {
        let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
        for j in 0..a.ncols() {
            for p in cp[j]..cp[j + 1] {
                if v[p] != 0.0 {
                    touched[ri[p]] = true;
                    touched[j] = true;
                }
            }
        }
    }
    for st in stamps {
        for &(i, j, w) in st.iter() {
            if w != 0.0 {
                touched[i] = true;
                touched[j] = true;
            }
        }
    }
    (0..n).filter(|&i| !touched[i]).collect()
}

/// The submatrix of `a` on the sorted DOF list `idx` (`pos[i]` is i's place in `idx`, or
/// `usize::MAX`). A sorted list keeps each column's rows in order, so the columns are copied
/// straight over.
pub fn restrict(a: &Sparse, idx: &[usize], pos: &[usize]) -> Sparse {
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    let mut col_ptr = Vec::with_capacity(idx.len() + 1);
    let mut row_idx = Vec::new();
    let mut val = Vec::new();
    col_ptr.push(0);
    for &j in idx {
        for p in cp[j]..cp[j + 1] {
            let il = pos[ri[p]];
            if il != usize::MAX {
                row_idx.push(il);
                val.push(v[p]);
            }
        }
        col_ptr.push(row_idx.len());
    }
    let sym = faer::sparse::SymbolicSparseColMat::new_checked(
        idx.len(),
        idx.len(),
        col_ptr,
        None,
        row_idx,
    );
    SparseColMat::new(sym, val)
}

/// 6×6 (or 12×12) rotation: rows of `r` are local axes; q_local = T·q_global.
pub fn rotation(r: &[[f64; 3]; 3], nodes: usize) -> Mat<f64> {
    let n = 6 * nodes;
    Mat::from_fn(
        n,
        n,
        |i, j| {
            if i / 3 == j / 3 { r[i % 3][j % 3] } else { 0.0 }
        },
    )
}

fn to_global(local: &Mat<f64>, t: &Mat<f64>) -> Mat<f64> {
    t.transpose() * local * t
}

pub fn node_dofs(nodes: &[usize]) -> Vec<usize> {
    nodes
        .iter()
        .flat_map(|&n| (0..6).map(move |d| n * 6 + d))
        .collect()
}

/// ½·[[0, 1], [−1, 0]] on the lateral translation and rotation pairs of each node (rotor
/// frame, spin about local z): Kc = S·C_r + C_r·S (SPEC §2).
fn spin_s(nodes: usize) -> Mat<f64> {
    let mut s = Mat::zeros(6 * nodes, 6 * nodes);
    for k in 0..nodes {
        for (a, b) in [(0, 1), (3, 4)] {
            s[(6 * k + a, 6 * k + b)] = 0.5;
            s[(6 * k + b, 6 * k + a)] = -0.5;
        }
    }
    s
}

/// Local matrices of a shaft element (see [`elements::shaft_props`]).
fn shaft_local(model: &FeModel, e: &crate::model::ShaftElement) -> elements::BeamMatrices {
    let r = &model.rotors[e.rotor];
    let len = distance(model.nodes[e.nodes[1]].pos, model.nodes[e.nodes[0]].pos);
    let props: BeamProps = elements::shaft_props(e, len, r.shear, r.rotary_inertia);
    elements::beam_matrices(&props)
}

impl System {
    /// Assembles a model.
    pub fn assemble(model: &FeModel) -> Self {
        let dofs = DofMap::new(model);
        let n = dofs.n();
        let (mut m, mut c, mut k) = (Accum::default(), Accum::default(), Accum::default());
        let mut m_full = Vec::new();
        let mut rot: Vec<(Accum, Accum)> = vec![Default::default(); model.rotors.len()];

        for e in &model.shafts {
            let r = &model.rotors[e.rotor];
            let t = rotation(&r.frame.rotation(), 2);
            let mats = shaft_local(model, e);
            let full = node_dofs(&e.nodes);
            let (kg, mg) = (to_global(&mats.k, &t), to_global(&mats.m, &t));
            k.add(&dofs, &full, &kg, 1.0);
            m.add(&dofs, &full, &mg, 1.0);
            add_full(&mut m_full, &full, &mg);
            c.add(&dofs, &full, &mg, r.rayleigh.alpha);
            c.add(&dofs, &full, &kg, r.rayleigh.beta);
            if r.gyroscopic {
                rot[e.rotor]
                    .0
                    .add(&dofs, &full, &to_global(&mats.g, &t), 1.0);
            }
            if r.internal_beta > 0.0 {
                // Rotating viscous damping C_r = β·K_shaft: stationary part into C, circulatory
                // part per unit speed into Kc.
                let cr = &mats.k * r.internal_beta;
                let s = spin_s(2);
                let kc = &s * &cr + &cr * &s;
                c.add(&dofs, &full, &to_global(&cr, &t), 1.0);
                rot[e.rotor].1.add(&dofs, &full, &to_global(&kc, &t), 1.0);
            }
        }

        for d in &model.disks {
            let r = &model.rotors[d.rotor];
            let t = rotation(&r.frame.rotation(), 1);
            let mut ml = Mat::zeros(6, 6);
            for i in 0..3 {
                ml[(i, i)] = d.m;
            }
            ml[(3, 3)] = d.id;
            ml[(4, 4)] = d.id;
            ml[(5, 5)] = d.ip;
            let full = node_dofs(&[d.node]);
            let mg = to_global(&ml, &t);
            m.add(&dofs, &full, &mg, 1.0);
            add_full(&mut m_full, &full, &mg);
            c.add(&dofs, &full, &mg, r.rayleigh.alpha);
            if r.gyroscopic {
                let mut gl = Mat::zeros(6, 6);
                gl[(3, 4)] = d.ip;
                gl[(4, 3)] = -d.ip;
                rot[d.rotor].0.add(&dofs, &full, &to_global(&gl, &t), 1.0);
            }
        }

        for pm in &model.masses {
            let mut mg = Mat::zeros(6, 6);
            for i in 0..3 {
                mg[(i, i)] = pm.m;
                mg[(i + 3, i + 3)] = pm.inertia[i];
            }
            let full = node_dofs(&[pm.node]);
            m.add(&dofs, &full, &mg, 1.0);
            add_full(&mut m_full, &full, &mg);
            let alpha = match model.nodes[pm.node].rotor {
                Some(r) => model.rotors[r].rayleigh.alpha,
                None => model.stator_rayleigh.alpha,
            };
            c.add(&dofs, &full, &mg, alpha);
        }

        for d in &model.internal_dampers {
            let r = &model.rotors[d.rotor];
            let t = rotation(&r.frame.rotation(), 1);
            let mut cl = Mat::zeros(6, 6);
            cl[(0, 0)] = d.c;
            cl[(1, 1)] = d.c;
            let s = spin_s(1);
            let kc = &s * &cl + &cl * &s;
            let full = node_dofs(&[d.node]);
            c.add(&dofs, &full, &to_global(&cl, &t), 1.0);
            rot[d.rotor].1.add(&dofs, &full, &to_global(&kc, &t), 1.0);
        }

        let sr = model.stator_rayleigh;
        for f in &model.frames {
            let len = distance(model.nodes[f.nodes[1]].pos, model.nodes[f.nodes[0]].pos);
            let props = BeamProps {
                length: len,
                e: f.material.e,
                g: f.material.g,
                rho: f.material.rho,
                area: f.area,
                ix: f.ix,
                iy: f.iy,
                j: f.j,
                phi_x: 0.0,
                phi_y: 0.0,
                rotary_inertia: true,
            };
            let mats = elements::beam_matrices(&props);
            let t = rotation(&f.rotation, 2);
            let full = node_dofs(&f.nodes);
            let (kg, mg) = (to_global(&mats.k, &t), to_global(&mats.m, &t));
            k.add(&dofs, &full, &kg, 1.0);
            m.add(&dofs, &full, &mg, 1.0);
            add_full(&mut m_full, &full, &mg);
            c.add(&dofs, &full, &mg, sr.alpha);
            c.add(&dofs, &full, &kg, sr.beta);
        }

        for s in &model.springs {
            let (ks, cs) = (relative(&s.k), relative(&s.c));
            let (kl, cl, full) = match s.to {
                Some(to) => (ks, cs, node_dofs(&[s.from, to])),
                None => (diag6(&s.k), diag6(&s.c), node_dofs(&[s.from])),
            };
            k.add(&dofs, &full, &kl, 1.0);
            c.add(&dofs, &full, &cl, 1.0);
            c.add(&dofs, &full, &kl, sr.beta);
        }

        let bearings: Vec<BearingStamp> = model
            .bearings
            .iter()
            .enumerate()
            .map(|(bi, b)| bearing_stamp(model, &dofs, bi, b))
            .collect();

        let rotors: Vec<RotorMatrices> = rot
            .iter()
            .map(|(g, kc)| RotorMatrices {
                g: g.build(n),
                kc: kc.build(n),
            })
            .collect();
        let nf = dofs.n_full;
        let m_full = SparseColMat::try_new_from_triplets(nf, nf, &m_full)
            .expect("full-DOF triplets lie inside the matrix");
        let (m, c, k) = (m.build(n), c.build(n), k.build(n));
        let mut mats: Vec<&Sparse> = vec![&m, &c, &k];
        for r in &rotors {
            mats.push(&r.g);
            mats.push(&r.kc);
        }
        let stamps: Vec<&UnitStamp> = bearings
            .iter()
            .flat_map(|b: &BearingStamp| b.parts.iter().map(|p| &p.2))
            .collect();
        let empty = untouched(n, &mats, &stamps);
        if !empty.is_empty() {
            let mut held = model.clone();
            let auto_fixed: Vec<usize> = empty.iter().map(|&i| dofs.free_to_full[i]).collect();
            for &f in &auto_fixed {
                held.nodes[f / 6].fixed[f % 6] = true;
            }
            let mut system = System::assemble(&held);
            system.auto_fixed = auto_fixed;
            return system;
        }
        let blocks = dof_blocks(n, &mats, &stamps);
        Self {
            auto_fixed: Vec::new(),
            blocks,
            m,
            c,
            k,
            rotors,
            bearings,
            m_full,
            bearing_tables: model.bearings.clone(),
            rotor_speeds: model
                .rotors
                .iter()
                .map(|r| (r.speed_ratio, r.speed_offset))
                .collect(),
            dofs,
        }
    }

    /// Speed of rotor `j` at reference speed `omega_ref`, rad/s.
    pub fn rotor_speed(&self, j: usize, omega_ref: f64) -> f64 {
        let (ratio, offset) = self.rotor_speeds[j];
        offset + ratio * omega_ref
    }

    /// M, C, K with the bearings read at reference speed `omega_ref` but without any rotor
    /// speed terms (G, Kc): the parts from which the synchronous problem is built.
    pub fn at_speed_bearings_only(&self, omega_ref: f64) -> SpeedMatrices {
        self.speed_matrices(omega_ref, false)
    }

    /// The system matrices at a reference speed (SPEC §2): M, C̃ = C + Σ Ω_j G_j (+ bearings),
    /// K̃ = K + Σ Ω_j Kc_j (+ bearings).
    pub fn at_speed(&self, omega_ref: f64) -> SpeedMatrices {
        self.speed_matrices(omega_ref, true)
    }

    fn speed_matrices(&self, omega_ref: f64, rotor_terms: bool) -> SpeedMatrices {
        let n = self.dofs.n();
        let m = [(&self.m, 1.0)];
        let mut c: Vec<(&Sparse, f64)> = vec![(&self.c, 1.0)];
        let mut k: Vec<(&Sparse, f64)> = vec![(&self.k, 1.0)];
        for (j, r) in self.rotors.iter().enumerate() {
            let w = self.rotor_speed(j, omega_ref);
            if rotor_terms && w != 0.0 {
                c.push((&r.g, w));
                k.push((&r.kc, w));
            }
        }
        let mut clamped = Vec::new();
        let mut extra: [Vec<(usize, usize, f64)>; 3] = Default::default();
        for st in &self.bearings {
            let b = &self.bearing_tables[st.bearing];
            let (coefs, outside) = b.coefs_at(self.rotor_speed(b.rotor, omega_ref).abs());
            if outside {
                clamped.push(b.name.clone());
            }
            for (ci, target, trips) in &st.parts {
                let v = coefs.0[*ci];
                if v == 0.0 {
                    continue;
                }
                let dst = match target {
                    Target::M => &mut extra[0],
                    Target::C => &mut extra[1],
                    Target::K => &mut extra[2],
                };
                dst.extend(trips.iter().map(|&(i, j, w)| (i, j, w * v)));
            }
        }
        let [em, ec, ek] = &mut extra;
        SpeedMatrices {
            omega_ref,
            m: sum_scaled(n, &m, em),
            c: sum_scaled(n, &c, ec),
            k: sum_scaled(n, &k, ek),
            clamped_bearings: clamped,
        }
    }
}

/// Σ wᵢ·Aᵢ plus the entries (row, column, value) of `extra` (which it sorts), repeated
/// positions added up: the pattern is the union of the terms' patterns, as from triplets, but
/// built column by column without sorting the whole matrix (a sweep assembles every speed).
pub fn sum_scaled(n: usize, terms: &[(&Sparse, f64)], extra: &mut [(usize, usize, f64)]) -> Sparse {
    extra.sort_unstable_by_key(|e| (e.1, e.0));
    let nnz: usize = terms.iter().map(|(a, _)| a.row_idx().len()).sum::<usize>() + extra.len();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(nnz);
    let mut val = Vec::with_capacity(nnz);
    let mut acc = vec![0.0; n];
    let mut mark = vec![usize::MAX; n];
    let mut rows: Vec<usize> = Vec::new();
    let mut e = 0;
    col_ptr.push(0);
    for j in 0..n {
        rows.clear();
        let mut add = |i: usize, v: f64| {
            if mark[i] != j {
                mark[i] = j;
                acc[i] = 0.0;
                rows.push(i);
            }
            acc[i] += v;
        };
        for (a, w) in terms {
            let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
            for p in cp[j]..cp[j + 1] {
                add(ri[p], w * v[p]);
            }
        }
        while e < extra.len() && extra[e].1 == j {
            add(extra[e].0, extra[e].2);
            e += 1;
        }
        rows.sort_unstable();
        for &i in &rows {
            row_idx.push(i);
            val.push(acc[i]);
        }
        col_ptr.push(row_idx.len());
    }
    let sym = faer::sparse::SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(sym, val)
}

/// The triplets of a sparse matrix, scaled.
pub fn triplets(a: &Sparse, s: f64) -> Vec<Triplet<usize, usize, f64>> {
    let mut out = Vec::with_capacity(a.compute_nnz());
    let (cp, ri, v) = (a.col_ptr(), a.row_idx(), a.val());
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            out.push(Triplet::new(ri[p], j, v[p] * s));
        }
    }
    out
}

/// A sparse matrix as a dense one.
pub fn dense(a: &Sparse) -> Mat<f64> {
    a.to_dense()
}

fn diag6(v: &[f64; 6]) -> Mat<f64> {
    Mat::from_fn(6, 6, |i, j| if i == j { v[i] } else { 0.0 })
}

/// [[D, −D], [−D, D]] for a diagonal D.
fn relative(v: &[f64; 6]) -> Mat<f64> {
    Mat::from_fn(12, 12, |i, j| {
        if i % 6 != j % 6 {
            0.0
        } else if i / 6 == j / 6 {
            v[i % 6]
        } else {
            -v[i % 6]
        }
    })
}

/// Where bearing coefficient `ci` (see [`crate::model::BearingCoefs::NAMES`]) sits in the
/// local 6×6 matrices of the rotor frame (a, b, e).
fn pattern(ci: usize) -> (Target, &'static [(usize, usize)]) {
    match ci {
        0 => (Target::K, &[(0, 0)]),
        1 => (Target::K, &[(0, 1)]),
        2 => (Target::K, &[(1, 0)]),
        3 => (Target::K, &[(1, 1)]),
        4 => (Target::C, &[(0, 0)]),
        5 => (Target::C, &[(0, 1)]),
        6 => (Target::C, &[(1, 0)]),
        7 => (Target::C, &[(1, 1)]),
        8 => (Target::M, &[(0, 0)]),
        9 => (Target::M, &[(1, 1)]),
        10 => (Target::K, &[(2, 2)]),
        11 => (Target::C, &[(2, 2)]),
        12 => (Target::K, &[(3, 3), (4, 4)]),
        _ => (Target::K, &[(5, 5)]),
    }
}

/// The local 6×6 matrix of one kind (M, C or K) of a bearing in its rotor frame.
pub fn bearing_local(coefs: &crate::model::BearingCoefs, target: Target) -> Mat<f64> {
    let mut local = Mat::zeros(6, 6);
    for ci in 0..14 {
        let (t, entries) = pattern(ci);
        if t == target {
            for &(i, j) in entries {
                local[(i, j)] += coefs.0[ci];
            }
        }
    }
    local
}

fn bearing_stamp(model: &FeModel, dofs: &DofMap, bi: usize, b: &Bearing) -> BearingStamp {
    let frame: RotorFrame = model.rotors[b.rotor].frame;
    let nodes: Vec<usize> = std::iter::once(b.node).chain(b.to).collect();
    let full = node_dofs(&nodes);
    let t1 = rotation(&frame.rotation(), 1);
    let mut parts = Vec::new();
    for ci in 0..14 {
        if b.rows.iter().all(|r| r.0[ci] == 0.0) {
            continue;
        }
        let (target, entries) = pattern(ci);
        let mut local = Mat::zeros(6, 6);
        for &(i, j) in entries {
            local[(i, j)] = 1.0;
        }
        let g6 = to_global(&local, &t1);
        let mat = if nodes.len() == 2 {
            Mat::from_fn(12, 12, |i, j| {
                let s = if i / 6 == j / 6 { 1.0 } else { -1.0 };
                s * g6[(i % 6, j % 6)]
            })
        } else {
            g6
        };
        let mut acc = Accum::default();
        acc.add(dofs, &full, &mat, 1.0);
        parts.push((
            ci,
            target,
            acc.0.iter().map(|t| (t.row, t.col, t.val)).collect(),
        ));
    }
    BearingStamp { bearing: bi, parts }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The benchmark compressor (cross-coupled, speed-dependent bearings) assembled.
    fn compressor() -> (FeModel, System) {
        let model = FeModel::from_document(&crate::bench::compressor()).expect("benchmark model");
        let system = System::assemble(&model);
        (model, system)
    }

    /// The speed matrices, summed column by column, against the same terms added up by faer's
    /// triplet assembly: the same pattern, and the same values to rounding.
    #[test]
    fn speed_matrices_are_the_sums_of_their_terms() {
        let (_, system) = compressor();
        let n = system.dofs.n();
        for omega in [0.0, 700.0] {
            let sm = system.at_speed(omega);
            let mut t: [Vec<Triplet<usize, usize, f64>>; 3] =
                [&system.m, &system.c, &system.k].map(|a| triplets(a, 1.0));
            for (j, r) in system.rotors.iter().enumerate() {
                let w = system.rotor_speed(j, omega);
                if w != 0.0 {
                    t[1].extend(triplets(&r.g, w));
                    t[2].extend(triplets(&r.kc, w));
                }
            }
            for st in &system.bearings {
                let b = &system.bearing_tables[st.bearing];
                let (coefs, _) = b.coefs_at(system.rotor_speed(b.rotor, omega).abs());
                for (ci, target, trips) in &st.parts {
                    let v = coefs.0[*ci];
                    if v == 0.0 {
                        continue;
                    }
                    let at = match target {
                        Target::M => 0,
                        Target::C => 1,
                        Target::K => 2,
                    };
                    t[at].extend(trips.iter().map(|&(i, j, w)| Triplet::new(i, j, w * v)));
                }
            }
            for (got, t) in [&sm.m, &sm.c, &sm.k].into_iter().zip(&t) {
                let want = SparseColMat::try_new_from_triplets(n, n, t).unwrap();
                assert_eq!(got.col_ptr(), want.col_ptr(), "{omega} rad/s");
                assert_eq!(got.row_idx(), want.row_idx(), "{omega} rad/s");
                let big = want.val().iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for (x, y) in got.val().iter().zip(want.val()) {
                    assert!((x - y).abs() <= 1e-14 * big, "{omega} rad/s: {x} vs {y}");
                }
            }
        }
    }

    /// A block's submatrix holds exactly the block's rows and columns of the matrix.
    #[test]
    fn restrict_keeps_the_block_entries() {
        let (_, system) = compressor();
        let sm = system.at_speed(500.0);
        let d = sm.k.to_dense();
        let mut pos = vec![usize::MAX; system.dofs.n()];
        for idx in &system.blocks {
            for (l, &g) in idx.iter().enumerate() {
                pos[g] = l;
            }
            let sub = restrict(&sm.k, idx, &pos).to_dense();
            for (r, &i) in idx.iter().enumerate() {
                for (c, &j) in idx.iter().enumerate() {
                    assert_eq!(sub[(r, c)], d[(i, j)]);
                }
            }
            for &g in idx {
                pos[g] = usize::MAX;
            }
        }
    }
}
