//! Friswell et al. (2010) §5.9 worked examples (shared/validation): frequencies to 0.05 %,
//! log decrements to 0.5 %, whirl labels exact, the torsional mode labelled TR and kept out
//! of the lateral list, and eigen residuals ≤ 1e-9 on every mode.

use whirl_validation::*;

const RPM: f64 = std::f64::consts::PI / 30.0;

fn check_case(case: &str) {
    let reference = friswell_reference();
    let r = reference["case"][case]
        .as_table()
        .unwrap_or_else(|| panic!("no reference for {case}"));
    let (_, model, system) = load(case);
    for (key, rpm) in [("rpm0", 0.0), ("rpm4000", 4000.0)] {
        let Some(at) = r.get(key).and_then(|v| v.as_table()) else {
            continue;
        };
        let modes = modes_at(&model, &system, rpm * RPM);
        for m in &modes.modes {
            assert!(
                m.residual <= 1e-9,
                "{case} {key}: residual {:.2e} at {:.3} rad/s",
                m.residual,
                m.wd
            );
        }
        let lateral: Vec<_> = modes
            .modes
            .iter()
            .filter(|m| !m.rigid_body && m.whirl.is_lateral())
            .collect();
        let wd = floats(&at["wd"]);
        for (i, expected) in wd.iter().enumerate() {
            let got = lateral[i].wd;
            assert!(
                rel(got, *expected) <= 5e-4,
                "{case} {key} mode {}: ω_d {got:.3} vs {expected}",
                i + 1
            );
        }
        if let Some(ld) = at.get("log_dec") {
            for (i, expected) in floats(ld).iter().enumerate() {
                let got = lateral[i].log_dec;
                assert!(
                    rel(got, *expected) <= 5e-3,
                    "{case} {key} mode {}: log dec {got:.4} vs {expected}",
                    i + 1
                );
            }
        }
        if let Some(labels) = at.get("whirl").and_then(|v| v.as_array()) {
            for (i, l) in labels.iter().enumerate() {
                assert_eq!(
                    lateral[i].whirl.as_str(),
                    l.as_str().unwrap(),
                    "{case} {key} mode {} at {:.2} rad/s",
                    i + 1,
                    lateral[i].wd
                );
            }
        }
        if let Some(t) = r.get("torsional_rad_s") {
            let t = t.as_float().unwrap();
            let tr: Vec<_> = modes
                .modes
                .iter()
                .filter(|m| !m.rigid_body && rel(m.wd, t) < 5e-4)
                .collect();
            assert_eq!(
                tr.len(),
                1,
                "{case} {key}: one mode at the torsional frequency {t}"
            );
            assert_eq!(tr[0].whirl.as_str(), "TR");
            assert!(tr[0].energy.torsional > 0.999);
            assert!(
                lateral
                    .iter()
                    .all(|m| rel(m.wd, t) >= 5e-4 || m.whirl.as_str() != "TR")
            );
        }
    }
}

#[test]
fn friswell_5_9_1_two_disks_undamped() {
    check_case("friswell_5_9_1");
}

#[test]
fn friswell_5_9_5_two_disks_damped() {
    check_case("friswell_5_9_5");
}

#[test]
fn friswell_5_9_9_overhung() {
    check_case("friswell_5_9_9");
}

#[test]
fn vendored_reference_matches_shared() {
    if let Some(p) = shared_friswell() {
        let shared = std::fs::read_to_string(p).unwrap();
        let ours = std::fs::read_to_string(root().join("tests/data/friswell.toml")).unwrap();
        assert_eq!(
            shared, ours,
            "tests/data/friswell.toml must be a copy of shared/validation/friswell.toml"
        );
    }
}

#[test]
fn rigid_body_modes_are_reported_not_crashed_on() {
    // The Friswell rotors have no axial or torsional support: one axial and one torsional
    // rigid-body mode, both at λ = 0 with their own labels.
    let (_, model, system) = load("friswell_5_9_1");
    let modes = modes_at(&model, &system, 4000.0 * RPM);
    let rigid: Vec<_> = modes.modes.iter().filter(|m| m.rigid_body).collect();
    assert_eq!(rigid.len(), 2);
    let mut labels: Vec<_> = rigid.iter().map(|m| m.whirl.as_str()).collect();
    labels.sort();
    assert_eq!(labels, ["AX", "TR"]);
    for m in rigid {
        assert_eq!(m.wd, 0.0);
        assert!(m.residual < 1e-12);
    }
}

/// The same rotor spinning about a skew axis (1, 1, 1): frequencies and whirl labels do not
/// depend on how the model sits in space.
#[test]
fn friswell_5_9_1_about_a_skew_axis() {
    let reference = friswell_reference();
    let at = reference["case"]["friswell_5_9_1"]["rpm4000"]
        .as_table()
        .unwrap()
        .clone();
    let (mut doc, _, _) = load("friswell_5_9_1");
    doc.rotors[0].axis = Some([1.0, 1.0, 1.0]);
    doc.rotors[0].origin = [0.3, -0.2, 0.1];
    let (model, system) = from_doc(&doc);
    let modes = modes_at(&model, &system, 4000.0 * RPM);
    let lateral: Vec<_> = modes
        .modes
        .iter()
        .filter(|m| !m.rigid_body && m.whirl.is_lateral())
        .collect();
    let labels = at["whirl"].as_array().unwrap();
    for (i, w) in floats(&at["wd"]).iter().enumerate() {
        assert!(
            rel(lateral[i].wd, *w) <= 5e-4,
            "mode {}: {} vs {w}",
            i + 1,
            lateral[i].wd
        );
        assert_eq!(lateral[i].whirl.as_str(), labels[i].as_str().unwrap());
    }
}

/// Left and right eigenvectors: ψᴴA = λ̂ψᴴB holds for every mode, and the modes are
/// biorthonormal, ψᵢᴴBφⱼ = δᵢⱼ — also inside the repeated pairs of an isotropic rotor at rest,
/// where the solver must pick matching bases.
#[test]
fn left_eigenvectors_are_biorthonormal_even_for_repeated_pairs() {
    use whirl_solver::assembly::dense;
    use whirl_solver::c64;
    use whirl_solver::eigen::Pencil;
    for (case, rpm) in [
        ("friswell_5_9_1", 0.0),
        ("friswell_5_9_5", 0.0),
        ("friswell_5_9_5", 4000.0),
    ] {
        let (_, model, system) = load(case);
        let modes = modes_at(&model, &system, rpm * RPM);
        let sm = system.at_speed(rpm * RPM);
        let p = Pencil::new(&dense(&sm.m), &dense(&sm.c), &dense(&sm.k), modes.scale);
        let elastic: Vec<_> = modes.modes.iter().filter(|m| !m.rigid_body).collect();
        for (i, mi) in elastic.iter().enumerate() {
            // ψᴴA − λ̂ψᴴB, as a vector: Aᵀψ̄ − λ̂Bᵀψ̄.
            let lam = mi.lambda / modes.scale;
            let n2 = mi.left.len();
            let mut worst: f64 = 0.0;
            for j in 0..n2 {
                let mut s = c64::new(0.0, 0.0);
                for k in 0..n2 {
                    s += mi.left[k].conj() * (p.a[(k, j)] - lam * p.b[(k, j)]);
                }
                worst = worst.max(s.norm());
            }
            let psi_norm = mi.left.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
            assert!(
                worst <= 1e-9 * psi_norm * p.a.norm_l2(),
                "{case} {rpm}: left residual {worst:.2e}"
            );
            for (j, mj) in elastic.iter().enumerate() {
                let v = p.b_product(&mi.left, &mj.right);
                let target = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (v - c64::new(target, 0.0)).norm() < 1e-8,
                    "{case} {rpm}: ψ{i}ᴴBφ{j} = {v}"
                );
            }
        }
    }
}
