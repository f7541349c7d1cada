//! `whirl/1` document → an MSC Nastran SOL 107 deck (complex modes with rotordynamics).
//!
//! Large-field entries keep 16 characters per number, so that importing the deck again gives
//! the same model to about eleven significant digits. Rotors: `ROTORG`, `RSPINR` (GRIDA →
//! GRIDB along the spin axis), `RGYRO`, `CAMPBLL` + `DDVAL`; shafts: `CBEAM` + `PBEAML`
//! (ROD or TUBE, tapered via end B); disks: `CONM2`; bearings: `CBUSH2D` + `PBUSH2D` (with a
//! `CBUSH` for axial, tilt and torsional terms); stator: `CBAR` + `PBAR`, `CONM2`, `CBUSH`,
//! `RBE2`, `SPC1`. Whatever Nastran cannot hold is in the returned report.

use std::collections::BTreeMap;
use std::fmt::Write;

use super::{ExportError, Report, Severity, fmt_real};
use crate::model::{Document, FeModel, Material};

/// Options of [`export_nastran`].
#[derive(Debug, Clone, Default)]
pub struct NastranExportOptions {
    /// Reference speeds of the Campbell diagram (`CAMPBLL`), rpm; default the model's
    /// `[analysis]` sweep, else 0–10 000 rpm in 1 000 rpm steps.
    pub speeds_rpm: Option<Vec<f64>>,
}

/// A field value.
enum F {
    I(i64),
    R(f64),
    S(String),
    B,
}

fn field(v: &F) -> String {
    match v {
        F::I(i) => i.to_string(),
        F::R(r) => fmt_real(*r, 16),
        F::S(s) => s.clone(),
        F::B => String::new(),
    }
}

/// Writes one large-field entry: 4 fields per line, `*` continuations.
fn entry(out: &mut String, name: &str, fields: &[F]) {
    let mut line = format!("{:<8}", format!("{name}*"));
    for (k, v) in fields.iter().enumerate() {
        if k > 0 && k % 4 == 0 {
            out.push_str(line.trim_end());
            out.push('\n');
            line = format!("{:<8}", "*");
        }
        let _ = write!(line, "{:<16}", field(v));
    }
    out.push_str(line.trim_end());
    out.push('\n');
}

/// Writes a model as a Nastran deck; the report lists what the deck cannot hold.
pub fn export_nastran(
    doc: &Document,
    opts: &NastranExportOptions,
) -> Result<(String, Report), ExportError> {
    let model = FeModel::from_document(doc)
        .map_err(|e| ExportError(format!("the model is not valid: {e}")))?;
    let mut report = Report::default();
    super::report_nonlinear(doc, "Nastran", &mut report);
    super::report_analysis(doc, "Nastran", true, &mut report);
    let mut note = |sev: Severity, item: &str, msg: &str| report.push(sev, "", None, item, msg);
    let grid = |n: usize| F::I(n as i64 + 1);
    let title: String = doc
        .title
        .chars()
        .filter(|c| c.is_ascii() && !c.is_ascii_control())
        .take(60)
        .collect();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "$ Written by Whirl: MSC Nastran SOL 107 (complex modes with rotordynamics).\n\
         $ SI units (N, m, kg, s). Speeds in RPM.\n\
         SOL 107\nCEND\nTITLE = {title}\nECHO = NONE"
    );
    let any_fixed = model.nodes.iter().any(|n| n.fixed.iter().any(|f| *f));
    if any_fixed {
        out.push_str("SPC = 1\n");
    }
    out.push_str(
        "RGYRO = 100\nCMETHOD = 10\nCAMPBELL = 30\nDISPLACEMENT(PLOT) = ALL\nBEGIN BULK\n",
    );
    entry(&mut out, "PARAM", &[F::S("COUPMASS".into()), F::I(1)]);

    // Grids and constraints.
    for (i, n) in model.nodes.iter().enumerate() {
        entry(
            &mut out,
            "GRID",
            &[
                grid(i),
                F::B,
                F::R(n.pos[0]),
                F::R(n.pos[1]),
                F::R(n.pos[2]),
            ],
        );
    }
    for (i, n) in model.nodes.iter().enumerate() {
        let c: String = (0..6)
            .filter(|&k| n.fixed[k])
            .map(|k| char::from(b'1' + k as u8))
            .collect();
        if !c.is_empty() {
            entry(&mut out, "SPC1", &[F::I(1), F::S(c), grid(i)]);
        }
    }
    // Materials, by value.
    let mut mats: Vec<Material> = Vec::new();
    let mid = |m: &Material, mats: &mut Vec<Material>| -> i64 {
        match mats.iter().position(|x| x == m) {
            Some(p) => p as i64 + 1,
            None => {
                mats.push(*m);
                mats.len() as i64
            }
        }
    };
    // Rotor coordinate systems (only where the axis is not +z).
    let mut rotor_cid = Vec::new();
    for (ri, r) in model.rotors.iter().enumerate() {
        if r.frame.e == [0.0, 0.0, 1.0] && r.frame.a == [1.0, 0.0, 0.0] {
            rotor_cid.push(0);
            continue;
        }
        let cid = 100 + ri as i64;
        let (e, a) = (r.frame.e, r.frame.a);
        entry(
            &mut out,
            "CORD2R",
            &[
                F::I(cid),
                F::I(0),
                F::R(0.0),
                F::R(0.0),
                F::R(0.0),
                F::R(e[0]),
                F::R(e[1]),
                F::R(e[2]),
                F::R(a[0]),
                F::R(a[1]),
                F::R(a[2]),
            ],
        );
        rotor_cid.push(cid);
    }
    let mut eid = 0i64;
    let mut next_eid = || {
        eid += 1;
        eid
    };
    let mut pid = 0i64;
    let mut props = String::new();
    let mut next_pid = || {
        pid += 1;
        pid
    };
    // Shafts.
    let mut beam_props: BTreeMap<String, i64> = BTreeMap::new();
    for s in &model.shafts {
        let r = &model.rotors[s.rotor];
        let m = mid(&s.material, &mut mats);
        let solid = s.id == [0.0, 0.0];
        let key = format!("{:?}{:?}{m}", s.od, s.id);
        let p = match beam_props.get(&key) {
            Some(p) => *p,
            None => {
                let p = next_pid();
                let mut f = vec![
                    F::I(p),
                    F::I(m),
                    F::B,
                    F::S(if solid { "ROD" } else { "TUBE" }.into()),
                    F::B,
                    F::B,
                    F::B,
                    F::B,
                ];
                f.push(F::R(s.od[0] / 2.0));
                if !solid {
                    f.push(F::R(s.id[0] / 2.0));
                }
                f.push(F::R(0.0));
                if s.od[0] != s.od[1] || s.id[0] != s.id[1] {
                    f.extend([F::S("YES".into()), F::R(1.0), F::R(s.od[1] / 2.0)]);
                    if !solid {
                        f.push(F::R(s.id[1] / 2.0));
                    }
                    f.push(F::R(0.0));
                }
                entry(&mut props, "PBEAML", &f);
                beam_props.insert(key, p);
                p
            }
        };
        let a = r.frame.a;
        entry(
            &mut out,
            "CBEAM",
            &[
                F::I(next_eid()),
                F::I(p),
                grid(s.nodes[0]),
                grid(s.nodes[1]),
                F::R(a[0]),
                F::R(a[1]),
                F::R(a[2]),
            ],
        );
    }
    for r in &model.rotors {
        if !r.shear || !r.rotary_inertia || !r.gyroscopic {
            note(
                Severity::Unsupported,
                &r.name,
                "shear, rotary inertia or gyroscopic switched off: Nastran's beams always include them",
            );
        }
        if r.rayleigh.alpha != 0.0 || r.rayleigh.beta != 0.0 {
            note(
                Severity::Unsupported,
                &r.name,
                "rotor Rayleigh damping not written",
            );
        }
    }
    // Disks and masses.
    for d in &model.disks {
        let cid = rotor_cid[d.rotor];
        entry(
            &mut out,
            "CONM2",
            &[
                F::I(next_eid()),
                grid(d.node),
                F::I(cid),
                F::R(d.m),
                F::B,
                F::B,
                F::B,
                F::B,
                F::R(d.id),
                F::R(0.0),
                F::R(d.id),
                F::R(0.0),
                F::R(0.0),
                F::R(d.ip),
            ],
        );
    }
    for m in &model.masses {
        if model.nodes[m.node].rotor.is_some() && m.inertia != [0.0; 3] {
            note(
                Severity::Approximated,
                &model.nodes[m.node].name,
                "inertia of a rotor point mass: Nastran counts its spin-axis part in the gyroscopic terms, Whirl does not",
            );
        }
        entry(
            &mut out,
            "CONM2",
            &[
                F::I(next_eid()),
                grid(m.node),
                F::I(0),
                F::R(m.m),
                F::B,
                F::B,
                F::B,
                F::B,
                F::R(m.inertia[0]),
                F::R(0.0),
                F::R(m.inertia[1]),
                F::R(0.0),
                F::R(0.0),
                F::R(m.inertia[2]),
            ],
        );
    }
    // Bearings.
    for b in &model.bearings {
        let c = &b.rows[0].0;
        if b.rows.len() > 1 {
            note(
                Severity::Approximated,
                &b.name,
                "speed table not written: the coefficients at its first speed are",
            );
        }
        if b.cubic.is_some() {
            note(
                Severity::Unsupported,
                &b.name,
                "cubic stiffness not written",
            );
        }
        let cid = rotor_cid[b.rotor];
        let p = next_pid();
        entry(
            &mut props,
            "PBUSH2D",
            &[
                F::I(p),
                F::R(c[0]),
                F::R(c[3]),
                F::R(c[4]),
                F::R(c[7]),
                F::R(c[8]),
                F::R(c[9]),
                F::B,
                F::S("CROSS".into()),
                F::R(c[1]),
                F::R(c[2]),
                F::R(c[5]),
                F::R(c[6]),
                F::R(0.0),
                F::R(0.0),
            ],
        );
        let gb = b.to.map_or(F::B, grid);
        entry(
            &mut out,
            "CBUSH2D",
            &[
                F::I(next_eid()),
                F::I(p),
                grid(b.node),
                gb,
                F::I(cid),
                F::S("XY".into()),
            ],
        );
        if c[10] != 0.0 || c[11] != 0.0 || c[12] != 0.0 || c[13] != 0.0 {
            let p = next_pid();
            entry(
                &mut props,
                "PBUSH",
                &[
                    F::I(p),
                    F::S("K".into()),
                    F::R(0.0),
                    F::R(0.0),
                    F::R(c[10]),
                    F::R(c[12]),
                    F::R(c[12]),
                    F::R(c[13]),
                    F::B,
                    F::S("B".into()),
                    F::R(0.0),
                    F::R(0.0),
                    F::R(c[11]),
                    F::R(0.0),
                    F::R(0.0),
                    F::R(0.0),
                ],
            );
            let gb = b.to.map_or(F::B, grid);
            entry(
                &mut out,
                "CBUSH",
                &[
                    F::I(next_eid()),
                    F::I(p),
                    grid(b.node),
                    gb,
                    F::B,
                    F::B,
                    F::B,
                    F::I(cid),
                ],
            );
        }
    }
    // Stator.
    for s in &model.springs {
        let p = next_pid();
        let mut f = vec![F::I(p), F::S("K".into())];
        f.extend(s.k.iter().map(|v| F::R(*v)));
        f.push(F::B);
        f.push(F::S("B".into()));
        f.extend(s.c.iter().map(|v| F::R(*v)));
        entry(&mut props, "PBUSH", &f);
        entry(
            &mut out,
            "CBUSH",
            &[
                F::I(next_eid()),
                F::I(p),
                grid(s.from),
                s.to.map_or(F::B, grid),
                F::B,
                F::B,
                F::B,
                F::I(0),
            ],
        );
    }
    for fr in &model.frames {
        let m = mid(&fr.material, &mut mats);
        let p = next_pid();
        // Whirl's Ix is about the orientation axis (Nastran's element y): PBAR's I2.
        entry(
            &mut props,
            "PBAR",
            &[
                F::I(p),
                F::I(m),
                F::R(fr.area),
                F::R(fr.iy),
                F::R(fr.ix),
                F::R(fr.j),
            ],
        );
        let x = fr.rotation[0];
        entry(
            &mut out,
            "CBAR",
            &[
                F::I(next_eid()),
                F::I(p),
                grid(fr.nodes[0]),
                grid(fr.nodes[1]),
                F::R(x[0]),
                F::R(x[1]),
                F::R(x[2]),
            ],
        );
    }
    for l in &model.links {
        entry(
            &mut out,
            "RBE2",
            &[
                F::I(next_eid()),
                grid(l.master),
                F::I(123456),
                grid(l.slave),
            ],
        );
    }
    if model.stator_rayleigh.alpha != 0.0 || model.stator_rayleigh.beta != 0.0 {
        note(
            Severity::Unsupported,
            "stator",
            "stator Rayleigh damping not written",
        );
    }
    if !model.internal_dampers.is_empty() {
        note(
            Severity::Unsupported,
            "rotor",
            "lumped internal dampers not written",
        );
    }
    out.push_str(&props);
    for (k, m) in mats.iter().enumerate() {
        entry(
            &mut out,
            "MAT1",
            &[F::I(k as i64 + 1), F::R(m.e), F::R(m.g), F::B, F::R(m.rho)],
        );
    }
    // Unbalances.
    for u in &model.unbalances {
        let e = model.rotors[u.rotor].frame.e;
        entry(
            &mut out,
            "UNBALNC",
            &[
                F::I(500),
                F::R(u.mass),
                grid(u.node),
                F::R(e[0]),
                F::R(e[1]),
                F::R(e[2]),
                F::B,
                F::B,
                F::R(u.radius),
                F::R(u.phase.to_degrees()),
                F::R(0.0),
            ],
        );
    }
    // Rotors and their speeds.
    // Given speeds, else the model's own sweep (`[analysis]`, 11 speeds unless it gives its
    // count), else 0–10 000 rpm.
    let rpm = std::f64::consts::PI / 30.0;
    let speeds: Vec<f64> = opts
        .speeds_rpm
        .clone()
        .or_else(|| {
            doc.analysis
                .sweep(11)
                .map(|s| s.iter().map(|w| w / rpm).collect())
        })
        .unwrap_or_else(|| (0..=10).map(|k| 1000.0 * k as f64).collect());
    let reference = model
        .rotors
        .iter()
        .position(|r| r.speed_ratio == 1.0 && r.speed_offset == 0.0);
    let ri0 = reference.unwrap_or(0);
    let r0 = &model.rotors[ri0];
    if reference.is_none() {
        note(
            Severity::Note,
            &r0.name,
            "no rotor runs at the reference speed itself: this one is Nastran's reference rotor and the Campbell speeds are its speeds",
        );
    }
    if r0.speed_ratio == 0.0 {
        return Err(ExportError(
            "the reference rotor's speed ratio is zero".into(),
        ));
    }
    let to_rad = std::f64::consts::PI / 30.0;
    let lists = model
        .rotors
        .iter()
        .any(|r| r.speed_offset - r.speed_ratio / r0.speed_ratio * r0.speed_offset != 0.0);
    let mut ddval_id = 41;
    let mut ddvals = String::new();
    for (ri, r) in model.rotors.iter().enumerate() {
        let rid = ri as i64 + 1;
        let e = r.frame.e;
        let mut nodes = r.nodes.clone();
        let ax = |n: usize| crate::geom::dot(model.nodes[n].pos, e);
        nodes.sort_by(|a, b| ax(*a).total_cmp(&ax(*b)));
        let mut f = vec![F::I(rid)];
        f.extend(nodes.iter().map(|n| grid(*n)));
        entry(&mut out, "ROTORG", &f);
        let (first, last) = (nodes[0], *nodes.last().unwrap_or(&nodes[0]));
        if ax(last) <= ax(first) {
            return Err(ExportError(format!(
                "rotor {} has a single node: RSPINR needs two rotor grids along the axis",
                r.name
            )));
        }
        // Ω_j in terms of the reference rotor's own speed Ω_0.
        let ratio = r.speed_ratio / r0.speed_ratio;
        let offset = r.speed_offset - ratio * r0.speed_offset;
        let sptid = if ri == ri0 {
            // With speed lists on other rotors, the reference rotor's list is the Campbell one.
            if lists { F::I(40) } else { F::R(1.0) }
        } else if offset == 0.0 {
            F::R(ratio)
        } else {
            let mut f = vec![F::I(ddval_id)];
            f.extend(speeds.iter().map(|s| F::R(offset / to_rad + ratio * s)));
            entry(&mut ddvals, "DDVAL", &f);
            ddval_id += 1;
            F::I(ddval_id - 1)
        };
        let mut f = vec![
            F::I(rid),
            grid(first),
            grid(last),
            F::S("RPM".into()),
            sptid,
            F::B,
            F::B,
            F::B,
        ];
        f.extend([F::B, F::R(0.0), F::R(r.internal_beta)]);
        entry(&mut out, "RSPINR", &f);
    }
    let lo = speeds.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = speeds.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    entry(
        &mut out,
        "RGYRO",
        &[
            F::I(100),
            F::S("ASYNC".into()),
            F::I(ri0 as i64 + 1),
            F::S("RPM".into()),
            F::R(lo),
            F::R(hi),
        ],
    );
    entry(
        &mut out,
        "CAMPBLL",
        &[F::I(30), F::S("SPEED".into()), F::I(40)],
    );
    let mut f = vec![F::I(40)];
    f.extend(speeds.iter().map(|s| F::R(*s)));
    entry(&mut out, "DDVAL", &f);
    out.push_str(&ddvals);
    if model.rotors.len() > 1 && model.rotors.iter().any(|r| r.speed_offset != 0.0) {
        note(
            Severity::Note,
            "RSPINR",
            "rotors with a speed offset get a DDVAL list of their speeds at the Campbell speeds",
        );
    }
    entry(
        &mut out,
        "EIGC",
        &[
            F::I(10),
            F::S("CLAN".into()),
            F::B,
            F::B,
            F::B,
            F::B,
            F::B,
            F::B,
            F::R(0.0),
            F::R(0.0),
            F::B,
            F::B,
            F::B,
            F::B,
            F::I(2 * model.nodes.len().min(20) as i64),
        ],
    );
    let g = model.gravity;
    let gn = crate::geom::norm(g);
    if gn > 0.0 {
        entry(
            &mut out,
            "GRAV",
            &[
                F::I(900),
                F::I(0),
                F::R(gn),
                F::R(g[0] / gn),
                F::R(g[1] / gn),
                F::R(g[2] / gn),
            ],
        );
        note(
            Severity::Note,
            "GRAV 900",
            "gravity written but not selected in case control (SOL 107 has no static load)",
        );
    }
    out.push_str("ENDDATA\n");
    Ok((out, report))
}
