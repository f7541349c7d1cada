//! Shared helpers of the cross-crate validation tests (`tests/*.rs` beside this file).

use std::path::PathBuf;

use whirl_solver::analysis::{self, Mode, ModeOptions, Modes};
use whirl_solver::assembly::System;
use whirl_solver::model::{Document, FeModel, load_file, load_str};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Path of a shipped model.
pub fn model_path(name: &str) -> PathBuf {
    root().join("assets/models").join(format!("{name}.toml"))
}

/// Loads and assembles a shipped model; panics with the loader's message if it is broken.
pub fn load(name: &str) -> (Document, FeModel, System) {
    let (doc, model) = load_file(&model_path(name)).unwrap_or_else(|e| panic!("{e}"));
    let system = System::assemble(&model);
    (doc, model, system)
}

/// Builds a model from TOML text.
pub fn build(text: &str) -> (FeModel, System) {
    let (_, model) = load_str(text, "test.toml").unwrap_or_else(|e| panic!("{e}"));
    let system = System::assemble(&model);
    (model, system)
}

/// Builds a model from a document.
pub fn from_doc(doc: &Document) -> (FeModel, System) {
    let model = FeModel::from_document(doc).unwrap_or_else(|e| panic!("{e}"));
    let system = System::assemble(&model);
    (model, system)
}

/// The document of rotor `ri` of a multi-rotor model alone, on the bearings at its own nodes.
pub fn rotor_alone(doc: &Document, model: &FeModel, ri: usize) -> Document {
    let mut alone = doc.clone();
    alone.rotors = vec![doc.rotors[ri].clone()];
    let own: Vec<&str> = model
        .nodes
        .iter()
        .filter(|n| n.rotor == Some(ri))
        .map(|n| n.name.as_str())
        .collect();
    alone.bearings.retain(|b| own.contains(&b.node.as_str()));
    alone
}

/// All modes at a speed, rad/s.
pub fn modes_at(model: &FeModel, system: &System, omega: f64) -> Modes {
    analysis::modes(model, system, omega, &ModeOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The reference values of Friswell et al. §5.9 (shared/validation/friswell.toml). The copy in
/// `tests/data` is used when the shared folder is not beside the checkout; a test checks that
/// the two agree whenever both exist.
pub fn friswell_reference() -> toml::Table {
    let shared = shared_friswell();
    let text = shared
        .as_ref()
        .and_then(|p| std::fs::read_to_string(p).ok())
        .unwrap_or_else(|| {
            std::fs::read_to_string(root().join("tests/data/friswell.toml"))
                .expect("vendored reference")
        });
    text.parse().expect("reference TOML")
}

/// `../shared/validation/friswell.toml`, if present.
pub fn shared_friswell() -> Option<PathBuf> {
    let p = root().join("../shared/validation/friswell.toml");
    p.exists().then_some(p)
}

/// A list of floats from the reference table.
pub fn floats(v: &toml::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| {
            x.as_float()
                .or_else(|| x.as_integer().map(|i| i as f64))
                .expect("number")
        })
        .collect()
}

/// The names of the models in assets/models, sorted.
pub fn shipped_models() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join("assets/models"))
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "toml")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    names
}

/// The mode of `modes` whose eigenvalue lies nearest `lambda`.
pub fn nearest_mode<'a>(
    modes: impl IntoIterator<Item = &'a Mode>,
    lambda: whirl_solver::c64,
) -> &'a Mode {
    modes
        .into_iter()
        .min_by(|a, b| {
            (a.lambda - lambda)
                .norm()
                .total_cmp(&(b.lambda - lambda).norm())
        })
        .expect("at least one mode")
}
