//! Nastran bulk data → `whirl/1` document.
//!
//! Rotor grids (listed by `ROTORG`) become explicit-form rotor nodes spinning about the
//! `RSPINR` axis (GRIDA → GRIDB); beams between them become shaft elements, `CONM2`s on them
//! disks or point masses. Everything else is stator: beams become frame elements, `CONM2`s
//! point masses (an offset one hangs on a rigid link to a node at its centre of gravity).
//! Scalar springs, dampers and bushings touching a rotor grid become bearings (their
//! coefficients turned into the rotor's a, b, e axes), the others stator springs.
//!
//! Conventions read from the MSC Quick Reference Guide: `CONM2` products of inertia enter the
//! inertia matrix with a minus sign; `PBARL`/`PBEAML` ROD: DIM1 = radius, TUBE: DIM1 = outer
//! radius, DIM2 = inner radius, BAR: DIM1 = width along the element y, DIM2 = height along z;
//! `PBAR` K1, K2 blank means no shear deformation; `PBEAM` K1, K2 on the line after the
//! stations (defaults 1.0); `CBAR`/`CBEAM`/`CBUSH` orientation components X1–X3 in GA's
//! displacement system CD; `RSPINR` speeds in RPM or FREQ (Hz).

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::f64::consts::PI;
use std::path::Path;

use super::bulk::{Card, Deck, IntOrReal, Reader, parse_deck};
use super::{Format, ImportError, Imported, Report, Severity};
use crate::geom::{cross, dot, norm, normalize, scale, sub};
use crate::model::RotorFrame;
use crate::model::document::*;

type M3 = [[f64; 3]; 3];
/// A PBUSH2D: K, B and M 2×2 matrices, and its card.
type Bush2d = ([[f64; 2]; 2], [[f64; 2]; 2], [[f64; 2]; 2], usize);

const IDENT: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn mat_t_vec(r: &M3, v: [f64; 3]) -> [f64; 3] {
    // Rᵀ·v: local components → basic, with R's rows the local axes.
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

/// Rᵀ·A·R: a tensor in local components → basic.
fn to_basic(r: &M3, a: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, o) in row.iter_mut().enumerate() {
            let mut s = 0.0;
            for k in 0..3 {
                for l in 0..3 {
                    s += r[k][i] * a[k][l] * r[l][j];
                }
            }
            *o = s;
        }
    }
    out
}

/// R·A·Rᵀ: a tensor in basic components → local (`to_basic` with Rᵀ).
fn to_local(r: &M3, a: &M3) -> M3 {
    let rt: M3 = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
    to_basic(&rt, a)
}

fn outer(u: [f64; 3], v: [f64; 3], s: f64) -> M3 {
    let mut o = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            o[i][j] = s * u[i] * v[j];
        }
    }
    o
}

fn add3(a: &mut M3, b: &M3) {
    for i in 0..3 {
        for j in 0..3 {
            a[i][j] += b[i][j];
        }
    }
}

fn max_abs(a: &M3) -> f64 {
    a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// A resolved rectangular coordinate system.
#[derive(Debug, Clone, Copy)]
struct Coord {
    origin: [f64; 3],
    /// Rows: local x, y, z in basic components.
    rot: M3,
}

const BASIC: Coord = Coord {
    origin: [0.0; 3],
    rot: IDENT,
};

#[derive(Debug, Clone)]
struct Grid {
    pos: [f64; 3],
    cd: i64,
    ps: String,
    card: usize,
}

#[derive(Debug, Clone, Copy)]
struct Mat {
    e: f64,
    g: Option<f64>,
    nu: Option<f64>,
    rho: f64,
    card: usize,
}

#[derive(Debug, Clone)]
enum Section {
    /// Outer and inner diameters at ends A and B.
    Tube { od: [f64; 2], id: [f64; 2] },
    /// General: A, I1 (about element z), I2 (about element y), J.
    General { a: f64, i1: f64, i2: f64, j: f64 },
}

#[derive(Debug, Clone)]
struct BeamProp {
    mid: i64,
    section: Section,
    /// Shear deformation: Some(false) when the property says none.
    shear: bool,
    card: usize,
}

#[derive(Debug, Clone, Copy, Default)]
struct Six {
    k: [[f64; 6]; 6],
    c: [[f64; 6]; 6],
    m: [[f64; 6]; 6],
}

impl Six {
    /// Adds s·v·vᵀ to one of the matrices for a unit direction `v` in block `blk` (0:
    /// translations, 1: rotations).
    fn add_dir(which: &mut [[f64; 6]; 6], blk: usize, v: [f64; 3], s: f64) {
        for i in 0..3 {
            for j in 0..3 {
                which[3 * blk + i][3 * blk + j] += s * v[i] * v[j];
            }
        }
    }
    fn add_pair(which: &mut [[f64; 6]; 6], blk: usize, u: [f64; 3], v: [f64; 3], s: f64) {
        for i in 0..3 {
            for j in 0..3 {
                which[3 * blk + i][3 * blk + j] += s * u[i] * v[j];
            }
        }
    }
}

/// A connection (spring, damper, bushing) between a grid and ground or another grid,
/// accumulated in basic axes.
#[derive(Debug, Clone)]
struct Conn {
    name: String,
    six: Six,
    cards: Vec<usize>,
}

struct Ctx<'a> {
    deck: &'a Deck,
    report: Report,
    coords: HashMap<i64, Coord>,
    grids: BTreeMap<i64, Grid>,
    mats: BTreeMap<i64, Mat>,
    wtmass: f64,
}

impl<'a> Ctx<'a> {
    fn card(&self, i: usize) -> &'a Card {
        &self.deck.cards[i]
    }

    fn note(&mut self, sev: Severity, ci: usize, msg: impl Into<String>) {
        let c = &self.deck.cards[ci];
        let item = format!("{} {}", c.name, c.id_text()).trim().to_owned();
        self.report
            .push(sev, &c.file, Some(c.line), item, msg.into());
    }

    fn grid(&self, ci: usize, field: usize, name: &str, id: i64) -> Result<&Grid, ImportError> {
        self.grids.get(&id).ok_or_else(|| {
            self.card(ci)
                .field_error(field, name, format!("grid {id} is not defined"))
        })
    }

    fn coord(&self, ci: usize, field: usize, name: &str, id: i64) -> Result<Coord, ImportError> {
        if id == 0 {
            return Ok(BASIC);
        }
        self.coords.get(&id).copied().ok_or_else(|| {
            self.card(ci).field_error(
                field,
                name,
                format!("coordinate system {id} is not defined (only CORD2R is read)"),
            )
        })
    }
}

fn gname(id: i64) -> String {
    format!("G{id}")
}

fn speed_factor(unit: &str) -> Option<f64> {
    match unit {
        "" | "RPM" => Some(PI / 30.0),
        "FREQ" => Some(2.0 * PI),
        _ => None,
    }
}

/// Parses a deck (and its includes, read with `read`) into a document and report.
pub fn import_deck(
    text: &str,
    file: &str,
    dir: &Path,
    read: &Reader<'_>,
) -> Result<Imported, ImportError> {
    let deck = parse_deck(text, file, dir, read)?;
    build(&deck, file)
}

/// Ids of the integers in a list that may use `THRU` (`1 THRU 9`).
fn id_list(c: &Card, from: usize, name: &str) -> Result<Vec<i64>, ImportError> {
    let mut out = Vec::new();
    let mut i = from;
    let n = c.len();
    while i < n {
        if c.blank(i) {
            i += 1;
            continue;
        }
        if c.word(i) == "THRU" {
            let (Some(&lo), Some(hi)) = (out.last(), c.int(i + 1, name)?) else {
                return Err(c.field_error(i, name, "THRU needs a number before and after it"));
            };
            if hi < lo || hi - lo > 1_000_000 {
                return Err(c.field_error(i + 1, name, format!("bad THRU range {lo}..{hi}")));
            }
            out.extend(lo + 1..=hi);
            i += 2;
            continue;
        }
        out.push(c.req_int(i, name)?);
        i += 1;
    }
    Ok(out)
}

/// Components such as `123456` → flags.
fn components(c: &Card, i: usize, name: &str) -> Result<[bool; 6], ImportError> {
    let t = c.text(i);
    let mut f = [false; 6];
    if t.is_empty() || t == "0" {
        return Ok(f);
    }
    for ch in t.chars() {
        match ch.to_digit(10) {
            Some(d @ 1..=6) => f[d as usize - 1] = true,
            _ => {
                return Err(c.field_error(
                    i,
                    name,
                    format!("'{t}' is not a component list (digits 1-6)"),
                ));
            }
        }
    }
    Ok(f)
}

/// Reads the layout of a PBEAM's continuations (MSC QRG) and returns its shear factors K1, K2.
///
/// After the first line: the stress points C1(A) … F2(A), unless the line starts with a
/// station's SO; then one line per further station (SO = YES, YESA or NO; X/XB; A … NSM),
/// followed by its stress points only when SO = YES; then, both optional, the line K1, K2,
/// S1, S2, NSI(A), NSI(B), CW(A), CW(B) and the line M1(A) … N2(B). The K line is therefore
/// the first line after the stations, not the last numeric one.
fn pbeam_tail(cx: &mut Ctx<'_>, ci: usize) -> Result<(f64, f64), ImportError> {
    let c = cx.card(ci);
    let is_so = |i: usize| matches!(c.word(i).as_str(), "YES" | "YESA" | "NO");
    // Field 0 is PID; the second line starts at 8.
    let mut at = if is_so(8) { 8 } else { 16 };
    let mut stations = 0;
    while is_so(at) {
        let stress_points = c.word(at) == "YES";
        if c.real(at + 1, "X/XB")?.is_none() {
            return Err(c.field_error(at + 1, "X/XB", "a PBEAM station needs X/XB"));
        }
        stations += 1;
        at += if stress_points { 16 } else { 8 };
    }
    if !c.text(at).is_empty() && crate::interop::bulk::parse_real(c.text(at)).is_none() {
        return Err(c.field_error(
            at,
            "K1",
            format!(
                "'{}' is neither a station's SO (YES, YESA, NO) nor a number",
                c.text(at)
            ),
        ));
    }
    let k1 = c.real_or(at, "K1", 1.0)?;
    let k2 = c.real_or(at + 1, "K2", 1.0)?;
    let names = [
        "S1", "S2", "NSI(A)", "NSI(B)", "CW(A)", "CW(B)", "M1(A)", "M2(A)", "M1(B)", "M2(B)",
        "N1(A)", "N2(A)", "N1(B)", "N2(B)",
    ];
    let mut given = Vec::new();
    for (k, name) in names.iter().enumerate() {
        if c.real_or(at + 2 + k, name, 0.0)? != 0.0 {
            given.push(*name);
        }
    }
    let end = at + 16;
    if c.len() > end {
        return Err(c.field_error(
            end,
            "after N2(B)",
            "data after the M1(A) … N2(B) line (a stress-point line after a YESA or NO station?)",
        ));
    }
    if stations > 0 {
        cx.note(
            Severity::Approximated,
            ci,
            "tapered PBEAM stations ignored: section A used throughout",
        );
    }
    if !given.is_empty() {
        cx.note(
            Severity::Unsupported,
            ci,
            format!(
                "{} ignored (shear relief, non-structural inertia, warping, offsets of the \
                 non-structural mass and the neutral axis)",
                given.join(", ")
            ),
        );
    }
    Ok((k1, k2))
}

fn build(deck: &Deck, file: &str) -> Result<Imported, ImportError> {
    let mut cx = Ctx {
        deck,
        report: Report::default(),
        coords: HashMap::new(),
        grids: BTreeMap::new(),
        mats: BTreeMap::new(),
        wtmass: 1.0,
    };
    cx.report.push(
        Severity::Note,
        file,
        None,
        "",
        "units: the deck is read as SI (N, m, kg, s)",
    );
    for (f, l, text) in &deck.ignored_control {
        let word = text
            .split_whitespace()
            .next()
            .unwrap_or("")
            .to_ascii_uppercase();
        if !matches!(
            word.as_str(),
            "CEND" | "SOL" | "TITLE" | "SUBTITLE" | "LABEL" | "ECHO" | "SUBCASE" | "ID" | "TIME"
        ) {
            cx.report.push(
                Severity::Note,
                f,
                Some(*l),
                "",
                format!("executive/case control not read: {text}"),
            );
        }
    }

    // Pass 1: index cards by kind, resolve coordinate systems and parameters.
    let mut by_kind: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, c) in deck.cards.iter().enumerate() {
        by_kind.entry(c.name.as_str()).or_default().push(i);
    }
    let list = |k: &str| by_kind.get(k).cloned().unwrap_or_default();

    for ci in list("PARAM") {
        let c = cx.card(ci);
        let name = c.word(0);
        match name.as_str() {
            "WTMASS" => {
                let v = c.req_real(1, "V1")?;
                if v <= 0.0 {
                    return Err(c.field_error(1, "V1", "WTMASS must be positive"));
                }
                cx.wtmass = v;
                if v != 1.0 {
                    cx.note(
                        Severity::Note,
                        ci,
                        format!("all masses and densities scaled by WTMASS = {v}"),
                    );
                }
            }
            "COUPMASS" => {
                let v = c.int(1, "V1")?.unwrap_or(-1);
                if v <= 0 {
                    cx.note(
                        Severity::Approximated,
                        ci,
                        "Nastran would use lumped mass; Whirl's shaft elements use consistent mass",
                    );
                }
            }
            _ => cx.note(
                Severity::Note,
                ci,
                format!("PARAM {name} is not used by Whirl"),
            ),
        }
    }
    let has_beams = !list("CBEAM").is_empty() || !list("CBAR").is_empty();
    if has_beams
        && list("PARAM")
            .iter()
            .all(|&ci| cx.card(ci).word(0) != "COUPMASS")
    {
        cx.report.push(
            Severity::Approximated,
            file,
            None,
            "PARAM COUPMASS",
            "not set: Nastran would lump beam masses; Whirl uses consistent mass",
        );
    }

    // CORD2R, possibly defined in terms of one another.
    let mut pending: Vec<usize> = list("CORD2R");
    for k in ["CORD1R", "CORD1C", "CORD1S", "CORD2C", "CORD2S", "CORD3R"] {
        for ci in list(k) {
            cx.note(
                Severity::Unsupported,
                ci,
                "only CORD2R coordinate systems are read",
            );
        }
    }
    let mut seen_cid = HashMap::new();
    for &ci in &pending {
        let c = cx.card(ci);
        let cid = c.req_int(0, "CID")?;
        if let Some(prev) = seen_cid.insert(cid, ci) {
            return Err(c.error(format!(
                "duplicate coordinate system id (first at {})",
                cx.card(prev).at()
            )));
        }
    }
    for _round in 0..64 {
        if pending.is_empty() {
            break;
        }
        let mut left = Vec::new();
        for &ci in &pending {
            let c = cx.card(ci);
            let cid = c.req_int(0, "CID")?;
            let rid = c.int_or(1, "RID", 0)?;
            let parent = if rid == 0 {
                Some(BASIC)
            } else {
                cx.coords.get(&rid).copied()
            };
            let Some(parent) = parent else {
                left.push(ci);
                continue;
            };
            let mut p = [[0.0; 3]; 3];
            let names = ["A1", "A2", "A3", "B1", "B2", "B3", "C1", "C2", "C3"];
            for k in 0..9 {
                p[k / 3][k % 3] = c.req_real(2 + k, names[k])?;
            }
            let to_b = |v: [f64; 3]| {
                let w = mat_t_vec(&parent.rot, v);
                [
                    w[0] + parent.origin[0],
                    w[1] + parent.origin[1],
                    w[2] + parent.origin[2],
                ]
            };
            let (a, b, cc) = (to_b(p[0]), to_b(p[1]), to_b(p[2]));
            let z = sub(b, a);
            if norm(z) == 0.0 {
                return Err(c.error("points A and B coincide"));
            }
            let z = normalize(z);
            let ac = sub(cc, a);
            let xr = sub(ac, scale(z, dot(ac, z)));
            if norm(xr) <= 1e-12 * norm(ac).max(1e-300) {
                return Err(c.error("point C lies on the z axis"));
            }
            let x = normalize(xr);
            let y = cross(z, x);
            cx.coords.insert(
                cid,
                Coord {
                    origin: a,
                    rot: [x, y, z],
                },
            );
        }
        if left.len() == pending.len() {
            let c = cx.card(left[0]);
            return Err(c.field_error(1, "RID", "reference system undefined or circular"));
        }
        pending = left;
    }

    // Grids.
    for ci in list("GRID") {
        let c = cx.card(ci);
        let id = c.req_int(0, "ID")?;
        if id <= 0 {
            return Err(c.field_error(0, "ID", "grid ids must be positive"));
        }
        let cp = c.int_or(1, "CP", 0)?;
        let x = [
            c.real_or(2, "X1", 0.0)?,
            c.real_or(3, "X2", 0.0)?,
            c.real_or(4, "X3", 0.0)?,
        ];
        let cd = c.int_or(5, "CD", 0)?;
        let ps = c.text(6).to_owned();
        components(c, 6, "PS")?;
        if c.len() > 7 {
            cx.note(Severity::Unsupported, ci, "SEID (superelements) ignored");
        }
        let sys = cx.coord(ci, 1, "CP", cp)?;
        if cd != 0 {
            cx.coord(ci, 5, "CD", cd)?;
        }
        let w = mat_t_vec(&sys.rot, x);
        let pos = [
            w[0] + sys.origin[0],
            w[1] + sys.origin[1],
            w[2] + sys.origin[2],
        ];
        if let Some(prev) = cx.grids.get(&id) {
            return Err(c.error(format!(
                "duplicate grid id {id} (first defined at {})",
                cx.card(prev.card).at()
            )));
        }
        cx.grids.insert(
            id,
            Grid {
                pos,
                cd,
                ps,
                card: ci,
            },
        );
    }
    if cx.grids.is_empty() {
        return Err(ImportError::whole(file, "the deck defines no GRID"));
    }

    // Materials.
    for ci in list("MAT1") {
        let c = cx.card(ci);
        let id = c.req_int(0, "MID")?;
        let e = c.real(1, "E")?;
        let g = c.real(2, "G")?;
        let nu = c.real(3, "NU")?;
        let rho = c.real_or(4, "RHO", 0.0)?;
        let ge = c.real_or(7, "GE", 0.0)?;
        let (e, g, nu) = match (e, g, nu) {
            (Some(e), Some(g), _) => (e, Some(g), None),
            (Some(e), None, Some(nu)) => (e, None, Some(nu)),
            (None, Some(g), Some(nu)) => (2.0 * (1.0 + nu) * g, Some(g), None),
            (Some(e), None, None) => {
                cx.note(
                    Severity::Approximated,
                    ci,
                    "only E given (Nastran would take G = 0); Whirl takes nu = 0.3",
                );
                (e, None, Some(0.3))
            }
            _ => return Err(c.field_error(1, "E", "MAT1 needs E with G or NU")),
        };
        let c = cx.card(ci);
        if e <= 0.0 {
            return Err(c.field_error(1, "E", "must be positive"));
        }
        if ge != 0.0 {
            cx.note(
                Severity::Unsupported,
                ci,
                format!("structural damping GE = {ge} ignored"),
            );
        }
        if cx
            .mats
            .insert(
                id,
                Mat {
                    e,
                    g,
                    nu,
                    rho: rho * cx.wtmass,
                    card: ci,
                },
            )
            .is_some()
        {
            return Err(cx.card(ci).error("duplicate material id"));
        }
    }
    for k in ["MAT2", "MAT8", "MAT9", "MATS1", "MATT1"] {
        for ci in list(k) {
            cx.note(
                Severity::Unsupported,
                ci,
                "material kind not supported (only MAT1)",
            );
        }
    }

    // Beam properties.
    let mut props: BTreeMap<i64, BeamProp> = BTreeMap::new();
    let mut scalar_k: BTreeMap<i64, (f64, usize)> = BTreeMap::new();
    let mut scalar_b: BTreeMap<i64, (f64, usize)> = BTreeMap::new();
    let mut bush: BTreeMap<i64, ([f64; 6], [f64; 6], usize)> = BTreeMap::new();
    let mut bush2d: BTreeMap<i64, Bush2d> = BTreeMap::new();
    let mut pid_seen: HashMap<i64, usize> = HashMap::new();
    let mut check_pid = |cx: &Ctx, ci: usize, pid: i64| -> Result<(), ImportError> {
        if let Some(prev) = pid_seen.insert(pid, ci) {
            return Err(cx.card(ci).error(format!(
                "duplicate property id {pid} (first at {})",
                cx.card(prev).at()
            )));
        }
        Ok(())
    };
    for kind in ["PBAR", "PBEAM", "PBARL", "PBEAML"] {
        for ci in list(kind) {
            let c = cx.card(ci);
            let pid = c.req_int(0, "PID")?;
            let mid = c.req_int(1, "MID")?;
            check_pid(&cx, ci, pid)?;
            let (section, shear) = match kind {
                "PBAR" => {
                    let a = c.req_real(2, "A")?;
                    let i1 = c.real_or(3, "I1", 0.0)?;
                    let i2 = c.real_or(4, "I2", 0.0)?;
                    let j = c.real_or(5, "J", 0.0)?;
                    let nsm = c.real_or(6, "NSM", 0.0)?;
                    if nsm != 0.0 {
                        cx.note(Severity::Unsupported, ci, "non-structural mass NSM ignored");
                    }
                    let k1 = c.real(16, "K1")?;
                    let k2 = c.real(17, "K2")?;
                    let i12 = c.real_or(18, "I12", 0.0)?;
                    if i12 != 0.0 {
                        cx.note(Severity::Unsupported, ci, "product of inertia I12 ignored");
                    }
                    let shear = k1.is_some_and(|v| v != 0.0) || k2.is_some_and(|v| v != 0.0);
                    if shear {
                        cx.note(Severity::Approximated, ci, "shear factors K1/K2 given: Whirl's rotor uses Cowper's shear coefficient, its frames none");
                    }
                    (Section::General { a, i1, i2, j }, shear)
                }
                "PBEAM" => {
                    let a = c.req_real(2, "A")?;
                    let i1 = c.real_or(3, "I1", 0.0)?;
                    let i2 = c.real_or(4, "I2", 0.0)?;
                    let i12 = c.real_or(5, "I12", 0.0)?;
                    let j = c.real_or(6, "J", 0.0)?;
                    if c.real_or(7, "NSM", 0.0)? != 0.0 {
                        cx.note(Severity::Unsupported, ci, "non-structural mass NSM ignored");
                    }
                    if i12 != 0.0 {
                        cx.note(Severity::Unsupported, ci, "product of inertia I12 ignored");
                    }
                    let k = pbeam_tail(&mut cx, ci)?;
                    let shear = k.0 != 0.0 || k.1 != 0.0;
                    if shear {
                        cx.note(Severity::Approximated, ci, format!("shear factors K1 = {}, K2 = {}: Whirl's rotor uses Cowper's shear coefficient, its frames none", k.0, k.1));
                    }
                    (Section::General { a, i1, i2, j }, shear)
                }
                _ => {
                    let ty = c.word(3);
                    let group = c.word(2);
                    if !group.is_empty() && group != "MSCBML0" {
                        cx.note(Severity::Note, ci, format!("GROUP {group} read as MSCBML0"));
                    }
                    let ndim = match ty.as_str() {
                        "ROD" => 1,
                        "TUBE" | "BAR" => 2,
                        _ => {
                            return Err(c.field_error(
                                3,
                                "TYPE",
                                format!("section type '{ty}' is not supported (ROD, TUBE, BAR)"),
                            ));
                        }
                    };
                    let d0 = 8;
                    let mut dims_a = [0.0; 2];
                    for (k, dim) in dims_a.iter_mut().enumerate().take(ndim) {
                        *dim = c.req_real(d0 + k, &format!("DIM{}", k + 1))?;
                        if *dim < 0.0 {
                            return Err(c.field_error(
                                d0 + k,
                                &format!("DIM{}", k + 1),
                                "must not be negative",
                            ));
                        }
                    }
                    let nsm_at = d0 + ndim;
                    if c.real_or(nsm_at, "NSM", 0.0)? != 0.0 {
                        cx.note(Severity::Unsupported, ci, "non-structural mass NSM ignored");
                    }
                    let mut dims_b = dims_a;
                    if kind == "PBEAML" {
                        // Further stations: SO, X/XB, DIM1..DIMn, NSM.
                        let mut at = nsm_at + 1;
                        let step = ndim + 3;
                        while at + step <= c.fields.len() && !c.blank(at + 1) {
                            let xb = c.req_real(at + 1, "X/XB")?;
                            let mut d = [0.0; 2];
                            for (k, dim) in d.iter_mut().enumerate().take(ndim) {
                                *dim = c.req_real(at + 2 + k, &format!("DIM{}", k + 1))?;
                            }
                            if (xb - 1.0).abs() <= 1e-12 {
                                dims_b = d;
                            } else {
                                cx.note(Severity::Approximated, ci, format!("intermediate station at X/XB = {xb} ignored: linear taper from A to B"));
                            }
                            at += step;
                        }
                    } else if c.len() > nsm_at + 1 {
                        cx.note(Severity::Unsupported, ci, "fields after NSM ignored");
                    }
                    let sec = match ty.as_str() {
                        "ROD" => Section::Tube {
                            od: [2.0 * dims_a[0], 2.0 * dims_b[0]],
                            id: [0.0, 0.0],
                        },
                        "TUBE" => {
                            for (d, end) in [(dims_a, "A"), (dims_b, "B")] {
                                if d[1] >= d[0] {
                                    return Err(c.field_error(d0 + 1, "DIM2", format!("inner radius must be smaller than the outer (end {end})")));
                                }
                            }
                            Section::Tube {
                                od: [2.0 * dims_a[0], 2.0 * dims_b[0]],
                                id: [2.0 * dims_a[1], 2.0 * dims_b[1]],
                            }
                        }
                        _ => {
                            if dims_b != dims_a {
                                cx.note(
                                    Severity::Approximated,
                                    ci,
                                    "tapered BAR: end A section used throughout",
                                );
                            }
                            let (w, h) = (dims_a[0], dims_a[1]);
                            let (long, short) = if w >= h { (w, h) } else { (h, w) };
                            // Roark's torsion constant of a rectangle.
                            let j = long
                                * short.powi(3)
                                * (1.0 / 3.0
                                    - 0.21 * short / long
                                        * (1.0 - short.powi(4) / (12.0 * long.powi(4))));
                            cx.note(
                                Severity::Approximated,
                                ci,
                                "BAR torsion constant J from Roark's formula for a rectangle",
                            );
                            Section::General {
                                a: w * h,
                                i1: w.powi(3) * h / 12.0,
                                i2: w * h.powi(3) / 12.0,
                                j,
                            }
                        }
                    };
                    (sec, true)
                }
            };
            props.insert(
                pid,
                BeamProp {
                    mid,
                    section,
                    shear,
                    card: ci,
                },
            );
        }
    }
    for ci in list("PELAS") {
        let c = cx.card(ci);
        for k in 0..2 {
            let o = 4 * k;
            if c.blank(o) {
                continue;
            }
            let pid = c.req_int(o, "PID")?;
            check_pid(&cx, ci, pid)?;
            let kv = c.real_or(o + 1, "K", 0.0)?;
            if c.real_or(o + 2, "GE", 0.0)? != 0.0 {
                cx.note(Severity::Unsupported, ci, "structural damping GE ignored");
            }
            scalar_k.insert(pid, (kv, ci));
        }
    }
    for ci in list("PDAMP") {
        let c = cx.card(ci);
        for k in 0..4 {
            let o = 2 * k;
            if c.blank(o) {
                continue;
            }
            let pid = c.req_int(o, "PID")?;
            check_pid(&cx, ci, pid)?;
            scalar_b.insert(pid, (c.real_or(o + 1, "B", 0.0)?, ci));
        }
    }
    for ci in list("PBUSH") {
        let c = cx.card(ci);
        let pid = c.req_int(0, "PID")?;
        check_pid(&cx, ci, pid)?;
        let (mut k, mut b) = ([0.0; 6], [0.0; 6]);
        let lines = c.fields.len().div_ceil(8);
        for l in 0..lines {
            let at = 8 * l + 1;
            let w = c.word(at);
            match w.as_str() {
                "K" | "B" => {
                    for i in 0..6 {
                        let name = format!("{w}{}", i + 1);
                        let v = c.real_or(at + 1 + i, &name, 0.0)?;
                        if w == "K" { k[i] = v } else { b[i] = v }
                    }
                }
                "" => {}
                other => cx.report.push(
                    Severity::Unsupported,
                    &c.file,
                    c.src.get(at).map(|s| s.line),
                    format!("PBUSH {pid}"),
                    format!("{other} line ignored (only K and B are read)"),
                ),
            }
        }
        bush.insert(pid, (k, b, ci));
    }
    for ci in list("PBUSH2D") {
        let c = cx.card(ci);
        let pid = c.req_int(0, "PID")?;
        check_pid(&cx, ci, pid)?;
        let mut k = [[0.0; 2]; 2];
        let mut b = [[0.0; 2]; 2];
        let mut m = [[0.0; 2]; 2];
        k[0][0] = c.real_or(1, "K11", 0.0)?;
        k[1][1] = c.real_or(2, "K22", 0.0)?;
        b[0][0] = c.real_or(3, "B11", 0.0)?;
        b[1][1] = c.real_or(4, "B22", 0.0)?;
        m[0][0] = c.real_or(5, "M11", 0.0)?;
        m[1][1] = c.real_or(6, "M22", 0.0)?;
        let lines = c.fields.len().div_ceil(8);
        for l in 1..lines {
            let at = 8 * l;
            let w = c.word(at);
            match w.as_str() {
                "CROSS" => {
                    k[0][1] = c.real_or(at + 1, "K12", 0.0)?;
                    k[1][0] = c.real_or(at + 2, "K21", 0.0)?;
                    b[0][1] = c.real_or(at + 3, "B12", 0.0)?;
                    b[1][0] = c.real_or(at + 4, "B21", 0.0)?;
                    m[0][1] = c.real_or(at + 5, "M12", 0.0)?;
                    m[1][0] = c.real_or(at + 6, "M21", 0.0)?;
                }
                "" => {}
                other => cx.report.push(
                    Severity::Unsupported,
                    &c.file,
                    c.src.get(at).map(|s| s.line),
                    format!("PBUSH2D {pid}"),
                    format!("{other} line ignored (only K, B, M and CROSS are read)"),
                ),
            }
        }
        bush2d.insert(pid, (k, b, m, ci));
    }

    // Rotors.
    let mut rotor_grids: BTreeMap<i64, Vec<i64>> = BTreeMap::new();
    let mut rotor_card: BTreeMap<i64, usize> = BTreeMap::new();
    let mut grid_rotor: HashMap<i64, i64> = HashMap::new();
    for ci in list("ROTORG") {
        let c = cx.card(ci);
        let rid = c.req_int(0, "ROTORID")?;
        let ids = id_list(c, 1, "GRID")?;
        if ids.is_empty() {
            return Err(c.error("lists no grid"));
        }
        for &g in &ids {
            cx.grid(ci, 1, "GRID", g)?;
            if let Some(other) = grid_rotor.insert(g, rid)
                && other != rid
            {
                return Err(c.error(format!("grid {g} is already in rotor {other}")));
            }
        }
        rotor_card.entry(rid).or_insert(ci);
        rotor_grids.entry(rid).or_default().extend(ids);
    }
    if rotor_grids.is_empty() {
        return Err(ImportError::whole(
            file,
            "the deck has no ROTORG: Whirl needs at least one rotor",
        ));
    }

    // RGYRO: the analysis selected by case control, or the only one.
    let rgyro_sel = deck
        .case
        .selections
        .get("RGYRO")
        .and_then(|(v, _, _)| v.parse::<i64>().ok());
    let rgyros = list("RGYRO");
    let mut rgyro: Option<usize> = None;
    for &ci in &rgyros {
        let id = cx.card(ci).req_int(0, "RID")?;
        if rgyro_sel.is_none_or(|s| s == id) && rgyro.is_none() {
            rgyro = Some(ci);
        }
    }
    if rgyros.len() > 1
        && let Some(ci) = rgyro
    {
        cx.note(
            Severity::Note,
            ci,
            "several RGYRO entries: this one is used",
        );
    }
    let mut ref_rotor = *rotor_grids.keys().next().unwrap_or(&0);
    let mut speed_unit = String::new();
    if let Some(ci) = rgyro {
        let c = cx.card(ci);
        let sync = c.word(1);
        let refr = c.req_int(2, "REFROTR")?;
        if !rotor_grids.contains_key(&refr) {
            return Err(c.field_error(2, "REFROTR", format!("rotor {refr} has no ROTORG")));
        }
        ref_rotor = refr;
        speed_unit = c.word(3);
        if speed_factor(&speed_unit).is_none() {
            return Err(c.field_error(3, "SPDUNT", format!("'{speed_unit}' is not RPM or FREQ")));
        }
        let lo = c.real(4, "SPDLOW")?;
        let hi = c.real(5, "SPDHIGH")?;
        let msg = match sync.as_str() {
            "SYNC" => "synchronous analysis: Whirl gives it with `whirl critical` (the speed range is not used)".to_owned(),
            "ASYNC" | "" => {
                let show = |v: Option<f64>| v.map_or("(blank)".to_owned(), |v| v.to_string());
                format!(
                    "asynchronous analysis about rotor {refr}; speed range {} to {} {speed_unit} kept for the record only",
                    show(lo),
                    show(hi)
                )
            }
            other => return Err(c.field_error(1, "SYNCFLG", format!("'{other}' is not SYNC or ASYNC"))),
        };
        cx.note(Severity::Note, ci, msg);
    } else {
        cx.report.push(
            Severity::Note,
            file,
            None,
            "RGYRO",
            format!("no RGYRO: rotor {ref_rotor} is the reference rotor"),
        );
    }

    // DDVAL lists.
    let mut ddval: BTreeMap<i64, (Vec<f64>, usize)> = BTreeMap::new();
    for ci in list("DDVAL") {
        let c = cx.card(ci);
        let id = c.req_int(0, "ID")?;
        let mut vals: Vec<f64> = Vec::new();
        let mut i = 1;
        let n = c.len();
        while i < n {
            if c.blank(i) {
                i += 1;
                continue;
            }
            if c.word(i) == "THRU" {
                let lo = *vals
                    .last()
                    .ok_or_else(|| c.field_error(i, "THRU", "needs a value before it"))?;
                let hi = c.req_real(i + 1, "DVAL")?;
                let by = if c.word(i + 2) == "BY" {
                    c.req_real(i + 3, "INC")?
                } else {
                    1.0
                };
                if by <= 0.0 || (hi - lo) / by > 100_000.0 {
                    return Err(c.field_error(i + 3, "INC", "bad THRU/BY range"));
                }
                let count = ((hi - lo) / by + 1e-9_f64).floor() as usize;
                vals.extend((1..=count).map(|k| lo + k as f64 * by));
                i += if c.word(i + 2) == "BY" { 4 } else { 2 };
                continue;
            }
            vals.push(c.req_real(i, "DVAL")?);
            i += 1;
        }
        if ddval.insert(id, (vals, ci)).is_some() {
            return Err(c.error("duplicate DDVAL id"));
        }
    }

    // RSPINR per rotor: axis and speed relation.
    struct Spin {
        axis: [f64; 3],
        unit: f64,
        rel: Option<IntOrReal>,
        alphar2: f64,
        card: usize,
    }
    let mut spins: BTreeMap<i64, Spin> = BTreeMap::new();
    for ci in list("RSPINR") {
        let c = cx.card(ci);
        let rid = c.req_int(0, "ROTORID")?;
        if !rotor_grids.contains_key(&rid) {
            return Err(c.field_error(0, "ROTORID", format!("rotor {rid} has no ROTORG")));
        }
        let ga = c.req_int(1, "GRIDA")?;
        let gb = c.req_int(2, "GRIDB")?;
        let pa = cx.grid(ci, 1, "GRIDA", ga)?.pos;
        let pb = cx.grid(ci, 2, "GRIDB", gb)?.pos;
        let d = sub(pb, pa);
        if norm(d) == 0.0 {
            return Err(c.field_error(2, "GRIDB", "GRIDA and GRIDB coincide: no spin axis"));
        }
        let unit_w = c.word(3);
        let Some(unit) = speed_factor(&unit_w) else {
            return Err(c.field_error(3, "SPDUNT", format!("'{unit_w}' is not RPM or FREQ")));
        };
        if unit_w.is_empty() {
            cx.note(Severity::Note, ci, "SPDUNT blank: RPM assumed");
        }
        let rel = c.int_or_real(4, "SPTID")?;
        let gr = c.real_or(8, "GR", 0.0)?;
        let alphar1 = c.real_or(9, "ALPHAR1", 0.0)?;
        let alphar2 = c.real_or(10, "ALPHAR2", 0.0)?;
        if gr != 0.0 {
            cx.note(
                Severity::Unsupported,
                ci,
                format!("rotor structural damping GR = {gr} ignored"),
            );
        }
        if alphar1 != 0.0 {
            cx.note(
                Severity::Unsupported,
                ci,
                format!("mass-proportional rotor damping ALPHAR1 = {alphar1} ignored"),
            );
        }
        if alphar2 != 0.0 {
            cx.note(
                Severity::Note,
                ci,
                "ALPHAR2 read as Whirl's internal (rotating) damping β",
            );
        }
        if c.len() > 11 {
            cx.note(Severity::Unsupported, ci, "fields after ALPHAR2 ignored");
        }
        if spins
            .insert(
                rid,
                Spin {
                    axis: normalize(d),
                    unit,
                    rel,
                    alphar2,
                    card: ci,
                },
            )
            .is_some()
        {
            return Err(cx.card(ci).error("second RSPINR for this rotor"));
        }
        if unit_w != speed_unit && rid == ref_rotor && speed_unit.is_empty() {
            speed_unit = unit_w;
        }
    }
    // Speeds of every rotor against the reference: Ω_j = offset + ratio·Ω_ref.
    let rel_list = |cx: &Ctx, rid: i64| -> Result<Option<Vec<f64>>, ImportError> {
        let Some(s) = spins.get(&rid) else {
            return Ok(None);
        };
        match s.rel {
            Some(IntOrReal::Int(id)) => match ddval.get(&id) {
                Some((v, _)) => Ok(Some(v.iter().map(|x| x * s.unit).collect())),
                None => Err(cx.card(s.card).field_error(
                    4,
                    "SPTID",
                    format!("DDVAL {id} is not defined"),
                )),
            },
            _ => Ok(None),
        }
    };
    let ref_list = rel_list(&cx, ref_rotor)?;

    // CAMPBLL: the reference speeds.
    let camp_sel = deck
        .case
        .selections
        .get("CAMPBELL")
        .and_then(|(v, _, _)| v.parse::<i64>().ok());
    let mut speeds: Option<Vec<f64>> = None;
    let unit = speed_factor(&speed_unit).unwrap_or(PI / 30.0);
    for ci in list("CAMPBLL") {
        let c = cx.card(ci);
        let id = c.req_int(0, "CID")?;
        if camp_sel.is_some_and(|s| s != id) || speeds.is_some() {
            cx.note(Severity::Note, ci, "not selected: another CAMPBLL is used");
            continue;
        }
        let parm = c.word(1);
        if !parm.is_empty() && parm != "SPEED" {
            return Err(c.field_error(1, "PARM", format!("'{parm}' is not SPEED")));
        }
        let did = c.req_int(2, "DDVALID")?;
        let Some((v, _)) = ddval.get(&did) else {
            return Err(c.field_error(2, "DDVALID", format!("DDVAL {did} is not defined")));
        };
        let mut v: Vec<f64> = v.iter().map(|x| x * unit).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        if v.is_empty() {
            return Err(c.field_error(2, "DDVALID", "the speed list is empty"));
        }
        cx.note(
            Severity::Note,
            ci,
            format!(
                "{} Campbell speeds read (the sweep of the workbench, of `whirl render` without \
                 --max and of `whirl campbell` without --speeds)",
                v.len()
            ),
        );
        speeds = Some(v);
    }

    // Beam elements.
    struct Beam {
        eid: i64,
        pid: i64,
        ga: i64,
        gb: i64,
        orient: Option<[f64; 3]>,
        card: usize,
    }
    let mut beams = Vec::new();
    let mut eids: HashMap<i64, usize> = HashMap::new();
    let mut check_eid = |cx: &Ctx, ci: usize, eid: i64| -> Result<(), ImportError> {
        if let Some(prev) = eids.insert(eid, ci) {
            return Err(cx.card(ci).error(format!(
                "duplicate element id {eid} (first at {})",
                cx.card(prev).at()
            )));
        }
        Ok(())
    };
    for kind in ["CBAR", "CBEAM"] {
        for ci in list(kind) {
            let c = cx.card(ci);
            let eid = c.req_int(0, "EID")?;
            check_eid(&cx, ci, eid)?;
            let pid = c.int_or(1, "PID", eid)?;
            let ga = c.req_int(2, "GA")?;
            let gb = c.req_int(3, "GB")?;
            let pa = cx.grid(ci, 2, "GA", ga)?.pos;
            cx.grid(ci, 3, "GB", gb)?;
            let orient = match c.int_or_real(4, "X1/G0")? {
                Some(IntOrReal::Int(g0)) => Some(sub(cx.grid(ci, 4, "G0", g0)?.pos, pa)),
                Some(IntOrReal::Real(x1)) => {
                    let v = [x1, c.real_or(5, "X2", 0.0)?, c.real_or(6, "X3", 0.0)?];
                    let gcd = cx.grids[&ga].cd;
                    let sys = cx.coord(ci, 4, "CD of GA", gcd)?;
                    Some(mat_t_vec(&sys.rot, v))
                }
                None => None,
            };
            let c = cx.card(ci);
            let extra =
                (8..c.fields.len()).any(|i| !c.blank(i)) || (!c.blank(7) && c.word(7) != "GGG");
            if extra {
                cx.note(
                    Severity::Unsupported,
                    ci,
                    "pin flags, offsets and OFFT/BIT ignored",
                );
            }
            beams.push(Beam {
                eid,
                pid,
                ga,
                gb,
                orient,
                card: ci,
            });
        }
    }

    // Grids in use.
    let mut used: BTreeSet<i64> = BTreeSet::new();
    let mut nodes_extra: Vec<NodeSpec> = Vec::new();
    let mut mats_used: BTreeSet<i64> = BTreeSet::new();

    // Rotors: axis, speeds, nodes.
    let mut rotors: Vec<RotorSpec> = Vec::new();
    let mut rotor_index: HashMap<i64, usize> = HashMap::new();
    let mut frames_of: HashMap<i64, RotorFrame> = HashMap::new();
    for (&rid, grids) in &rotor_grids {
        let rcard = rotor_card[&rid];
        let axis = match spins.get(&rid) {
            Some(s) => s.axis,
            None => {
                cx.note(Severity::Approximated, rcard, "no RSPINR: the axis runs from the first grid listed to the last, speed as the reference rotor's");
                let (a, b) = (
                    cx.grids[&grids[0]].pos,
                    cx.grids[grids.last().unwrap_or(&grids[0])].pos,
                );
                if norm(sub(b, a)) == 0.0 {
                    return Err(cx
                        .card(rcard)
                        .error("cannot find a spin axis (add an RSPINR)"));
                }
                normalize(sub(b, a))
            }
        };
        let frame = RotorFrame::from_axis(axis);
        frames_of.insert(rid, frame);
        let (mut ratio, mut offset) = (1.0, 0.0);
        if rid != ref_rotor {
            let s = spins.get(&rid);
            match (s.and_then(|s| s.rel), rel_list(&cx, rid)?, &ref_list) {
                (Some(IntOrReal::Real(r)), _, _) => ratio = r,
                (Some(IntOrReal::Int(_)), Some(list), Some(rl))
                    if list.len() == rl.len() && rl.len() >= 2 =>
                {
                    let n = rl.len() as f64;
                    let (mx, my) = (rl.iter().sum::<f64>() / n, list.iter().sum::<f64>() / n);
                    let sxx: f64 = rl.iter().map(|x| (x - mx) * (x - mx)).sum();
                    let sxy: f64 = rl.iter().zip(&list).map(|(x, y)| (x - mx) * (y - my)).sum();
                    if sxx <= 0.0 {
                        return Err(cx.card(s.map_or(rcard, |s| s.card)).field_error(
                            4,
                            "SPTID",
                            "the reference rotor's speeds do not vary",
                        ));
                    }
                    ratio = sxy / sxx;
                    offset = my - ratio * mx;
                    let worst = rl
                        .iter()
                        .zip(&list)
                        .map(|(x, y)| (offset + ratio * x - y).abs())
                        .fold(0.0, f64::max);
                    let scale_v = list.iter().fold(0.0f64, |m, y| m.max(y.abs())).max(1e-300);
                    if worst > 1e-9 * scale_v {
                        cx.note(Severity::Approximated, s.map_or(rcard, |s| s.card), format!("rotor speeds are not an affine function of the reference speed: least-squares fit Ω = {offset:.6} + {ratio:.6}·Ω_ref (worst error {worst:.3e} rad/s)"));
                    }
                }
                (Some(IntOrReal::Int(_)), _, _) => {
                    return Err(cx.card(s.map_or(rcard, |s| s.card)).field_error(
                        4,
                        "SPTID",
                        "a DDVAL speed list needs the reference rotor's list of the same length",
                    ));
                }
                (None, _, _) => {}
            }
        } else if let Some(s) = spins.get(&rid)
            && let Some(IntOrReal::Real(r)) = s.rel
            && r != 1.0
        {
            cx.note(
                Severity::Note,
                s.card,
                format!("the reference rotor's relative speed {r} is taken as 1"),
            );
        }
        let alphar2 = spins.get(&rid).map_or(0.0, |s| s.alphar2);
        let mut sorted = grids.clone();
        sorted.sort_by(|a, b| dot(cx.grids[a].pos, axis).total_cmp(&dot(cx.grids[b].pos, axis)));
        sorted.dedup();
        rotor_index.insert(rid, rotors.len());
        for g in &sorted {
            used.insert(*g);
        }
        rotors.push(RotorSpec {
            name: format!("rotor{rid}"),
            speed_ratio: ratio,
            speed_offset: offset,
            material: None,
            origin: [0.0; 3],
            axis: Some(axis),
            shear: true,
            rotary_inertia: true,
            gyroscopic: true,
            rayleigh: None,
            internal_damping: (alphar2 != 0.0).then_some(InternalDampingSpec { beta: alphar2 }),
            stations: Vec::new(),
            nodes: sorted.iter().map(|g| gname(*g)).collect(),
            elements: Vec::new(),
            disks: Vec::new(),
            masses: Vec::new(),
            internal_dampers: Vec::new(),
        });
    }
    let mut doc = super::empty_document();

    let mat_name = |mid: i64| format!("mat{mid}");
    let mut has_mass: BTreeSet<i64> = BTreeSet::new();
    let mut rotor_shear: BTreeMap<i64, BTreeSet<bool>> = BTreeMap::new();
    for b in &beams {
        let ci = b.card;
        let Some(p) = props.get(&b.pid) else {
            return Err(cx.card(ci).field_error(
                1,
                "PID",
                format!(
                    "property {} is not defined (PBAR, PBARL, PBEAM or PBEAML)",
                    b.pid
                ),
            ));
        };
        let Some(mat) = cx.mats.get(&p.mid).copied() else {
            return Err(cx.card(p.card).field_error(
                1,
                "MID",
                format!("material {} is not defined (MAT1)", p.mid),
            ));
        };
        if mat.rho <= 0.0 {
            return Err(cx.card(mat.card).field_error(
                4,
                "RHO",
                "Whirl's elements need a positive density",
            ));
        }
        mats_used.insert(p.mid);
        let (ra, rb) = (
            grid_rotor.get(&b.ga).copied(),
            grid_rotor.get(&b.gb).copied(),
        );
        match (ra, rb) {
            (Some(r1), Some(r2)) if r1 == r2 => {
                let axis = frames_of[&r1].e;
                let d = sub(cx.grids[&b.gb].pos, cx.grids[&b.ga].pos);
                let len = norm(d);
                if len == 0.0 {
                    return Err(cx.card(ci).error("zero length"));
                }
                let along = dot(d, axis);
                if along.abs() < len * (1.0 - 1e-9) {
                    return Err(cx
                        .card(ci)
                        .error("a rotor element must run along the rotor's spin axis"));
                }
                let (mut od, mut id) = match &p.section {
                    Section::Tube { od, id } => (*od, *id),
                    Section::General { a, i1, i2, j } => {
                        let i = 0.5 * (i1 + i2);
                        if (i1 - i2).abs() > 1e-9 * i.abs().max(1e-300) || *a <= 0.0 || i <= 0.0 {
                            return Err(cx.card(p.card).error(
                                "a rotor element needs a circular section (I1 = I2 > 0, A > 0)",
                            ));
                        }
                        let od2 = 8.0 * i / a + 2.0 * a / PI;
                        let mut id2 = 8.0 * i / a - 2.0 * a / PI;
                        if id2 < -1e-9 * od2 {
                            return Err(cx
                                .card(p.card)
                                .error("A and I do not describe a hollow circle"));
                        }
                        id2 = id2.max(0.0);
                        let jt = 2.0 * i;
                        if (j - jt).abs() > 1e-6 * jt {
                            cx.note(
                                Severity::Approximated,
                                p.card,
                                format!("rotor section: J = {j} replaced by the tube's 2I = {jt}"),
                            );
                        }
                        cx.note(Severity::Note, p.card, format!("general section read as the tube of the same A and I: od = {:.6e}, id = {:.6e}", od2.sqrt(), id2.sqrt()));
                        ([od2.sqrt(); 2], [id2.sqrt(); 2])
                    }
                };
                let (mut from, mut to) = (b.ga, b.gb);
                if along < 0.0 {
                    std::mem::swap(&mut from, &mut to);
                    od.swap(0, 1);
                    id.swap(0, 1);
                }
                rotor_shear.entry(r1).or_default().insert(p.shear);
                has_mass.insert(b.ga);
                has_mass.insert(b.gb);
                let ri = rotor_index[&r1];
                rotors[ri].elements.push(ShaftSpec {
                    from: gname(from),
                    to: gname(to),
                    od: od[0],
                    id: id[0],
                    od_end: (od[1] != od[0]).then_some(od[1]),
                    id_end: (id[1] != id[0]).then_some(id[1]),
                    material: Some(mat_name(p.mid)),
                });
                let _ = b.eid;
            }
            (None, None) => {
                let section = match &p.section {
                    Section::Tube { od, id } => {
                        if od[0] != od[1] || id[0] != id[1] {
                            cx.note(
                                Severity::Approximated,
                                ci,
                                "tapered stator beam: end A section used throughout",
                            );
                        }
                        SectionSpec {
                            od: Some(od[0]),
                            id: (id[0] > 0.0).then_some(id[0]),
                            ..Default::default()
                        }
                    }
                    Section::General { a, i1, i2, j } => SectionSpec {
                        a: Some(*a),
                        // Whirl's Ix is about the orientation axis (Nastran's element y): I2.
                        ix: Some(*i2),
                        iy: Some(*i1),
                        j: Some(*j),
                        ..Default::default()
                    },
                };
                used.insert(b.ga);
                used.insert(b.gb);
                doc.stator.frames.push(FrameSpec {
                    from: gname(b.ga),
                    to: gname(b.gb),
                    section,
                    orient: b.orient,
                    material: Some(mat_name(p.mid)),
                });
            }
            _ => {
                return Err(cx.card(ci).error("joins a rotor grid to a stator grid or another rotor: connect them through a bearing (CBUSH, CELAS, …)"));
            }
        }
    }
    for (rid, s) in &rotor_shear {
        let ri = rotor_index[rid];
        if s.len() > 1 {
            cx.note(Severity::Approximated, rotor_card[rid], "some rotor sections include shear deformation and some do not: Whirl includes it throughout");
        }
        rotors[ri].shear = s.contains(&true);
    }

    // Rigid links (RBE2 with all six components) between stator grids.
    let mut slave_of: HashMap<i64, i64> = HashMap::new();
    for ci in list("RBE2") {
        let c = cx.card(ci);
        let eid = c.req_int(0, "EID")?;
        check_eid(&cx, ci, eid)?;
        let gn = c.req_int(1, "GN")?;
        cx.grid(ci, 1, "GN", gn)?;
        let cm = components(c, 2, "CM")?;
        // Dependent grids, then an optional real ALPHA at the end.
        let mut gms = Vec::new();
        let mut i = 3;
        while i < c.len() {
            if c.blank(i) {
                i += 1;
                continue;
            }
            if c.word(i) == "THRU" {
                let lo = *gms
                    .last()
                    .ok_or_else(|| c.field_error(i, "GM", "THRU needs a grid before it"))?;
                let hi = c.req_int(i + 1, "GM")?;
                if hi < lo || hi - lo > 1_000_000 {
                    return Err(c.field_error(i + 1, "GM", "bad THRU range"));
                }
                gms.extend(lo + 1..=hi);
                i += 2;
                continue;
            }
            match crate::interop::bulk::parse_int(c.text(i)) {
                Some(g) => gms.push(g),
                None if i + 1 >= c.len() => {
                    cx.note(Severity::Unsupported, ci, "thermal expansion ALPHA ignored");
                }
                None => {
                    return Err(c.field_error(
                        i,
                        "GM",
                        format!("'{}' is not a grid id", c.text(i)),
                    ));
                }
            }
            i += 1;
        }
        for &g in &gms {
            cx.grid(ci, 3, "GM", g)?;
        }
        let rotorish =
            grid_rotor.contains_key(&gn) || gms.iter().any(|g| grid_rotor.contains_key(g));
        if cm != [true; 6] || rotorish {
            cx.note(
                Severity::Unsupported,
                ci,
                if rotorish {
                    "RBE2 on rotor grids is not supported (Whirl's rigid links join stator nodes)"
                } else {
                    "RBE2 with fewer than all six dependent components is not supported"
                },
            );
            continue;
        }
        used.insert(gn);
        for &g in &gms {
            used.insert(g);
            if slave_of.insert(g, gn).is_some() {
                return Err(cx
                    .card(ci)
                    .error(format!("grid {g} is already dependent on another RBE2")));
            }
        }
        doc.stator.rigid_links.push(RigidLinkSpec {
            master: gname(gn),
            slaves: gms.iter().map(|g| gname(*g)).collect(),
        });
    }

    // Concentrated masses.
    for ci in list("CONM2") {
        let c = cx.card(ci);
        let eid = c.req_int(0, "EID")?;
        check_eid(&cx, ci, eid)?;
        let g = c.req_int(1, "G")?;
        let gpos = cx.grid(ci, 1, "G", g)?.pos;
        let cid = c.int_or(2, "CID", 0)?;
        let m = c.req_real(3, "M")? * cx.wtmass;
        if m < 0.0 {
            return Err(c.field_error(3, "M", "must not be negative"));
        }
        let x = [
            c.real_or(4, "X1", 0.0)?,
            c.real_or(5, "X2", 0.0)?,
            c.real_or(6, "X3", 0.0)?,
        ];
        let names = ["I11", "I21", "I22", "I31", "I32", "I33"];
        let mut iv = [0.0; 6];
        for k in 0..6 {
            iv[k] = c.real_or(8 + k, names[k], 0.0)? * cx.wtmass;
        }
        let il: M3 = [
            [iv[0], -iv[1], -iv[3]],
            [-iv[1], iv[2], -iv[4]],
            [-iv[3], -iv[4], iv[5]],
        ];
        let (r, ib) = if cid == -1 {
            (sub(x, gpos), il)
        } else {
            if cid < -1 {
                return Err(c.field_error(2, "CID", "must be -1 or a coordinate system id"));
            }
            let sys = cx.coord(ci, 2, "CID", cid)?;
            (mat_t_vec(&sys.rot, x), to_basic(&sys.rot, &il))
        };
        let offset = norm(r) > 0.0;
        has_mass.insert(g);
        used.insert(g);
        if let Some(rid) = grid_rotor.get(&g) {
            let fr = frames_of[rid];
            let mut it = ib;
            if offset {
                // Parallel-axis transfer to the grid; the translation–rotation coupling m·r is
                // what Whirl's disks cannot hold.
                let r2 = dot(r, r);
                let mut pa = outer(r, r, -m);
                for (k, row) in pa.iter_mut().enumerate() {
                    row[k] += m * r2;
                }
                add3(&mut it, &pa);
                cx.note(Severity::Approximated, ci, format!("offset {:?} on a rotor grid: inertia moved to the grid by the parallel-axis rule, mass–rotation coupling (m·r) dropped", r));
            }
            let loc = to_local(&fr.rotation(), &it);
            let (ia, ibb, ie) = (loc[0][0], loc[1][1], loc[2][2]);
            let scale_i = max_abs(&loc).max(1e-300);
            let off = loc[0][1].abs().max(loc[0][2].abs()).max(loc[1][2].abs());
            let mut id_d = ia;
            if (ia - ibb).abs() > 1e-9 * scale_i || off > 1e-9 * scale_i {
                id_d = 0.5 * (ia + ibb);
                cx.note(Severity::Approximated, ci, format!("inertia is not axisymmetric about the spin axis: Whirl's disk takes Id = {id_d:.6e} (mean of {ia:.6e}, {ibb:.6e}), products of inertia dropped"));
            }
            let ri = rotor_index[rid];
            if max_abs(&loc) == 0.0 {
                rotors[ri].masses.push(MassSpec {
                    at: gname(g),
                    m,
                    inertia: [0.0; 3],
                });
            } else {
                rotors[ri].disks.push(DiskSpec {
                    at: gname(g),
                    body: DiskBody {
                        m: Some(m),
                        ip: Some(ie),
                        id_inertia: Some(id_d),
                        od: None,
                        id: None,
                        width: None,
                        material: None,
                    },
                });
            }
        } else {
            let off = ib[0][1].abs().max(ib[0][2].abs()).max(ib[1][2].abs());
            if off > 1e-9 * max_abs(&ib).max(1e-300) {
                cx.note(Severity::Approximated, ci, "products of inertia (in basic axes) dropped: Whirl's point masses have diagonal inertia");
            }
            let inertia = [ib[0][0], ib[1][1], ib[2][2]];
            if offset {
                let name = format!("G{g}.cg{eid}");
                let pos = [gpos[0] + r[0], gpos[1] + r[1], gpos[2] + r[2]];
                nodes_extra.push(NodeSpec {
                    name: name.clone(),
                    pos,
                    fixed: Vec::new(),
                });
                let master = slave_of.get(&g).copied().unwrap_or(g);
                match doc
                    .stator
                    .rigid_links
                    .iter_mut()
                    .find(|l| l.master == gname(master))
                {
                    Some(l) => l.slaves.push(name.clone()),
                    None => doc.stator.rigid_links.push(RigidLinkSpec {
                        master: gname(master),
                        slaves: vec![name.clone()],
                    }),
                }
                used.insert(master);
                cx.note(Severity::Note, ci, "offset mass placed on a node at its centre of gravity, rigidly linked to the grid");
                doc.stator.masses.push(MassSpec {
                    at: name,
                    m,
                    inertia,
                });
            } else {
                doc.stator.masses.push(MassSpec {
                    at: gname(g),
                    m,
                    inertia,
                });
            }
        }
    }
    for k in ["CONM1", "CMASS1", "CMASS2", "CMASS3", "CMASS4"] {
        for ci in list(k) {
            cx.note(
                Severity::Unsupported,
                ci,
                "mass element not supported (use CONM2)",
            );
        }
    }

    // Springs, dampers and bushings, merged per pair of grids.
    let mut conns: BTreeMap<(i64, i64), Conn> = BTreeMap::new();
    let dir_of = |cx: &Ctx,
                  ci: usize,
                  g: i64,
                  comp: i64,
                  field: usize|
     -> Result<(usize, [f64; 3]), ImportError> {
        if !(1..=6).contains(&comp) {
            return Err(cx.card(ci).field_error(
                field,
                "C",
                format!("component {comp} is not 1-6"),
            ));
        }
        let gfield = if field == 3 { "G1" } else { "G2" };
        let cd = cx.grid(ci, field - 1, gfield, g)?.cd;
        let sys = cx.coord(ci, field - 1, "CD", cd)?;
        let k = ((comp - 1) % 3) as usize;
        Ok((((comp - 1) / 3) as usize, sys.rot[k]))
    };
    // Key with the rotor grid first; 0 stands for ground.
    let key = |a: i64, b: i64| -> (i64, i64) {
        let ra = grid_rotor.contains_key(&a);
        let rb = b != 0 && grid_rotor.contains_key(&b);
        if (rb && !ra) || (a == 0) {
            (b, a)
        } else {
            (a, b)
        }
    };
    for kind in ["CELAS1", "CELAS2", "CDAMP1", "CDAMP2"] {
        for ci in list(kind) {
            let c = cx.card(ci);
            let eid = c.req_int(0, "EID")?;
            check_eid(&cx, ci, eid)?;
            let value = if kind.ends_with('2') {
                c.req_real(1, if kind.starts_with("CELAS") { "K" } else { "B" })?
            } else {
                let pid = c.int_or(1, "PID", eid)?;
                let table = if kind.starts_with("CELAS") {
                    &scalar_k
                } else {
                    &scalar_b
                };
                match table.get(&pid) {
                    Some((v, _)) => *v,
                    None => {
                        return Err(c.field_error(
                            1,
                            "PID",
                            format!(
                                "property {pid} is not defined ({})",
                                if kind.starts_with("CELAS") {
                                    "PELAS"
                                } else {
                                    "PDAMP"
                                }
                            ),
                        ));
                    }
                }
            };
            let g1 = c.int_or(2, "G1", 0)?;
            let c1 = c.int_or(3, "C1", 0)?;
            let g2 = c.int_or(4, "G2", 0)?;
            let c2 = c.int_or(5, "C2", 0)?;
            if kind == "CELAS2" && c.real_or(6, "GE", 0.0)? != 0.0 {
                cx.note(Severity::Unsupported, ci, "structural damping GE ignored");
            }
            let (ga, ca, gb, cb) = if g1 == 0 {
                (g2, c2, 0, 0)
            } else {
                (g1, c1, g2, c2)
            };
            if ga == 0 {
                return Err(c.field_error(2, "G1", "needs a grid"));
            }
            let (blk, va) = dir_of(&cx, ci, ga, ca, if g1 == 0 { 5 } else { 3 })?;
            if gb != 0 {
                let (blk2, vb) = dir_of(&cx, ci, gb, cb, 5)?;
                if blk2 != blk || norm(sub(va, vb)) > 1e-12 {
                    cx.note(Severity::Unsupported, ci, "a scalar element between different directions of two grids is not supported");
                    continue;
                }
            }
            let k = key(ga, gb);
            used.insert(ga);
            if gb != 0 {
                used.insert(gb);
            }
            let conn = conns.entry(k).or_insert_with(|| Conn {
                name: format!("{kind}_{eid}"),
                six: Six::default(),
                cards: Vec::new(),
            });
            conn.cards.push(ci);
            let target = if kind.starts_with("CELAS") {
                &mut conn.six.k
            } else {
                &mut conn.six.c
            };
            Six::add_dir(target, blk, va, value);
        }
    }
    for ci in list("CBUSH") {
        let c = cx.card(ci);
        let eid = c.req_int(0, "EID")?;
        check_eid(&cx, ci, eid)?;
        let pid = c.int_or(1, "PID", eid)?;
        let Some(&(kv, bv, _)) = bush.get(&pid) else {
            return Err(c.field_error(1, "PID", format!("property {pid} is not defined (PBUSH)")));
        };
        let ga = c.req_int(2, "GA")?;
        let gb = c.int_or(3, "GB", 0)?;
        let pa = cx.grid(ci, 2, "GA", ga)?.pos;
        let pb = if gb != 0 {
            Some(cx.grid(ci, 3, "GB", gb)?.pos)
        } else {
            None
        };
        let cid = c.int(7, "CID")?;
        let axes: M3 = match cid {
            Some(cid) if cid >= 0 => cx.coord(ci, 7, "CID", cid)?.rot,
            _ => {
                let along = pb.map(|p| sub(p, pa)).filter(|d| norm(*d) > 0.0);
                match along {
                    Some(d) => {
                        let x = normalize(d);
                        let v = match c.int_or_real(4, "X1/GO")? {
                            Some(IntOrReal::Int(g0)) => sub(cx.grid(ci, 4, "GO", g0)?.pos, pa),
                            Some(IntOrReal::Real(x1)) => {
                                // X1–X3 are in GA's displacement system CD (MSC QRG).
                                let v = [x1, c.real_or(5, "X2", 0.0)?, c.real_or(6, "X3", 0.0)?];
                                let gcd = cx.grid(ci, 2, "GA", ga)?.cd;
                                let sys = cx.coord(ci, 4, "CD of GA", gcd)?;
                                mat_t_vec(&sys.rot, v)
                            }
                            None => {
                                return Err(c.field_error(
                                    4,
                                    "X1/GO",
                                    "a CBUSH between separate grids needs an orientation or CID",
                                ));
                            }
                        };
                        let yr = sub(v, scale(x, dot(v, x)));
                        if norm(yr) == 0.0 {
                            return Err(c.field_error(
                                4,
                                "X1/GO",
                                "orientation is parallel to the element",
                            ));
                        }
                        let y = normalize(yr);
                        [x, y, cross(x, y)]
                    }
                    None => {
                        cx.note(
                            Severity::Note,
                            ci,
                            "coincident or grounded CBUSH without CID: basic axes assumed",
                        );
                        IDENT
                    }
                }
            }
        };
        let c = cx.card(ci);
        if (8..c.fields.len()).any(|i| !c.blank(i)) {
            cx.note(
                Severity::Unsupported,
                ci,
                "spring-damper offset (S, OCID, S1–S3) ignored",
            );
        }
        let k = key(ga, gb);
        used.insert(ga);
        if gb != 0 {
            used.insert(gb);
        }
        let conn = conns.entry(k).or_insert_with(|| Conn {
            name: format!("CBUSH_{eid}"),
            six: Six::default(),
            cards: Vec::new(),
        });
        conn.cards.push(ci);
        for i in 0..6 {
            Six::add_dir(&mut conn.six.k, i / 3, axes[i % 3], kv[i]);
            Six::add_dir(&mut conn.six.c, i / 3, axes[i % 3], bv[i]);
        }
    }
    for ci in list("CBUSH2D") {
        let c = cx.card(ci);
        let eid = c.req_int(0, "EID")?;
        check_eid(&cx, ci, eid)?;
        let pid = c.int_or(1, "PID", eid)?;
        let Some(&(kv, bv, mv, _)) = bush2d.get(&pid) else {
            return Err(c.field_error(
                1,
                "PID",
                format!("property {pid} is not defined (PBUSH2D)"),
            ));
        };
        let ga = c.req_int(2, "GA")?;
        let gb = c.int_or(3, "GB", 0)?;
        cx.grid(ci, 2, "GA", ga)?;
        if gb != 0 {
            cx.grid(ci, 3, "GB", gb)?;
        }
        let cid = c.int_or(4, "CID", 0)?;
        let sys = cx.coord(ci, 4, "CID", cid)?;
        let plane = c.word(5);
        let (i1, i2) = match plane.as_str() {
            "" | "XY" => (0, 1),
            "YZ" => (1, 2),
            "ZX" => (2, 0),
            other => {
                return Err(c.field_error(5, "PLANE", format!("'{other}' is not XY, YZ or ZX")));
            }
        };
        if !c.blank(6) {
            cx.note(Severity::Unsupported, ci, "SPTID ignored");
        }
        let u = [sys.rot[i1], sys.rot[i2]];
        let k = key(ga, gb);
        used.insert(ga);
        if gb != 0 {
            used.insert(gb);
        }
        let conn = conns.entry(k).or_insert_with(|| Conn {
            name: format!("CBUSH2D_{eid}"),
            six: Six::default(),
            cards: Vec::new(),
        });
        conn.cards.push(ci);
        for p in 0..2 {
            for q in 0..2 {
                Six::add_pair(&mut conn.six.k, 0, u[p], u[q], kv[p][q]);
                Six::add_pair(&mut conn.six.c, 0, u[p], u[q], bv[p][q]);
                Six::add_pair(&mut conn.six.m, 0, u[p], u[q], mv[p][q]);
            }
        }
    }
    for k in [
        "CELAS3", "CELAS4", "CDAMP3", "CDAMP4", "CBUSH1D", "CVISC", "CGAP", "CROD", "CONROD",
        "CTUBE", "PROD", "PTUBE",
    ] {
        for ci in list(k) {
            cx.note(Severity::Unsupported, ci, "element kind not supported");
        }
    }
    let mut bearing_names: BTreeSet<String> = BTreeSet::new();
    for ((a, b), conn) in &conns {
        let first = conn.cards[0];
        if conn.cards.len() > 1 {
            cx.note(
                Severity::Note,
                first,
                format!(
                    "{} elements between the same grids merged into one",
                    conn.cards.len()
                ),
            );
        }
        let six = &conn.six;
        let tblk = |m: &[[f64; 6]; 6], bi: usize, bj: usize| -> M3 {
            let mut o = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    o[i][j] = m[3 * bi + i][3 * bj + j];
                }
            }
            o
        };
        if let Some(rid) = grid_rotor.get(a) {
            let fr = frames_of[rid].rotation();
            let mut spec = BearingSpec {
                name: conn.name.clone(),
                node: gname(*a),
                to: (*b != 0).then(|| gname(*b)),
                ..Default::default()
            };
            let mut n = 2;
            while !bearing_names.insert(spec.name.clone()) {
                spec.name = format!("{}_{n}", conn.name);
                n += 1;
            }
            for (mi, m) in [&six.k, &six.c, &six.m].into_iter().enumerate() {
                let t = to_local(&fr, &tblk(m, 0, 0));
                let q = to_local(&fr, &tblk(m, 1, 1));
                let cross_blk = max_abs(&tblk(m, 0, 1)).max(max_abs(&tblk(m, 1, 0)));
                let s = max_abs(&t).max(max_abs(&q)).max(1e-300);
                let tiny = 1e-12 * s;
                let axial_cross = t[0][2]
                    .abs()
                    .max(t[1][2].abs())
                    .max(t[2][0].abs())
                    .max(t[2][1].abs());
                let rot_cross = q[0][1]
                    .abs()
                    .max(q[1][0].abs())
                    .max(q[0][2].abs())
                    .max(q[2][0].abs())
                    .max(q[1][2].abs())
                    .max(q[2][1].abs());
                if axial_cross > tiny || rot_cross > tiny || cross_blk > tiny {
                    cx.note(Severity::Approximated, first, "couplings between axial, lateral and rotational directions dropped (Whirl's bearings have none)");
                }
                match mi {
                    0 => {
                        spec.kxx = Coef::Constant(t[0][0]);
                        spec.kxy = Coef::Constant(t[0][1]);
                        spec.kyx = Coef::Constant(t[1][0]);
                        spec.kyy = Coef::Constant(t[1][1]);
                        spec.kzz = Coef::Constant(t[2][2]);
                        spec.ktors = Coef::Constant(q[2][2]);
                        if (q[0][0] - q[1][1]).abs() > tiny {
                            cx.note(Severity::Approximated, first, format!("tilt stiffnesses differ ({:e}, {:e}): Whirl's ktilt takes their mean", q[0][0], q[1][1]));
                        }
                        spec.ktilt = Coef::Constant(0.5 * (q[0][0] + q[1][1]));
                    }
                    1 => {
                        spec.cxx = Coef::Constant(t[0][0]);
                        spec.cxy = Coef::Constant(t[0][1]);
                        spec.cyx = Coef::Constant(t[1][0]);
                        spec.cyy = Coef::Constant(t[1][1]);
                        spec.czz = Coef::Constant(t[2][2]);
                        if q[0][0].abs().max(q[1][1].abs()).max(q[2][2].abs()) > tiny {
                            cx.note(
                                Severity::Unsupported,
                                first,
                                "rotational damping dropped (Whirl's bearings have none)",
                            );
                        }
                    }
                    _ => {
                        spec.mxx = Coef::Constant(t[0][0]);
                        spec.myy = Coef::Constant(t[1][1]);
                        if t[0][1].abs().max(t[1][0].abs()).max(t[2][2].abs()) > tiny {
                            cx.note(Severity::Unsupported, first, "cross or axial added mass dropped (Whirl's bearings have mxx, myy)");
                        }
                    }
                }
            }
            doc.bearings.push(spec);
        } else {
            let t = tblk(&six.k, 0, 0);
            let q = tblk(&six.k, 1, 1);
            let tc = tblk(&six.c, 0, 0);
            let qc = tblk(&six.c, 1, 1);
            let mut off = 0.0f64;
            let mut scale_v = 0.0f64;
            for m in [&t, &q, &tc, &qc] {
                scale_v = scale_v.max(max_abs(m));
                for (i, row) in m.iter().enumerate() {
                    for (j, v) in row.iter().enumerate() {
                        if i != j {
                            off = off.max(v.abs());
                        }
                    }
                }
            }
            if off > 1e-12 * scale_v.max(1e-300) {
                cx.note(Severity::Approximated, first, "off-diagonal terms (in basic axes) dropped: Whirl's stator springs are diagonal");
            }
            if max_abs(&tblk(&six.m, 0, 0)) > 0.0 {
                cx.note(
                    Severity::Unsupported,
                    first,
                    "added mass of a stator bushing dropped",
                );
            }
            let k = [t[0][0], t[1][1], t[2][2], q[0][0], q[1][1], q[2][2]];
            let cc = [tc[0][0], tc[1][1], tc[2][2], qc[0][0], qc[1][1], qc[2][2]];
            if k.iter().chain(&cc).any(|v| *v < 0.0) {
                return Err(cx
                    .card(first)
                    .error("negative stiffness or damping on a stator spring"));
            }
            doc.stator.springs.push(SpringSpec {
                from: gname(*a),
                to: (*b != 0).then(|| gname(*b)),
                k,
                c: cc,
            });
        }
    }

    // Constraints.
    let spc_sel = deck
        .case
        .selections
        .get("SPC")
        .and_then(|(v, _, _)| v.parse::<i64>().ok());
    let mut spc_sets: BTreeMap<i64, Vec<(i64, [bool; 6], usize)>> = BTreeMap::new();
    for ci in list("SPC") {
        let c = cx.card(ci);
        let sid = c.req_int(0, "SID")?;
        for k in 0..2 {
            let o = 1 + 3 * k;
            if c.blank(o) {
                continue;
            }
            let g = c.req_int(o, "G")?;
            cx.grid(ci, o, "G", g)?;
            let comp = components(c, o + 1, "C")?;
            if c.real_or(o + 2, "D", 0.0)? != 0.0 {
                cx.note(
                    Severity::Unsupported,
                    ci,
                    "enforced displacement D ignored (held at zero)",
                );
            }
            spc_sets.entry(sid).or_default().push((g, comp, ci));
        }
    }
    for ci in list("SPC1") {
        let c = cx.card(ci);
        let sid = c.req_int(0, "SID")?;
        let comp = components(c, 1, "C")?;
        for g in id_list(c, 2, "G")? {
            cx.grid(ci, 2, "G", g)?;
            spc_sets.entry(sid).or_default().push((g, comp, ci));
        }
    }
    for ci in list("SPCADD") {
        cx.note(
            Severity::Unsupported,
            ci,
            "SPCADD not read: select an SPC set directly",
        );
    }
    let mut fixed: BTreeMap<i64, [bool; 6]> = BTreeMap::new();
    if spc_sets.len() > 1 && spc_sel.is_none() {
        cx.report.push(
            Severity::Note,
            file,
            None,
            "SPC",
            "several SPC sets and no SPC selection in case control: all are applied",
        );
    }
    for (sid, entries) in &spc_sets {
        if spc_sel.is_some_and(|s| s != *sid) {
            if let Some((_, _, ci)) = entries.first() {
                cx.note(
                    Severity::Note,
                    *ci,
                    format!("SPC set {sid} not selected by case control"),
                );
            }
            continue;
        }
        for (g, comp, ci) in entries {
            if cx.grids[g].cd != 0 {
                cx.note(
                    Severity::Approximated,
                    *ci,
                    format!(
                        "grid {g} has displacement system CD {}: components taken in basic axes",
                        cx.grids[g].cd
                    ),
                );
            }
            let f = fixed.entry(*g).or_insert([false; 6]);
            for i in 0..6 {
                f[i] |= comp[i];
            }
        }
    }
    for (id, g) in &cx.grids {
        if !g.ps.is_empty() {
            let comp = components(cx.card(g.card), 6, "PS")?;
            let f = fixed.entry(*id).or_insert([false; 6]);
            for i in 0..6 {
                f[i] |= comp[i];
            }
        }
    }

    // Unbalances.
    for ci in list("UNBALNC") {
        let c = cx.card(ci);
        let mass = match c.int_or_real(1, "MASS")? {
            Some(IntOrReal::Real(m)) => m * cx.wtmass,
            Some(IntOrReal::Int(_)) => {
                cx.note(
                    Severity::Unsupported,
                    ci,
                    "MASS given by a table: unbalance dropped",
                );
                continue;
            }
            None => return Err(c.field_error(1, "MASS", "is required but blank")),
        };
        let g = c.req_int(2, "GRID")?;
        cx.grid(ci, 2, "GRID", g)?;
        if !grid_rotor.contains_key(&g) {
            return Err(c.field_error(2, "GRID", format!("grid {g} is not on a rotor")));
        }
        let radius = match c.int_or_real(8, "ROFFSET")? {
            Some(IntOrReal::Real(r)) => r,
            Some(IntOrReal::Int(_)) => {
                cx.note(
                    Severity::Unsupported,
                    ci,
                    "ROFFSET given by a table: unbalance dropped",
                );
                continue;
            }
            None => {
                cx.note(
                    Severity::Note,
                    ci,
                    "ROFFSET blank: radius 1.0 (Nastran's default)",
                );
                1.0
            }
        };
        let theta = c.real_or(9, "THETA", 0.0)?;
        if c.real_or(10, "ZOFFSET", 0.0)? != 0.0 {
            cx.note(
                Severity::Unsupported,
                ci,
                "ZOFFSET ignored: the unbalance acts at the grid",
            );
        }
        if !c.blank(11) || !c.blank(12) {
            cx.note(
                Severity::Unsupported,
                ci,
                "T/FON and T/FOFF ignored: the unbalance acts at every speed",
            );
        }
        cx.note(
            Severity::Note,
            ci,
            "THETA measured from the rotor's first lateral axis a (Whirl's convention)",
        );
        doc.unbalances.push(UnbalanceSpec {
            at: gname(g),
            mass,
            radius,
            phase_deg: theta,
        });
    }

    // Gravity.
    for ci in list("GRAV") {
        let c = cx.card(ci);
        let cid = c.int_or(1, "CID", 0)?;
        let a = c.req_real(2, "A")?;
        let n = [
            c.req_real(3, "N1")?,
            c.real_or(4, "N2", 0.0)?,
            c.real_or(5, "N3", 0.0)?,
        ];
        let sys = cx.coord(ci, 1, "CID", cid)?;
        let nb = mat_t_vec(&sys.rot, n);
        if norm(nb) == 0.0 {
            return Err(c.field_error(3, "N1", "direction must not be zero"));
        }
        doc.gravity = scale(nb, a);
        cx.note(
            Severity::Note,
            ci,
            "sets the model's gravity (used by static analyses)",
        );
    }

    // Cards read above, and the rest.
    let known: BTreeSet<&str> = [
        "GRID", "CORD2R", "MAT1", "PBAR", "PBARL", "PBEAM", "PBEAML", "PELAS", "PDAMP", "PBUSH",
        "PBUSH2D", "CBAR", "CBEAM", "CELAS1", "CELAS2", "CDAMP1", "CDAMP2", "CBUSH", "CBUSH2D",
        "CONM2", "RBE2", "SPC", "SPC1", "ROTORG", "RSPINR", "RGYRO", "CAMPBLL", "DDVAL", "UNBALNC",
        "PARAM", "GRAV", "CORD1R", "CORD1C", "CORD1S", "CORD2C", "CORD2S", "CORD3R", "MAT2",
        "MAT8", "MAT9", "MATS1", "MATT1", "CONM1", "CMASS1", "CMASS2", "CMASS3", "CMASS4",
        "CELAS3", "CELAS4", "CDAMP3", "CDAMP4", "CBUSH1D", "CVISC", "CGAP", "CROD", "CONROD",
        "CTUBE", "PROD", "PTUBE", "SPCADD",
    ]
    .into_iter()
    .collect();
    let analysis: BTreeSet<&str> = [
        "EIGC", "EIGRL", "EIGR", "RSPEED", "FREQ", "FREQ1", "FREQ2", "TABLED1", "DLOAD", "RLOAD1",
        "RLOAD2", "TSTEP", "EIGB", "MDLPRM",
    ]
    .into_iter()
    .collect();
    for (i, c) in deck.cards.iter().enumerate() {
        if known.contains(c.name.as_str()) {
            continue;
        }
        if analysis.contains(c.name.as_str()) {
            cx.note(
                Severity::Note,
                i,
                "analysis-control entry not used by Whirl",
            );
        } else {
            cx.note(Severity::Unsupported, i, "card not supported: ignored");
        }
    }

    // Rotor grids must carry mass.
    for (rid, grids) in &rotor_grids {
        for g in grids {
            if !has_mass.contains(g) {
                let ci = rotor_card[rid];
                return Err(cx.card(ci).error(format!(
                    "rotor grid {g} has no mass: no beam element and no CONM2 on it"
                )));
            }
        }
    }

    // Nodes and materials.
    let grids_all = cx.grids.clone();
    for (id, g) in &grids_all {
        if !used.contains(id) {
            cx.note(
                Severity::Note,
                g.card,
                "grid not used by any element Whirl reads: left out",
            );
            continue;
        }
        let f = fixed.get(id).copied().unwrap_or_default();
        let fixed_names: Vec<String> = if f == [true; 6] {
            vec!["all".into()]
        } else {
            crate::model::DOF_NAMES
                .iter()
                .zip(f)
                .filter(|(_, on)| *on)
                .map(|(n, _)| (*n).to_owned())
                .collect()
        };
        doc.nodes.push(NodeSpec {
            name: gname(*id),
            pos: g.pos,
            fixed: fixed_names,
        });
    }
    for (g, _) in fixed.iter().filter(|(g, _)| !used.contains(g)) {
        if let Some(gr) = cx.grids.get(g) {
            cx.note(
                Severity::Note,
                gr.card,
                "constraint on a grid Whirl leaves out",
            );
        }
    }
    doc.nodes.extend(nodes_extra);
    for mid in &mats_used {
        let m = cx.mats[mid];
        doc.materials.insert(
            mat_name(*mid),
            MaterialSpec {
                e: m.e,
                g: m.g,
                nu: m.nu,
                rho: m.rho,
            },
        );
    }
    doc.rotors = rotors;
    doc.title = format!(
        "Imported from {}",
        Path::new(file)
            .file_name()
            .map_or(file.to_owned(), |f| f.to_string_lossy().into_owned())
    );

    let _ = ref_list;
    let _ = &rel_list;
    Ok(Imported {
        doc,
        report: cx.report,
        speeds,
        format: Format::Nastran,
    })
}
