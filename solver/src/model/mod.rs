//! Model: the file document, the material library, validation and the built finite-element
//! model that assembly works from.

mod build;
pub mod document;
mod load;
mod path;

pub use build::{
    Bearing, BearingCoefs, Disk, FeModel, FrameElement, InternalDamper, MAX_ELEMENTS, Material,
    Node, PointMass, RigidLink, Rotor, RotorFrame, ShaftElement, Spring, Unbalance,
    builtin_material,
};
pub use document::Document;
pub use load::{LoadError, load_file, load_str, locate, parse_document};
pub use path::{FieldPath, ModelError};

/// DOF names in node order.
pub const DOF_NAMES: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];
