//! The `whirl/1` model document: what a model file says, field for field.
//!
//! These types mirror the TOML file one-to-one so that an error found while building the
//! finite-element model can name the field at fault (see [`crate::model::FieldPath`]).
//! All quantities are SI: metres, kilograms, seconds, newtons, radians (phases in degrees,
//! as engineers write them, where the field name says `_deg`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The format tag every model file carries.
pub const FORMAT_TAG: &str = "whirl/1";

/// A whole model file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Document {
    /// Must be `"whirl/1"`.
    pub format: String,
    /// Free text shown in summaries.
    #[serde(default)]
    pub title: String,
    /// Gravity vector in m/s² (default `[0, -9.81, 0]`: y is up).
    #[serde(default = "default_gravity", deserialize_with = "exact")]
    pub gravity: [f64; 3],
    /// Materials that add to or override the built-in library (steel, aluminium, titanium).
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialSpec>,
    /// Explicitly placed nodes (stator nodes, or rotor nodes for the explicit rotor form).
    #[serde(default)]
    pub nodes: Vec<NodeSpec>,
    /// Rotors: named sets of shaft elements, disks and masses spinning together.
    #[serde(default)]
    pub rotors: Vec<RotorSpec>,
    /// Bearings, seals and bushings between a rotor node and ground or another node.
    #[serde(default)]
    pub bearings: Vec<BearingSpec>,
    /// Everything that does not spin.
    #[serde(default)]
    pub stator: StatorSpec,
    /// Unbalance masses (used by forced response).
    #[serde(default)]
    pub unbalances: Vec<UnbalanceSpec>,
    /// Radial-clearance contacts with friction (rubs). Nonlinear: transient and harmonic
    /// balance only.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rubs: Vec<RubSpec>,
    /// Short-bearing squeeze-film dampers with a cavitated (π) film. Nonlinear.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub squeeze_films: Vec<SqueezeFilmSpec>,
    /// Breathing transverse cracks in shaft elements. Time-varying: transient and harmonic
    /// balance only.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cracks: Vec<CrackSpec>,
    /// Analysis settings kept with the model: what the workbench and the commands sweep when
    /// not told otherwise.
    #[serde(default, skip_serializing_if = "AnalysisSpec::is_empty")]
    pub analysis: AnalysisSpec,
}

/// The `[analysis]` section: the speed range, sweep size, tracked modes, excitation orders and
/// operating range the model is studied with (every field optional; commands' flags win).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// Speeds swept [from, to], rad/s: the Campbell diagram's, the critical speeds' top, the
    /// unbalance and harmonic-balance sweeps'.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "two_numbers"
    )]
    pub speed_range: Option<[f64; 2]>,
    /// Reference speeds of the Campbell sweep (2 to 2001).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_count: Option<usize>,
    /// Curves tracked on the Campbell diagram (1 to 200).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modes: Option<usize>,
    /// Excitation orders of the order lines and critical speeds (each above 0, at most 1000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orders: Option<Vec<f64>>,
    /// Operating speed range [from, to], rad/s, 0 < from, inside `speed_range` where that is
    /// given, for separation margins.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "two_numbers"
    )]
    pub operating: Option<[f64; 2]>,
}

/// An array of exactly `N` numbers: a longer one was cut to its first `N` without a word
/// (`gravity = [0, -9.81, 0, 7]` read as `[0, -9.81, 0]`), a shorter one named no count.
fn exact<'de, D: serde::Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    numbers(d, |got| format!("expected {N} numbers, not {got} of them"))
}

/// [`exact`] for an optional field.
fn exact_opt<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    exact::<D, N>(d).map(Some)
}

/// A `[from, to]` pair of speeds: [`exact`] with the pair's own message.
fn two_numbers<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    numbers(d, |got| {
        format!("expected [from, to], two numbers in rad/s, not {got} of them")
    })
    .map(Some)
}

/// `N` numbers, or the error `wrong` gives for the count found.
fn numbers<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
    wrong: impl Fn(usize) -> String,
) -> Result<[f64; N], D::Error> {
    let v: Vec<f64> = Vec::deserialize(d)?;
    <[f64; N]>::try_from(v.as_slice()).map_err(|_| serde::de::Error::custom(wrong(v.len())))
}

impl AnalysisSpec {
    /// The most reference speeds a saved sweep may ask for.
    pub const MAX_SPEEDS: usize = 2001;
    /// The most curves a saved sweep may track.
    pub const MAX_MODES: usize = 200;
    /// The highest speed, rad/s, a range may reach.
    pub const MAX_SPEED: f64 = 1e7;

    /// Whether no setting is given (the section is then left out of a saved file).
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// The Campbell sweep's reference speeds, evenly spaced over the range (`count` of them
    /// unless the section gives its own count); None without a range.
    pub fn sweep(&self, count: usize) -> Option<Vec<f64>> {
        let [a, b] = self.speed_range?;
        Some(crate::units::even_speeds(
            a,
            b,
            self.speed_count.unwrap_or(count),
        ))
    }
}

fn default_gravity() -> [f64; 3] {
    [0.0, -9.81, 0.0]
}

fn default_one() -> f64 {
    1.0
}

fn default_true() -> bool {
    true
}

/// An isotropic linear-elastic material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Young's modulus, Pa.
    #[serde(rename = "E")]
    pub e: f64,
    /// Shear modulus, Pa (give `G` or `nu`).
    #[serde(rename = "G", default, skip_serializing_if = "Option::is_none")]
    pub g: Option<f64>,
    /// Poisson's ratio (give `G` or `nu`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nu: Option<f64>,
    /// Density, kg/m³.
    pub rho: f64,
}

/// A node placed by coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    /// Unique node name.
    pub name: String,
    /// Position in metres.
    #[serde(deserialize_with = "exact")]
    pub pos: [f64; 3],
    /// Fixed degrees of freedom: any of `ux uy uz rx ry rz`, or `all`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fixed: Vec<String>,
}

/// Rayleigh damping C = α·M + β·K of one group of elements.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RayleighSpec {
    /// Mass-proportional coefficient, 1/s.
    #[serde(default)]
    pub alpha: f64,
    /// Stiffness-proportional coefficient, s.
    #[serde(default)]
    pub beta: f64,
}

/// Rotating (internal) viscous damping of a rotor's shaft: C_r = β·K_shaft in rotor coordinates.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InternalDampingSpec {
    /// Stiffness-proportional internal damping coefficient of the shaft elements, s.
    #[serde(default)]
    pub beta: f64,
}

/// One rotor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSpec {
    /// Unique rotor name.
    pub name: String,
    /// Rotor speed Ω = offset + ratio·Ω_ref.
    #[serde(default = "default_one")]
    pub speed_ratio: f64,
    /// Speed offset, rad/s.
    #[serde(default)]
    pub speed_offset: f64,
    /// Default material of the shaft elements and geometric disks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// Station-table form: the position of axial station 0 (m).
    #[serde(default, deserialize_with = "exact")]
    pub origin: [f64; 3],
    /// Spin axis (normalised on use). For the explicit form it defaults to the direction from
    /// the first node to the last; for the station table to +z (stations run along it).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact_opt"
    )]
    pub axis: Option<[f64; 3]>,
    /// Include shear deformation (Timoshenko). Off gives Euler–Bernoulli bending.
    #[serde(default = "default_true")]
    pub shear: bool,
    /// Include the rotary inertia of the shaft cross-sections.
    #[serde(default = "default_true")]
    pub rotary_inertia: bool,
    /// Include gyroscopic coupling (shaft and disks).
    #[serde(default = "default_true")]
    pub gyroscopic: bool,
    /// Rayleigh damping of the rotor's elements (non-rotating).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh: Option<RayleighSpec>,
    /// Internal (rotating) damping of the shaft.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub internal_damping: Option<InternalDampingSpec>,
    /// Station table: axial positions with the element that starts at each one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stations: Vec<StationSpec>,
    /// Explicit form: names of `[[nodes]]` that belong to this rotor.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub nodes: Vec<String>,
    /// Explicit form: shaft elements between named nodes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub elements: Vec<ShaftSpec>,
    /// Rigid disks.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub disks: Vec<DiskSpec>,
    /// Point masses on rotor nodes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub masses: Vec<MassSpec>,
    /// Lumped rotating viscous dampers from a rotor node to ground (internal damping of a
    /// shaft modelled as a spring, as in the Jeffcott rotor).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub internal_dampers: Vec<InternalDamperSpec>,
}

/// One row of a station table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationSpec {
    /// Axial position from the rotor origin along its axis, m.
    pub z: f64,
    /// Node name (default `<rotor>.<station index>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Outer diameter of the element from this station to the next, m (absent on the last).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub od: Option<f64>,
    /// Inner diameter of that element, m (default 0: solid).
    #[serde(default)]
    pub id: f64,
    /// Outer diameter at the next station for a tapered element, m (default `od`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub od_end: Option<f64>,
    /// Inner diameter at the next station for a tapered element, m (default `id`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id_end: Option<f64>,
    /// Number of equal finite elements the segment is split into (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n: Option<u64>,
    /// Material of the element (default: the rotor's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// A disk sitting at this station.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disk: Option<DiskBody>,
    /// A point mass at this station, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
}

/// An explicit shaft element between two nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftSpec {
    /// First node.
    pub from: String,
    /// Second node.
    pub to: String,
    /// Outer diameter at `from`, m.
    pub od: f64,
    /// Inner diameter at `from`, m.
    #[serde(default)]
    pub id: f64,
    /// Outer diameter at `to` (tapered), m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub od_end: Option<f64>,
    /// Inner diameter at `to` (tapered), m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id_end: Option<f64>,
    /// Material (default: the rotor's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
}

/// A rigid disk given by mass properties or by geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiskBody {
    /// Mass, kg (mass-property form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m: Option<f64>,
    /// Polar moment of inertia, kg·m².
    #[serde(rename = "Ip", default, skip_serializing_if = "Option::is_none")]
    pub ip: Option<f64>,
    /// Diametral moment of inertia, kg·m².
    #[serde(rename = "Id", default, skip_serializing_if = "Option::is_none")]
    pub id_inertia: Option<f64>,
    /// Outer diameter, m (geometric form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub od: Option<f64>,
    /// Bore, m (geometric form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<f64>,
    /// Axial width, m (geometric form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Material of a geometric disk (default: the rotor's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
}

/// A disk placed on a named node.
// Read through `DiskFields`: serde's `flatten` buffers the table, and a wrong value or an
// unknown key then lost its place (the error named the `[[rotors.disks]]` header, not the key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "DiskFields")]
pub struct DiskSpec {
    /// Node the disk sits on.
    pub at: String,
    /// Its body.
    #[serde(flatten)]
    pub body: DiskBody,
}

/// [`DiskSpec`] as it is written: `at` beside the body's own keys.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DiskFields {
    at: String,
    #[serde(default)]
    m: Option<f64>,
    #[serde(rename = "Ip", default)]
    ip: Option<f64>,
    #[serde(rename = "Id", default)]
    id_inertia: Option<f64>,
    #[serde(default)]
    od: Option<f64>,
    #[serde(default)]
    id: Option<f64>,
    #[serde(default)]
    width: Option<f64>,
    #[serde(default)]
    material: Option<String>,
}

impl From<DiskFields> for DiskSpec {
    fn from(f: DiskFields) -> Self {
        let DiskFields {
            at,
            m,
            ip,
            id_inertia,
            od,
            id,
            width,
            material,
        } = f;
        DiskSpec {
            at,
            body: DiskBody {
                m,
                ip,
                id_inertia,
                od,
                id,
                width,
                material,
            },
        }
    }
}

/// A point mass with optional inertias.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassSpec {
    /// Node.
    pub at: String,
    /// Mass, kg.
    pub m: f64,
    /// Moments of inertia about the global x, y, z axes through the node, kg·m².
    #[serde(default, deserialize_with = "exact")]
    pub inertia: [f64; 3],
}

/// A rotating viscous damper on a rotor node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InternalDamperSpec {
    /// Rotor node.
    pub at: String,
    /// Lateral damping coefficient in rotating coordinates, N·s/m.
    pub c: f64,
}

/// A bearing coefficient: a constant, or a table against rotor speed (see `speeds`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Coef {
    /// The same value at every speed.
    Constant(f64),
    /// One value per entry of the bearing's `speeds`.
    Table(Vec<f64>),
}

// By hand rather than `untagged`, whose error ("data did not match any variant of untagged
// enum Coef") names our type instead of what the field wants.
impl<'de> Deserialize<'de> for Coef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Coef;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a number, or an array of numbers with one per entry of the bearing's `speeds`",
                )
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Coef, E> {
                Ok(Coef::Constant(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Coef, E> {
                Ok(Coef::Constant(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Coef, E> {
                Ok(Coef::Constant(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Coef, A::Error> {
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
                while let Some(v) = seq.next_element::<f64>()? {
                    out.push(v);
                }
                Ok(Coef::Table(out))
            }
        }
        d.deserialize_any(Visit)
    }
}

impl Default for Coef {
    fn default() -> Self {
        Coef::Constant(0.0)
    }
}

/// A bearing, seal or bushing.
///
/// Lateral coefficients are in the rotor's lateral axes (a, b) with (a, b, e) right-handed;
/// for a rotor spinning about +z, a = x and b = y. Force on the rotor: f = −K·d − C·ḋ with d
/// the rotor node's displacement relative to the other end.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingSpec {
    /// Unique name.
    pub name: String,
    /// Rotor node.
    pub node: String,
    /// Other end: a stator or rotor node; ground when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<String>,
    /// Rotor speeds of the table rows, rad/s, strictly increasing.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub speeds: Vec<f64>,
    /// Stiffness, N/m.
    #[serde(default)]
    pub kxx: Coef,
    /// Stiffness, N/m.
    #[serde(default)]
    pub kxy: Coef,
    /// Stiffness, N/m.
    #[serde(default)]
    pub kyx: Coef,
    /// Stiffness, N/m.
    #[serde(default)]
    pub kyy: Coef,
    /// Damping, N·s/m.
    #[serde(default)]
    pub cxx: Coef,
    /// Damping, N·s/m.
    #[serde(default)]
    pub cxy: Coef,
    /// Damping, N·s/m.
    #[serde(default)]
    pub cyx: Coef,
    /// Damping, N·s/m.
    #[serde(default)]
    pub cyy: Coef,
    /// Lateral added mass (seals), kg.
    #[serde(default)]
    pub mxx: Coef,
    /// Lateral added mass, kg.
    #[serde(default)]
    pub myy: Coef,
    /// Axial stiffness, N/m.
    #[serde(default)]
    pub kzz: Coef,
    /// Axial damping, N·s/m.
    #[serde(default)]
    pub czz: Coef,
    /// Tilt stiffness (both lateral rotations), N·m/rad.
    #[serde(default)]
    pub ktilt: Coef,
    /// Torsional stiffness, N·m/rad.
    #[serde(default)]
    pub ktors: Coef,
    /// Hardening (positive) or softening cubic stiffness in a and b, N/m³: a force k₃·d³ on
    /// top of the linear one. Nonlinear: used by the harmonic-balance and transient analyses;
    /// modes, Campbell and critical speeds see the linear bearing only.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact_opt"
    )]
    pub cubic: Option<[f64; 2]>,
    /// A tabulated spring force in a and b, on top of the linear one (nonlinear, like `cubic`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_table: Option<ForceTableSpec>,
}

/// A force–deflection table, N against m, piecewise linear and extended linearly beyond its
/// ends. A table that starts at zero deflection is mirrored: F(−d) = −F(d).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceTableSpec {
    /// Deflections, m, strictly increasing.
    pub deflection: Vec<f64>,
    /// Forces there, N (restoring: positive for a positive deflection).
    pub force: Vec<f64>,
}

/// The stator.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatorSpec {
    /// Default material of frame elements.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// Rayleigh damping of stator elements.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh: Option<RayleighSpec>,
    /// 3D frame (beam) elements.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub frames: Vec<FrameSpec>,
    /// Springs between nodes or to ground.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub springs: Vec<SpringSpec>,
    /// Point masses on stator nodes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub masses: Vec<MassSpec>,
    /// Rigid links: each slave node moves rigidly with its master.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rigid_links: Vec<RigidLinkSpec>,
}

/// A cross-section: a tube (od, id), or general properties.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionSpec {
    /// Tube outer diameter, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub od: Option<f64>,
    /// Tube inner diameter, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<f64>,
    /// Area, m².
    #[serde(rename = "A", default, skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
    /// Second moment of area about the local x axis (bending in the local y–z plane), m⁴.
    #[serde(rename = "Ix", default, skip_serializing_if = "Option::is_none")]
    pub ix: Option<f64>,
    /// Second moment of area about the local y axis (bending in the local x–z plane), m⁴.
    #[serde(rename = "Iy", default, skip_serializing_if = "Option::is_none")]
    pub iy: Option<f64>,
    /// Torsion constant, m⁴.
    #[serde(rename = "J", default, skip_serializing_if = "Option::is_none")]
    pub j: Option<f64>,
}

/// A stator frame element. Local z runs from `from` to `to`; local x is `orient` made
/// perpendicular to it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    /// First node.
    pub from: String,
    /// Second node.
    pub to: String,
    /// Cross-section.
    pub section: SectionSpec,
    /// Direction of the local x axis (default: global x, or global y for an element along x).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact_opt"
    )]
    pub orient: Option<[f64; 3]>,
    /// Material (default: the stator's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
}

/// A diagonal 6×6 spring in global axes, between two nodes or a node and ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    /// First node.
    pub from: String,
    /// Second node; ground when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<String>,
    /// Stiffness for ux uy uz (N/m) and rx ry rz (N·m/rad).
    #[serde(deserialize_with = "exact")]
    pub k: [f64; 6],
    /// Damping for the same directions.
    #[serde(default, deserialize_with = "exact")]
    pub c: [f64; 6],
}

/// A rigid link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidLinkSpec {
    /// Independent node.
    pub master: String,
    /// Dependent nodes.
    pub slaves: Vec<String>,
}

/// An unbalance mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnbalanceSpec {
    /// Rotor node.
    pub at: String,
    /// Unbalance mass, kg.
    pub mass: f64,
    /// Radius, m.
    pub radius: f64,
    /// Phase from the rotor's lateral axis a, degrees.
    #[serde(default)]
    pub phase_deg: f64,
}

/// A radial-clearance contact between a rotor node and ground or another node: once the
/// radial gap closes, a penalty force k·(r − clearance) pushes back along the line of centres
/// and Coulomb friction μ times that force opposes the sliding of the rotor's surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RubSpec {
    /// Name shown in reports.
    #[serde(default)]
    pub name: String,
    /// Rotor node.
    pub node: String,
    /// Other side (a stator node, say); ground when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<String>,
    /// Radial clearance, m.
    pub clearance: f64,
    /// Contact (penetration) stiffness, N/m.
    pub stiffness: f64,
    /// Coulomb friction coefficient.
    #[serde(default)]
    pub friction: f64,
    /// Rotor radius at the contact, m: sets the sliding speed and the friction torque on the
    /// rotor's torsion DOF.
    #[serde(default)]
    pub radius: f64,
}

/// A short-bearing squeeze-film damper (no centring spring: add a bearing for that) between a
/// rotor node (the journal) and ground or another node (the housing). The film pressure solves
/// the short-bearing Reynolds equation and is set to zero where it would be negative (the
/// cavitated π film).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SqueezeFilmSpec {
    /// Name shown in reports.
    #[serde(default)]
    pub name: String,
    /// Journal node.
    pub node: String,
    /// Housing node; ground when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<String>,
    /// Journal radius, m.
    pub radius: f64,
    /// Land length, m.
    pub length: f64,
    /// Radial clearance, m.
    pub clearance: f64,
    /// Oil viscosity, Pa·s.
    pub viscosity: f64,
}

/// A breathing crack in the shaft element that starts at node `at` (and ends at the next
/// station). Fully open, it takes `loss` of the element's bending stiffness across the crack
/// (in the crack's direction ξ, which turns with the rotor); it opens and closes as
/// f(ψ) = (1 + cos ψ)/2, ψ the angle between ξ and `opens_toward` (the weight-dominated
/// breathing model: the crack is open when it sits on the tension side of the static sag).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrackSpec {
    /// Name shown in reports.
    #[serde(default)]
    pub name: String,
    /// Rotor node where the cracked element starts.
    pub at: String,
    /// Share of the element's bending stiffness across the crack lost when fully open, 0–1.
    pub loss: f64,
    /// Direction ξ of the crack at rotor angle zero, degrees from the rotor's a axis.
    #[serde(default)]
    pub angle_deg: f64,
    /// Global direction in which ξ points when the crack is fully open (default: gravity's).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact_opt"
    )]
    pub opens_toward: Option<[f64; 3]>,
    /// `false` keeps the crack open at every angle (an asymmetric shaft element).
    #[serde(default = "default_true")]
    pub breathing: bool,
}
