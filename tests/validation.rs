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
