//! Checks against closed-form results (SPEC §8, shared/validation/README.md "Analytic checks",
//! and textbook beam and spring formulas).

use std::f64::consts::PI;

use whirl_solver::analysis::{self, Whirl};
use whirl_validation::*;

/// Jeffcott: ω_n = √(k/m) = 316.23 rad/s at every speed.
#[test]
fn jeffcott_natural_frequency_at_every_speed() {
    let (_, model, system) = load("jeffcott");
    let wn = (1e6f64 / 10.0).sqrt();
    assert!((wn - 316.23).abs() < 0.005);
    for omega in [0.0, 100.0, 316.0, 1000.0, 5000.0] {
        let modes = modes_at(&model, &system, omega);
        assert_eq!(modes.modes.len(), 2, "two lateral modes, nothing else free");
        for m in &modes.modes {
            assert!(rel(m.wd, wn) < 1e-10, "Ω = {omega}: {}", m.wd);
            assert!(m.zeta.abs() < 1e-10);
        }
    }
}

fn forward_and_backward(
    model: &whirl_solver::model::FeModel,
    system: &whirl_solver::assembly::System,
    omega: f64,
) -> (analysis::Mode, analysis::Mode) {
    let modes = modes_at(model, system, omega);
    let fw = modes
        .modes
        .iter()
        .find(|m| m.whirl == Whirl::Fw)
        .cloned()
        .expect("forward mode");
    let bw = modes
        .modes
        .iter()
        .find(|m| m.whirl == Whirl::Bw)
        .cloned()
        .expect("backward mode");
    (fw, bw)
}

/// Internal damping: the forward mode loses stability at Ω = ω_n(1 + c_e/c_i) = 474.3 rad/s
/// (c_e = 200, c_i = 400 N·s/m); the backward mode stays stable.
#[test]
fn internal_damping_onset_and_only_forward_goes_unstable() {
    let (_, model, system) = load("jeffcott_internal_damping");
    let wn = (1e6f64 / 10.0).sqrt();
    let onset = wn * (1.0 + 200.0 / 400.0);
    assert!((onset - 474.3).abs() < 0.05);
    // Bisection on the forward mode's real part.
    let (mut lo, mut hi) = (100.0, 1000.0);
    assert!(forward_and_backward(&model, &system, lo).0.lambda.re < 0.0);
    assert!(forward_and_backward(&model, &system, hi).0.lambda.re > 0.0);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if forward_and_backward(&model, &system, mid).0.lambda.re < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!(
        rel(0.5 * (lo + hi), onset) < 1e-6,
        "onset {} vs {onset}",
        0.5 * (lo + hi)
    );
    for omega in [50.0, 200.0, 474.0, 475.0, 800.0, 3.0 * wn, 2000.0] {
        let (fw, bw) = forward_and_backward(&model, &system, omega);
        assert!(bw.lambda.re < 0.0, "backward stable at {omega}");
        assert_eq!(
            fw.lambda.re > 0.0,
            omega > onset,
            "forward stability at {omega}"
        );
    }
}

/// The internally damped Jeffcott rotor's roots in closed form: in r = x + iy its motion is
/// m r̈ + (c_e + c_i) ṙ + (k ∓ iΩc_i) r = 0 for forward and backward whirl, four roots in all;
/// the sparse solver (which failed with a zero pivot at 10 000 and 17 000 rpm, its inverse
/// iteration for the left vectors factorising Q(λ) at the eigenvalue itself) and the dense
/// one give the two with Im λ > 0 to 1e-9 at speeds below and far above the onset.
#[test]
fn internal_damping_roots_equal_the_closed_form_for_both_solvers() {
    use whirl_solver::analysis::{Method, ModeOptions, modes};
    use whirl_solver::c64;
    let (_, model, system) = load("jeffcott_internal_damping");
    let (m, ce, ci, k) = (10.0, 200.0, 400.0, 1e6);
    for rpm in [3000.0, 9999.0, 10_000.0, 17_000.0] {
        let omega = rpm * PI / 30.0;
        let mut exact: Vec<c64> = Vec::new();
        for sign in [-1.0, 1.0] {
            // m s² + (c_e + c_i) s + (k + sign·iΩc_i) = 0.
            let b = c64::new((ce + ci) / m, 0.0);
            let c = c64::new(k / m, sign * omega * ci / m);
            let d = (b * b - c * 4.0).sqrt();
            for s in [(-b + d) * 0.5, (-b - d) * 0.5] {
                // x and y are real: the root and its conjugate are both eigenvalues.
                exact.push(if s.im < 0.0 { s.conj() } else { s });
            }
        }
        for method in [Method::Dense, Method::Sparse] {
            let opts = ModeOptions {
                count: Some(2),
                method,
                ..Default::default()
            };
            let got = modes(&model, &system, omega, &opts)
                .unwrap_or_else(|e| panic!("{method:?} at {rpm} rpm: {e}"));
            assert_eq!(got.modes.len(), 2);
            for md in &got.modes {
                let err = exact
                    .iter()
                    .map(|e| (md.lambda - e).norm() / e.norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    err < 1e-9,
                    "{method:?} at {rpm} rpm: {} vs {exact:?} ({err:.1e})",
                    md.lambda
                );
            }
        }
    }
}

/// A 10 kg disk (Ip = 0.2, Id = 0.1 kg·m²) on a 0.3 m, nearly massless cantilever shaft
/// spinning at `ratio` times the reference speed.
fn overhung_disk(ratio: f64) -> String {
    format!(
        r#"
format = "whirl/1"
[materials.light]
E = 2e11
nu = 0.3
rho = 1e-3
[[rotors]]
name = "overhung"
material = "light"
speed_ratio = {ratio}
stations = [
  {{ z = 0.0, name = "root", od = 0.04 }},
  {{ z = 0.3, name = "tip", disk = {{ m = 10.0, Ip = 0.2, Id = 0.1 }} }},
]
[[bearings]]
name = "clamp"
node = "root"
kxx = 1e12
kyy = 1e12
kzz = 1e12
ktilt = 1e12
ktors = 1e12
"#
    )
}

/// A disk with Ip = 2·Id on a stiff, (nearly) massless cantilever: the forward tilting branch
/// rises monotonically with speed, the backward one falls towards zero.
#[test]
fn gyroscopic_overhung_disk_branches_split() {
    let (model, system) = build(&overhung_disk(1.0));
    let speeds: Vec<f64> = (0..=20).map(|i| i as f64 * 250.0).collect();
    let mut fw_top = Vec::new();
    let mut bw_low = Vec::new();
    for &omega in &speeds {
        let modes = modes_at(&model, &system, omega);
        // The four disk modes; the (nearly massless) shaft's own modes lie far above.
        let lateral: Vec<_> = modes
            .modes
            .iter()
            .filter(|m| m.whirl.is_lateral() && m.wd < 1e5)
            .collect();
        assert_eq!(
            lateral.len(),
            4,
            "translation and tilt, forward and backward"
        );
        if omega > 0.0 {
            let f: Vec<f64> = lateral
                .iter()
                .filter(|m| m.whirl == Whirl::Fw)
                .map(|m| m.wd)
                .collect();
            let b: Vec<f64> = lateral
                .iter()
                .filter(|m| m.whirl == Whirl::Bw)
                .map(|m| m.wd)
                .collect();
            assert_eq!((f.len(), b.len()), (2, 2), "at {omega} rad/s");
            fw_top.push(f.iter().cloned().fold(0.0, f64::max));
            bw_low.push(b.iter().cloned().fold(f64::INFINITY, f64::min));
        } else {
            fw_top.push(lateral[3].wd);
            bw_low.push(lateral[0].wd);
        }
    }
    for w in fw_top.windows(2) {
        assert!(w[1] > w[0], "forward branch rises: {fw_top:?}");
    }
    for w in bw_low.windows(2) {
        assert!(w[1] < w[0], "backward branch falls: {bw_low:?}");
    }
    assert!(
        bw_low.last().unwrap() < &(0.25 * bw_low[0]),
        "backward branch tends to zero: {bw_low:?}"
    );
    // At high speed the forward tilt frequency approaches (Ip/Id)·Ω = 2Ω from below.
    let last = *speeds.last().unwrap();
    assert!(*fw_top.last().unwrap() > 2.0 * last && *fw_top.last().unwrap() < 2.2 * last);
}

/// Forward means the way the rotor spins. A rotor spinning backwards about its axis
/// (speed_ratio = −1) is the mirror image of the same rotor spinning forwards: the same
/// frequencies, and the same labels, the forward tilt branch still rising towards (Ip/Id)·|Ω|.
#[test]
fn whirl_direction_follows_the_spin() {
    let omega = 3000.0;
    let lateral = |ratio: f64| {
        let (model, system) = build(&overhung_disk(ratio));
        let m = modes_at(&model, &system, omega);
        m.modes
            .into_iter()
            .filter(|m| m.whirl.is_lateral() && m.wd < 1e5)
            .map(|m| (m.wd, m.whirl))
            .collect::<Vec<_>>()
    };
    let (plus, minus) = (lateral(1.0), lateral(-1.0));
    assert_eq!(plus.len(), 4);
    assert_eq!(minus.len(), 4);
    for (p, q) in plus.iter().zip(&minus) {
        assert!(rel(p.0, q.0) < 1e-9, "{plus:?} vs {minus:?}");
        assert_eq!(p.1, q.1, "{plus:?} vs {minus:?}");
    }
    let top = minus.last().unwrap();
    assert_eq!(top.1, Whirl::Fw);
    assert!(top.0 > 2.0 * omega && top.0 < 2.2 * omega);
}

/// Euler–Bernoulli switches: with shear, rotary inertia and gyroscopics off, a pinned–pinned
/// shaft has ω_n = (nπ)²·√(EI/(ρAL⁴)).
#[test]
fn euler_bernoulli_pinned_pinned_shaft() {
    let n_el = 20;
    let mut stations = String::new();
    for i in 0..=n_el {
        let z = i as f64 * 1.0 / n_el as f64;
        let name = if i == 0 {
            "A".to_owned()
        } else if i == n_el {
            "B".to_owned()
        } else {
            format!("s{i}")
        };
        if i < n_el {
            stations += &format!("  {{ z = {z}, name = \"{name}\", od = 0.05 }},\n");
        } else {
            stations += &format!("  {{ z = {z}, name = \"{name}\" }},\n");
        }
    }
    let text = format!(
        r#"
format = "whirl/1"
[[rotors]]
name = "beam"
material = "steel"
shear = false
rotary_inertia = false
gyroscopic = false
stations = [
{stations}]
[[bearings]]
name = "a"
node = "A"
kxx = 1e14
kyy = 1e14
kzz = 1e14
ktors = 1e14
[[bearings]]
name = "b"
node = "B"
kxx = 1e14
kyy = 1e14
"#
    );
    let (model, system) = build(&text);
    let modes = modes_at(&model, &system, 1000.0);
    let lateral: Vec<_> = modes
        .modes
        .iter()
        .filter(|m| m.whirl.is_lateral())
        .collect();
    let (e, rho, d, l) = (211e9, 7810.0, 0.05f64, 1.0f64);
    let i = PI * d.powi(4) / 64.0;
    let a = PI * d * d / 4.0;
    for n in 1..=3 {
        let exact = (n as f64 * PI).powi(2) * (e * i / (rho * a * l.powi(4))).sqrt();
        // Two equal frequencies per n (x and y planes); gyroscopics off, so speed does nothing.
        for k in 0..2 {
            let got = lateral[2 * (n - 1) + k].wd;
            assert!(rel(got, exact) < 1e-4, "mode {n}: {got} vs {exact}");
        }
    }
}

/// A light frame-element pedestal under a bearing: the disk sees the bearing in series with
/// the pedestal's bending stiffness 3EI/L³ across it and its axial stiffness EA/L along it.
/// The pedestal's massless top node makes M singular, which must be fine.
#[test]
fn frame_pedestal_in_series_with_bearing_and_singular_mass() {
    let text = r#"
format = "whirl/1"
[materials.light]
E = 2e11
nu = 0.3
rho = 1e-9
[[nodes]]
name = "disk"
pos = [0.0, 0.5, 0.0]
fixed = ["uz", "rx", "ry", "rz"]
[[nodes]]
name = "ground"
pos = [0.0, 0.0, 0.0]
fixed = ["all"]
[[nodes]]
name = "top"
pos = [0.0, 0.5, 0.0]
[[rotors]]
name = "r"
axis = [0.0, 0.0, 1.0]
nodes = ["disk"]
[[rotors.disks]]
at = "disk"
m = 10.0
[[bearings]]
name = "brg"
node = "disk"
to = "top"
kxx = 2e6
kyy = 2e6
[stator]
material = "light"
[[stator.frames]]
from = "ground"
to = "top"
section = { A = 1e-4, Ix = 2e-8, Iy = 3e-8, J = 4e-8 }
orient = [1.0, 0.0, 0.0]
"#;
    let (model, system) = build(text);
    let modes = modes_at(&model, &system, 0.0);
    let (e, l, m, kb) = (2e11, 0.5f64, 10.0, 2e6);
    // Local z runs up the pedestal (global y), local x = global x. Bending that moves the top
    // along global x is bending in the local x–z plane, about local y: I = Iy.
    let kp_x = 3.0 * e * 3e-8 / l.powi(3);
    let ka = e * 1e-4 / l;
    let series = |a: f64, b: f64| a * b / (a + b);
    let wx = (series(kb, kp_x) / m).sqrt();
    let wy = (series(kb, ka) / m).sqrt();
    let lateral: Vec<f64> = modes
        .modes
        .iter()
        .filter(|md| md.energy.rotors[0] > 0.5)
        .map(|md| md.wd)
        .collect();
    assert_eq!(lateral.len(), 2, "{lateral:?}");
    assert!(rel(lateral[0], wx) < 1e-6, "{} vs {wx}", lateral[0]);
    assert!(rel(lateral[1], wy) < 1e-6, "{} vs {wy}", lateral[1]);
}

/// Euler–Bernoulli cantilever of frame elements: ω₁ = 1.8751²·√(EI/(ρAL⁴)). The tube is
/// slender (radius of gyration / length ≈ 0.003), so the frame's rotary inertia shifts ω₁ by
/// less than 1e-5.
#[test]
fn frame_cantilever_first_bending_frequency() {
    let n_el = 12;
    let mut text = String::from(
        r#"
format = "whirl/1"
[[nodes]]
name = "disk"
pos = [5.0, 0.0, 0.0]
fixed = ["uz", "rx", "ry", "rz"]
[[rotors]]
name = "idle"
axis = [0.0, 0.0, 1.0]
nodes = ["disk"]
[[rotors.disks]]
at = "disk"
m = 1.0
[[bearings]]
name = "soft"
node = "disk"
kxx = 1.0
kyy = 1.0
[stator]
material = "steel"
"#,
    );
    for i in 0..=n_el {
        let y = i as f64 * 2.0 / n_el as f64;
        let fixed = if i == 0 { "fixed = [\"all\"]" } else { "" };
        text += &format!("[[nodes]]\nname = \"c{i}\"\npos = [0.0, {y}, 0.0]\n{fixed}\n");
    }
    for i in 0..n_el {
        text += &format!(
            "[[stator.frames]]\nfrom = \"c{i}\"\nto = \"c{}\"\nsection = {{ od = 0.02, id = 0.016 }}\n",
            i + 1
        );
    }
    let (model, system) = build(&text);
    let modes = modes_at(&model, &system, 0.0);
    let (e, rho, l) = (211e9, 7810.0, 2.0f64);
    let i = PI / 64.0 * (0.02f64.powi(4) - 0.016f64.powi(4));
    let a = PI / 4.0 * (0.02f64.powi(2) - 0.016f64.powi(2));
    let exact = 1.875104f64.powi(2) * (e * i / (rho * a * l.powi(4))).sqrt();
    let stator: Vec<f64> = modes
        .modes
        .iter()
        .filter(|m| m.energy.stator > 0.99)
        .map(|m| m.wd)
        .collect();
    // Two bending planes, equal for a tube.
    assert!(
        rel(stator[0], exact) < 1e-4 && rel(stator[1], exact) < 1e-4,
        "{stator:?} vs {exact}"
    );
}

/// Rayleigh damping C = α·M on a Jeffcott rotor: ζ = α/(2ω_n).
#[test]
fn rayleigh_mass_proportional_damping() {
    let (mut doc, _, _) = load("jeffcott");
    doc.rotors[0].rayleigh = Some(whirl_solver::model::document::RayleighSpec {
        alpha: 6.0,
        beta: 0.0,
    });
    let (model, system) = from_doc(&doc);
    let wn = (1e5f64).sqrt();
    for m in &modes_at(&model, &system, 200.0).modes {
        assert!(rel(m.zeta, 6.0 / (2.0 * wn)) < 1e-9, "{}", m.zeta);
        assert!(rel(m.wn, wn) < 1e-9);
    }
}

/// Bearing tables: coefficients interpolate linearly between speeds and clamp outside.
#[test]
fn bearing_speed_table_interpolates() {
    let (mut doc, _, _) = load("jeffcott");
    let b = &mut doc.bearings[0];
    b.speeds = vec![0.0, 1000.0, 2000.0];
    use whirl_solver::model::document::Coef;
    b.kxx = Coef::Table(vec![1e6, 3e6, 3e6]);
    b.kyy = Coef::Table(vec![1e6, 3e6, 3e6]);
    let (model, system) = from_doc(&doc);
    let at = |omega: f64| {
        let r = modes_at(&model, &system, omega);
        (r.modes[0].wd, r.clamped_bearings)
    };
    let (w, clamped) = at(250.0);
    assert!(rel(w, (1.5e6f64 / 10.0).sqrt()) < 1e-10 && clamped.is_empty());
    let (w, clamped) = at(2500.0);
    assert!(rel(w, (3e6f64 / 10.0).sqrt()) < 1e-10);
    assert_eq!(clamped, ["shaft"]);
}

/// Static deflection: a Jeffcott disk sags m·g/k; the Friswell 5.9.1 reactions follow the lever
/// rule (two supports: statically determinate) and add up to the weight.
#[test]
fn static_gravity_deflection_and_reactions() {
    let (_, model, system) = load("jeffcott");
    let r = analysis::static_gravity(&model, &system).unwrap();
    assert!(rel(r.displacement[0][1], -10.0 * 9.81 / 1e6) < 1e-12);

    let (_, model, system) = load("friswell_5_9_1");
    let r = analysis::static_gravity(&model, &system).unwrap();
    let rho = 7810.0;
    let disk = |od: f64| rho * PI / 4.0 * (od * od - 0.05 * 0.05) * 0.07;
    let (m_shaft, m1, m2) = (rho * PI / 4.0 * 0.05 * 0.05 * 1.5, disk(0.28), disk(0.35));
    let weight = 9.81 * (m_shaft + m1 + m2);
    // Moments about the left bearing (z = 0): R_right·1.5 = g(m_shaft·0.75 + m1·0.5 + m2·1.0).
    let right = 9.81 * (m_shaft * 0.75 + m1 * 0.5 + m2 * 1.0) / 1.5;
    let left = weight - right;
    assert!(
        rel(r.reactions[0].force[1], left) < 1e-9,
        "{:?} vs {left}",
        r.reactions[0]
    );
    assert!(rel(r.reactions[1].force[1], right) < 1e-9);
    assert!(
        r.reactions
            .iter()
            .all(|b| b.force[0].abs() < 1e-9 * weight && b.force[2].abs() < 1e-9 * weight)
    );
}

/// Rotor summary of Friswell 5.9.1 against the hand calculation.
#[test]
fn rotor_summary_mass_cg_and_inertias() {
    let (_, model, system) = load("friswell_5_9_1");
    let s = &analysis::rotor_summaries(&model, &system)[0];
    let rho = 7810.0;
    let (d, l) = (0.05f64, 1.5f64);
    let ms = rho * PI / 4.0 * d * d * l;
    let disk = |od: f64| {
        let m = rho * PI / 4.0 * (od * od - d * d) * 0.07;
        let ip = m * (od * od + d * d) / 8.0;
        (m, ip, ip / 2.0 + m * 0.07 * 0.07 / 12.0)
    };
    let ((m1, ip1, id1), (m2, ip2, id2)) = (disk(0.28), disk(0.35));
    let mass = ms + m1 + m2;
    let cg = (ms * 0.75 + m1 * 0.5 + m2 * 1.0) / mass;
    let ip = ms * d * d / 8.0 + ip1 + ip2;
    let id = ms * (l * l / 12.0 + d * d / 16.0)
        + ms * (0.75 - cg).powi(2)
        + id1
        + m1 * (0.5 - cg).powi(2)
        + id2
        + m2 * (1.0 - cg).powi(2);
    assert!(rel(s.mass, mass) < 1e-12, "{} vs {mass}", s.mass);
    assert!(rel(s.cg[2], cg) < 1e-12);
    assert!(rel(s.ip, ip) < 1e-12, "{} vs {ip}", s.ip);
    assert!(rel(s.id, id) < 1e-10, "{} vs {id}", s.id);
}

/// Rigid link kinematics: the bearing acts on a slave node offset by d along y from a master
/// held by a translational spring k_x and a torsional spring k_rz about z. A slave motion
/// along x is u_m,x − d·rz_m, so the support stiffness there is 1/(1/k_x + d²/k_rz).
#[test]
fn rigid_link_offset_turns_rotation_into_translation() {
    let (kx, krz, d, kb, m) = (4e6, 2e5, 0.5f64, 3e6, 10.0);
    let text = format!(
        r#"
format = "whirl/1"
[[nodes]]
name = "disk"
pos = [0.0, 0.5, 0.0]
fixed = ["uy", "uz", "rx", "ry", "rz"]
[[nodes]]
name = "master"
pos = [0.0, 0.0, 0.0]
fixed = ["uy", "uz", "rx", "ry"]
[[nodes]]
name = "slave"
pos = [0.0, {d}, 0.0]
[[rotors]]
name = "r"
axis = [0.0, 0.0, 1.0]
nodes = ["disk"]
[[rotors.disks]]
at = "disk"
m = {m}
[[bearings]]
name = "brg"
node = "disk"
to = "slave"
kxx = {kb}
[[stator.springs]]
from = "master"
k = [{kx}, 0.0, 0.0, 0.0, 0.0, {krz}]
[[stator.rigid_links]]
master = "master"
slaves = ["slave"]
"#
    );
    let (model, system) = build(&text);
    let modes = modes_at(&model, &system, 0.0);
    let support = 1.0 / (1.0 / kx + d * d / krz);
    let expected = (kb * support / (kb + support) / m).sqrt();
    assert_eq!(
        modes.modes.len(),
        1,
        "one free rotor DOF; the massless stator DOFs add no modes"
    );
    assert!(
        rel(modes.modes[0].wd, expected) < 1e-10,
        "{} vs {expected}",
        modes.modes[0].wd
    );
}

/// Cross-coupled bearing stiffness (kxy = q, kyx = −q) on a Jeffcott rotor: in z = x + iy the
/// equation is m z̈ = (−k + iq) z, so λ² = (−k + iq)/m. The forward mode has σ = +Re√(…)
/// (destabilised for q > 0), the backward σ = −Re√(…), both at ω = Im√(…).
#[test]
fn cross_coupled_stiffness_destabilises_forward_whirl() {
    use whirl_solver::c64;
    use whirl_solver::model::document::Coef;
    let (mut doc, _, _) = load("jeffcott");
    let (k, q, m) = (1e6, 2e5, 10.0);
    doc.bearings[0].kxy = Coef::Constant(q);
    doc.bearings[0].kyx = Coef::Constant(-q);
    let (model, system) = from_doc(&doc);
    let root = (c64::new(-k, q) / m).sqrt();
    let modes = modes_at(&model, &system, 100.0);
    let fw = modes
        .modes
        .iter()
        .find(|md| md.whirl == Whirl::Fw)
        .expect("forward");
    let bw = modes
        .modes
        .iter()
        .find(|md| md.whirl == Whirl::Bw)
        .expect("backward");
    assert!(rel(fw.wd, root.im) < 1e-10 && rel(bw.wd, root.im) < 1e-10);
    assert!(
        rel(fw.lambda.re, root.re) < 1e-8,
        "{} vs {}",
        fw.lambda.re,
        root.re
    );
    assert!(rel(bw.lambda.re, -root.re) < 1e-8);
    assert!(fw.lambda.re > 0.0);
}

/// Regressions from review: a finely meshed rotor keeps its lever-rule reactions (the static
/// equilibrium check is relative to ‖K‖‖q‖), and a very soft support's bounce mode is not
/// mistaken for a rigid-body mode.
#[test]
fn fine_mesh_statics_and_soft_support_modes() {
    let (mut doc, _, _) = load("friswell_5_9_1");
    for st in doc.rotors[0].stations.iter_mut() {
        if st.od.is_some() {
            st.n = Some(20);
        }
    }
    let (model, system) = from_doc(&doc);
    let r = analysis::static_gravity(&model, &system).unwrap();
    let rho = 7810.0;
    let disk = |od: f64| rho * PI / 4.0 * (od * od - 0.05 * 0.05) * 0.07;
    let (ms, m1, m2) = (rho * PI / 4.0 * 0.05 * 0.05 * 1.5, disk(0.28), disk(0.35));
    let right = 9.81 * (ms * 0.75 + m1 * 0.5 + m2 * 1.0) / 1.5;
    assert!(
        rel(r.reactions[1].force[1], right) < 1e-6,
        "{} vs {right}",
        r.reactions[1].force[1]
    );

    let (mut doc, _, _) = load("friswell_5_9_1");
    use whirl_solver::model::document::Coef;
    for b in &mut doc.bearings {
        b.kxx = Coef::Constant(1e2);
        b.kyy = Coef::Constant(1e2);
    }
    let (model, system) = from_doc(&doc);
    let modes = modes_at(&model, &system, 0.0);
    assert_eq!(
        modes.modes.iter().filter(|m| m.rigid_body).count(),
        2,
        "only the axial and torsional rigid modes"
    );
    // The bounce pair on 2×100 N/m: ω ≈ √(2k/m_total) to first order.
    let bounce = modes.modes.iter().find(|m| !m.rigid_body).unwrap();
    let approx = (2.0 * 1e2 / (ms + m1 + m2)).sqrt();
    assert!(rel(bounce.wd, approx) < 0.01, "{} vs {approx}", bounce.wd);
}

/// A disk (m) on a bearing (k_b, with a damper c) whose housing is a massless node on a spring
/// k_s: per direction, m c s³ + m(k_b + k_s) s² + c k_s s + k_b k_s = 0. Its real root (the
/// damper relaxing the massless housing) is an overdamped mode, repeated (x and y): both
/// solvers give it with finite vectors and small residuals, no whirl (a straight line), ω_d = 0
/// and an infinite log dec; the Campbell diagram has no curve for it, only the vibrating pair.
#[test]
fn an_overdamped_root_has_no_whirl_and_no_campbell_curve() {
    let (m, c, kb, ks) = (10.0, 100.0, 1e6, 1e6);
    let text = format!(
        r#"format = "whirl/1"
[[nodes]]
name = "disk"
pos = [0.0, 0.0, 0.0]
fixed = ["uz", "rx", "ry", "rz"]
[[nodes]]
name = "housing"
pos = [0.0, -0.1, 0.0]
fixed = ["uz", "rx", "ry", "rz"]
[[rotors]]
name = "j"
nodes = ["disk"]
[[rotors.disks]]
at = "disk"
m = {m}
[[bearings]]
name = "b"
node = "disk"
to = "housing"
kxx = {kb}
kyy = {kb}
cxx = {c}
cyy = {c}
[[stator.springs]]
from = "housing"
k = [{ks}, {ks}, 0, 0, 0, 0]
"#
    );
    let (model, system) = build(&text);
    let cubic = |s: f64| m * c * s.powi(3) + m * (kb + ks) * s * s + c * ks * s + kb * ks;
    let slope = |s: f64| 3.0 * m * c * s * s + 2.0 * m * (kb + ks) * s + c * ks;
    // The real root by Newton from −(k_b + k_s)/c.
    let mut root = -(kb + ks) / c;
    for _ in 0..50 {
        root -= cubic(root) / slope(root);
    }
    let omega = 1000.0 * PI / 30.0;
    for method in [analysis::Method::Dense, analysis::Method::Sparse] {
        let opts = analysis::ModeOptions {
            method,
            count: Some(4),
            ..Default::default()
        };
        let modes = analysis::modes(&model, &system, omega, &opts).unwrap();
        let real: Vec<_> = modes.modes.iter().filter(|m| m.overdamped()).collect();
        assert_eq!(real.len(), 2, "{method:?}");
        for md in real {
            assert!(
                rel(md.lambda.re, root) < 1e-9,
                "{method:?}: {} vs {root}",
                md.lambda.re
            );
            assert!(md.residual < 1e-10, "{method:?}: residual {}", md.residual);
            assert!(
                md.right
                    .iter()
                    .all(|z| z.re.is_finite() && z.im.is_finite())
            );
            assert_eq!(md.whirl, Whirl::Ln, "{method:?}");
            assert_eq!(md.wd, 0.0);
            assert_eq!(md.log_dec, f64::INFINITY);
        }
    }
    let speeds: Vec<f64> = (0..11).map(|i| 100.0 * i as f64).collect();
    let c = analysis::campbell(&model, &system, &speeds, &Default::default()).unwrap();
    assert_eq!(c.curves.len(), 2);
    assert!(
        c.curves
            .iter()
            .all(|cv| cv.points.iter().all(|p| p.wd > 100.0))
    );
}
