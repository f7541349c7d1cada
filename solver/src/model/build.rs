//! From a [`Document`] to a validated finite-element model.
//!
//! Every check names the document field at fault, so the file loader can point at the line and
//! column and the editor at the widget.

use std::collections::{BTreeMap, HashMap};

use super::DOF_NAMES;
use super::document::*;
use super::path::{FieldPath, ModelError};
use crate::geom::{cross, dot, norm, normalize, scale, sub};

/// The most finite elements (shaft, frame) a model may ask for; larger requests are rejected
/// before anything is allocated.
pub const MAX_ELEMENTS: u64 = 200_000;

/// An isotropic material with all constants resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus, Pa.
    pub e: f64,
    /// Shear modulus, Pa.
    pub g: f64,
    /// Poisson's ratio, E/(2G) − 1.
    pub nu: f64,
    /// Density, kg/m³.
    pub rho: f64,
}

/// The built-in material library: `steel`, `aluminium` (also `aluminum`), `titanium`.
pub fn builtin_material(name: &str) -> Option<Material> {
    let (e, nu, rho) = match name {
        // Steel with the constants of Friswell et al. (2010) §5.9: E = 211 GPa, G = 81.2 GPa.
        "steel" => (211e9, 211e9 / (2.0 * 81.2e9) - 1.0, 7810.0),
        "aluminium" | "aluminum" => (69e9, 0.33, 2700.0),
        "titanium" => (114e9, 0.34, 4430.0),
        _ => return None,
    };
    Some(Material {
        e,
        g: e / (2.0 * (1.0 + nu)),
        nu,
        rho,
    })
}

/// A node with its position and, if it belongs to one, its rotor.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Unique name.
    pub name: String,
    /// Position, m.
    pub pos: [f64; 3],
    /// Owning rotor, or `None` for a stator node.
    pub rotor: Option<usize>,
    /// Fixed DOFs in the order ux uy uz rx ry rz.
    pub fixed: [bool; 6],
}

/// A right-handed frame (a, b, e) attached to a rotor: e is the spin axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorFrame {
    /// First lateral axis.
    pub a: [f64; 3],
    /// Second lateral axis, e × a.
    pub b: [f64; 3],
    /// Spin axis (unit).
    pub e: [f64; 3],
}

impl RotorFrame {
    /// A frame whose third axis is `e` (normalised); a is the global axis least aligned with e,
    /// made perpendicular, so that e = +z gives a = x, b = y.
    pub fn from_axis(e: [f64; 3]) -> Self {
        let e = normalize(e);
        let cands = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let pick = cands
            .iter()
            .min_by(|p, q| dot(**p, e).abs().total_cmp(&dot(**q, e).abs()))
            .copied()
            .unwrap_or([1.0, 0.0, 0.0]);
        let a = normalize(sub(pick, scale(e, dot(pick, e))));
        let b = cross(e, a);
        Self { a, b, e }
    }

    /// Rows a, b, e: maps global components to rotor components.
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        [self.a, self.b, self.e]
    }
}

/// A rotor: everything that spins together.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotor {
    /// Unique name.
    pub name: String,
    /// Ω = offset + ratio·Ω_ref.
    pub speed_ratio: f64,
    /// Offset, rad/s.
    pub speed_offset: f64,
    /// Spin axis and lateral axes.
    pub frame: RotorFrame,
    /// Node indices, in axial order for station-table rotors.
    pub nodes: Vec<usize>,
    /// Shear deformation on.
    pub shear: bool,
    /// Shaft rotary inertia on.
    pub rotary_inertia: bool,
    /// Gyroscopic terms on.
    pub gyroscopic: bool,
    /// Rayleigh damping of the rotor's elements.
    pub rayleigh: RayleighSpec,
    /// Internal viscous damping: C_r = β·K_shaft, s.
    pub internal_beta: f64,
}

impl Rotor {
    /// This rotor's speed at reference speed `omega_ref`, rad/s.
    pub fn speed(&self, omega_ref: f64) -> f64 {
        self.speed_offset + self.speed_ratio * omega_ref
    }
}

/// A shaft element (hollow circular, possibly tapered).
#[derive(Debug, Clone, PartialEq)]
pub struct ShaftElement {
    /// Owning rotor.
    pub rotor: usize,
    /// End nodes.
    pub nodes: [usize; 2],
    /// Outer diameters at the two ends, m.
    pub od: [f64; 2],
    /// Inner diameters at the two ends, m.
    pub id: [f64; 2],
    /// Material.
    pub material: Material,
}

/// A rigid disk.
#[derive(Debug, Clone, PartialEq)]
pub struct Disk {
    /// Owning rotor.
    pub rotor: usize,
    /// Node.
    pub node: usize,
    /// Mass, kg.
    pub m: f64,
    /// Polar moment of inertia, kg·m².
    pub ip: f64,
    /// Diametral moment of inertia, kg·m².
    pub id: f64,
}

/// A point mass (inertias about global axes).
#[derive(Debug, Clone, PartialEq)]
pub struct PointMass {
    /// Node.
    pub node: usize,
    /// Mass, kg.
    pub m: f64,
    /// Inertias about global x, y, z, kg·m².
    pub inertia: [f64; 3],
}

/// A lumped rotating damper.
#[derive(Debug, Clone, PartialEq)]
pub struct InternalDamper {
    /// Owning rotor.
    pub rotor: usize,
    /// Node.
    pub node: usize,
    /// Lateral damping in rotating coordinates, N·s/m.
    pub c: f64,
}

/// Bearing coefficients at one speed, in the order of [`BearingCoefs::NAMES`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BearingCoefs(pub [f64; 14]);

impl BearingCoefs {
    /// Coefficient names, as in the file.
    pub const NAMES: [&'static str; 14] = [
        "kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy", "mxx", "myy", "kzz", "czz",
        "ktilt", "ktors",
    ];
}

/// A bearing between a rotor node and ground or another node.
#[derive(Debug, Clone, PartialEq)]
pub struct Bearing {
    /// Unique name.
    pub name: String,
    /// Rotor node.
    pub node: usize,
    /// Other node, `None` for ground.
    pub to: Option<usize>,
    /// The rotor whose speed the table is read at.
    pub rotor: usize,
    /// Table speeds, rad/s (empty for constant coefficients).
    pub speeds: Vec<f64>,
    /// One row per speed (a single row when constant).
    pub rows: Vec<BearingCoefs>,
    /// Cubic stiffness in the rotor's a and b directions, N/m³, when the file gives one (the
    /// bearing is then a nonlinear element, even with zero values).
    pub cubic: Option<[f64; 2]>,
    /// Tabulated spring force: (deflections, forces), mirrored when it starts at zero.
    pub force_table: Option<(Vec<f64>, Vec<f64>)>,
}

impl Bearing {
    /// Coefficients at rotor speed `omega` (its magnitude is what tables are given against) by
    /// linear interpolation, clamped at the table ends; the flag says whether `omega` lay outside
    /// the table.
    pub fn coefs_at(&self, omega: f64) -> (BearingCoefs, bool) {
        let n = self.speeds.len();
        if n < 2 {
            return (self.rows[0], false);
        }
        if omega <= self.speeds[0] {
            return (self.rows[0], omega < self.speeds[0]);
        }
        if omega >= self.speeds[n - 1] {
            return (self.rows[n - 1], omega > self.speeds[n - 1]);
        }
        let k = self.speeds.partition_point(|&s| s <= omega).clamp(1, n - 1);
        let (s0, s1) = (self.speeds[k - 1], self.speeds[k]);
        let t = (omega - s0) / (s1 - s0);
        let mut out = [0.0; 14];
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.rows[k - 1].0[i] * (1.0 - t) + self.rows[k].0[i] * t;
        }
        (BearingCoefs(out), false)
    }
}

/// A stator frame element with resolved section and orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameElement {
    /// End nodes.
    pub nodes: [usize; 2],
    /// Rows: local x, y, z axes in global components (z along the element).
    pub rotation: [[f64; 3]; 3],
    /// Area, m².
    pub area: f64,
    /// Second moment about local x, m⁴.
    pub ix: f64,
    /// Second moment about local y, m⁴.
    pub iy: f64,
    /// Torsion constant, m⁴.
    pub j: f64,
    /// Material.
    pub material: Material,
}

/// A diagonal spring/damper in global axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Spring {
    /// First node.
    pub from: usize,
    /// Second node, `None` for ground.
    pub to: Option<usize>,
    /// Stiffnesses ux..rz.
    pub k: [f64; 6],
    /// Dampings ux..rz.
    pub c: [f64; 6],
}

/// A rigid link: `slave` follows `master` rigidly.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidLink {
    /// Independent node.
    pub master: usize,
    /// Dependent node.
    pub slave: usize,
}

/// An unbalance on a rotor node.
#[derive(Debug, Clone, PartialEq)]
pub struct Unbalance {
    /// Rotor.
    pub rotor: usize,
    /// Node.
    pub node: usize,
    /// Mass, kg.
    pub mass: f64,
    /// Radius, m.
    pub radius: f64,
    /// Phase from the rotor's a axis, rad.
    pub phase: f64,
}

/// A validated finite-element model, ready to assemble.
#[derive(Debug, Clone, PartialEq)]
pub struct FeModel {
    /// Title.
    pub title: String,
    /// Gravity, m/s².
    pub gravity: [f64; 3],
    /// All nodes.
    pub nodes: Vec<Node>,
    /// All rotors.
    pub rotors: Vec<Rotor>,
    /// Shaft elements.
    pub shafts: Vec<ShaftElement>,
    /// Disks.
    pub disks: Vec<Disk>,
    /// Point masses (rotor and stator).
    pub masses: Vec<PointMass>,
    /// Lumped rotating dampers.
    pub internal_dampers: Vec<InternalDamper>,
    /// Bearings.
    pub bearings: Vec<Bearing>,
    /// Stator frame elements.
    pub frames: Vec<FrameElement>,
    /// Springs.
    pub springs: Vec<Spring>,
    /// Rigid links.
    pub links: Vec<RigidLink>,
    /// Stator Rayleigh damping.
    pub stator_rayleigh: RayleighSpec,
    /// Unbalances.
    pub unbalances: Vec<Unbalance>,
    /// Rub contacts (nonlinear).
    pub rubs: Vec<Rub>,
    /// Squeeze-film dampers (nonlinear).
    pub squeeze_films: Vec<SqueezeFilm>,
    /// Breathing cracks (time-varying).
    pub cracks: Vec<Crack>,
    /// The file's analysis settings, checked.
    pub analysis: crate::model::document::AnalysisSpec,
}

/// A radial-clearance contact with Coulomb friction.
#[derive(Debug, Clone, PartialEq)]
pub struct Rub {
    /// Name.
    pub name: String,
    /// Rotor of `node`.
    pub rotor: usize,
    /// Rotor node.
    pub node: usize,
    /// Other side, `None` for ground.
    pub to: Option<usize>,
    /// Radial clearance, m.
    pub clearance: f64,
    /// Penetration stiffness, N/m.
    pub stiffness: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Rotor radius at the contact, m.
    pub radius: f64,
}

/// A short-bearing, cavitated squeeze-film damper.
#[derive(Debug, Clone, PartialEq)]
pub struct SqueezeFilm {
    /// Name.
    pub name: String,
    /// Rotor of `node`.
    pub rotor: usize,
    /// Journal node.
    pub node: usize,
    /// Housing node, `None` for ground.
    pub to: Option<usize>,
    /// Journal radius, m.
    pub radius: f64,
    /// Land length, m.
    pub length: f64,
    /// Radial clearance, m.
    pub clearance: f64,
    /// Viscosity, Pa·s.
    pub viscosity: f64,
}

/// A breathing crack in a shaft element.
#[derive(Debug, Clone, PartialEq)]
pub struct Crack {
    /// Name.
    pub name: String,
    /// Rotor.
    pub rotor: usize,
    /// Index of the cracked element in [`FeModel::shafts`].
    pub shaft: usize,
    /// Share of the bending stiffness across the crack lost when open.
    pub loss: f64,
    /// Crack direction at rotor angle zero, rad from the rotor's a axis.
    pub angle: f64,
    /// Angle of the opening direction in the rotor's (a, b) plane, rad from a.
    pub opens_at: f64,
    /// Whether it breathes (false: always open).
    pub breathing: bool,
}

impl FeModel {
    /// Builds and validates a model from its document.
    pub fn from_document(doc: &Document) -> Result<Self, ModelError> {
        Builder::new(doc)?.build(doc)
    }

    /// Node index by name.
    pub fn node_index(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// Number of full DOFs (6 per node).
    pub fn full_dofs(&self) -> usize {
        self.nodes.len() * 6
    }
}

// ---------------------------------------------------------------------------------------------

fn err(path: FieldPath, msg: impl Into<String>) -> ModelError {
    ModelError::new(path, msg)
}

/// The largest magnitude any number of a model may have. Far beyond any physical input in SI
/// units (a "rigid" bearing is 1e12–1e15 N/m), it keeps products and norms of the assembled
/// matrices clear of overflow, which would otherwise give silently wrong modes.
pub const MAX_MAGNITUDE: f64 = 1e30;

/// A number as a message shows it: plain, or with an exponent where plain would be long.
fn num(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-4 || v.abs() >= 1e9) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The `[analysis]` section's rules: speed ranges from below to above within 0–1e7 rad/s,
/// counts within their limits, orders as the commands take them.
fn check_analysis(
    p: &FieldPath,
    a: &crate::model::document::AnalysisSpec,
) -> Result<(), ModelError> {
    use crate::model::document::AnalysisSpec as A;
    // `rest`: whether the range may start at 0 (a sweep may; an operating range may not).
    let range = |key: &str, r: Option<[f64; 2]>, rest: bool| -> Result<(), ModelError> {
        let Some([lo, hi]) = r else { return Ok(()) };
        let from_ok = if rest { 0.0 <= lo } else { 0.0 < lo };
        // Wide enough for the largest sweep's speeds to differ (a range of round-off gave a
        // sweep of equal speeds).
        let wide = hi - lo >= 1e-6 * hi.abs().max(1.0);
        if !(lo.is_finite() && hi.is_finite() && from_ok && lo < hi && hi <= A::MAX_SPEED) {
            return Err(err(
                p.key(key),
                format!(
                    "[{}, {}] must be [from, to] in rad/s with 0 {} from < to ≤ {:e}",
                    num(lo),
                    num(hi),
                    if rest { "≤" } else { "<" },
                    A::MAX_SPEED
                ),
            ));
        }
        if !wide {
            return Err(err(
                p.key(key),
                format!(
                    "[{}, {}] is too narrow to sweep: make to − from at least 1e-6·to",
                    num(lo),
                    num(hi)
                ),
            ));
        }
        Ok(())
    };
    range("speed_range", a.speed_range, true)?;
    range("operating", a.operating, false)?;
    if let (Some([a0, b0]), Some([lo, hi])) = (a.operating, a.speed_range)
        && (a0 < lo || b0 > hi)
    {
        return Err(err(
            p.key("operating"),
            format!(
                "[{}, {}] lies outside the speed_range [{}, {}]: the sweeps would not reach \
                 the operating speeds, and their margins would miss what lies there",
                num(a0),
                num(b0),
                num(lo),
                num(hi)
            ),
        ));
    }
    if let Some(n) = a.speed_count
        && !(2..=A::MAX_SPEEDS).contains(&n)
    {
        return Err(err(
            p.key("speed_count"),
            format!("{n} must be 2 to {}", A::MAX_SPEEDS),
        ));
    }
    if let Some(n) = a.modes
        && !(1..=A::MAX_MODES).contains(&n)
    {
        return Err(err(
            p.key("modes"),
            format!("{n} must be 1 to {}", A::MAX_MODES),
        ));
    }
    if let Some(orders) = &a.orders {
        if orders.is_empty() {
            return Err(err(
                p.key("orders"),
                "give at least one order, e.g. [1.0, 2.0]",
            ));
        }
        for (i, &o) in orders.iter().enumerate() {
            if !(o.is_finite() && o > 0.0 && o <= crate::analysis::MAX_ORDER) {
                return Err(err(
                    p.item("orders", i),
                    format!(
                        "{o} must be above 0 and at most {}",
                        crate::analysis::MAX_ORDER
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn finite(path: &FieldPath, v: f64) -> Result<f64, ModelError> {
    if v.is_finite() && v.abs() <= MAX_MAGNITUDE {
        Ok(v)
    } else {
        Err(err(
            path.clone(),
            format!("must be a finite number of magnitude at most 1e30 (got {v:e})"),
        ))
    }
}

fn positive(path: &FieldPath, v: f64) -> Result<f64, ModelError> {
    finite(path, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(err(path.clone(), format!("must be positive (got {v})")))
    }
}

fn non_negative(path: &FieldPath, v: f64) -> Result<f64, ModelError> {
    finite(path, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(err(path.clone(), format!("must not be negative (got {v})")))
    }
}

fn finite3(path: &FieldPath, v: [f64; 3]) -> Result<[f64; 3], ModelError> {
    for (i, x) in v.iter().enumerate() {
        finite(&path.index(i), *x)?;
    }
    Ok(v)
}

struct Builder {
    materials: BTreeMap<String, Material>,
    node_index: HashMap<String, usize>,
    nodes: Vec<Node>,
}

impl Builder {
    fn new(doc: &Document) -> Result<Self, ModelError> {
        let root = FieldPath::root();
        if doc.format != FORMAT_TAG {
            return Err(err(
                root.key("format"),
                format!("must be \"{FORMAT_TAG}\" (got \"{}\")", doc.format),
            ));
        }
        finite3(&root.key("gravity"), doc.gravity)?;
        let mut materials = BTreeMap::new();
        for name in ["steel", "aluminium", "aluminum", "titanium"] {
            if let Some(m) = builtin_material(name) {
                materials.insert(name.to_owned(), m);
            }
        }
        for (name, spec) in &doc.materials {
            let p = root.key("materials").key(name);
            let e = positive(&p.key("E"), spec.e)?;
            let rho = positive(&p.key("rho"), spec.rho)?;
            let g = match (spec.g, spec.nu) {
                (Some(_), Some(_)) => {
                    return Err(err(p, "give either G or nu, not both"));
                }
                (Some(g), None) => positive(&p.key("G"), g)?,
                (None, Some(nu)) => {
                    finite(&p.key("nu"), nu)?;
                    if !(nu > -1.0 && nu < 0.5) {
                        return Err(err(
                            p.key("nu"),
                            format!("must lie in (-1, 0.5) (got {nu})"),
                        ));
                    }
                    e / (2.0 * (1.0 + nu))
                }
                (None, None) => return Err(err(p, "needs G or nu")),
            };
            let nu = e / (2.0 * g) - 1.0;
            materials.insert(name.clone(), Material { e, g, nu, rho });
        }
        Ok(Self {
            materials,
            node_index: HashMap::new(),
            nodes: Vec::new(),
        })
    }

    fn material(
        &self,
        path: &FieldPath,
        name: Option<&str>,
        fallback: Option<&str>,
    ) -> Result<Material, ModelError> {
        let Some(name) = name.or(fallback) else {
            return Err(err(
                path.clone(),
                "no material given here or on the rotor/stator",
            ));
        };
        self.materials.get(name).copied().ok_or_else(|| {
            let known: Vec<&str> = self.materials.keys().map(String::as_str).collect();
            err(
                path.clone(),
                format!("unknown material \"{name}\" (known: {})", known.join(", ")),
            )
        })
    }

    fn add_node(
        &mut self,
        path: &FieldPath,
        name: &str,
        pos: [f64; 3],
        rotor: Option<usize>,
    ) -> Result<usize, ModelError> {
        if name.is_empty() {
            return Err(err(path.clone(), "node name must not be empty"));
        }
        if self.node_index.contains_key(name) {
            return Err(err(path.clone(), format!("duplicate node name \"{name}\"")));
        }
        let idx = self.nodes.len();
        self.nodes.push(Node {
            name: name.to_owned(),
            pos,
            rotor,
            fixed: [false; 6],
        });
        self.node_index.insert(name.to_owned(), idx);
        Ok(idx)
    }

    fn node(&self, path: &FieldPath, name: &str) -> Result<usize, ModelError> {
        self.node_index
            .get(name)
            .copied()
            .ok_or_else(|| err(path.clone(), format!("unknown node \"{name}\"")))
    }

    fn rotor_node(
        &self,
        path: &FieldPath,
        name: &str,
        rotor: usize,
        rotor_name: &str,
    ) -> Result<usize, ModelError> {
        let n = self.node(path, name)?;
        if self.nodes[n].rotor != Some(rotor) {
            return Err(err(
                path.clone(),
                format!("node \"{name}\" is not on rotor \"{rotor_name}\""),
            ));
        }
        Ok(n)
    }

    fn build(mut self, doc: &Document) -> Result<FeModel, ModelError> {
        let root = FieldPath::root();
        check_element_count(doc)?;
        check_analysis(&root.key("analysis"), &doc.analysis)?;

        for (i, n) in doc.nodes.iter().enumerate() {
            let p = root.item("nodes", i);
            let pos = finite3(&p.key("pos"), n.pos)?;
            let idx = self.add_node(&p.key("name"), &n.name, pos, None)?;
            for (k, f) in n.fixed.iter().enumerate() {
                let fp = p.item("fixed", k);
                if f == "all" {
                    self.nodes[idx].fixed = [true; 6];
                } else if let Some(d) = DOF_NAMES.iter().position(|x| x == f) {
                    self.nodes[idx].fixed[d] = true;
                } else {
                    return Err(err(
                        fp,
                        format!("unknown DOF \"{f}\" (use ux uy uz rx ry rz or all)"),
                    ));
                }
            }
        }

        let mut model = FeModel {
            title: doc.title.clone(),
            gravity: doc.gravity,
            nodes: Vec::new(),
            rotors: Vec::new(),
            shafts: Vec::new(),
            disks: Vec::new(),
            masses: Vec::new(),
            internal_dampers: Vec::new(),
            bearings: Vec::new(),
            frames: Vec::new(),
            springs: Vec::new(),
            links: Vec::new(),
            stator_rayleigh: doc.stator.rayleigh.unwrap_or_default(),
            unbalances: Vec::new(),
            rubs: Vec::new(),
            squeeze_films: Vec::new(),
            cracks: Vec::new(),
            analysis: doc.analysis.clone(),
        };

        if doc.rotors.is_empty() {
            return Err(err(
                root.key("rotors"),
                "the model has no rotor: add a [[rotors]] table",
            ));
        }
        let mut rotor_names = HashMap::new();
        for (ri, spec) in doc.rotors.iter().enumerate() {
            let p = root.item("rotors", ri);
            if spec.name.is_empty() {
                return Err(err(p.key("name"), "rotor name must not be empty"));
            }
            if rotor_names.insert(spec.name.clone(), ri).is_some() {
                return Err(err(
                    p.key("name"),
                    format!("duplicate rotor name \"{}\"", spec.name),
                ));
            }
            self.build_rotor(&p, ri, spec, &mut model)?;
        }

        let mut bearing_names = HashMap::new();
        for (bi, b) in doc.bearings.iter().enumerate() {
            let p = root.item("bearings", bi);
            if bearing_names.insert(b.name.clone(), bi).is_some() {
                return Err(err(
                    p.key("name"),
                    format!("duplicate bearing name \"{}\"", b.name),
                ));
            }
            model.bearings.push(self.build_bearing(&p, b)?);
        }

        self.build_stator(&root.key("stator"), &doc.stator, &mut model)?;

        for (ui, u) in doc.unbalances.iter().enumerate() {
            let p = root.item("unbalances", ui);
            let node = self.node(&p.key("at"), &u.at)?;
            let Some(rotor) = self.nodes[node].rotor else {
                return Err(err(
                    p.key("at"),
                    format!("node \"{}\" is not on a rotor", u.at),
                ));
            };
            model.unbalances.push(Unbalance {
                rotor,
                node,
                mass: non_negative(&p.key("mass"), u.mass)?,
                radius: non_negative(&p.key("radius"), u.radius)?,
                phase: finite(&p.key("phase_deg"), u.phase_deg)?.to_radians(),
            });
        }

        self.build_nonlinear(doc, &mut model)?;
        model.nodes = self.nodes;
        Ok(model)
    }

    /// The rotor node and the other side of a two-node nonlinear element.
    fn rotor_pair(
        &self,
        p: &FieldPath,
        node: &str,
        to: Option<&str>,
    ) -> Result<(usize, usize, Option<usize>), ModelError> {
        let n = self.node(&p.key("node"), node)?;
        let Some(rotor) = self.nodes[n].rotor else {
            return Err(err(
                p.key("node"),
                format!("node \"{node}\" is not on a rotor"),
            ));
        };
        let to = match to {
            Some(t) => {
                let k = self.node(&p.key("to"), t)?;
                if k == n {
                    return Err(err(p.key("to"), "cannot connect a node to itself"));
                }
                Some(k)
            }
            None => None,
        };
        Ok((rotor, n, to))
    }

    fn build_nonlinear(&self, doc: &Document, model: &mut FeModel) -> Result<(), ModelError> {
        let root = FieldPath::root();
        for (i, r) in doc.rubs.iter().enumerate() {
            let p = root.item("rubs", i);
            let (rotor, node, to) = self.rotor_pair(&p, &r.node, r.to.as_deref())?;
            model.rubs.push(Rub {
                name: r.name.clone(),
                rotor,
                node,
                to,
                clearance: non_negative(&p.key("clearance"), r.clearance)?,
                stiffness: positive(&p.key("stiffness"), r.stiffness)?,
                friction: non_negative(&p.key("friction"), r.friction)?,
                radius: non_negative(&p.key("radius"), r.radius)?,
            });
        }
        for (i, f) in doc.squeeze_films.iter().enumerate() {
            let p = root.item("squeeze_films", i);
            let (rotor, node, to) = self.rotor_pair(&p, &f.node, f.to.as_deref())?;
            model.squeeze_films.push(SqueezeFilm {
                name: f.name.clone(),
                rotor,
                node,
                to,
                radius: positive(&p.key("radius"), f.radius)?,
                length: positive(&p.key("length"), f.length)?,
                clearance: positive(&p.key("clearance"), f.clearance)?,
                viscosity: positive(&p.key("viscosity"), f.viscosity)?,
            });
        }
        for (i, c) in doc.cracks.iter().enumerate() {
            let p = root.item("cracks", i);
            let node = self.node(&p.key("at"), &c.at)?;
            let Some(rotor) = self.nodes[node].rotor else {
                return Err(err(
                    p.key("at"),
                    format!("node \"{}\" is not on a rotor", c.at),
                ));
            };
            let Some(shaft) = model.shafts.iter().position(|e| e.nodes[0] == node) else {
                return Err(err(
                    p.key("at"),
                    format!("no shaft element starts at node \"{}\"", c.at),
                ));
            };
            let loss = finite(&p.key("loss"), c.loss)?;
            if !(0.0..1.0).contains(&loss) {
                return Err(err(
                    p.key("loss"),
                    format!("must lie in [0, 1) (got {loss})"),
                ));
            }
            let angle = finite(&p.key("angle_deg"), c.angle_deg)?.to_radians();
            let (dir, dp) = match c.opens_toward {
                Some(d) => (finite3(&p.key("opens_toward"), d)?, p.key("opens_toward")),
                None => (doc.gravity, root.key("gravity")),
            };
            let frame = &model.rotors[rotor].frame;
            let (da, db) = (dot(dir, frame.a), dot(dir, frame.b));
            if c.breathing && da.hypot(db) <= 1e-9 * norm(dir).max(1e-300) {
                return Err(err(
                    dp,
                    "a breathing crack needs an opening direction across the shaft: give \
                     opens_toward (or a gravity vector that is not along the spin axis)",
                ));
            }
            model.cracks.push(Crack {
                name: c.name.clone(),
                rotor,
                shaft,
                loss,
                angle,
                opens_at: db.atan2(da),
                breathing: c.breathing,
            });
        }
        Ok(())
    }

    fn build_rotor(
        &mut self,
        p: &FieldPath,
        ri: usize,
        spec: &RotorSpec,
        model: &mut FeModel,
    ) -> Result<(), ModelError> {
        finite(&p.key("speed_ratio"), spec.speed_ratio)?;
        finite(&p.key("speed_offset"), spec.speed_offset)?;
        let rayleigh = spec.rayleigh.unwrap_or_default();
        non_negative(&p.key("rayleigh").key("alpha"), rayleigh.alpha)?;
        non_negative(&p.key("rayleigh").key("beta"), rayleigh.beta)?;
        let internal_beta = non_negative(
            &p.key("internal_damping").key("beta"),
            spec.internal_damping.unwrap_or_default().beta,
        )?;
        let axis = match spec.axis {
            Some(a) => {
                let a = finite3(&p.key("axis"), a)?;
                if norm(a) == 0.0 {
                    return Err(err(p.key("axis"), "must not be the zero vector"));
                }
                Some(normalize(a))
            }
            None => None,
        };
        // A default material is checked where it is written, not where it is first used.
        if let Some(name) = &spec.material {
            self.material(&p.key("material"), Some(name), None)?;
        }
        let has_table = !spec.stations.is_empty();
        let has_explicit = !spec.nodes.is_empty() || !spec.elements.is_empty();
        if has_table && has_explicit {
            return Err(err(
                p.key("stations"),
                "give a station table or explicit nodes/elements, not both",
            ));
        }
        if !has_table && spec.nodes.is_empty() {
            return Err(err(
                p.clone(),
                format!("rotor \"{}\" has no stations and no nodes", spec.name),
            ));
        }

        let mut rotor = Rotor {
            name: spec.name.clone(),
            speed_ratio: spec.speed_ratio,
            speed_offset: spec.speed_offset,
            frame: RotorFrame::from_axis(axis.unwrap_or([0.0, 0.0, 1.0])),
            nodes: Vec::new(),
            shear: spec.shear,
            rotary_inertia: spec.rotary_inertia,
            gyroscopic: spec.gyroscopic,
            rayleigh,
            internal_beta,
        };
        let mut inline_disks = Vec::new();
        if has_table {
            let origin = finite3(&p.key("origin"), spec.origin)?;
            let e = rotor.frame.e;
            let at = |z: f64| {
                [
                    origin[0] + e[0] * z,
                    origin[1] + e[1] * z,
                    origin[2] + e[2] * z,
                ]
            };
            // Pass 1: one node per station, so every segment knows its end node.
            let mut station_nodes = Vec::with_capacity(spec.stations.len());
            let mut prev_z = f64::NEG_INFINITY;
            // An element far shorter than the rotor is numerically rigid (EI/L³ swamps every
            // other term) and its rounding shows as spurious rigid-body modes.
            let span = match (spec.stations.first(), spec.stations.last()) {
                (Some(a), Some(b)) if a.z.is_finite() && b.z.is_finite() => (b.z - a.z).abs(),
                _ => 0.0,
            };
            for (si, st) in spec.stations.iter().enumerate() {
                let sp = p.item("stations", si);
                let z = finite(&sp.key("z"), st.z)?;
                if z <= prev_z {
                    return Err(err(
                        sp.key("z"),
                        format!("stations must be in increasing z (got {z} after {prev_z})"),
                    ));
                }
                if z - prev_z < 1e-6 * span {
                    return Err(err(
                        sp.key("z"),
                        format!(
                            "station is {:e} m after the previous one, less than a millionth of \
                             the rotor's length ({span} m): merge the two stations",
                            z - prev_z
                        ),
                    ));
                }
                prev_z = z;
                let name = st
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("{}.{si}", spec.name));
                station_nodes.push(self.add_node(&sp.key("name"), &name, at(z), Some(ri))?);
            }
            rotor.nodes.extend_from_slice(&station_nodes);
            // Pass 2: the element (or equal sub-elements) from each station to the next.
            for (si, st) in spec.stations.iter().enumerate() {
                let sp = p.item("stations", si);
                let n = station_nodes[si];
                if si + 1 == spec.stations.len() {
                    let element_keys = [
                        ("od", st.od.is_some()),
                        ("id", st.id != 0.0),
                        ("od_end", st.od_end.is_some()),
                        ("id_end", st.id_end.is_some()),
                        ("n", st.n.is_some()),
                        ("material", st.material.is_some()),
                    ];
                    if let Some((key, _)) = element_keys.iter().find(|(_, given)| *given) {
                        return Err(err(
                            sp.key(key),
                            "the last station has no element after it; remove this field",
                        ));
                    }
                } else {
                    let Some(od) = st.od else {
                        return Err(err(
                            sp.key("od"),
                            "needs od: the outer diameter of the element to the next station",
                        ));
                    };
                    let count = st.n.unwrap_or(1);
                    if count == 0 {
                        return Err(err(sp.key("n"), "must be at least 1"));
                    }
                    let od0 = positive(&sp.key("od"), od)?;
                    let id0 = non_negative(&sp.key("id"), st.id)?;
                    let od1 = positive(&sp.key("od_end"), st.od_end.unwrap_or(od0))?;
                    let id1 = non_negative(&sp.key("id_end"), st.id_end.unwrap_or(id0))?;
                    if id0 >= od0 {
                        return Err(err(
                            sp.key("id"),
                            format!("inner diameter {id0} must be smaller than od {od0}"),
                        ));
                    }
                    if id1 >= od1 {
                        return Err(err(
                            sp.key("id_end"),
                            format!("inner diameter {id1} must be smaller than od_end {od1}"),
                        ));
                    }
                    let material = self.material(
                        &sp.key("material"),
                        st.material.as_deref(),
                        spec.material.as_deref(),
                    )?;
                    let (z0, z1) = (st.z, spec.stations[si + 1].z);
                    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
                    let mut from = n;
                    for k in 1..=count {
                        let (t0, t1) = ((k - 1) as f64 / count as f64, k as f64 / count as f64);
                        let to = if k == count {
                            station_nodes[si + 1]
                        } else {
                            let name = format!("{}.{k}", self.nodes[n].name);
                            let nk =
                                self.add_node(&sp.key("n"), &name, at(lerp(z0, z1, t1)), Some(ri))?;
                            rotor.nodes.push(nk);
                            nk
                        };
                        model.shafts.push(ShaftElement {
                            rotor: ri,
                            nodes: [from, to],
                            od: [lerp(od0, od1, t0), lerp(od0, od1, t1)],
                            id: [lerp(id0, id1, t0), lerp(id0, id1, t1)],
                            material,
                        });
                        from = to;
                    }
                }
                if let Some(d) = &st.disk {
                    inline_disks.push((sp.key("disk"), n, d.clone()));
                }
                if let Some(m) = st.mass {
                    model.masses.push(PointMass {
                        node: n,
                        m: non_negative(&sp.key("mass"), m)?,
                        inertia: [0.0; 3],
                    });
                }
            }
            // Keep the rotor's node list in axial order (sub-element nodes were appended).
            let nodes = &self.nodes;
            rotor
                .nodes
                .sort_by(|&a, &b| dot(nodes[a].pos, e).total_cmp(&dot(nodes[b].pos, e)));
        } else {
            for (k, name) in spec.nodes.iter().enumerate() {
                let np = p.item("nodes", k);
                let n = self.node(&np, name)?;
                if let Some(other) = self.nodes[n].rotor {
                    let msg = if other == ri {
                        format!("node \"{name}\" is listed twice")
                    } else {
                        format!(
                            "node \"{name}\" already belongs to rotor {}",
                            model.rotors[other].name
                        )
                    };
                    return Err(err(np, msg));
                }
                self.nodes[n].rotor = Some(ri);
                rotor.nodes.push(n);
            }
            if axis.is_none() {
                let first = self.nodes[rotor.nodes[0]].pos;
                let last = self.nodes[*rotor.nodes.last().unwrap_or(&rotor.nodes[0])].pos;
                let d = sub(last, first);
                if norm(d) > 0.0 {
                    rotor.frame = RotorFrame::from_axis(d);
                }
            }
            for (k, el) in spec.elements.iter().enumerate() {
                let ep = p.item("elements", k);
                let a = self.rotor_node(&ep.key("from"), &el.from, ri, &spec.name)?;
                let b = self.rotor_node(&ep.key("to"), &el.to, ri, &spec.name)?;
                let d = sub(self.nodes[b].pos, self.nodes[a].pos);
                let len = norm(d);
                if len <= 0.0 {
                    return Err(err(ep.key("to"), "element has zero length"));
                }
                if dot(d, rotor.frame.e) <= len * (1.0 - 1e-9) {
                    return Err(err(
                        ep.key("to"),
                        "element must run along the rotor axis, from `from` to `to`",
                    ));
                }
                let od0 = positive(&ep.key("od"), el.od)?;
                let id0 = non_negative(&ep.key("id"), el.id)?;
                let od1 = positive(&ep.key("od_end"), el.od_end.unwrap_or(od0))?;
                let id1 = non_negative(&ep.key("id_end"), el.id_end.unwrap_or(id0))?;
                if id0 >= od0 {
                    return Err(err(
                        ep.key("id"),
                        format!("inner diameter {id0} must be smaller than od {od0}"),
                    ));
                }
                if id1 >= od1 {
                    return Err(err(
                        ep.key("id_end"),
                        format!("inner diameter {id1} must be smaller than od_end {od1}"),
                    ));
                }
                let material = self.material(
                    &ep.key("material"),
                    el.material.as_deref(),
                    spec.material.as_deref(),
                )?;
                model.shafts.push(ShaftElement {
                    rotor: ri,
                    nodes: [a, b],
                    od: [od0, od1],
                    id: [id0, id1],
                    material,
                });
            }
        }

        for (k, d) in spec.disks.iter().enumerate() {
            let dp = p.item("disks", k);
            let n = self.rotor_node(&dp.key("at"), &d.at, ri, &spec.name)?;
            inline_disks.push((dp, n, d.body.clone()));
        }
        for (dp, n, body) in inline_disks {
            let disk = self.build_disk(&dp, ri, n, &body, spec.material.as_deref())?;
            model.disks.push(disk);
        }
        for (k, m) in spec.masses.iter().enumerate() {
            let mp = p.item("masses", k);
            let n = self.rotor_node(&mp.key("at"), &m.at, ri, &spec.name)?;
            model.masses.push(self.build_mass(&mp, n, m)?);
        }
        for (k, d) in spec.internal_dampers.iter().enumerate() {
            let dp = p.item("internal_dampers", k);
            let n = self.rotor_node(&dp.key("at"), &d.at, ri, &spec.name)?;
            model.internal_dampers.push(InternalDamper {
                rotor: ri,
                node: n,
                c: non_negative(&dp.key("c"), d.c)?,
            });
        }
        model.rotors.push(rotor);
        Ok(())
    }

    fn build_disk(
        &self,
        p: &FieldPath,
        rotor: usize,
        node: usize,
        d: &DiskBody,
        rotor_mat: Option<&str>,
    ) -> Result<Disk, ModelError> {
        let geometric = d.od.is_some() || d.width.is_some() || d.id.is_some();
        let inertial = d.m.is_some() || d.ip.is_some() || d.id_inertia.is_some();
        if geometric && inertial {
            return Err(err(
                p.clone(),
                "give a disk either by m/Ip/Id or by od/id/width, not both",
            ));
        }
        if geometric {
            let od = positive(&p.key("od"), d.od.unwrap_or(f64::NAN)).map_err(|e| {
                if d.od.is_none() {
                    err(p.key("od"), "geometric disk needs od")
                } else {
                    e
                }
            })?;
            let width = positive(&p.key("width"), d.width.unwrap_or(f64::NAN)).map_err(|e| {
                if d.width.is_none() {
                    err(p.key("width"), "geometric disk needs width")
                } else {
                    e
                }
            })?;
            let bore = non_negative(&p.key("id"), d.id.unwrap_or(0.0))?;
            if bore >= od {
                return Err(err(
                    p.key("id"),
                    format!("bore {bore} must be smaller than od {od}"),
                ));
            }
            let mat = self.material(&p.key("material"), d.material.as_deref(), rotor_mat)?;
            // SPEC §1: m = ρπ/4·(OD²−ID²)·w, Ip = m(OD²+ID²)/8, Id = Ip/2 + m·w²/12.
            let m = mat.rho * std::f64::consts::PI / 4.0 * (od * od - bore * bore) * width;
            let ip = m * (od * od + bore * bore) / 8.0;
            let id = ip / 2.0 + m * width * width / 12.0;
            Ok(Disk {
                rotor,
                node,
                m,
                ip,
                id,
            })
        } else {
            let Some(m) = d.m else {
                return Err(err(
                    p.clone(),
                    "a disk needs m (with Ip, Id) or od and width",
                ));
            };
            if d.material.is_some() {
                return Err(err(
                    p.key("material"),
                    "material only applies to a disk given by od/id/width",
                ));
            }
            Ok(Disk {
                rotor,
                node,
                m: non_negative(&p.key("m"), m)?,
                ip: non_negative(&p.key("Ip"), d.ip.unwrap_or(0.0))?,
                id: non_negative(&p.key("Id"), d.id_inertia.unwrap_or(0.0))?,
            })
        }
    }

    fn build_mass(
        &self,
        p: &FieldPath,
        node: usize,
        m: &MassSpec,
    ) -> Result<PointMass, ModelError> {
        let mut inertia = [0.0; 3];
        for (i, v) in m.inertia.iter().enumerate() {
            inertia[i] = non_negative(&p.item("inertia", i), *v)?;
        }
        Ok(PointMass {
            node,
            m: non_negative(&p.key("m"), m.m)?,
            inertia,
        })
    }

    fn build_bearing(&self, p: &FieldPath, b: &BearingSpec) -> Result<Bearing, ModelError> {
        if b.name.is_empty() {
            return Err(err(p.key("name"), "bearing name must not be empty"));
        }
        let node = self.node(&p.key("node"), &b.node)?;
        let Some(rotor) = self.nodes[node].rotor else {
            return Err(err(
                p.key("node"),
                format!(
                    "bearing \"{}\" sits on node \"{}\", which is not on any rotor",
                    b.name, b.node
                ),
            ));
        };
        let to = match &b.to {
            Some(t) => {
                let n = self.node(&p.key("to"), t)?;
                if n == node {
                    return Err(err(
                        p.key("to"),
                        "a bearing cannot connect a node to itself",
                    ));
                }
                Some(n)
            }
            None => None,
        };
        for (i, s) in b.speeds.iter().enumerate() {
            let sp = p.item("speeds", i);
            finite(&sp, *s)?;
            if i > 0 && *s <= b.speeds[i - 1] {
                return Err(err(
                    sp,
                    format!(
                        "speeds must be strictly increasing (got {s} after {})",
                        b.speeds[i - 1]
                    ),
                ));
            }
        }
        let coefs: [&Coef; 14] = [
            &b.kxx, &b.kxy, &b.kyx, &b.kyy, &b.cxx, &b.cxy, &b.cyx, &b.cyy, &b.mxx, &b.myy, &b.kzz,
            &b.czz, &b.ktilt, &b.ktors,
        ];
        let nrows = b.speeds.len().max(1);
        let mut rows = vec![BearingCoefs::default(); nrows];
        for (ci, c) in coefs.iter().enumerate() {
            let cp = p.key(BearingCoefs::NAMES[ci]);
            match c {
                Coef::Constant(v) => {
                    finite(&cp, *v)?;
                    for r in rows.iter_mut() {
                        r.0[ci] = *v;
                    }
                }
                Coef::Table(vals) => {
                    if b.speeds.is_empty() {
                        return Err(err(cp, "a table of values needs `speeds` on the bearing"));
                    }
                    if vals.len() != b.speeds.len() {
                        return Err(err(
                            cp,
                            format!(
                                "has {} values but `speeds` has {}",
                                vals.len(),
                                b.speeds.len()
                            ),
                        ));
                    }
                    for (k, v) in vals.iter().enumerate() {
                        rows[k].0[ci] = finite(&cp.index(k), *v)?;
                    }
                }
            }
        }
        // Direct stiffness, damping and mass must not be negative at any table speed.
        for (k, r) in rows.iter().enumerate() {
            for ci in [0, 3, 4, 7, 8, 9, 10, 11, 12, 13] {
                if r.0[ci] < 0.0 {
                    let cp = p.key(BearingCoefs::NAMES[ci]);
                    let cp = if matches!(coefs[ci], Coef::Table(_)) {
                        cp.index(k)
                    } else {
                        cp
                    };
                    return Err(err(
                        cp,
                        format!("direct coefficient must not be negative (got {})", r.0[ci]),
                    ));
                }
            }
        }
        let mut cubic = None;
        if let Some(c) = b.cubic {
            let mut v = [0.0; 2];
            for (k, x) in c.iter().enumerate() {
                v[k] = finite(&p.key("cubic").index(k), *x)?;
            }
            cubic = Some(v);
        }
        let mut force_table = None;
        if let Some(t) = &b.force_table {
            let tp = p.key("force_table");
            if t.deflection.len() < 2 || t.deflection.len() != t.force.len() {
                return Err(err(
                    tp,
                    format!(
                        "needs at least two points and as many forces as deflections (got {} and {})",
                        t.deflection.len(),
                        t.force.len()
                    ),
                ));
            }
            for (k, (d, f)) in t.deflection.iter().zip(&t.force).enumerate() {
                finite(&tp.key("deflection").index(k), *d)?;
                finite(&tp.key("force").index(k), *f)?;
                if k > 0 && *d <= t.deflection[k - 1] {
                    return Err(err(
                        tp.key("deflection").index(k),
                        "deflections must increase strictly",
                    ));
                }
            }
            force_table = Some((t.deflection.clone(), t.force.clone()));
        }
        Ok(Bearing {
            name: b.name.clone(),
            node,
            to,
            rotor,
            speeds: b.speeds.clone(),
            rows,
            cubic,
            force_table,
        })
    }

    fn build_stator(
        &mut self,
        p: &FieldPath,
        st: &StatorSpec,
        model: &mut FeModel,
    ) -> Result<(), ModelError> {
        if let Some(r) = st.rayleigh {
            non_negative(&p.key("rayleigh").key("alpha"), r.alpha)?;
            non_negative(&p.key("rayleigh").key("beta"), r.beta)?;
        }
        if let Some(name) = &st.material {
            self.material(&p.key("material"), Some(name), None)?;
        }
        for (k, f) in st.frames.iter().enumerate() {
            let fp = p.item("frames", k);
            let a = self.node(&fp.key("from"), &f.from)?;
            let b = self.node(&fp.key("to"), &f.to)?;
            for (n, key, name) in [(a, "from", &f.from), (b, "to", &f.to)] {
                if self.nodes[n].rotor.is_some() {
                    return Err(err(
                        fp.key(key),
                        format!(
                            "node \"{name}\" is on a rotor; connect the stator through a bearing"
                        ),
                    ));
                }
            }
            let d = sub(self.nodes[b].pos, self.nodes[a].pos);
            if norm(d) <= 0.0 {
                return Err(err(fp.key("to"), "frame element has zero length"));
            }
            let z = normalize(d);
            let guess = match f.orient {
                Some(o) => finite3(&fp.key("orient"), o)?,
                None if z[0].abs() > 0.9 => [0.0, 1.0, 0.0],
                None => [1.0, 0.0, 0.0],
            };
            let xr = sub(guess, scale(z, dot(guess, z)));
            if norm(xr) < 1e-9 * norm(guess).max(1e-300) {
                return Err(err(fp.key("orient"), "must not be parallel to the element"));
            }
            let x = normalize(xr);
            let y = cross(z, x);
            let s = &f.section;
            let sp = fp.key("section");
            if s.od.is_some()
                && (s.a.is_some() || s.ix.is_some() || s.iy.is_some() || s.j.is_some())
            {
                return Err(err(
                    sp.clone(),
                    "give a tube (od, id) or general properties (A, Ix, Iy, J), not both",
                ));
            }
            if s.od.is_none() && s.id.is_some() {
                return Err(err(sp.key("id"), "id needs od (a tube section)"));
            }
            let (area, ix, iy, j) = if let Some(od) = s.od {
                let od = positive(&sp.key("od"), od)?;
                let id = non_negative(&sp.key("id"), s.id.unwrap_or(0.0))?;
                if id >= od {
                    return Err(err(
                        sp.key("id"),
                        format!("inner diameter {id} must be smaller than od {od}"),
                    ));
                }
                let pi = std::f64::consts::PI;
                let i = pi / 64.0 * (od.powi(4) - id.powi(4));
                (pi / 4.0 * (od * od - id * id), i, i, 2.0 * i)
            } else {
                let need = |v: Option<f64>, key: &str| -> Result<f64, ModelError> {
                    match v {
                        Some(v) => positive(&sp.key(key), v),
                        None => Err(err(
                            sp.key(key),
                            format!("section needs od (tube) or A, Ix, Iy, J; {key} is missing"),
                        )),
                    }
                };
                (
                    need(s.a, "A")?,
                    need(s.ix, "Ix")?,
                    need(s.iy, "Iy")?,
                    need(s.j, "J")?,
                )
            };
            let material = self.material(
                &fp.key("material"),
                f.material.as_deref(),
                st.material.as_deref(),
            )?;
            model.frames.push(FrameElement {
                nodes: [a, b],
                rotation: [x, y, z],
                area,
                ix,
                iy,
                j,
                material,
            });
        }
        for (k, s) in st.springs.iter().enumerate() {
            let sp = p.item("springs", k);
            let from = self.node(&sp.key("from"), &s.from)?;
            let to = match &s.to {
                Some(t) => Some(self.node(&sp.key("to"), t)?),
                None => None,
            };
            if to == Some(from) {
                return Err(err(
                    sp.key("to"),
                    "a spring cannot connect a node to itself",
                ));
            }
            for i in 0..6 {
                non_negative(&sp.item("k", i), s.k[i])?;
                non_negative(&sp.item("c", i), s.c[i])?;
            }
            model.springs.push(Spring {
                from,
                to,
                k: s.k,
                c: s.c,
            });
        }
        for (k, m) in st.masses.iter().enumerate() {
            let mp = p.item("masses", k);
            let n = self.node(&mp.key("at"), &m.at)?;
            if self.nodes[n].rotor.is_some() {
                return Err(err(
                    mp.key("at"),
                    format!(
                        "node \"{}\" is on a rotor; put its mass in the rotor's masses",
                        m.at
                    ),
                ));
            }
            model.masses.push(self.build_mass(&mp, n, m)?);
        }
        let mut slaves = HashMap::new();
        let mut link_entry: Vec<usize> = Vec::new();
        for (k, l) in st.rigid_links.iter().enumerate() {
            let lp = p.item("rigid_links", k);
            let master = self.node(&lp.key("master"), &l.master)?;
            for (si, s) in l.slaves.iter().enumerate() {
                let sp = lp.item("slaves", si);
                let slave = self.node(&sp, s)?;
                if slave == master {
                    return Err(err(sp, "a node cannot be its own slave"));
                }
                if slaves.insert(slave, master).is_some() {
                    return Err(err(
                        sp,
                        format!("node \"{s}\" is already the slave of another rigid link"),
                    ));
                }
                if self.nodes[slave].rotor.is_some() {
                    return Err(err(
                        sp,
                        format!("node \"{s}\" is on a rotor; rigid links join stator nodes"),
                    ));
                }
                if self.nodes[slave].fixed.iter().any(|&f| f) {
                    return Err(err(
                        sp,
                        format!("node \"{s}\" has fixed DOFs; fix its master instead"),
                    ));
                }
                model.links.push(RigidLink { master, slave });
                link_entry.push(k);
            }
        }
        for (l, &k) in model.links.iter().zip(&link_entry) {
            if slaves.contains_key(&l.master) {
                let name = &self.nodes[l.master].name;
                return Err(err(
                    p.item("rigid_links", k).key("master"),
                    format!(
                        "master \"{name}\" is itself a slave; chains of rigid links are not supported"
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Rejects absurd element counts before any node or element is created.
fn check_element_count(doc: &Document) -> Result<(), ModelError> {
    let root = FieldPath::root();
    let mut total: u64 = doc.stator.frames.len() as u64;
    for (ri, r) in doc.rotors.iter().enumerate() {
        total = total.saturating_add(r.elements.len() as u64);
        let stations = r.stations.len().saturating_sub(1);
        for (si, st) in r.stations.iter().take(stations).enumerate() {
            total = total.saturating_add(st.n.unwrap_or(1));
            if total > MAX_ELEMENTS {
                return Err(err(
                    root.item("rotors", ri).item("stations", si).key("n"),
                    format!("the model would have more than {MAX_ELEMENTS} elements; refine less"),
                ));
            }
        }
    }
    if total > MAX_ELEMENTS {
        return Err(err(
            root,
            format!("the model would have more than {MAX_ELEMENTS} elements"),
        ));
    }
    Ok(())
}
