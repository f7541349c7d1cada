//! ROSS rotor files (the TOML `ross.Rotor.save` writes, versions 1.x and 2.x) in and out.
//!
//! A ROSS file holds one table per element, keyed `"<Class>_<tag>"`, with the arguments of
//! the element's constructor: `ShaftElement` (L, idl, odl, idr, odr, material, n, shear and
//! inertia switches, alpha, beta), `DiskElement` (n, m, Id, Ip), `BearingElement` and
//! `SealElement` (n, n_link, kxx … myy, kzz, czz, arrays against `frequency`, the rotor speed
//! in rad/s), `PointMass` (n, m, mx, my, mz). Shaft element `n` joins nodes n and n + 1 along
//! +z; nodes past the shaft's last are support nodes (stator in Whirl), which a bearing's
//! `n_link` must reach. Without `n`, shaft elements follow their tags' natural order. Keys an
//! element's constructor does not take are reported. Units are SI.

use std::collections::{BTreeMap, BTreeSet};

use toml::{Table, Value};

use super::{ExportError, Format, ImportError, Imported, Report, Severity};
use crate::model::document::*;
use crate::model::{FeModel, Material};

const KNOWN: [&str; 6] = [
    "ShaftElement",
    "DiskElement",
    "BearingElement",
    "SealElement",
    "PointMass",
    "BearingElement6DoF",
];

/// Whether TOML text is a ROSS rotor file rather than a `whirl/1` model.
pub fn looks_like_ross(text: &str) -> bool {
    let Ok(t) = text.parse::<Table>() else {
        return false;
    };
    if t.contains_key("format") {
        return false;
    }
    t.contains_key("ross_version")
        || t.keys().any(|k| {
            let class = k.split('_').next().unwrap_or("");
            KNOWN.contains(&class) || class.ends_with("Element")
        })
}

struct In<'a> {
    file: &'a str,
    report: Report,
}

impl In<'_> {
    fn err(&self, key: &str, msg: impl std::fmt::Display) -> ImportError {
        ImportError::whole(self.file, format!("[\"{key}\"]: {msg}"))
    }
    fn note(&mut self, sev: Severity, key: &str, msg: impl Into<String>) {
        self.report.push(sev, self.file, None, key, msg);
    }
}

/// The keys ROSS writes for each element class (its constructor's arguments, and `tag`,
/// `color`, `scale_factor` for its drawings); others are reported.
fn known_keys(class: &str) -> &'static [&'static str] {
    match class {
        "ShaftElement" => &[
            "L",
            "idl",
            "odl",
            "idr",
            "odr",
            "material",
            "n",
            "axial_force",
            "torque",
            "shear_effects",
            "rotary_inertia",
            "gyroscopic",
            "shear_method_calc",
            "alpha",
            "beta",
        ],
        "DiskElement" => &["n", "m", "Id", "Ip"],
        "PointMass" => &["n", "m", "mx", "my", "mz"],
        _ => &[
            "n",
            "n_link",
            "frequency",
            "kxx",
            "kxy",
            "kyx",
            "kyy",
            "cxx",
            "cxy",
            "cyx",
            "cyy",
            "mxx",
            "mxy",
            "myx",
            "myy",
            "kzz",
            "czz",
            "mzz",
            "seal_leakage",
        ],
    }
}

/// A key in natural order: `ShaftElement_2` before `ShaftElement_10`.
fn natural(key: &str) -> (&str, u64) {
    let digits = key.len() - key.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let (head, tail) = key.split_at(key.len() - digits);
    (head, tail.parse().unwrap_or(0))
}

fn num(v: &Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// A coefficient: a number, or an array of numbers.
#[derive(Debug, Clone)]
enum Val {
    One(f64),
    Many(Vec<f64>),
}

fn coef(cx: &In, key: &str, t: &Table, name: &str) -> Result<Option<Val>, ImportError> {
    let Some(v) = t.get(name) else {
        return Ok(None);
    };
    if let Some(x) = num(v) {
        return Ok(Some(Val::One(x)));
    }
    if let Some(a) = v.as_array() {
        let mut out = Vec::with_capacity(a.len());
        for (i, x) in a.iter().enumerate() {
            out.push(num(x).ok_or_else(|| cx.err(key, format!("{name}[{i}] is not a number")))?);
        }
        return Ok(Some(Val::Many(out)));
    }
    Err(cx.err(
        key,
        format!("{name} must be a number or an array of numbers"),
    ))
}

fn get_f(cx: &In, key: &str, t: &Table, name: &str) -> Result<Option<f64>, ImportError> {
    match t.get(name) {
        None => Ok(None),
        Some(v) => num(v)
            .map(Some)
            .ok_or_else(|| cx.err(key, format!("{name} must be a number"))),
    }
}

fn req_f(cx: &In, key: &str, t: &Table, name: &str) -> Result<f64, ImportError> {
    get_f(cx, key, t, name)?.ok_or_else(|| cx.err(key, format!("{name} is missing")))
}

fn get_n(cx: &In, key: &str, t: &Table, name: &str) -> Result<Option<usize>, ImportError> {
    match t.get(name) {
        None => Ok(None),
        Some(v) => match v.as_integer() {
            Some(i) if (0..=1_000_000).contains(&i) => Ok(Some(i as usize)),
            _ => Err(cx.err(key, format!("{name} must be a node number ≥ 0"))),
        },
    }
}

fn get_b(t: &Table, name: &str, default: bool) -> bool {
    t.get(name).and_then(Value::as_bool).unwrap_or(default)
}

struct Shaft {
    key: String,
    n: Option<usize>,
    l: f64,
    od: [f64; 2],
    id: [f64; 2],
    mat: String,
    flags: (bool, bool, bool),
    ab: (f64, f64),
}

struct Brg {
    key: String,
    n: usize,
    link: Option<usize>,
    speeds: Vec<f64>,
    /// kxx kxy kyx kyy cxx cxy cyx cyy mxx myy kzz czz, one row per speed.
    rows: Vec<[f64; 12]>,
}

/// Reads a ROSS rotor file.
pub fn import_ross(text: &str, file: &str) -> Result<Imported, ImportError> {
    let table: Table = text.parse().map_err(|e: toml::de::Error| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        ImportError {
            file: file.to_owned(),
            line,
            message: e.message().trim().to_owned(),
        }
    })?;
    let mut cx = In {
        file,
        report: Report::default(),
    };
    if let Some(v) = table.get("ross_version") {
        let v = v.as_str().unwrap_or("?").to_owned();
        cx.note(
            Severity::Note,
            "ross_version",
            format!("file written by ROSS {v}"),
        );
    }
    if let Some(p) = table.get("parameters").and_then(Value::as_table) {
        for k in p.keys() {
            cx.note(
                Severity::Note,
                "parameters",
                format!("rotor parameter '{k}' is not used by Whirl"),
            );
        }
    }
    let mut shafts = Vec::new();
    let mut disks = Vec::new();
    let mut brgs = Vec::new();
    let mut points = Vec::new();
    let mut materials: BTreeMap<String, MaterialSpec> = BTreeMap::new();
    let mut scale_noted = false;
    for (key, v) in &table {
        if key == "ross_version" || key == "parameters" || key.starts_with('_') {
            continue;
        }
        let class = key.split('_').next().unwrap_or("");
        let Some(t) = v.as_table() else {
            cx.note(Severity::Unsupported, key, "not an element table: ignored");
            continue;
        };
        if KNOWN.contains(&class) {
            for k in t.keys() {
                let drawing = matches!(k.as_str(), "tag" | "color" | "scale_factor");
                if !drawing && !known_keys(class).contains(&k.as_str()) {
                    cx.note(
                        Severity::Unsupported,
                        key,
                        format!("'{k}' is not a {class} argument Whirl reads: ignored"),
                    );
                }
            }
        }
        if t.contains_key("scale_factor") && !scale_noted {
            cx.note(
                Severity::Note,
                key,
                "scale_factor only sizes ROSS's drawings: not used",
            );
            scale_noted = true;
        }
        match class {
            "ShaftElement" => {
                let l = req_f(&cx, key, t, "L")?;
                let idl = req_f(&cx, key, t, "idl")?;
                let odl = req_f(&cx, key, t, "odl")?;
                let idr = get_f(&cx, key, t, "idr")?.unwrap_or(idl);
                let odr = get_f(&cx, key, t, "odr")?.unwrap_or(odl);
                if !(l > 0.0 && l.is_finite()) {
                    return Err(cx.err(key, format!("L must be positive (got {l})")));
                }
                let mat = match t.get("material") {
                    Some(Value::Table(m)) => {
                        let name = m
                            .get("name")
                            .and_then(Value::as_str)
                            .unwrap_or("ross_material")
                            .to_owned();
                        let rho = req_f(&cx, key, m, "rho")?;
                        let e = get_f(&cx, key, m, "E")?;
                        let g = get_f(&cx, key, m, "G_s")?;
                        let nu = get_f(&cx, key, m, "Poisson")?;
                        let (e, g, nu) = match (e, g, nu) {
                            (Some(e), Some(g), _) => (e, Some(g), None),
                            (Some(e), None, Some(nu)) => (e, None, Some(nu)),
                            (None, Some(g), Some(nu)) => (2.0 * g * (1.0 + nu), Some(g), None),
                            _ => return Err(cx.err(key, "material needs two of E, G_s, Poisson")),
                        };
                        let spec = MaterialSpec { e, g, nu, rho };
                        if let Some(prev) = materials.get(&name)
                            && *prev != spec {
                                return Err(cx.err(key, format!("material '{name}' differs from an earlier one of the same name")));
                            }
                        materials.insert(name.clone(), spec);
                        name
                    }
                    Some(Value::String(s)) if s.eq_ignore_ascii_case("steel") => {
                        // ROSS's library steel: ρ = 7810, E = 211 GPa, G = 81.2 GPa (Whirl's too).
                        materials.insert(s.clone(), MaterialSpec { e: 211e9, g: Some(81.2e9), nu: None, rho: 7810.0 });
                        s.clone()
                    }
                    Some(Value::String(s)) => return Err(cx.err(key, format!("material '{s}' is given by name only; ROSS's library is not available here"))),
                    _ => return Err(cx.err(key, "material is missing")),
                };
                for f in ["axial_force", "torque"] {
                    if get_f(&cx, key, t, f)?.unwrap_or(0.0) != 0.0 {
                        cx.note(
                            Severity::Unsupported,
                            key,
                            format!("{f} ignored (no geometric stiffness in Whirl)"),
                        );
                    }
                }
                let method = t
                    .get("shear_method_calc")
                    .and_then(Value::as_str)
                    .unwrap_or("cowper");
                if method != "cowper" && get_b(t, "shear_effects", true) {
                    cx.note(
                        Severity::Approximated,
                        key,
                        format!(
                            "shear_method_calc '{method}': Whirl uses Cowper's shear coefficient"
                        ),
                    );
                }
                shafts.push(Shaft {
                    key: key.clone(),
                    n: get_n(&cx, key, t, "n")?,
                    l,
                    od: [odl, odr],
                    id: [idl, idr],
                    mat,
                    flags: (
                        get_b(t, "shear_effects", true),
                        get_b(t, "rotary_inertia", true),
                        get_b(t, "gyroscopic", true),
                    ),
                    ab: (
                        get_f(&cx, key, t, "alpha")?.unwrap_or(0.0),
                        get_f(&cx, key, t, "beta")?.unwrap_or(0.0),
                    ),
                });
            }
            "DiskElement" => {
                let n = get_n(&cx, key, t, "n")?.ok_or_else(|| cx.err(key, "n is missing"))?;
                disks.push((
                    key.clone(),
                    n,
                    req_f(&cx, key, t, "m")?,
                    req_f(&cx, key, t, "Id")?,
                    req_f(&cx, key, t, "Ip")?,
                ));
            }
            "PointMass" => {
                let n = get_n(&cx, key, t, "n")?.ok_or_else(|| cx.err(key, "n is missing"))?;
                let m = get_f(&cx, key, t, "m")?;
                let mx = get_f(&cx, key, t, "mx")?;
                let my = get_f(&cx, key, t, "my")?;
                let mz = get_f(&cx, key, t, "mz")?;
                let mass = m.or(mx).ok_or_else(|| cx.err(key, "needs m (or mx, my)"))?;
                let differ = [mx, my, mz]
                    .iter()
                    .flatten()
                    .any(|v| (v - mass).abs() > 1e-12 * mass.abs());
                if differ {
                    cx.note(Severity::Approximated, key, format!("direction masses mx, my, mz differ: Whirl's point mass takes m = {mass}"));
                }
                points.push((key.clone(), n, mass));
            }
            "BearingElement" | "SealElement" | "BearingElement6DoF" => {
                let n = get_n(&cx, key, t, "n")?.ok_or_else(|| cx.err(key, "n is missing"))?;
                let link = get_n(&cx, key, t, "n_link")?;
                let freq = coef(&cx, key, t, "frequency")?;
                let speeds = match freq {
                    Some(Val::Many(v)) if v.len() > 1 => v,
                    _ => Vec::new(),
                };
                let names = [
                    "kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy", "mxx", "myy", "kzz",
                    "czz",
                ];
                let mut vals: Vec<Option<Val>> = Vec::new();
                for nm in names {
                    vals.push(coef(&cx, key, t, nm)?);
                }
                // ROSS defaults: kyy = kxx, cyy = cxx, myy = mxx, the rest 0.
                if vals[3].is_none() {
                    vals[3] = vals[0].clone();
                }
                if vals[7].is_none() {
                    vals[7] = vals[4].clone();
                }
                if vals[9].is_none() {
                    vals[9] = vals[8].clone();
                }
                if vals[0].is_none() || vals[4].is_none() {
                    return Err(cx.err(key, "kxx and cxx are required"));
                }
                for nm in ["mxy", "myx", "mzz"] {
                    let nonzero = match coef(&cx, key, t, nm)? {
                        Some(Val::One(x)) => x != 0.0,
                        Some(Val::Many(v)) => v.iter().any(|x| *x != 0.0),
                        None => false,
                    };
                    if nonzero {
                        cx.note(
                            Severity::Unsupported,
                            key,
                            format!("{nm} ignored (Whirl's bearings have mxx, myy)"),
                        );
                    }
                }
                if t.get("seal_leakage")
                    .is_some_and(|v| !matches!(v, Value::String(_)))
                {
                    cx.note(Severity::Note, key, "seal_leakage not used");
                }
                let nrows = speeds.len().max(1);
                let mut rows = vec![[0.0; 12]; nrows];
                for (ci, v) in vals.iter().enumerate() {
                    match v {
                        None => {}
                        Some(Val::One(x)) => rows.iter_mut().for_each(|r| r[ci] = *x),
                        Some(Val::Many(a)) if a.len() == nrows => {
                            for (r, x) in rows.iter_mut().zip(a) {
                                r[ci] = *x;
                            }
                        }
                        Some(Val::Many(a)) if a.len() == 1 => {
                            rows.iter_mut().for_each(|r| r[ci] = a[0])
                        }
                        Some(Val::Many(a)) => {
                            return Err(cx.err(
                                key,
                                format!(
                                    "{} has {} values but frequency has {}",
                                    names[ci],
                                    a.len(),
                                    nrows
                                ),
                            ));
                        }
                    }
                }
                // Whirl's tables need strictly increasing speeds.
                let mut order: Vec<usize> = (0..speeds.len()).collect();
                order.sort_by(|a, b| speeds[*a].total_cmp(&speeds[*b]));
                let speeds_sorted: Vec<f64> = order.iter().map(|&i| speeds[i]).collect();
                if speeds_sorted.windows(2).any(|w| w[0] == w[1]) {
                    return Err(cx.err(key, "frequency has repeated values"));
                }
                let rows = if speeds.is_empty() {
                    rows
                } else {
                    order.iter().map(|&i| rows[i]).collect()
                };
                brgs.push(Brg {
                    key: key.clone(),
                    n,
                    link,
                    speeds: speeds_sorted,
                    rows,
                });
            }
            _ => cx.note(
                Severity::Unsupported,
                key,
                format!("element kind {class} is not supported: left out"),
            ),
        }
    }
    if shafts.is_empty() {
        return Err(ImportError::whole(file, "the file has no ShaftElement"));
    }

    // Without n, ROSS numbers the elements in the order of its list: the tags' order, taken
    // naturally (the file's tables come sorted as text, `_10` before `_2`).
    if shafts.iter().any(|s| s.n.is_none()) {
        shafts.sort_by(|a, b| natural(&a.key).cmp(&natural(&b.key)));
        cx.note(
            Severity::Note,
            &shafts[0].key,
            "shaft elements without n are numbered in the order of their tags (ShaftElement_2 before ShaftElement_10)",
        );
    }
    // Node positions: element n spans nodes n..n+1; elements sharing n are layers.
    let mut next = 0;
    for s in &mut shafts {
        if s.n.is_none() {
            s.n = Some(next);
        }
        next = s.n.unwrap_or(0) + 1;
    }
    let mut by_n: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (i, s) in shafts.iter().enumerate() {
        by_n.entry(s.n.unwrap_or(0)).or_default().push(i);
    }
    let first = *by_n.keys().next().unwrap_or(&0);
    let last = *by_n.keys().last().unwrap_or(&0);
    let mut z = vec![0.0; last + 2 - first];
    for n in first..=last {
        let Some(els) = by_n.get(&n) else {
            return Err(ImportError::whole(
                file,
                format!("no shaft element at n = {n}: the shaft has a gap"),
            ));
        };
        let l = shafts[els[0]].l;
        for &e in els {
            if (shafts[e].l - l).abs() > 1e-12 * l {
                return Err(cx.err(
                    &shafts[e].key,
                    format!("layered elements at n = {n} have different lengths"),
                ));
            }
        }
        z[n + 1 - first] = z[n - first] + l;
    }
    let shaft_node = |n: usize| n >= first && n <= last + 1;
    let flags = shafts[0].flags;
    let ab = shafts[0].ab;
    for s in &shafts {
        if s.flags != flags {
            cx.note(Severity::Approximated, &s.key, "shear/rotary inertia/gyroscopic switches differ between elements: the first element's are used for the whole rotor");
            break;
        }
    }
    for s in &shafts {
        if s.ab != ab {
            cx.note(Severity::Approximated, &s.key, "alpha/beta differ between elements: the first element's are used for the whole rotor");
            break;
        }
    }
    let layered = by_n.values().any(|v| v.len() > 1);
    let name = |n: usize| format!("n{n}");
    let mut rotor = RotorSpec {
        name: "rotor".into(),
        speed_ratio: 1.0,
        speed_offset: 0.0,
        material: None,
        origin: [0.0; 3],
        axis: Some([0.0, 0.0, 1.0]),
        shear: flags.0,
        rotary_inertia: flags.1,
        gyroscopic: flags.2,
        rayleigh: (ab != (0.0, 0.0)).then_some(RayleighSpec {
            alpha: ab.0,
            beta: ab.1,
        }),
        internal_damping: None,
        stations: Vec::new(),
        nodes: Vec::new(),
        elements: Vec::new(),
        disks: Vec::new(),
        masses: Vec::new(),
        internal_dampers: Vec::new(),
    };
    if ab.0 != 0.0 && (!disks.is_empty() || !points.is_empty()) {
        cx.note(Severity::Approximated, &shafts[0].key, "alpha (mass-proportional damping) applies to the shaft only in ROSS; Whirl's rotor Rayleigh damping includes disks and masses");
    }
    let mut doc = super::empty_document();
    doc.title = "Imported from a ROSS rotor file".into();
    doc.materials = materials;
    if layered {
        for n in first..=last + 1 {
            doc.nodes.push(NodeSpec {
                name: name(n),
                pos: [0.0, 0.0, z[n - first]],
                fixed: Vec::new(),
            });
            rotor.nodes.push(name(n));
        }
        for s in &shafts {
            let n = s.n.unwrap_or(0);
            rotor.elements.push(ShaftSpec {
                from: name(n),
                to: name(n + 1),
                od: s.od[0],
                id: s.id[0],
                od_end: (s.od[1] != s.od[0]).then_some(s.od[1]),
                id_end: (s.id[1] != s.id[0]).then_some(s.id[1]),
                material: Some(s.mat.clone()),
            });
        }
    } else {
        for n in first..=last + 1 {
            let el = by_n.get(&n).map(|v| &shafts[v[0]]);
            rotor.stations.push(StationSpec {
                z: z[n - first],
                name: Some(name(n)),
                od: el.map(|s| s.od[0]),
                id: el.map_or(0.0, |s| s.id[0]),
                od_end: el.and_then(|s| (s.od[1] != s.od[0]).then_some(s.od[1])),
                id_end: el.and_then(|s| (s.id[1] != s.id[0]).then_some(s.id[1])),
                n: None,
                material: el.map(|s| s.mat.clone()),
                disk: None,
                mass: None,
            });
        }
    }
    for (key, n, m, id, ip) in &disks {
        if !shaft_node(*n) {
            return Err(cx.err(key, format!("node {n} is not on the shaft")));
        }
        rotor.disks.push(DiskSpec {
            at: name(*n),
            body: DiskBody {
                m: Some(*m),
                ip: Some(*ip),
                id_inertia: Some(*id),
                od: None,
                id: None,
                width: None,
                material: None,
            },
        });
    }
    // A bearing off the shaft must hang on a support node some element links to (ROSS's
    // n_link); on a node nothing reaches it would be a spring on a loose point.
    let linked: BTreeSet<usize> = brgs.iter().filter_map(|b| b.link).collect();
    for b in &brgs {
        if !shaft_node(b.n) && !linked.contains(&b.n) {
            return Err(cx.err(
                &b.key,
                format!(
                    "n = {} is not a shaft node (the shaft's nodes are {first}–{}) and no element links to it with n_link",
                    b.n,
                    last + 1
                ),
            ));
        }
    }
    // Support nodes (off the shaft): placed at the shaft node they are linked to.
    let mut support: BTreeMap<usize, [f64; 3]> = BTreeMap::new();
    for b in &brgs {
        if let Some(l) = b.link
            && !shaft_node(l)
        {
            let at = if shaft_node(b.n) {
                [0.0, 0.0, z[b.n - first]]
            } else {
                support.get(&b.n).copied().unwrap_or([0.0; 3])
            };
            support.entry(l).or_insert(at);
        }
        if !shaft_node(b.n) {
            support.entry(b.n).or_insert([0.0; 3]);
        }
    }
    for (key, n, _) in &points {
        if !shaft_node(*n) && !support.contains_key(n) {
            cx.note(
                Severity::Note,
                key,
                format!("node {n} is linked to nothing: placed at the origin"),
            );
            support.insert(*n, [0.0; 3]);
        }
    }
    for (n, pos) in &support {
        doc.nodes.push(NodeSpec {
            name: name(*n),
            pos: *pos,
            fixed: Vec::new(),
        });
    }
    for (_, n, m) in &points {
        let spec = MassSpec {
            at: name(*n),
            m: *m,
            inertia: [0.0; 3],
        };
        if shaft_node(*n) {
            rotor.masses.push(spec)
        } else {
            doc.stator.masses.push(spec)
        }
    }
    let mut names: BTreeSet<String> = BTreeSet::new();
    for b in &brgs {
        let bname = b
            .key
            .split_once('_')
            .map_or(b.key.clone(), |(_, t)| t.to_owned());
        let mut bname = if bname.is_empty() {
            b.key.clone()
        } else {
            bname
        };
        while !names.insert(bname.clone()) {
            bname.push('\'');
        }
        let col = |i: usize| -> Coef {
            if b.rows.len() == 1 {
                Coef::Constant(b.rows[0][i])
            } else {
                Coef::Table(b.rows.iter().map(|r| r[i]).collect())
            }
        };
        if shaft_node(b.n) {
            doc.bearings.push(BearingSpec {
                name: bname,
                node: name(b.n),
                to: b.link.map(name),
                speeds: b.speeds.clone(),
                kxx: col(0),
                kxy: col(1),
                kyx: col(2),
                kyy: col(3),
                cxx: col(4),
                cxy: col(5),
                cyx: col(6),
                cyy: col(7),
                mxx: col(8),
                myy: col(9),
                kzz: col(10),
                czz: col(11),
                ..Default::default()
            });
        } else {
            // A support bearing: a diagonal, constant stator spring in Whirl.
            let r = b.rows[0];
            let cross = [1, 2, 5, 6]
                .iter()
                .any(|&i| b.rows.iter().any(|row| row[i] != 0.0));
            if b.rows.len() > 1 || cross || r[8] != 0.0 || r[9] != 0.0 {
                cx.note(Severity::Approximated, &b.key, "support bearing read as a constant diagonal stator spring (first row; cross terms and added mass dropped)");
            }
            let k = [r[0], r[3], r[10], 0.0, 0.0, 0.0];
            let c = [r[4], r[7], r[11], 0.0, 0.0, 0.0];
            if k.iter().chain(&c).any(|v| *v < 0.0) {
                return Err(cx.err(
                    &b.key,
                    "a support bearing needs non-negative direct coefficients",
                ));
            }
            doc.stator.springs.push(SpringSpec {
                from: name(b.n),
                to: b.link.map(name),
                k,
                c,
            });
        }
    }
    doc.rotors.push(rotor);
    Ok(Imported {
        doc,
        report: cx.report,
        speeds: None,
        format: Format::Ross,
    })
}

// ---------------------------------------------------------------------------------------------

fn material_table(name: &str, m: &Material) -> Table {
    let mut t = Table::new();
    t.insert("name".into(), Value::String(name.into()));
    t.insert("rho".into(), Value::Float(m.rho));
    t.insert("E".into(), Value::Float(m.e));
    t.insert("G_s".into(), Value::Float(m.g));
    t.insert("color".into(), Value::String("#525252".into()));
    t
}

fn f(v: f64) -> Value {
    Value::Float(v)
}

/// Writes a model as a ROSS rotor file (2.x layout, which ROSS 1.x also loads: it ignores the
/// keys it does not know). One rotor; its axis becomes ROSS's z, its a and b axes x and y.
/// A rotor without shaft elements (a single-node Jeffcott rotor) is refused: ROSS has no
/// rotor without them.
pub fn export_ross(doc: &Document) -> Result<(String, Report), ExportError> {
    let model = FeModel::from_document(doc)
        .map_err(|e| ExportError(format!("the model is not valid: {e}")))?;
    let mut report = Report::default();
    super::report_nonlinear(doc, "ROSS", &mut report);
    super::report_analysis(doc, "ROSS", false, &mut report);
    let mut note = |sev: Severity, item: &str, msg: String| report.push(sev, "", None, item, msg);
    if model.rotors.len() != 1 {
        return Err(ExportError(format!(
            "a ROSS file holds one rotor; this model has {}",
            model.rotors.len()
        )));
    }
    let rotor = &model.rotors[0];
    if model.shafts.is_empty() {
        let what = if rotor.nodes.len() == 1 {
            "a single node and no shaft element"
        } else {
            "no shaft element"
        };
        return Err(ExportError(format!(
            "rotor {} has {what}: a ROSS rotor is built from shaft elements, and ROSS reads no file without one",
            rotor.name
        )));
    }
    let e = rotor.frame.e;
    let axial = |n: usize| crate::geom::dot(model.nodes[n].pos, e);
    let mut order = rotor.nodes.clone();
    order.sort_by(|a, b| axial(*a).total_cmp(&axial(*b)));
    let index: BTreeMap<usize, usize> = order.iter().enumerate().map(|(i, n)| (*n, i)).collect();
    if rotor.frame.e != [0.0, 0.0, 1.0] {
        note(
            Severity::Note,
            "rotor",
            "the rotor's axis is written as ROSS's z axis, its a and b axes as x and y".into(),
        );
    }
    if rotor.speed_ratio != 1.0 || rotor.speed_offset != 0.0 {
        note(
            Severity::Unsupported,
            "rotor",
            "speed ratio/offset: ROSS runs the rotor at the analysis speed".into(),
        );
    }
    if rotor.internal_beta != 0.0 {
        note(
            Severity::Unsupported,
            "rotor",
            "internal (rotating) damping has no ROSS counterpart".into(),
        );
    }
    let (alpha, beta) = (rotor.rayleigh.alpha, rotor.rayleigh.beta);
    if alpha != 0.0 && (!model.disks.is_empty() || !model.masses.is_empty()) {
        note(
            Severity::Approximated,
            "rotor",
            "Rayleigh alpha: ROSS applies it to shaft elements only, Whirl to disks and masses too"
                .into(),
        );
    }
    let mut out = Table::new();
    out.insert("ross_version".into(), Value::String("2.0.0".into()));
    out.insert("parameters".into(), Value::Table(Table::new()));
    let mut mats: Vec<(Material, String)> = Vec::new();
    let mut gaps = BTreeSet::new();
    for (k, s) in model.shafts.iter().enumerate() {
        let (i0, i1) = (index[&s.nodes[0]], index[&s.nodes[1]]);
        let (n, l_nodes) = if i1 == i0 + 1 {
            (i0, s.nodes)
        } else if i0 == i1 + 1 {
            (i1, [s.nodes[1], s.nodes[0]])
        } else {
            return Err(ExportError(format!(
                "shaft element {k} does not join neighbouring nodes: ROSS needs a chain of elements"
            )));
        };
        gaps.insert(n);
        let flip = l_nodes != s.nodes;
        let (od, id) = if flip {
            ([s.od[1], s.od[0]], [s.id[1], s.id[0]])
        } else {
            (s.od, s.id)
        };
        let mname = match mats.iter().find(|(m, _)| *m == s.material) {
            Some((_, nm)) => nm.clone(),
            None => {
                let nm = format!("whirl_material_{}", mats.len() + 1);
                mats.push((s.material, nm.clone()));
                nm
            }
        };
        let len = crate::geom::distance(model.nodes[s.nodes[1]].pos, model.nodes[s.nodes[0]].pos);
        let tag = format!("ShaftElement {k}");
        let mut t = Table::new();
        t.insert("L".into(), f(len));
        t.insert("idl".into(), f(id[0]));
        t.insert("odl".into(), f(od[0]));
        t.insert("idr".into(), f(id[1]));
        t.insert("odr".into(), f(od[1]));
        t.insert("n".into(), Value::Integer(n as i64));
        t.insert("axial_force".into(), Value::Integer(0));
        t.insert("torque".into(), Value::Integer(0));
        t.insert("shear_effects".into(), Value::Boolean(rotor.shear));
        t.insert(
            "rotary_inertia".into(),
            Value::Boolean(rotor.rotary_inertia),
        );
        t.insert("gyroscopic".into(), Value::Boolean(rotor.gyroscopic));
        t.insert("shear_method_calc".into(), Value::String("cowper".into()));
        t.insert("tag".into(), Value::String(tag.clone()));
        t.insert("alpha".into(), f(alpha));
        t.insert("beta".into(), f(beta));
        t.insert(
            "material".into(),
            Value::Table(material_table(&mname, &s.material)),
        );
        out.insert(format!("ShaftElement_{tag}"), Value::Table(t));
    }
    if gaps.len() + 1 != order.len() {
        return Err(ExportError("some neighbouring rotor nodes have no shaft element between them: ROSS needs a continuous shaft".into()));
    }
    for (k, d) in model.disks.iter().enumerate() {
        let tag = format!("Disk {k}");
        let mut t = Table::new();
        t.insert("n".into(), Value::Integer(index[&d.node] as i64));
        t.insert("m".into(), f(d.m));
        t.insert("Id".into(), f(d.id));
        t.insert("Ip".into(), f(d.ip));
        t.insert("tag".into(), Value::String(tag.clone()));
        t.insert("scale_factor".into(), f(1.0));
        t.insert("color".into(), Value::String("Firebrick".into()));
        out.insert(format!("DiskElement_{tag}"), Value::Table(t));
    }
    // Stator nodes get numbers after the shaft's.
    let mut extra: BTreeMap<usize, usize> = BTreeMap::new();
    let mut num_of = |n: usize| -> usize {
        if let Some(i) = index.get(&n) {
            return *i;
        }
        let next = order.len() + extra.len();
        *extra.entry(n).or_insert(next)
    };
    for (pm, m) in model.masses.iter().enumerate() {
        if m.inertia != [0.0; 3] {
            note(
                Severity::Unsupported,
                &model.nodes[m.node].name,
                "point-mass inertia dropped (ROSS's PointMass has none)".into(),
            );
        }
        let tag = format!("PointMass {pm}");
        let mut t = Table::new();
        t.insert("n".into(), Value::Integer(num_of(m.node) as i64));
        t.insert("m".into(), f(m.m));
        t.insert("tag".into(), Value::String(tag.clone()));
        out.insert(format!("PointMass_{tag}"), Value::Table(t));
    }
    let speeds_row = |t: &mut Table,
                      names: &[(&str, usize)],
                      rows: &[crate::model::BearingCoefs],
                      speeds: &[f64]| {
        for (nm, i) in names {
            if speeds.is_empty() {
                t.insert((*nm).into(), f(rows[0].0[*i]));
            } else {
                t.insert(
                    (*nm).into(),
                    Value::Array(rows.iter().map(|r| f(r.0[*i])).collect()),
                );
            }
        }
        if !speeds.is_empty() {
            t.insert(
                "frequency".into(),
                Value::Array(speeds.iter().map(|s| f(*s)).collect()),
            );
        }
    };
    let coef_names = [
        ("kxx", 0),
        ("kxy", 1),
        ("kyx", 2),
        ("kyy", 3),
        ("cxx", 4),
        ("cxy", 5),
        ("cyx", 6),
        ("cyy", 7),
        ("mxx", 8),
        ("myy", 9),
        ("kzz", 10),
        ("czz", 11),
    ];
    for b in &model.bearings {
        if b.rows.iter().any(|r| r.0[12] != 0.0 || r.0[13] != 0.0) {
            note(
                Severity::Unsupported,
                &b.name,
                "ktilt/ktors dropped (ROSS's bearings are translational)".into(),
            );
        }
        if b.cubic.is_some() {
            note(
                Severity::Unsupported,
                &b.name,
                "cubic stiffness dropped".into(),
            );
        }
        let mut t = Table::new();
        t.insert("n".into(), Value::Integer(num_of(b.node) as i64));
        if let Some(to) = b.to {
            t.insert("n_link".into(), Value::Integer(num_of(to) as i64));
        }
        speeds_row(&mut t, &coef_names, &b.rows, &b.speeds);
        for nm in ["mxy", "myx", "mzz"] {
            t.insert(nm.into(), f(0.0));
        }
        t.insert("tag".into(), Value::String(b.name.clone()));
        t.insert("scale_factor".into(), f(1.0));
        out.insert(format!("BearingElement_{}", b.name), Value::Table(t));
    }
    for (k, s) in model.springs.iter().enumerate() {
        let on_rotor = model.nodes[s.from].rotor.is_some()
            || s.to.is_some_and(|t| model.nodes[t].rotor.is_some());
        if s.k[3..].iter().chain(&s.c[3..]).any(|v| *v != 0.0) {
            note(
                Severity::Unsupported,
                &format!("stator spring {k}"),
                "rotational stiffness/damping dropped".into(),
            );
        }
        if on_rotor && rotor.frame.e != [0.0, 0.0, 1.0] {
            note(
                Severity::Approximated,
                &format!("stator spring {k}"),
                "global x, y, z read as the rotor's a, b, e".into(),
            );
        }
        let mut t = Table::new();
        t.insert("n".into(), Value::Integer(num_of(s.from) as i64));
        if let Some(to) = s.to {
            t.insert("n_link".into(), Value::Integer(num_of(to) as i64));
        }
        for (nm, v) in [
            ("kxx", s.k[0]),
            ("kyy", s.k[1]),
            ("kzz", s.k[2]),
            ("cxx", s.c[0]),
            ("cyy", s.c[1]),
            ("czz", s.c[2]),
        ] {
            t.insert(nm.into(), f(v));
        }
        let tag = format!("Support {k}");
        t.insert("tag".into(), Value::String(tag.clone()));
        t.insert("scale_factor".into(), f(1.0));
        out.insert(format!("BearingElement_{tag}"), Value::Table(t));
    }
    if !model.frames.is_empty() {
        note(
            Severity::Unsupported,
            "stator",
            format!(
                "{} frame elements dropped (ROSS has no stator structure)",
                model.frames.len()
            ),
        );
    }
    if !model.links.is_empty() {
        note(
            Severity::Unsupported,
            "stator",
            "rigid links dropped".into(),
        );
    }
    if !model.internal_dampers.is_empty() {
        note(
            Severity::Unsupported,
            "rotor",
            "lumped internal dampers dropped".into(),
        );
    }
    if !model.unbalances.is_empty() {
        note(
            Severity::Unsupported,
            "unbalances",
            "ROSS files do not store unbalances (pass them to run_unbalance_response)".into(),
        );
    }
    if model.nodes.iter().any(|n| n.fixed.iter().any(|x| *x)) {
        note(
            Severity::Unsupported,
            "nodes",
            "fixed DOFs dropped (ROSS has no constraints; use stiff bearings)".into(),
        );
    }
    if model.stator_rayleigh != RayleighSpec::default() {
        note(
            Severity::Unsupported,
            "stator",
            "stator Rayleigh damping dropped".into(),
        );
    }
    let _ = &mut num_of;
    let body = toml::to_string(&out).map_err(|e| ExportError(format!("cannot write TOML: {e}")))?;
    let text = format!(
        "# Written by Whirl from \"{}\" in the layout of ROSS's Rotor.save (2.x; 1.x reads it too).\n# SI units; `frequency` is the rotor speed in rad/s.\n\n{body}",
        doc.title.replace('"', "'")
    );
    Ok((text, report))
}
