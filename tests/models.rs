//! The shipped models: every one loads and solves with small residuals; the two-rotor model
//! splits into its rotors; the flexible-stator model shows stator participation; the complete
//! example in docs/model-format.md stays valid.

use whirl_solver::analysis::Mode;
use whirl_solver::model::load_str;
use whirl_validation::*;

const RPM: f64 = std::f64::consts::PI / 30.0;

#[test]
fn every_shipped_model_solves_with_small_residuals() {
    let names = shipped_models();
    assert!(names.len() >= 7, "{names:?}");
    for name in names {
        let (_, model, system) = load(&name);
        for rpm in [0.0, 4000.0] {
            let modes = modes_at(&model, &system, rpm * RPM);
            assert!(!modes.modes.is_empty(), "{name}");
            assert!(
                modes.max_residual() <= 1e-9,
                "{name} at {rpm} rpm: residual {:.2e}",
                modes.max_residual()
            );
            for w in modes.modes.windows(2) {
                assert!(w[0].wd <= w[1].wd, "{name}: sorted by ω_d");
            }
        }
    }
}

/// A mode shape is scaled to its largest translation, and a torsional mode's, whose
/// translations are round-off, to its twist: its largest component is 1 and its translations
/// stay round-off (scaled by their own largest, the rigid twist of 5.9.1 became 1e17 and the
/// 3D view drew the round-off as a bent shaft).
#[test]
fn a_torsional_mode_is_scaled_by_its_twist() {
    let (_, model, system) = load("friswell_5_9_1");
    let modes = modes_at(&model, &system, 4000.0 * RPM);
    let tr: Vec<&Mode> = modes
        .modes
        .iter()
        .filter(|m| m.whirl.as_str() == "TR")
        .collect();
    assert!(tr.len() >= 2, "a rigid and an elastic torsional mode");
    for m in tr {
        let big = m
            .shape
            .iter()
            .flatten()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        let trans = m
            .shape
            .iter()
            .flat_map(|s| &s[..3])
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        assert!((big - 1.0).abs() < 1e-12, "largest component {big}");
        assert!(trans < 1e-8, "translations {trans:.2e} of a torsional mode");
    }
}

fn lambdas(modes: &[&Mode]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = modes.iter().map(|m| (m.lambda.im, m.lambda.re)).collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// Each mode of the uncoupled gearbox belongs ≥ 99 % to one rotor and equals that rotor's
/// mode computed alone (each at its own speed ratio).
#[test]
fn two_rotor_modes_belong_to_one_rotor_and_match_it_alone() {
    let (doc, model, system) = load("two_rotor_gearbox");
    assert_eq!(model.rotors.len(), 2);
    let omega = 3000.0 * RPM;
    let both = modes_at(&model, &system, omega);
    for m in &both.modes {
        let top = m.energy.rotors.iter().cloned().fold(0.0, f64::max);
        assert!(
            top >= 0.99,
            "mode at {:.2} rad/s is shared: {:?}",
            m.wd,
            m.energy.rotors
        );
    }
    for (ri, rotor) in doc.rotors.iter().enumerate() {
        let (m1, s1) = from_doc(&rotor_alone(&doc, &model, ri));
        let single = modes_at(&m1, &s1, omega);
        let from_both: Vec<&Mode> = both
            .modes
            .iter()
            .filter(|m| m.energy.rotors[ri] > 0.5)
            .collect();
        let from_alone: Vec<&Mode> = single.modes.iter().collect();
        let (a, b) = (lambdas(&from_both), lambdas(&from_alone));
        assert_eq!(a.len(), b.len(), "rotor {}", rotor.name);
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x.0 - y.0).abs() <= 1e-9 * y.0.abs().max(1.0),
                "{}: ω_d {x:?} vs {y:?}",
                rotor.name
            );
            assert!(
                (x.1 - y.1).abs() <= 1e-9 * y.0.abs().max(1.0),
                "{}: σ {x:?} vs {y:?}",
                rotor.name
            );
        }
    }
    // The output shaft spins 2.5× faster: its gyroscopic split is the larger one.
    assert_eq!(model.rotors[1].speed(omega), 2.5 * omega);
}

/// The rotor on flexible pedestals: modes carry stator energy, some are stator-dominated,
/// and the flexible supports lower the first rotor mode below that on rigid ground.
#[test]
fn flexible_stator_modes_show_stator_participation() {
    let (doc, model, system) = load("flexible_pedestals");
    let modes = modes_at(&model, &system, 3000.0 * RPM);
    let elastic: Vec<&Mode> = modes.modes.iter().filter(|m| !m.rigid_body).collect();
    assert!(
        elastic
            .iter()
            .any(|m| m.energy.rotors[0] > 0.5 && m.energy.stator > 0.05),
        "a rotor mode with ≥ 5 % stator energy"
    );
    assert!(
        elastic.iter().any(|m| m.energy.stator > 0.5),
        "a pedestal mode"
    );
    for m in &elastic {
        assert!((m.energy.rotors[0] + m.energy.stator - 1.0).abs() < 1e-9);
    }
    let mut rigid = doc.clone();
    for b in &mut rigid.bearings {
        b.to = None;
    }
    rigid.stator = Default::default();
    rigid.nodes.clear();
    let (mr, sr) = from_doc(&rigid);
    let on_ground = modes_at(&mr, &sr, 3000.0 * RPM);
    let first = |v: &[Mode]| {
        v.iter()
            .find(|m| !m.rigid_body && m.whirl.is_lateral())
            .map(|m| m.wd)
            .unwrap()
    };
    assert!(first(&modes.modes) < first(&on_ground.modes));
}

#[test]
fn model_format_complete_example_loads() {
    let doc = std::fs::read_to_string(root().join("docs/model-format.md")).unwrap();
    let start = doc.find("## A complete example").expect("section");
    let body = &doc[start..];
    let open = body.find("```toml\n").expect("toml block") + 8;
    let close = body[open..].find("\n```").expect("end of block") + open;
    let (_, model) =
        load_str(&body[open..close], "model-format.md").unwrap_or_else(|e| panic!("{e}"));
    assert!(model.rotors.len() >= 2 && !model.frames.is_empty() && !model.links.is_empty());
}

/// The sparse shift-invert solver agrees with the dense reference on every shipped model:
/// the lowest elastic eigenvalues to 1e-9 relative, with small residuals and biorthonormal
/// left vectors.
#[test]
fn sparse_and_dense_agree_on_every_shipped_model() {
    use whirl_solver::analysis::{Method, ModeOptions, modes};
    for name in shipped_models() {
        let (_, model, system) = load(&name);
        for rpm in [0.0, 4000.0] {
            let dense = modes_at(&model, &system, rpm * RPM);
            let elastic: Vec<&Mode> = dense.modes.iter().filter(|m| !m.rigid_body).collect();
            let count = elastic.len().min(8);
            let opts = ModeOptions {
                count: Some(count),
                method: Method::Sparse,
                ..Default::default()
            };
            let sparse =
                modes(&model, &system, rpm * RPM, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(sparse.modes.len(), count, "{name} at {rpm} rpm");
            // The sparse solver returns the modes nearest the shift (smallest |λ|): each must be
            // a dense eigenvalue, and none of the dense ones nearer than the farthest may be missing.
            let reach = sparse
                .modes
                .iter()
                .map(|m| m.lambda.norm())
                .fold(0.0, f64::max);
            let inside = elastic
                .iter()
                .filter(|d| d.lambda.norm() < reach * (1.0 - 1e-9))
                .count();
            assert!(
                inside < count,
                "{name}: a dense mode nearer than the sparse set was missed"
            );
            for s in &sparse.modes {
                let d = nearest_mode(elastic.iter().copied(), s.lambda);
                let err = (s.lambda - d.lambda).norm() / d.lambda.norm();
                assert!(
                    err < 1e-9,
                    "{name} at {rpm} rpm: sparse {} vs dense {} ({err:.1e})",
                    s.lambda,
                    d.lambda
                );
                assert!(
                    s.residual < 1e-9,
                    "{name}: sparse residual {:.1e}",
                    s.residual
                );
                let repeated = elastic
                    .iter()
                    .filter(|o| (o.lambda - d.lambda).norm() < 1e-6 * d.lambda.norm())
                    .count()
                    > 1;
                if !repeated {
                    assert_eq!(s.whirl, d.whirl, "{name} at {rpm} rpm, {:.3} rad/s", d.wd);
                }
            }
        }
    }
}

/// A pedestal node with a point mass on translational springs only: its rotations have no
/// mass, stiffness or damping. Left free they made the pencil singular (NaN residuals, ζ = ±1
/// at 0 Hz, a fake instability at 871 rad/s); the assembly now holds them fixed, as Nastran's
/// AUTOSPC does, and the modes are those of the same model with the rotations fixed in the
/// file.
#[test]
fn dofs_that_nothing_reaches_are_held_fixed_like_autospc() {
    let model = |fixed: &str| {
        format!(
            r#"
format = "whirl/1"
[[nodes]]
name = "housing"
pos = [0.0, 0.0, 0.0]
{fixed}
[[rotors]]
name = "rotor"
material = "steel"
stations = [
  {{ z = 0.00, name = "B1", od = 0.05 }},
  {{ z = 0.50, name = "D1", od = 0.05, disk = {{ od = 0.28, id = 0.05, width = 0.07 }} }},
  {{ z = 1.00, name = "B2" }},
]
[[bearings]]
name = "left"
node = "B1"
to = "housing"
kxx = 1e6
kyy = 1e6
cxx = 500.0
cyy = 500.0
kzz = 1e7
[[bearings]]
name = "right"
node = "B2"
kxx = 1e6
kyy = 1e6
cxx = 500.0
cyy = 500.0
[stator]
[[stator.masses]]
at = "housing"
m = 25.0
[[stator.springs]]
from = "housing"
k = [1e7, 1e7, 1e7, 0.0, 0.0, 0.0]
"#
        )
    };
    let (free, free_sys) = build(&model(""));
    let (held, held_sys) = build(&model(r#"fixed = ["rx", "ry", "rz"]"#));
    assert_eq!(free_sys.auto_fixed, vec![3, 4, 5], "housing is node 0");
    assert!(held_sys.auto_fixed.is_empty());
    assert_eq!(free_sys.dofs.n(), held_sys.dofs.n());
    let speed = 3000.0 * RPM;
    let (a, b) = (
        modes_at(&free, &free_sys, speed),
        modes_at(&held, &held_sys, speed),
    );
    assert_eq!(a.modes.len(), b.modes.len());
    for (x, y) in a.modes.iter().zip(&b.modes) {
        assert!(x.residual.is_finite() && x.residual < 1e-8, "{x:?}");
        assert!((x.lambda - y.lambda).norm() <= 1e-9 * y.lambda.norm().max(1.0));
        assert_eq!(x.whirl, y.whirl);
    }
    // No mode of this damped, grounded model grows.
    assert!(a.modes.iter().all(|m| m.zeta > -1e-9), "{:?}", a.modes);
}

/// A repeated eigenvalue's two shapes span a plane that, on an isotropic rotor, holds one
/// forward and one backward circular orbit; they are reported as those two, not as two planar
/// (LN) shapes the solver happened to pick: the Jeffcott rotor at ω_n = √(k/m) at every speed
/// (no gyroscopic terms), and Friswell 5.9.1 / 5.9.5 at rest (dense and sparse alike, on the
/// validation table's frequencies); the Jeffcott critical speed is one forward and one
/// backward root at √(k/m).
#[test]
fn a_repeated_pair_of_an_isotropic_rotor_is_one_forward_and_one_backward_circle() {
    use whirl_solver::analysis::{Method, ModeOptions, Whirl, critical_speeds, modes};
    let circular = |m: &Mode| {
        m.orbits
            .iter()
            .filter(|o| o.major() > 1e-6)
            .all(|o| o.minor() > (1.0 - 1e-6) * o.major())
    };
    let (_, model, system) = load("jeffcott");
    let wn = (1e6f64 / 10.0).sqrt();
    for speed in [0.0, 100.0, 1000.0] {
        let ms = modes_at(&model, &system, speed);
        let lateral: Vec<&Mode> = ms.modes.iter().filter(|m| !m.rigid_body).collect();
        assert_eq!(lateral.len(), 2);
        let mut labels: Vec<Whirl> = lateral.iter().map(|m| m.whirl).collect();
        labels.sort_by_key(|w| w.as_str());
        assert_eq!(labels, vec![Whirl::Bw, Whirl::Fw], "at {speed} rad/s");
        for m in &lateral {
            assert!(rel(m.wd, wn) < 1e-9);
            assert!(circular(m), "{:?}", m.orbits);
        }
    }
    let crit = critical_speeds(&model, &system, &[1.0], 1000.0).unwrap();
    let mut labels: Vec<Whirl> = crit.iter().map(|c| c.whirl).collect();
    labels.sort_by_key(|w| w.as_str());
    assert_eq!(labels, vec![Whirl::Bw, Whirl::Fw], "{crit:?}");
    assert!(crit.iter().all(|c| rel(c.speed, wn) < 1e-9));
    // The same with the bearing given as a (constant) speed table: the fixed point keeps both.
    let (mut doc, _, _) = load("jeffcott");
    use whirl_solver::model::document::Coef;
    doc.bearings[0].speeds = vec![0.0, 1000.0];
    doc.bearings[0].kxx = Coef::Table(vec![1e6, 1e6]);
    doc.bearings[0].kyy = Coef::Table(vec![1e6, 1e6]);
    let (tabled, tabled_sys) = from_doc(&doc);
    let crit = critical_speeds(&tabled, &tabled_sys, &[1.0], 1000.0).unwrap();
    let mut labels: Vec<Whirl> = crit.iter().map(|c| c.whirl).collect();
    labels.sort_by_key(|w| w.as_str());
    assert_eq!(labels, vec![Whirl::Bw, Whirl::Fw], "{crit:?}");
    // Anisotropic by 1e-7: two distinct eigenvalues with planar modes, each exact (a
    // combination of the two would be an eigenvector of neither).
    let (mut doc, _, _) = load("jeffcott");
    doc.bearings[0].kyy = Coef::Constant(1e6 * (1.0 + 1e-7));
    let (aniso, aniso_sys) = from_doc(&doc);
    let ms = modes_at(&aniso, &aniso_sys, 0.0);
    for m in ms.modes.iter().filter(|m| !m.rigid_body) {
        assert_eq!(m.whirl, Whirl::Ln, "{m:?}");
        assert!(m.residual < 1e-12, "residual {}", m.residual);
    }

    let reference = friswell_reference();
    for case in ["friswell_5_9_1", "friswell_5_9_5"] {
        let want: Vec<f64> = reference["case"][case]["rpm0"]["wd"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        let (_, model, system) = load(case);
        for method in [Method::Dense, Method::Sparse] {
            let opts = ModeOptions {
                count: Some(12),
                method,
                ..ModeOptions::default()
            };
            let ms = modes(&model, &system, 0.0, &opts).unwrap();
            let lateral: Vec<&Mode> = ms
                .modes
                .iter()
                .filter(|m| !m.rigid_body && !matches!(m.whirl, Whirl::Tr | Whirl::Ax))
                .take(6)
                .collect();
            for (k, pair) in lateral.chunks(2).enumerate() {
                let mut labels: Vec<Whirl> = pair.iter().map(|m| m.whirl).collect();
                labels.sort_by_key(|w| w.as_str());
                assert_eq!(
                    labels,
                    vec![Whirl::Bw, Whirl::Fw],
                    "{case} {method:?} pair {k}"
                );
                for m in pair {
                    assert!(
                        rel(m.wd, want[2 * k]) < 5e-4,
                        "{case}: {} vs {}",
                        m.wd,
                        want[2 * k]
                    );
                }
            }
        }
    }
}

/// Friswell 5.9.1 on 10 kN/m bearings at 534.0707511 rad/s: the real QZ returned eleven of its
/// 2×2 blocks as two unrelated imaginary values, and the dense solver, reading each block as a
/// mode and its conjugate, listed 31 of the 42 modes (a Campbell curve failed there). Every
/// mode is there now (one per free DOF), each with a small residual, as many as 1 mrad/s
/// lower, and the sparse solver's 24 lowest are among them to 1e-9.
#[test]
fn the_dense_solver_keeps_every_mode_where_the_real_qz_pairs_fail() {
    use whirl_solver::analysis::{Method, ModeOptions, modes};
    let (mut doc, _, _) = load("friswell_5_9_1");
    for b in &mut doc.bearings {
        b.kxx = whirl_solver::model::document::Coef::Constant(1e4);
        b.kyy = whirl_solver::model::document::Coef::Constant(1e4);
    }
    let (model, system) = from_doc(&doc);
    let at = 534.070_751_110_264_8;
    let here = modes_at(&model, &system, at);
    let near = modes_at(&model, &system, at - 1e-3);
    assert_eq!(here.modes.len(), near.modes.len());
    // An undamped rotor has one mode per free DOF (each a ± pair of imaginary eigenvalues).
    assert_eq!(here.modes.len(), system.dofs.n());
    for m in &here.modes {
        assert!(
            m.residual < 1e-9,
            "{} rad/s: residual {:.1e}",
            m.wd,
            m.residual
        );
    }
    let opts = ModeOptions {
        count: Some(24),
        method: Method::Sparse,
        ..Default::default()
    };
    let sparse = modes(&model, &system, at, &opts).unwrap();
    assert_eq!(sparse.modes.len(), 24);
    for s in &sparse.modes {
        let d = nearest_mode(here.modes.iter(), s.lambda);
        let err = (s.lambda - d.lambda).norm() / d.lambda.norm();
        assert!(
            err < 1e-9,
            "sparse {} vs dense {} ({err:.1e})",
            s.lambda,
            d.lambda
        );
    }
}
