//! Campbell diagrams with eigenvector tracking (SPEC §5) against the validation tables and
//! analytic results.

use whirl_solver::analysis::{self, CampbellOptions, EventKind, Whirl, campbell, nc2o_matrix};
use whirl_validation::*;

const RPM: f64 = std::f64::consts::PI / 30.0;

fn speeds(stop_rpm: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| stop_rpm * RPM * i as f64 / (n - 1) as f64)
        .collect()
}

/// Friswell 5.9.1: the tracked curves at 0 and 4000 rpm are the validation table's modes, and
/// every curve keeps one whirl label along the sweep (also at 0 rpm, where the isotropic pairs
/// are degenerate and their basis is taken from the next speed).
#[test]
fn friswell_5_9_1_curves_match_table_and_keep_their_labels() {
    let reference = friswell_reference();
    let case = reference["case"]["friswell_5_9_1"].as_table().unwrap();
    let (_, model, system) = load("friswell_5_9_1");
    let opts = CampbellOptions {
        modes: 7,
        ..Default::default()
    };
    let c = campbell(&model, &system, &speeds(4000.0, 41), &opts).unwrap();
    assert!(c.events.iter().all(|e| e.kind != EventKind::Failed));
    let lateral: Vec<_> = c
        .curves
        .iter()
        .filter(|cu| cu.points[0].whirl.is_lateral())
        .collect();
    assert_eq!(lateral.len(), 6);
    for cu in &c.curves {
        let w = cu.points[0].whirl;
        assert!(
            cu.points.iter().all(|p| p.whirl == w),
            "curve {} changes label",
            cu.id
        );
        assert_eq!(
            cu.points.len(),
            c.speeds.len(),
            "curve {} spans the sweep",
            cu.id
        );
    }
    let mut at0: Vec<f64> = lateral.iter().map(|cu| cu.points[0].wd).collect();
    at0.sort_by(f64::total_cmp);
    for (got, want) in at0.iter().zip(floats(&case["rpm0"]["wd"])) {
        assert!(rel(*got, want) < 5e-4, "{got} vs {want}");
    }
    let mut at4000: Vec<(f64, Whirl)> = lateral
        .iter()
        .map(|cu| {
            (
                cu.points.last().unwrap().wd,
                cu.points.last().unwrap().whirl,
            )
        })
        .collect();
    at4000.sort_by(|a, b| a.0.total_cmp(&b.0));
    let labels = case["rpm4000"]["whirl"].as_array().unwrap();
    for (i, want) in floats(&case["rpm4000"]["wd"]).iter().enumerate() {
        assert!(rel(at4000[i].0, *want) < 5e-4, "{} vs {want}", at4000[i].0);
        assert_eq!(at4000[i].1.as_str(), labels[i].as_str().unwrap());
    }
    // The torsional curve is followed through the falling third backward mode (716 → 600 rad/s).
    let tr = c
        .curves
        .iter()
        .find(|cu| cu.points[0].whirl == Whirl::Tr)
        .unwrap();
    assert!(tr.points.iter().all(|p| rel(p.wd, 650.41) < 5e-4));
}

/// Bearing dampers 100 times those of 5.9.5 (3·10⁵ N·s/m) leave pairs damped critically to
/// within 1 % of their size in ω_d (ζ > 0.99995, log dec > 628), which do not vibrate: they
/// take no Campbell curve, the sweep tracks without a failure, and its curves at 4000 rpm are
/// the lowest vibrating modes of the dense solver.
#[test]
fn near_critically_damped_pairs_take_no_curve() {
    let (mut doc, _, _) = load("friswell_5_9_5");
    for b in &mut doc.bearings {
        b.cxx = whirl_solver::model::document::Coef::Constant(3e5);
        b.cyy = whirl_solver::model::document::Coef::Constant(3e5);
    }
    let (model, system) = from_doc(&doc);
    let top = 4000.0 * RPM;
    let all = modes_at(&model, &system, top);
    let decaying = |m: &&analysis::Mode| !m.rigid_body && m.lambda.re < 0.0;
    let near = all
        .modes
        .iter()
        .filter(decaying)
        .filter(|m| !m.overdamped() && m.lambda.im.abs() <= 0.01 * m.lambda.norm())
        .count();
    assert!(
        near >= 2,
        "the case has near-critically-damped pairs ({near})"
    );
    let vibrating: Vec<f64> = all
        .modes
        .iter()
        .filter(|m| !m.rigid_body && m.lambda.im.abs() > 0.01 * m.lambda.norm())
        .map(|m| m.wd)
        .collect();
    // The sparse solver's lowest modes include the pair at ω_n = 3.3 rad/s: it asks for two
    // more, or the window would end between the two modes of the repeated pair at 4434 rad/s.
    for method in [analysis::Method::Dense, analysis::Method::Sparse] {
        let opts = CampbellOptions {
            method,
            ..Default::default()
        };
        let c = campbell(&model, &system, &speeds(4000.0, 41), &opts).unwrap();
        assert!(
            c.events.iter().all(|e| e.kind != EventKind::Failed),
            "{method:?}: {:?}",
            c.events
        );
        let mut last: Vec<f64> = Vec::new();
        for cu in &c.curves {
            for p in &cu.points {
                assert!(p.zeta < 0.99995, "curve {} at ζ = {}", cu.id, p.zeta);
            }
            let p = cu.points.last().unwrap();
            if (p.speed - top).abs() < 1e-9 * top {
                last.push(p.wd);
            }
        }
        last.sort_by(f64::total_cmp);
        assert!(last.len() >= 12, "{method:?}: {last:?}");
        for (got, want) in last.iter().zip(&vibrating) {
            assert!(
                rel(*got, *want) < 1e-8,
                "{method:?}: {got} vs {want}: {last:?} against {vibrating:?}"
            );
        }
    }
}

/// A forward curve rising through a backward one (Friswell 5.9.9 to 20 000 rpm, near
/// 635 rad/s) is followed straight through and reported as a switch; connecting by frequency
/// order would swap the two labels after the crossing.
#[test]
fn crossing_is_followed_by_shape_not_by_frequency() {
    let (_, model, system) = load("friswell_5_9_9");
    let opts = CampbellOptions {
        modes: 8,
        ..Default::default()
    };
    let c = campbell(&model, &system, &speeds(20000.0, 81), &opts).unwrap();
    let fw = c
        .curves
        .iter()
        .find(|cu| cu.points[0].whirl == Whirl::Fw && rel(cu.points[0].wd, 630.73) < 1e-3)
        .unwrap();
    let bw = c
        .curves
        .iter()
        .find(|cu| cu.points[0].whirl == Whirl::Bw && rel(cu.points[0].wd, 830.43) < 1e-3)
        .unwrap();
    let (f0, b0) = (fw.points[0].wd, bw.points[0].wd);
    let (f1, b1) = (fw.points.last().unwrap().wd, bw.points.last().unwrap().wd);
    assert!(
        f0 < b0 && f1 > b1,
        "the curves cross: FW {f0}→{f1}, BW {b0}→{b1}"
    );
    assert!(fw.points.iter().all(|p| p.whirl == Whirl::Fw));
    assert!(bw.points.iter().all(|p| p.whirl == Whirl::Bw));
    for w in fw.points.windows(2) {
        assert!(
            w[1].wd >= w[0].wd - 1e-9,
            "the forward curve rises monotonically"
        );
    }
    assert!(c.events.iter().any(|e| e.kind == EventKind::Switched
        && e.curves.contains(&fw.id)
        && e.curves.contains(&bw.id)));
}

/// NC2O of a step with itself is the identity (biorthonormal eigenvectors, repeated pairs
/// included); over a small step its diagonal stays above 0.99.
#[test]
fn nc2o_identity_and_small_steps() {
    let (_, model, system) = load("friswell_5_9_5");
    for rpm in [0.0, 4000.0] {
        let opts = analysis::ModeOptions {
            scale: Some(1000.0),
            ..Default::default()
        };
        let r = analysis::modes(&model, &system, rpm * RPM, &opts).unwrap();
        let elastic: Vec<_> = r.modes.iter().filter(|m| !m.rigid_body).cloned().collect();
        let m = system.at_speed(rpm * RPM).m;
        let n = nc2o_matrix(&elastic, &m, &elastic, &m);
        for (i, row) in n.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-10, "{rpm} rpm: N[{i}][{j}] = {v}");
            }
        }
    }
    let c = campbell(
        &model,
        &system,
        &speeds(4000.0, 201),
        &CampbellOptions {
            modes: 8,
            ..Default::default()
        },
    )
    .unwrap();
    for s in &c.nc2o[1..] {
        for (i, row) in s.matrix.iter().enumerate().take(8) {
            let best = row.iter().cloned().fold(0.0, f64::max);
            assert!(best > 0.99, "step {}: row {i} best match {best}", s.step);
        }
    }
}

/// The internal-damping Jeffcott's forward curve goes unstable at ω_n(1 + c_e/c_i) (0.5 %).
#[test]
fn instability_onset_of_internal_damping() {
    let (_, model, system) = load("jeffcott_internal_damping");
    let sp: Vec<f64> = (0..=50).map(|i| i as f64 * 20.0).collect();
    let c = campbell(
        &model,
        &system,
        &sp,
        &CampbellOptions {
            modes: 2,
            ..Default::default()
        },
    )
    .unwrap();
    let onsets = analysis::instability_onsets(&c);
    assert_eq!(onsets.len(), 1, "{onsets:?}");
    let expected = (1e5f64).sqrt() * 1.5;
    assert!(
        rel(onsets[0].speed, expected) < 5e-3,
        "{} vs {expected}",
        onsets[0].speed
    );
    let curve = &c.curves[onsets[0].curve];
    assert_eq!(curve.points.last().unwrap().whirl, Whirl::Fw);
    // Unstable from the onset to the top of the sweep, and nowhere below it.
    let spans = analysis::unstable_ranges(&c);
    assert_eq!(spans.len(), 1, "{spans:?}");
    assert!(rel(spans[0].0, expected) < 5e-3, "{spans:?}");
    assert_eq!(spans[0].1, 1000.0);
}

#[test]
fn bad_sweep_input_is_rejected() {
    let (_, model, system) = load("jeffcott");
    let ok = CampbellOptions::default();
    assert!(
        campbell(&model, &system, &[], &ok)
            .unwrap_err()
            .to_string()
            .contains("at least two")
    );
    assert!(
        campbell(&model, &system, &[100.0, 50.0], &ok)
            .unwrap_err()
            .to_string()
            .contains("increase")
    );
    assert!(
        campbell(&model, &system, &[0.0, f64::NAN], &ok)
            .unwrap_err()
            .to_string()
            .contains("not finite")
    );
    let zero = CampbellOptions {
        modes: 0,
        ..Default::default()
    };
    assert!(
        campbell(&model, &system, &[0.0, 1.0], &zero)
            .unwrap_err()
            .to_string()
            .contains("at least 1")
    );
    for t in [0.0, 1.5, f64::NAN] {
        let bad = CampbellOptions {
            threshold: t,
            ..Default::default()
        };
        assert!(
            campbell(&model, &system, &[0.0, 1.0], &bad)
                .unwrap_err()
                .to_string()
                .contains("(0, 1]")
        );
    }
}

/// Critical speeds of the synchronous eigenproblem equal the crossings of the tracked curves
/// with the 1X line (0.1 %) on every shipped model. For damped modes the two definitions differ
/// by O(ζ²) (λ = iΩ exactly versus ω_d = Ω with σ ≠ 0), so the comparison covers the lightly
/// damped ones: synchronous root and tracked mode both with ζ < 0.04 (ζ²/2 < 0.1 %). Heavily
/// damped roots, and modes whose damping depends on the whirl speed (internal damping), are
/// reported but not compared; each still needs a crossing within 1 %.
#[test]
fn critical_speeds_agree_with_campbell_crossings_on_every_shipped_model() {
    let top = 6000.0 * RPM;
    let names = shipped_models();
    let mut compared = 0;
    for name in names {
        let (_, model, system) = load(&name);
        let crit = analysis::critical_speeds(&model, &system, &[1.0], top).unwrap();
        let c = campbell(
            &model,
            &system,
            &speeds(6000.0, 61),
            &CampbellOptions {
                modes: 12,
                ..Default::default()
            },
        )
        .unwrap();
        let crossings = analysis::order_crossings(&c, &[1.0]);
        for cs in crit
            .iter()
            .filter(|cs| cs.zeta.abs() < 0.04 && cs.speed < 0.98 * top)
        {
            let nearest = crossings
                .iter()
                .min_by(|a, b| rel(a.speed, cs.speed).total_cmp(&rel(b.speed, cs.speed)))
                .unwrap_or_else(|| panic!("{name}: no 1X crossing at all"));
            let gap = rel(nearest.speed, cs.speed);
            assert!(
                gap < 1e-2,
                "{name}: critical {:.3} rad/s has no Campbell crossing near it",
                cs.speed
            );
            // The tracked mode's own damping where it crosses the order line.
            let curve = &c.curves[nearest.curve];
            let at = curve
                .points
                .iter()
                .min_by(|a, b| {
                    (a.speed - nearest.speed)
                        .abs()
                        .total_cmp(&(b.speed - nearest.speed).abs())
                })
                .unwrap();
            // With rotating (internal) damping the circulatory term shifts ω_d of the tracked
            // mode at first order in c_i, while λ = iΩ sees no internal damping in forward
            // synchronous whirl: the two definitions part by more than ζ²/2 (Jeffcott with
            // c_e = 200, c_i = 400: ω_d² = ω_n² + σ² + (c_e + c_i)σ/m versus
            // (Re Ω)² = ω_n² − σ²).
            let rotating_damping = !model.internal_dampers.is_empty()
                || model.rotors.iter().any(|r| r.internal_beta > 0.0);
            if at.zeta.abs() >= 0.04 || rotating_damping {
                continue;
            }
            assert!(
                gap < 1e-3,
                "{name}: critical {:.3} rad/s (ζ {:.3}) vs Campbell {:.3} rad/s ({gap:.2e})",
                cs.speed,
                cs.zeta,
                nearest.speed
            );
            compared += 1;
        }
    }
    assert!(compared >= 15, "only {compared} critical speeds compared");
}

/// With speed-dependent bearings the synchronous roots are fixed points (the tables read at the
/// root's own speed). On 5.9.1 with its left bearing stiffening from 1 to 2 MN/m over 0-1000
/// rad/s, every Campbell crossing of the 1X line has one critical speed of its whirl within
/// 0.1 %, and there are no others: the forward root 5 rpm above the first backward one used to
/// settle on the backward one, which was then listed twice and the forward one not at all.
#[test]
fn critical_speeds_with_bearing_tables_are_the_campbell_crossings_once_each() {
    use whirl_solver::model::document::Coef;
    let (mut doc, _, _) = load("friswell_5_9_1");
    let b = &mut doc.bearings[0];
    b.speeds = vec![0.0, 500.0, 1000.0];
    b.kxx = Coef::Table(vec![1e6, 1.5e6, 2e6]);
    b.kyy = Coef::Table(vec![1e6, 1.5e6, 2e6]);
    table_criticals_are_the_crossings(&doc, 10_000.0, 6, true);
}

/// A bearing isotropic at its first tabled speed only (k_xx stiffening 1 → 2 MN/m over
/// 0-1000 rad/s, k_yy 1 MN/m) at the disk of a 1 m shaft on stiff bearings: the two roots of
/// the first pair coincide at rest, both starting roots used to settle on the 324.2 rad/s fixed
/// point and the 338.8 rad/s one was missing. Every Campbell crossing is listed once.
#[test]
fn a_table_isotropic_at_its_first_speed_loses_no_critical_speed() {
    let text = r#"format = "whirl/1"
[[rotors]]
name = "r"
material = "steel"
stations = [
  { z = 0.0, name = "B1", od = 0.05, n = 2 },
  { z = 0.5, name = "D1", od = 0.05, disk = { od = 0.3, id = 0.05, width = 0.05 } },
  { z = 1.0, name = "B2" },
]
[[bearings]]
name = "L"
node = "B1"
kxx = 1e7
kyy = 1e7
[[bearings]]
name = "R"
node = "B2"
kxx = 1e7
kyy = 1e7
[[bearings]]
name = "T"
node = "D1"
speeds = [0.0, 1000.0]
kxx = [1e6, 2e6]
kyy = 1e6
"#;
    let (doc, _) = whirl_solver::model::load_str(text, "table.toml").unwrap();
    table_criticals_are_the_crossings(&doc, 20_000.0, 4, false);
}

/// Every 1X crossing of the tracked curves below `rpm` (at least `count` of them) has exactly
/// one critical speed within 0.1 % (of its whirl, where `whirl` is set), and there are no
/// others.
fn table_criticals_are_the_crossings(
    doc: &whirl_solver::model::document::Document,
    rpm: f64,
    count: usize,
    whirl: bool,
) {
    let (model, system) = from_doc(doc);
    let top = rpm * RPM;
    let crit = analysis::critical_speeds(&model, &system, &[1.0], top).unwrap();
    let c = campbell(
        &model,
        &system,
        &speeds(rpm, 201),
        &CampbellOptions {
            modes: 12,
            ..Default::default()
        },
    )
    .unwrap();
    let crossings: Vec<_> = analysis::order_crossings(&c, &[1.0])
        .into_iter()
        .filter(|x| x.speed < 0.99 * top)
        .collect();
    let listed: Vec<_> = crit.iter().filter(|cs| cs.speed < 0.99 * top).collect();
    assert!(crossings.len() >= count, "{crossings:?}");
    for x in &crossings {
        let near: Vec<_> = listed
            .iter()
            .filter(|cs| rel(cs.speed, x.speed) < 1e-3)
            .collect();
        assert_eq!(
            near.len(),
            1,
            "crossing {:.3} rad/s ({:?}): critical speeds {near:?}",
            x.speed,
            x.whirl
        );
        if whirl {
            let along = c.curves[x.curve].points[0].whirl;
            assert_eq!(near[0].whirl, along, "at {:.3} rad/s", x.speed);
        }
    }
    assert_eq!(listed.len(), crossings.len(), "{listed:?}");
}

/// The modes of a repeated eigenvalue are tracked together: on Friswell 5.9.1 (isotropic) with
/// 8 tracked modes, every lateral curve at rest has its partner of the same frequency, though
/// the lowest 8 at rest end inside a pair (the pair at 10 181 cpm, whose backward mode comes
/// down into the lowest 8 at speed, lost its forward partner).
#[test]
fn a_repeated_pair_is_never_cut_by_the_tracked_count() {
    let (_, model, system) = load("friswell_5_9_1");
    let c = campbell(
        &model,
        &system,
        &speeds(10000.0, 51),
        &CampbellOptions {
            modes: 8,
            ..Default::default()
        },
    )
    .unwrap();
    let at_rest: Vec<f64> = c
        .curves
        .iter()
        .filter_map(|cv| cv.points.first())
        .filter(|p| p.speed == 0.0 && p.whirl.is_lateral() && p.wd > 1.0)
        .map(|p| p.wd)
        .collect();
    assert!(at_rest.len() >= 6, "{at_rest:?}");
    for w in &at_rest {
        let partners = at_rest
            .iter()
            .filter(|v| (*v - w).abs() <= 1e-6 * w)
            .count();
        assert_eq!(partners, 2, "{w} rad/s at rest: {at_rest:?}");
    }
}

/// The undamped Friswell 5.9.1 critical speeds are real roots (ζ = 0) with whirl labels.
#[test]
fn undamped_critical_speeds_are_real() {
    let (_, model, system) = load("friswell_5_9_1");
    let crit = analysis::critical_speeds(&model, &system, &[1.0, 2.0], 6000.0 * RPM).unwrap();
    assert!(crit.iter().all(|c| c.zeta.abs() < 1e-9));
    let first = crit
        .iter()
        .find(|c| c.order == 1.0 && c.whirl == Whirl::Fw)
        .unwrap();
    let half = crit
        .iter()
        .find(|c| c.order == 2.0 && c.whirl == Whirl::Fw)
        .unwrap();
    // The 2X forward critical sits where the forward curve meets ω = 2Ω: near half the 1X speed.
    assert!(half.speed < first.speed && half.speed > 0.45 * first.speed);
}

/// Undamped critical speed map: a Jeffcott rotor's 1X critical is √(k/m) for every bearing
/// stiffness k, and the Friswell 5.9.1 map at its own k = 1 MN/m equals its critical speeds.
#[test]
fn undamped_critical_speed_map() {
    let (_, model, _) = load("jeffcott_internal_damping");
    let ks = [1e4, 1e5, 1e6, 1e7];
    let map = analysis::ucs_map(&model, &ks, 2).unwrap();
    for (k, cs) in ks.iter().zip(&map.critical_speeds) {
        assert_eq!(cs.len(), 2);
        for w in cs {
            assert!(rel(*w, (k / 10.0).sqrt()) < 1e-9, "k = {k}: {w}");
        }
    }
    let (_, model, system) = load("friswell_5_9_1");
    let map = analysis::ucs_map(&model, &[1e6], 4).unwrap();
    let crit = analysis::critical_speeds(&model, &system, &[1.0], f64::INFINITY).unwrap();
    for (a, b) in map.critical_speeds[0].iter().zip(crit.iter()) {
        assert!(rel(*a, b.speed) < 1e-9, "{a} vs {}", b.speed);
    }
    assert_eq!(map.bearings.len(), 2);
    assert_eq!(map.bearings[0].kxx, vec![1e6]);
}

/// On the gearbox each shaft's map is that shaft's own: the critical speeds of the modes it
/// holds, at its own 1X (the output's at 2.5X of the input speed), equal to the map of that
/// shaft modelled alone on its own bearings; the whole map lists both shafts' together.
#[test]
fn undamped_critical_speed_map_of_each_shaft() {
    let (doc, model, _) = load("two_rotor_gearbox");
    let ks = [1e6, 1e7, 1e8];
    let map = analysis::ucs_map(&model, &ks, 3).unwrap();
    assert_eq!(map.shafts.len(), 2);
    for (ri, rotor) in doc.rotors.iter().enumerate() {
        let shaft = &map.shafts[ri];
        assert_eq!(
            (shaft.rotor, shaft.name.as_str()),
            (ri, rotor.name.as_str())
        );
        assert_eq!(shaft.order, rotor.speed_ratio);
        let (m1, _) = from_doc(&rotor_alone(&doc, &model, ri));
        let single = analysis::ucs_map(&m1, &ks, 3).unwrap();
        for (k, (a, b)) in ks
            .iter()
            .zip(shaft.critical_speeds.iter().zip(&single.critical_speeds))
        {
            assert_eq!(a.len(), 3, "{}: k = {k}", rotor.name);
            assert_eq!(a.len(), b.len(), "{}: k = {k}", rotor.name);
            for (x, y) in a.iter().zip(b) {
                assert!(rel(*x, *y) < 1e-9, "{}: k = {k}: {x} vs {y}", rotor.name);
            }
        }
        assert!(map.bearings.iter().any(|b| b.rotor == ri));
    }
    // The output shaft at rest has no 1X: the map is the input shaft's alone, and the output
    // shaft's bearings belong to no line of it.
    let mut still = doc.clone();
    still.rotors[1].speed_ratio = 0.0;
    let (ms, _) = from_doc(&still);
    let rest = analysis::ucs_map(&ms, &ks, 3).unwrap();
    assert_eq!(rest.shafts.len(), 1);
    assert_eq!(rest.shafts[0].rotor, 0);
    for (a, b) in rest.shafts[0]
        .critical_speeds
        .iter()
        .zip(&map.shafts[0].critical_speeds)
    {
        for (x, y) in a.iter().zip(b) {
            assert!(rel(*x, *y) < 1e-9, "{x} vs {y}");
        }
    }
    for (i, all) in map.critical_speeds.iter().enumerate() {
        let mut both: Vec<f64> = map
            .shafts
            .iter()
            .flat_map(|s| s.critical_speeds[i].iter().copied())
            .collect();
        both.sort_by(f64::total_cmp);
        assert_eq!(all, &both);
    }
}

/// The rotor–stator scale case at reduced size: sparse and dense agree on a 40-node rotor in a
/// casing, and a sparse Campbell of a 200-node one tracks every curve through the sweep.
#[test]
fn rotor_in_casing_at_reduced_size() {
    use whirl_solver::analysis::{Method, ModeOptions, modes};
    let (model, system) = from_doc(&whirl_solver::bench::rotor_in_casing(40));
    let dense = modes_at(&model, &system, 300.0);
    let opts = ModeOptions {
        count: Some(8),
        method: Method::Sparse,
        ..Default::default()
    };
    let sparse = modes(&model, &system, 300.0, &opts).unwrap();
    for s in &sparse.modes {
        let d = nearest_mode(&dense.modes, s.lambda);
        assert!(
            (s.lambda - d.lambda).norm() < 1e-9 * d.lambda.norm(),
            "{} vs {}",
            s.lambda,
            d.lambda
        );
    }
    let (model, system) = from_doc(&whirl_solver::bench::rotor_in_casing(200));
    assert_eq!(model.nodes.len(), 200);
    let c = campbell(
        &model,
        &system,
        &speeds(6000.0, 11),
        &CampbellOptions {
            modes: 8,
            method: Method::Sparse,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        c.events.iter().all(|e| e.kind != EventKind::Failed),
        "{:?}",
        c.events
    );
    assert!(
        c.curves
            .iter()
            .filter(|cu| cu.points.len() == c.speeds.len())
            .count()
            >= 8
    );
}

/// The sparse synchronous solver (real form of the complex problem, block by block) finds the
/// same lowest critical speeds and damping as the dense reference, on every shipped model and
/// on the benchmark compressor rotor, for orders 1 and 2.
#[test]
fn sparse_critical_speeds_agree_with_dense() {
    use analysis::{CriticalOptions, Method, critical_speeds_with};
    let mut cases: Vec<(
        String,
        whirl_solver::model::FeModel,
        whirl_solver::assembly::System,
    )> = shipped_models()
        .into_iter()
        .map(|n| {
            let (_, m, s) = load(&n);
            (n, m, s)
        })
        .collect();
    let (m, s) = from_doc(&whirl_solver::bench::compressor());
    cases.push(("compressor".into(), m, s));
    for (name, model, system) in &cases {
        for order in [1.0, 2.0] {
            let count = 6;
            let dense = critical_speeds_with(
                model,
                system,
                &[order],
                &CriticalOptions {
                    method: Some(Method::Dense),
                    ..Default::default()
                },
            )
            .unwrap();
            let sparse = critical_speeds_with(
                model,
                system,
                &[order],
                &CriticalOptions {
                    method: Some(Method::Sparse),
                    count,
                    ..Default::default()
                },
            )
            .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(
                sparse.len(),
                count.min(dense.len()),
                "{name} {order}X: {sparse:?} vs {dense:?}"
            );
            for (s, d) in sparse.iter().zip(&dense) {
                assert!(
                    rel(s.speed, d.speed) < 1e-9,
                    "{name} {order}X: sparse {} vs dense {} rad/s",
                    s.speed,
                    d.speed
                );
                assert!(
                    (s.zeta - d.zeta).abs() < 1e-9,
                    "{name} {order}X: ζ {} vs {}",
                    s.zeta,
                    d.zeta
                );
            }
        }
    }
}

/// A rotor whose right bearing pedestal is tuned near its conical mode
/// (`assets/models/pedestal_veering.toml`): the forward conical curve rises into the pedestal's
/// sway mode and the two veer — their frequencies keep a gap while their shapes trade places.
/// The tracker reports the veering and keeps each curve with its shape: the conical curve goes
/// on rising past the pedestal frequency and the pedestal curve stays there, where following
/// the eigenvector from step to step (or the frequency order) would bend each curve onto the
/// other's path. The same at any resolution of the sweep: in fine steps the shapes mix only a
/// little at each.
#[test]
fn veering_pair_is_reported_and_keeps_its_shape() {
    // (At 400 rpm steps a speed lands mid-veering, where the shape is truly mixed.)
    for count in [61, 121, 241, 601] {
        veering_at(count);
    }
}

fn veering_at(count: usize) {
    let (_, model, system) = load("pedestal_veering");
    // Pedestal sway with the rotor held still: √((k_spring + k_bearing) / m_housing).
    let wp = ((2e9f64 + 1e8) / 500.0).sqrt();
    let opts = CampbellOptions {
        modes: 8,
        ..Default::default()
    };
    let c = campbell(&model, &system, &speeds(12000.0, count), &opts).unwrap();
    let last = |cu: &analysis::Curve| cu.points.last().unwrap().wd;
    let pedestal = c
        .curves
        .iter()
        .find(|cu| rel(cu.points[0].wd, wp) < 0.05 && rel(last(cu), wp) < 0.05)
        .unwrap_or_else(|| panic!("{count} speeds: no curve stays at the pedestal frequency"));
    let conical = c
        .curves
        .iter()
        .find(|cu| cu.points[0].wd < 0.8 * wp && last(cu) > 1.2 * wp)
        .unwrap_or_else(|| panic!("{count} speeds: no curve rises through the pedestal"));
    assert_eq!(conical.points.len(), c.speeds.len());
    let partner = |p: &analysis::CurvePoint| {
        let q = pedestal.points.iter().find(|q| q.speed == p.speed).unwrap();
        q.wd
    };
    let gap = |p: &analysis::CurvePoint| (p.wd - partner(p)).abs();
    let narrowest = conical.points.iter().map(gap).fold(f64::INFINITY, f64::min);
    // The conical curve passes over the pedestal curve once, where the gap between them is
    // narrowest (mid-veering: the shapes are half and half), not after the veering is over.
    let passes: Vec<usize> = (0..conical.points.len() - 1)
        .filter(|&k| {
            let (p, q) = (&conical.points[k], &conical.points[k + 1]);
            p.wd < partner(p) && q.wd > partner(q)
        })
        .collect();
    assert_eq!(passes.len(), 1, "{count} speeds: passes at {passes:?}");
    let k = passes[0];
    for p in &conical.points[k..=k + 1] {
        assert!(gap(p) <= 2.0 * narrowest, "{count} speeds: passes at {p:?}");
    }
    // Forward whirl all along, but next to that narrowest gap, where the shape is mixed.
    for p in &conical.points[1..] {
        assert!(
            p.whirl == Whirl::Fw || gap(p) <= 2.0 * narrowest,
            "{count} speeds: {p:?}, narrowest gap {narrowest}"
        );
    }
    for w in conical.points.windows(2) {
        assert!(w[1].wd >= w[0].wd, "the conical curve rises: {w:?}");
    }
    let names =
        |e: &&analysis::Event| e.curves.contains(&conical.id) && e.curves.contains(&pedestal.id);
    // Reported once, not at every step of it.
    assert_eq!(
        c.events
            .iter()
            .filter(names)
            .filter(|e| e.kind == EventKind::Veering)
            .count(),
        1,
        "{count} speeds: {:?}",
        c.events
    );
    assert!(
        !c.events
            .iter()
            .filter(names)
            .any(|e| e.kind == EventKind::Switched)
    );
    // A veering, not a crossing: at no speed do the two frequencies meet.
    for p in &conical.points {
        let q = pedestal.points.iter().find(|q| q.speed == p.speed).unwrap();
        assert!((p.wd - q.wd).abs() > 0.01 * wp, "{p:?} vs {q:?}");
    }
}

/// Every reversal of two curves' frequency order from one step to the next is an event of
/// that step: a crossing (switched) or a veering. Close curves whose shapes mix a little and
/// cross (two backward curves of 5.9.5 near 19 000 rpm, the Zu & Ji rotor's) were watched as
/// a possible veering and their crossing went unreported; a veering of a curve that had
/// veered before (at rest) was not reported, nor a trade of places the step after a report.
#[test]
fn every_reversal_of_frequency_order_is_an_event() {
    for (name, top, count, modes) in [
        ("friswell_5_9_5", 20000.0, 41, 16),
        ("zu_ji_cubic", 20000.0, 41, 16),
        // A veering that a curve's earlier one (a split at rest) hid, and one reported the
        // step before its curves trade places.
        ("pedestal_veering", 12000.0, 41, 10),
        ("two_rotor_gearbox", 20000.0, 161, 12),
        ("flexible_pedestals", 20000.0, 81, 16),
    ] {
        let (_, model, system) = load(name);
        let opts = CampbellOptions {
            modes,
            ..Default::default()
        };
        let c = campbell(&model, &system, &speeds(top, count), &opts).unwrap();
        let at = |cu: &analysis::Curve, step: usize| {
            cu.points.iter().find(|p| p.step == step).map(|p| p.wd)
        };
        let mut reversals = 0;
        for step in 1..c.speeds.len() {
            for (x, p) in c.curves.iter().enumerate() {
                for q in &c.curves[x + 1..] {
                    let (Some(p0), Some(p1), Some(q0), Some(q1)) =
                        (at(p, step - 1), at(p, step), at(q, step - 1), at(q, step))
                    else {
                        continue;
                    };
                    let apart = |a: f64, b: f64| (a - b).abs() > 1e-7 * (a + b);
                    if !(apart(p0, q0) && apart(p1, q1)) || (p0 < q0) == (p1 < q1) {
                        continue;
                    }
                    // Modes past the tracked count (the window's margin) report no switch.
                    let mut present: Vec<f64> =
                        c.curves.iter().filter_map(|cu| at(cu, step - 1)).collect();
                    present.sort_by(f64::total_cmp);
                    if present.len() > modes && p0.min(q0) > present[modes - 1] {
                        continue;
                    }
                    reversals += 1;
                    assert!(
                        c.events.iter().any(|e| e.step == step
                            && matches!(e.kind, EventKind::Switched | EventKind::Veering)
                            && e.curves.contains(&p.id)
                            && e.curves.contains(&q.id)),
                        "{name}: curves {} and {} reverse at step {step} with no event: {:?}",
                        p.id,
                        q.id,
                        c.events
                    );
                }
            }
        }
        assert!(reversals > 0, "{name}: no crossing to check");
    }
}

/// A sparse Campbell sweep (warm starts, blocks solved once when no speed term reaches them,
/// fewer modes asked of the blocks that change) gives the same lowest frequencies at every
/// speed as the dense sweep, on models with one, three and more DOF blocks.
#[test]
fn sparse_sweep_matches_dense_sweep() {
    use analysis::Method;
    for name in ["friswell_5_9_5", "pedestal_veering", "two_rotor_gearbox"] {
        let (_, model, system) = load(name);
        let sp = speeds(6000.0, 13);
        let run = |method| {
            let opts = CampbellOptions {
                modes: 8,
                method,
                ..Default::default()
            };
            let c = campbell(&model, &system, &sp, &opts).unwrap();
            // The eight lowest frequencies at each speed of the list.
            sp.iter()
                .map(|s| {
                    let k = c.speeds.iter().position(|x| x == s).unwrap();
                    let mut w: Vec<f64> = c
                        .curves
                        .iter()
                        .flat_map(|cu| cu.points.iter().filter(|p| p.step == k).map(|p| p.wd))
                        .collect();
                    w.sort_by(f64::total_cmp);
                    w.truncate(8);
                    w
                })
                .collect::<Vec<_>>()
        };
        let (dense, sparse) = (run(Method::Dense), run(Method::Sparse));
        for (k, (d, s)) in dense.iter().zip(&sparse).enumerate() {
            assert_eq!(d.len(), 8, "{name}");
            for (a, b) in d.iter().zip(s) {
                assert!(
                    rel(*a, *b) < 1e-9,
                    "{name} at step {k}: dense {d:?} sparse {s:?}"
                );
            }
        }
    }
}

/// The same speeds (the halved steps included), the same curves point by point with the same
/// whirl labels, and the same events.
fn assert_same_sweep(got: &analysis::Campbell, want: &analysis::Campbell, at: &str) {
    assert_eq!(got.speeds, want.speeds, "{at}");
    assert_eq!(got.curves.len(), want.curves.len(), "{at}");
    for (a, b) in got.curves.iter().zip(&want.curves) {
        assert_eq!(a.points.len(), b.points.len(), "{at}: curve {}", a.id);
        for (p, q) in a.points.iter().zip(&b.points) {
            assert_eq!((p.step, p.whirl), (q.step, q.whirl), "{at}: curve {}", a.id);
            assert!(
                rel(p.wd, q.wd) < 1e-9,
                "{at}: curve {} at {}: {} vs {}",
                a.id,
                p.speed,
                p.wd,
                q.wd
            );
        }
    }
    let events = |c: &analysis::Campbell| -> Vec<(usize, EventKind, Vec<usize>)> {
        c.events
            .iter()
            .map(|e| (e.step, e.kind, e.curves.clone()))
            .collect()
    };
    assert_eq!(events(got), events(want), "{at}");
    assert_eq!(got.nc2o.len(), want.nc2o.len(), "{at}");
    for (x, y) in got.nc2o.iter().zip(&want.nc2o) {
        assert_eq!(
            (x.step, &x.row_curves, &x.col_curves),
            (y.step, &y.row_curves, &y.col_curves),
            "{at}"
        );
    }
}

/// With one thread (as on wasm32, which has none) the sweep solves each speed as the tracking
/// reaches it, and the progress hook sees every speed in order. A sweep split over threads
/// (one segment of consecutive speeds per thread, joined in order, a segment tracked again
/// where a veering is active at its joint) gives the curves of the one-thread sweep
/// ([`assert_same_sweep`]), and its progress reaches the length of the list. Two, three and
/// six threads put the joints at different speeds, inside and outside the veerings of the
/// pedestal model and of the pairs splitting from rest. (Spliced as tracked, without the
/// replay, the pedestal model's segments after a joint inside its veering come out different
/// with six threads; the solver's unit test joins that sweep at every speed.)
#[test]
fn split_sweeps_give_the_one_thread_curves_and_progress() {
    use std::sync::{Arc, Mutex};
    use whirl_solver::analysis::{Method, SweepControl};
    for (name, top) in [
        ("friswell_5_9_5", 8000.0),
        ("friswell_5_9_1", 12000.0),
        ("pedestal_veering", 20000.0),
        ("two_rotor_gearbox", 12000.0),
    ] {
        let (_, model, system) = load(name);
        let sp = speeds(top, 41);
        let run = |threads, control| {
            let opts = CampbellOptions {
                modes: 8,
                method: Method::Sparse,
                threads,
                control,
                ..Default::default()
            };
            campbell(&model, &system, &sp, &opts).unwrap()
        };
        let seen = Arc::new(Mutex::new(Vec::new()));
        let log = seen.clone();
        let hook = SweepControl::default().on_progress(move |done, total| {
            log.lock().unwrap().push((done, total));
        });
        let single = run(1, Some(hook));
        let expected: Vec<(usize, usize)> = (1..=sp.len()).map(|d| (d, sp.len())).collect();
        assert_eq!(*seen.lock().unwrap(), expected, "{name}");
        for threads in [0, 2, 3, 6] {
            let control = SweepControl::default();
            let split = run(threads, Some(control.clone()));
            let at = format!("{name}, {threads} threads");
            assert_eq!(control.progress(), (sp.len(), sp.len()), "{at}");
            assert_same_sweep(&split, &single, &at);
        }
    }
}

/// On a coarse sweep the crossings are still the synchronous critical speeds to 0.1 %: Friswell
/// 5.9.1 on soft 10 kN/m bearings, 51 speeds to 30 000 rpm (63 rad/s a step), where the
/// straight line between two steps put the first backward and forward crossings 0.14 % and
/// 0.13 % off (31.86 against 31.82 rad/s). Each crossing is found on the cubic through the
/// points around it.
#[test]
fn coarse_sweep_crossings_are_the_critical_speeds() {
    use whirl_solver::model::document::Coef;
    let (mut doc, _, _) = load("friswell_5_9_1");
    for b in &mut doc.bearings {
        b.kxx = Coef::Constant(1e4);
        b.kyy = Coef::Constant(1e4);
    }
    let (model, system) = from_doc(&doc);
    let top = 30_000.0 * RPM;
    let c = campbell(
        &model,
        &system,
        &speeds(30_000.0, 51),
        &CampbellOptions {
            modes: 20,
            ..Default::default()
        },
    )
    .unwrap();
    let crit = analysis::critical_speeds(&model, &system, &[1.0], top).unwrap();
    let mut compared = 0;
    for x in analysis::order_crossings(&c, &[1.0]) {
        if !x.whirl.is_lateral() || x.speed > 0.99 * top {
            continue;
        }
        let near = crit
            .iter()
            .map(|cs| rel(cs.speed, x.speed))
            .fold(f64::INFINITY, f64::min);
        assert!(
            near < 1e-3,
            "crossing {:.4} rad/s: {near:.2e} from a root",
            x.speed
        );
        compared += 1;
    }
    assert!(compared >= 6, "{compared}");
}
