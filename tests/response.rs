//! Forced response (SPEC §7) against closed forms and against the modal properties it must agree
//! with.

use whirl_solver::analysis::response::{
    Probe, ResponseMethod, ResponseOptions, bearing_forces, frf, orbit, peaks, peaks_refined,
    unbalance_response, unbalance_response_resolved,
};
use whirl_solver::analysis::{CriticalOptions, Whirl, critical_speeds_with};
use whirl_solver::c64;
use whirl_solver::model::document::Coef;
use whirl_validation::{from_doc, load, rel};

/// The Jeffcott rotor of the validation set (k = 1 MN/m, m = 10 kg) with bearing damping
/// c = 2ζ√(km).
fn jeffcott(zeta: f64) -> (whirl_solver::model::FeModel, whirl_solver::assembly::System) {
    let (mut doc, model, _) = load("jeffcott");
    let (k, m) = (1e6, 10.0);
    assert_eq!(model.disks[0].m, m);
    let c = 2.0 * zeta * (k * m).sqrt();
    doc.bearings[0].cxx = Coef::Constant(c);
    doc.bearings[0].cyy = Coef::Constant(c);
    from_doc(&doc)
}

#[test]
fn refined_peaks_on_a_coarse_grid_give_the_closed_form_peak_and_half_power_points() {
    // Jeffcott, ζ = 0.1, 21 speeds over 0–2 ω_n: the samples straddle the peak, yet refining
    // between them finds the closed-form maximum at ω_n/√(1 − 2ζ²) and the half-power points
    // where the closed-form amplitude falls to peak/√2.
    let zeta = 0.1;
    let (model, system) = jeffcott(zeta);
    let wn = 316.22776601683796;
    let amp = |w: f64| {
        let r = w / wn;
        1e-5 * r * r / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt()
    };
    let (peak, n1, n2) = jeffcott_half_power(zeta);
    let speeds: Vec<f64> = (0..21).map(|i| 2.0 * wn * i as f64 / 20.0 + 3.7).collect();
    let x = Probe { node: 0, dir: 0 };
    let opts = ResponseOptions::default();
    let resp = unbalance_response(&model, &system, &speeds, &opts).expect("solves");
    let (ax, _) = resp.probe(x);
    let eval = |w: f64| {
        unbalance_response(&model, &system, &[w], &opts)
            .ok()
            .map(|r| r.probe(x).0[0])
    };
    let coarse = peaks(&speeds, &ax, None);
    let fine = peaks_refined(&speeds, &ax, None, &eval);
    assert_eq!(fine.len(), 1);
    let p = fine[0];
    assert!(rel(p.speed, peak) < 1e-6, "{} vs {peak}", p.speed);
    assert!(rel(p.amplitude, amp(peak)) < 1e-6);
    assert!(rel(p.half_power.0, n1) < 1e-6 && rel(p.half_power.1, n2) < 1e-6);
    let af = peak / (n2 - n1);
    assert!(
        rel(p.amplification_factor, af) < 1e-6,
        "{} vs {af}",
        p.amplification_factor
    );
    // The sampled estimate is only as good as the grid.
    assert!(rel(coarse[0].speed, peak) > 1e-4);
}

#[test]
fn the_force_a_jeffcott_shaft_transmits_is_the_transmissibility_formula() {
    // |F_T| = m_u e Ω²·√(1 + (2ζr)²)/√((1 − r²)² + (2ζr)²): the spring and damper forces of the
    // shaft (the model's one "bearing") on the circular orbit.
    let zeta = 0.08;
    let (model, system) = jeffcott(zeta);
    let wn = 316.22776601683796;
    let speeds: Vec<f64> = (1..=60).map(|i| 3.0 * wn * i as f64 / 60.0).collect();
    let resp =
        unbalance_response(&model, &system, &speeds, &ResponseOptions::default()).expect("solves");
    for (i, &w) in speeds.iter().enumerate() {
        let r = w / wn;
        let want = 1e-4 * w * w * (1.0 + (2.0 * zeta * r).powi(2)).sqrt()
            / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
        let f = bearing_forces(&model, &resp.harmonics[i][0], w);
        assert_eq!(f.len(), 1);
        for d in 0..2 {
            assert!(
                rel(f[0].1[d], want) < 1e-9,
                "r = {r}: {} vs {want}",
                f[0].1[d]
            );
        }
    }
}

#[test]
fn jeffcott_unbalance_amplitude_and_phase_are_the_closed_form() {
    let zeta = 0.05;
    let (model, system) = jeffcott(zeta);
    let (k, m, mu, r) = (1e6f64, 10.0, 0.001, 0.1);
    let wn = (k / m).sqrt();
    let speeds: Vec<f64> = (1..=300).map(|i| 3.0 * wn * i as f64 / 300.0).collect();
    let resp =
        unbalance_response(&model, &system, &speeds, &ResponseOptions::default()).expect("solves");
    let x = Probe { node: 0, dir: 0 };
    let y = Probe { node: 0, dir: 1 };
    let (ax, px) = resp.probe(x);
    let (ay, py) = resp.probe(y);
    for (i, &s) in speeds.iter().enumerate() {
        let ratio = s / wn;
        // SPEC §8: (m_u r / m)·r²/√((1−r²)² + (2ζr)²).
        let want = (mu * r / m) * ratio * ratio
            / ((1.0 - ratio * ratio).powi(2) + (2.0 * zeta * ratio).powi(2)).sqrt();
        assert!(
            rel(ax[i], want) < 1e-3,
            "x at r = {ratio}: {} vs {want}",
            ax[i]
        );
        assert!(
            rel(ay[i], want) < 1e-3,
            "y at r = {ratio}: {} vs {want}",
            ay[i]
        );
        // Phase lag behind the force: atan2(2ζr, 1 − r²); y lags x by 90° (forward circle).
        let lag = (2.0 * zeta * ratio).atan2(1.0 - ratio * ratio);
        let dphi = |a: f64, b: f64| {
            (a - b + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        };
        assert!(
            dphi(px[i], -lag).abs() < 1e-3,
            "phase at r = {ratio}: {} vs {}",
            px[i],
            -lag
        );
        assert!(dphi(py[i], -lag - std::f64::consts::FRAC_PI_2).abs() < 1e-3);
        let (major, minor, forward) = orbit(&resp.harmonics[i][0].q, 0, &model.rotors[0].frame);
        assert!(forward && rel(major, want) < 1e-3 && rel(minor, want) < 1e-3);
    }
    // The peak: at ω_n/√(1 − 2ζ²) for this (m_u r Ω²) forcing, AF ≈ 1/(2ζ).
    let p = peaks(&speeds, &ax, None);
    assert_eq!(p.len(), 1, "{p:?}");
    let want_peak = wn / (1.0 - 2.0 * zeta * zeta).sqrt();
    assert!(
        rel(p[0].speed, want_peak) < 2e-3,
        "{} vs {want_peak}",
        p[0].speed
    );
    assert!(
        rel(p[0].amplification_factor, 1.0 / (2.0 * zeta)) < 0.05,
        "{p:?}"
    );
}

#[test]
fn jeffcott_frf_is_the_receptance() {
    let zeta = 0.02;
    let (model, system) = jeffcott(zeta);
    let (k, m) = (1e6f64, 10.0);
    let c = 2.0 * zeta * (k * m).sqrt();
    let freqs: Vec<f64> = (0..=200).map(|i| 3.0 * i as f64).collect();
    let input = Probe { node: 0, dir: 0 };
    for speed in [0.0, 500.0] {
        let resp = frf(
            &model,
            &system,
            speed,
            &freqs,
            input,
            &ResponseOptions::default(),
        )
        .expect("solves");
        for (i, &w) in freqs.iter().enumerate() {
            let h = resp.harmonics[i][0].q[0];
            let want = c64::new(1.0, 0.0) / c64::new(k - m * w * w, c * w);
            assert!(
                (h - want).norm() <= 1e-9 * want.norm(),
                "ω = {w}: {h} vs {want}"
            );
            // No coupling into y: the shaft has no gyroscopic or cross-coupled terms.
            assert!(resp.harmonics[i][0].q[1].norm() <= 1e-12 * want.norm());
        }
    }
}

#[test]
fn friswell_5_9_5_first_peak_is_the_first_forward_critical_speed() {
    let (_, model, system) = load("friswell_5_9_5_unbalance");
    let rpm = std::f64::consts::PI / 30.0;
    let speeds: Vec<f64> = (1..=800).map(|i| 8000.0 * rpm * i as f64 / 800.0).collect();
    let resp =
        unbalance_response(&model, &system, &speeds, &ResponseOptions::default()).expect("solves");
    let d1 = model.node_index("D1").expect("D1");
    let (amp, _) = resp.probe(Probe { node: d1, dir: 0 });
    let found = peaks(&speeds, &amp, None);
    assert!(!found.is_empty(), "no peak");
    let crit = critical_speeds_with(
        &model,
        &system,
        &[1.0],
        &CriticalOptions {
            max_speed: 8000.0 * rpm,
            ..CriticalOptions::default()
        },
    )
    .expect("critical speeds");
    let first_fw = crit
        .iter()
        .find(|c| c.whirl == Whirl::Fw)
        .expect("a forward critical speed");
    let p = found[0];
    assert!(
        rel(p.speed, first_fw.speed) < 0.01,
        "peak {} vs critical {} rad/s",
        p.speed,
        first_fw.speed
    );
    let af = 1.0 / (2.0 * first_fw.zeta);
    assert!(
        rel(p.amplification_factor, af) < 0.10,
        "AF {} vs 1/(2ζ) = {af} (ζ = {})",
        p.amplification_factor,
        first_fw.zeta
    );
    // Every reported peak is a real maximum with both half-power points, and none is claimed
    // where the response has no maximum: between two reported peaks the amplitude dips below
    // the lower one's half-power level.
    for w in found.windows(2) {
        let (a, b) = (w[0], w[1]);
        let dip = speeds
            .iter()
            .zip(&amp)
            .filter(|(s, _)| **s > a.speed && **s < b.speed)
            .map(|(_, v)| *v)
            .fold(f64::INFINITY, f64::min);
        assert!(dip < a.amplitude.min(b.amplitude) / std::f64::consts::SQRT_2);
    }
    // The conical forward critical speed is heavily damped: the response has no maximum there,
    // and none may be reported.
    let damped: Vec<_> = crit
        .iter()
        .filter(|c| c.whirl == Whirl::Fw && c.zeta > 0.2 && c.speed < 8000.0 * rpm)
        .collect();
    assert!(!damped.is_empty(), "{crit:?}");
    for c in damped {
        assert!(
            found.iter().all(|q| rel(q.speed, c.speed) > 0.05),
            "a peak claimed at the heavily damped critical speed {} rad/s (ζ = {}): {found:?}",
            c.speed,
            c.zeta
        );
    }
}

#[test]
fn modal_response_matches_the_direct_one() {
    let (_, model, system) = load("friswell_5_9_5_unbalance");
    let rpm = std::f64::consts::PI / 30.0;
    let speeds: Vec<f64> = (1..=200)
        .map(|i| 10000.0 * rpm * i as f64 / 200.0)
        .collect();
    let direct =
        unbalance_response(&model, &system, &speeds, &ResponseOptions::default()).expect("direct");
    let node = model.node_index("D2").expect("D2");
    let (a_direct, _) = direct.probe(Probe { node, dir: 1 });
    let scale = a_direct.iter().copied().fold(0.0, f64::max);
    // A truncated basis (12 modes and the static deflection): within 1 % of the peak everywhere.
    let modal = unbalance_response(
        &model,
        &system,
        &speeds,
        &ResponseOptions {
            method: ResponseMethod::Modal { modes: 12 },
        },
    )
    .expect("modal");
    let (a_modal, _) = modal.probe(Probe { node, dir: 1 });
    for (i, (a, b)) in a_direct.iter().zip(&a_modal).enumerate() {
        assert!(
            (a - b).abs() < 0.01 * scale,
            "speed {}: {a} vs {b}",
            speeds[i]
        );
    }
    // Every mode: the basis spans the whole space and the answer is the direct one.
    let all = unbalance_response(
        &model,
        &system,
        &speeds,
        &ResponseOptions {
            method: ResponseMethod::Modal { modes: 1000 },
        },
    )
    .expect("modal, every mode");
    let (a_all, _) = all.probe(Probe { node, dir: 1 });
    for (a, b) in a_direct.iter().zip(&a_all) {
        assert!((a - b).abs() < 1e-8 * scale, "{a} vs {b}");
    }
}

#[test]
fn a_model_without_unbalance_is_told_so() {
    let (_, model, system) = load("friswell_5_9_5");
    let e = unbalance_response(&model, &system, &[100.0], &ResponseOptions::default())
        .expect_err("no unbalance");
    assert!(e.to_string().contains("no unbalances"), "{e}");
}

mod harmonic_balance {
    use super::*;
    use whirl_solver::analysis::harmonic::{
        Direction, HarmonicOptions, harmonic_balance, peak_over_period,
    };

    fn zu_ji(cubic: f64) -> (whirl_solver::model::FeModel, whirl_solver::assembly::System) {
        let (mut doc, _, _) = load("zu_ji_cubic");
        for b in &mut doc.bearings {
            b.cubic = Some([cubic, cubic]);
        }
        from_doc(&doc)
    }

    fn speeds() -> Vec<f64> {
        (0..241).map(|i| 60.0 + i as f64).collect()
    }

    #[test]
    fn with_linear_springs_it_is_the_linear_response() {
        // The cubic coefficients are there but zero: the whole AFT–Newton path runs.
        let (model, system) = zu_ji(0.0);
        let s = speeds();
        let hb =
            harmonic_balance(&model, &system, &s, &HarmonicOptions::default()).expect("solves");
        assert_eq!(hb.failed_at, None);
        let lin =
            unbalance_response(&model, &system, &s, &ResponseOptions::default()).expect("solves");
        let disk = model.node_index("disk").expect("disk");
        for (i, hs) in hb.response.harmonics.iter().enumerate() {
            let a = hs[0].q[disk * 6];
            let b = lin.harmonics[i][0].q[disk * 6];
            assert!((a - b).norm() <= 1e-8 * b.norm(), "{}: {a} vs {b}", s[i]);
            for h in &hs[1..] {
                assert!(h.q[disk * 6].norm() <= 1e-10 * b.norm());
            }
        }
    }

    #[test]
    fn the_cubic_bearings_jump_at_different_speeds_up_and_down() {
        let (model, system) = zu_ji(1e12);
        let s = speeds();
        let disk = model.node_index("disk").expect("disk");
        let run = |direction| {
            let hb = harmonic_balance(
                &model,
                &system,
                &s,
                &HarmonicOptions {
                    harmonics: 3,
                    direction,
                    ..HarmonicOptions::default()
                },
            )
            .expect("solves");
            assert_eq!(hb.failed_at, None, "Newton failed");
            let mut pts: Vec<(f64, f64)> = hb
                .response
                .axis
                .iter()
                .zip(&hb.response.harmonics)
                .map(|(w, hs)| (*w, peak_over_period(hs, disk * 6)))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            pts
        };
        let up = run(Direction::Up);
        let down = run(Direction::Down);
        // The largest change of amplitude from one speed to the next: a jump.
        let jump = |pts: &[(f64, f64)]| {
            pts.windows(2)
                .map(|w| ((w[1].1 / w[0].1).ln().abs(), 0.5 * (w[0].0 + w[1].0)))
                .fold((0.0, 0.0), |b, x| if x.0 > b.0 { x } else { b })
        };
        let (ju, su) = jump(&up);
        let (jd, sd) = jump(&down);
        assert!(
            ju.max(jd) > 0.2,
            "no jump: up {ju} at {su} rad/s, down {jd} at {sd} rad/s"
        );
        // Hysteresis: somewhere the two sweeps sit on different branches.
        let apart = up
            .iter()
            .zip(&down)
            .map(|(u, d)| (u.1 / d.1).ln().abs())
            .fold(0.0, f64::max);
        assert!(apart > 0.2, "up and down sweeps agree everywhere ({apart})");
        // Where both sweeps jump, they jump at different speeds.
        if ju > 0.2 && jd > 0.2 {
            assert!((su - sd).abs() > 2.0, "both jump at {su} / {sd} rad/s");
        }
        // Hardening springs stiffen the rotor: below the resonance it moves less than the linear one.
        let lin = unbalance_response(&model, &system, &s[..1], &ResponseOptions::default())
            .expect("solves");
        let a_lin = lin.harmonics[0][0].q[disk * 6].norm();
        assert!(up[0].1 < a_lin, "{} vs {a_lin}", up[0].1);
    }
}

/// The half-power points of the closed-form Jeffcott amplitude (m_u r/m)·r²/√((1−r²)²+(2ζr)²)
/// around its maximum at ω_n/√(1 − 2ζ²): (peak speed, N₁, N₂).
fn jeffcott_half_power(zeta: f64) -> (f64, f64, f64) {
    let wn = 316.22776601683796;
    let amp = |w: f64| {
        let r = w / wn;
        r * r / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt()
    };
    let peak = wn / (1.0 - 2.0 * zeta * zeta).sqrt();
    let level = amp(peak) / std::f64::consts::SQRT_2;
    let cross = |mut a: f64, mut b: f64| {
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if (amp(m) > level) == (amp(a) > level) {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    };
    (peak, cross(0.5 * wn, peak), cross(peak, 2.0 * wn))
}

#[test]
fn the_resolved_response_is_drawn_through_the_closed_form_top_of_a_light_peak() {
    // Jeffcott, ζ = 0.005: the half-power band is 3.2 rad/s, the app's 401-speed grid over
    // 0-10 000 rpm has 2.6 rad/s between speeds. Its largest sample may lie well below the
    // closed-form top (m_u r/m)/(2ζ√(1 − ζ²)); the resolved response must reach it within
    // 0.1 %, keep every original speed, stay in ascending order, and agree with a plain solve
    // at every speed it adds.
    let zeta = 0.005;
    let (model, system) = jeffcott(zeta);
    let top_rad_s = 10_000.0 * std::f64::consts::PI / 30.0;
    let opts = ResponseOptions::default();
    let x = Probe { node: 0, dir: 0 };
    let closed_top = 1e-5 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
    let mut worst_plain: f64 = 1.0;
    for offset in [0.0, 0.4, 0.9, 1.3] {
        let speeds: Vec<f64> = (0..401)
            .map(|i| offset + (top_rad_s - offset) * i as f64 / 400.0)
            .collect();
        let plain = unbalance_response(&model, &system, &speeds, &opts).expect("solves");
        let resolved =
            unbalance_response_resolved(&model, &system, &speeds, &opts).expect("solves");
        let max = |r: &whirl_solver::analysis::response::Response| {
            r.probe(x).0.iter().copied().fold(0.0, f64::max)
        };
        worst_plain = worst_plain.min(max(&plain) / closed_top);
        assert!(
            rel(max(&resolved), closed_top) < 1e-3,
            "offset {offset}: {} vs {closed_top}",
            max(&resolved)
        );
        assert!(resolved.axis.windows(2).all(|w| w[0] < w[1]));
        assert!(speeds.iter().all(|s| resolved.axis.contains(s)));
        assert!(resolved.axis.len() > speeds.len());
        // No step of the resolved response turns its vector by more than FAST_CHANGE of its
        // size (the polar plot's chords span a few degrees of the resonance circle).
        let q = |k: usize| resolved.harmonics[k][0].q[0];
        let worst = (1..resolved.axis.len())
            .filter(|&k| q(k - 1).norm() > 0.0)
            .map(|k| (q(k) - q(k - 1)).norm() / q(k).norm().max(q(k - 1).norm()))
            .fold(0.0, f64::max);
        assert!(
            worst <= whirl_solver::analysis::response::FAST_CHANGE,
            "offset {offset}: a step changes the response by {worst}"
        );
        let (amp, _) = resolved.probe(x);
        for (w, a) in resolved.axis.iter().zip(&amp).step_by(7) {
            let one = unbalance_response(&model, &system, &[*w], &opts).expect("solves");
            let d = (one.probe(x).0[0] - a).abs();
            assert!(d <= 1e-12 * a, "at {w}: {d}");
        }
    }
    // The grid alone misses the top somewhere (this is what the refinement is for).
    assert!(
        worst_plain < 0.95,
        "plain grid reached {worst_plain} of the top"
    );
}

#[test]
fn the_resolved_response_of_an_undamped_rotor_does_not_chase_its_singularity() {
    // ζ = 0: the amplitude at √(k/m) is infinite, and each round of refinement would land
    // five times nearer it. The resolved response keeps every grid speed and stops before a
    // round that would triple its largest amplitude (the plain grid's 2.9 mm grew to 2 m).
    let (model, system) = jeffcott(0.0);
    let top = 10_000.0 * std::f64::consts::PI / 30.0;
    let speeds: Vec<f64> = (0..401).map(|i| top * i as f64 / 400.0).collect();
    let opts = ResponseOptions::default();
    let x = Probe { node: 0, dir: 0 };
    let max = |r: &whirl_solver::analysis::response::Response| {
        r.probe(x).0.iter().copied().fold(0.0, f64::max)
    };
    let plain = unbalance_response(&model, &system, &speeds, &opts).expect("solves");
    let resolved = unbalance_response_resolved(&model, &system, &speeds, &opts).expect("solves");
    assert!(speeds.iter().all(|s| resolved.axis.contains(s)));
    assert!(
        max(&resolved) < 3.0 * max(&plain),
        "{} m against {} m",
        max(&resolved),
        max(&plain)
    );
}

#[test]
fn an_undamped_resonance_is_reported_unbounded_at_sqrt_k_over_m_on_any_grid() {
    // ζ = 0: the response is infinite at ω_n = √(k/m); there are no half-power points and no
    // amplification factor, whatever the grid (the review found AF 301.98 with 601 speeds and
    // 301.47 with 600).
    let (model, system) = jeffcott(0.0);
    let wn = (1e6f64 / 10.0).sqrt();
    let opts = ResponseOptions::default();
    let top = 6000.0 * std::f64::consts::PI / 30.0;
    for count in [601, 600, 23] {
        let speeds: Vec<f64> = (0..count)
            .map(|i| top * i as f64 / (count - 1) as f64)
            .collect();
        let step = speeds[1] - speeds[0];
        let resp = unbalance_response(&model, &system, &speeds, &opts).expect("solves");
        for dir in [0, 1] {
            let p = Probe { node: 0, dir };
            let (amp, _) = resp.probe(p);
            let eval = |w: f64| {
                unbalance_response(&model, &system, &[w], &opts)
                    .ok()
                    .map(|r| r.probe(p).0[0])
            };
            let found = peaks_refined(&speeds, &amp, None, &eval);
            assert_eq!(found.len(), 1, "{count} speeds: {found:?}");
            let k = found[0];
            assert!(k.unbounded, "{count} speeds: {k:?}");
            assert!(k.amplification_factor.is_infinite(), "{k:?}");
            assert!(
                (k.speed - wn).abs() < step,
                "{count} speeds: peak at {} vs √(k/m) = {wn}",
                k.speed
            );
        }
    }
}

#[test]
fn a_lightly_damped_peak_keeps_its_closed_form_amplification_factor() {
    // A grid of 10 rad/s, far coarser than the half-power band (0.6 rad/s at ζ = 10⁻³, 6·10⁻⁷
    // rad/s at ζ = 10⁻⁹): bounded, with AF, peak and half-power points as the closed form
    // gives them. However light the damping, a resolved band is a real peak (AF 5·10⁶ and
    // 5·10⁸ included), not an undamped one.
    for zeta in [1e-3, 1e-7, 1e-9] {
        let (model, system) = jeffcott(zeta);
        let (peak, n1, n2) = jeffcott_half_power(zeta);
        let speeds: Vec<f64> = (0..61).map(|i| 3.3 + 10.0 * i as f64).collect();
        let p = Probe { node: 0, dir: 0 };
        let opts = ResponseOptions::default();
        let resp = unbalance_response(&model, &system, &speeds, &opts).expect("solves");
        let (amp, _) = resp.probe(p);
        let eval = |w: f64| {
            unbalance_response(&model, &system, &[w], &opts)
                .ok()
                .map(|r| r.probe(p).0[0])
        };
        let found = peaks_refined(&speeds, &amp, None, &eval);
        assert_eq!(found.len(), 1, "ζ = {zeta}: {found:?}");
        let k = found[0];
        assert!(!k.unbounded, "ζ = {zeta}: {k:?}");
        assert!(rel(k.speed, peak) < 1e-6, "{} vs {peak}", k.speed);
        let af = peak / (n2 - n1);
        assert!(
            rel(k.amplification_factor, af) < 1e-4,
            "ζ = {zeta}: AF {} vs {af}",
            k.amplification_factor
        );
    }
}

#[test]
fn a_modal_basis_of_two_modes_skips_the_rigid_torsion_and_axial_modes() {
    // 5.9.5 is free in torsion and axially: its two lowest modes at rest are those rigid
    // motions, which a lateral unbalance does not excite. Two modes must mean the first
    // lateral pair, whose peak is the first forward critical speed.
    let (_, model, system) = load("friswell_5_9_5_unbalance");
    let rpm = std::f64::consts::PI / 30.0;
    let speeds: Vec<f64> = (1..=300).map(|i| 3000.0 * rpm * i as f64 / 300.0).collect();
    let node = model.node_index("D1").expect("D1");
    let p = Probe { node, dir: 0 };
    let direct =
        unbalance_response(&model, &system, &speeds, &ResponseOptions::default()).expect("direct");
    let modal = unbalance_response(
        &model,
        &system,
        &speeds,
        &ResponseOptions {
            method: ResponseMethod::Modal { modes: 2 },
        },
    )
    .expect("modal");
    let (a_direct, _) = direct.probe(p);
    let (a_modal, _) = modal.probe(p);
    let crit = critical_speeds_with(
        &model,
        &system,
        &[1.0],
        &CriticalOptions {
            max_speed: 3000.0 * rpm,
            ..CriticalOptions::default()
        },
    )
    .expect("critical speeds");
    let first_fw = crit
        .iter()
        .find(|c| c.whirl == Whirl::Fw)
        .expect("a forward critical speed");
    let found = peaks(&speeds, &a_modal, None);
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(
        rel(found[0].speed, first_fw.speed) < 0.01,
        "modal peak {} vs critical {} rad/s",
        found[0].speed,
        first_fw.speed
    );
    // Near the resonance the first mode is the response.
    let i = a_direct
        .iter()
        .enumerate()
        .fold(0, |b, (i, &v)| if v > a_direct[b] { i } else { b });
    assert!(
        rel(a_modal[i], a_direct[i]) < 0.05,
        "at {} rad/s: modal {} vs direct {}",
        speeds[i],
        a_modal[i],
        a_direct[i]
    );
}

/// Harmonic balance on linear models (validation README: the linear run equals the linear
/// frequency response exactly).
mod linear_harmonic_balance {
    use super::*;
    use whirl_solver::analysis::harmonic::{
        Direction, HarmonicOptions, constant_term, harmonic_balance, peak_over_period,
        synchronous_amplitude,
    };

    /// (m_u r/m)·r²/√((1−r²)² + (2ζr)²) of the validation Jeffcott rotor.
    fn closed_form(w: f64, zeta: f64) -> f64 {
        let r = w / 1e5f64.sqrt();
        (0.001 * 0.1 / 10.0) * r * r / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt()
    }

    #[test]
    fn its_amplitude_is_the_closed_form_jeffcott_response() {
        let zeta = 0.05;
        let (model, system) = jeffcott(zeta);
        let speeds: Vec<f64> = (0..11).map(|i| 250.0 + 10.0 * i as f64).collect();
        for harmonics in [1, 3] {
            let hb = harmonic_balance(
                &model,
                &system,
                &speeds,
                &HarmonicOptions {
                    harmonics,
                    ..HarmonicOptions::default()
                },
            )
            .expect("solves");
            assert_eq!(hb.failed_at, None);
            for (w, hs) in hb.response.axis.iter().zip(&hb.response.harmonics) {
                let want = closed_form(*w, zeta);
                for dof in [0, 1] {
                    let got = peak_over_period(hs, dof);
                    assert!(
                        rel(got, want) < 1e-9,
                        "{harmonics} harmonics, {w} rad/s: {got} vs {want} ({:.2e})",
                        rel(got, want)
                    );
                    assert!(rel(synchronous_amplitude(hs, dof, 1), want) < 1e-9);
                }
            }
        }
    }

    #[test]
    fn with_gravity_the_peak_displacement_adds_the_static_sag() {
        // The weight m·g on the shaft k sags the disk by mg/k in −y; the largest |y(t)| over a
        // period is that sag plus the 1X amplitude, which alone is the closed form.
        let zeta = 0.05;
        let (model, system) = jeffcott(zeta);
        let sag = 10.0 * 9.81 / 1e6;
        let speeds = [280.0, 316.0, 350.0];
        let hb = harmonic_balance(
            &model,
            &system,
            &speeds,
            &HarmonicOptions {
                gravity: true,
                ..HarmonicOptions::default()
            },
        )
        .expect("solves");
        for (w, hs) in hb.response.axis.iter().zip(&hb.response.harmonics) {
            let a = closed_form(*w, zeta);
            assert!(
                rel(constant_term(hs, 1), -sag) < 1e-9,
                "{}",
                constant_term(hs, 1)
            );
            assert!(rel(synchronous_amplitude(hs, 1, 1), a) < 1e-9);
            assert!(rel(peak_over_period(hs, 1), sag + a) < 1e-9);
            assert!(rel(peak_over_period(hs, 0), a) < 1e-9);
        }
    }

    #[test]
    fn a_linear_model_never_jumps_however_coarse_the_grid() {
        // Zu & Ji with its cubic terms present but zero: the AFT–Newton path and the jump test
        // run, on grids so coarse that neighbouring amplitudes differ by far more than the
        // ratio the old detector took for a jump; the response is single-valued.
        let (mut doc, _, _) = load("zu_ji_cubic");
        for b in &mut doc.bearings {
            b.cubic = Some([0.0, 0.0]);
        }
        let (model, system) = from_doc(&doc);
        let disk = model.node_index("disk").expect("disk");
        for count in [7, 13, 25] {
            let speeds: Vec<f64> = (0..count)
                .map(|i| 60.0 + 240.0 * i as f64 / (count - 1) as f64)
                .collect();
            for direction in [Direction::Up, Direction::Down] {
                let hb = harmonic_balance(
                    &model,
                    &system,
                    &speeds,
                    &HarmonicOptions {
                        direction,
                        ..HarmonicOptions::default()
                    },
                )
                .expect("solves");
                let amp: Vec<f64> = hb
                    .response
                    .harmonics
                    .iter()
                    .map(|hs| peak_over_period(hs, disk * 6))
                    .collect();
                let steepest = amp
                    .windows(2)
                    .map(|v| (v[1] / v[0]).ln().abs())
                    .fold(0.0, f64::max);
                assert!(steepest > 0.2, "{count} speeds: the grid is not coarse");
                assert!(hb.jumps.is_empty(), "{count} speeds: jumps {:?}", hb.jumps);
            }
        }
        // The linear Jeffcott rotor of the review: 250–350 rad/s in 11 speeds.
        let (model, system) = jeffcott(0.05);
        let speeds: Vec<f64> = (0..11).map(|i| 250.0 + 10.0 * i as f64).collect();
        let hb = harmonic_balance(&model, &system, &speeds, &HarmonicOptions::default())
            .expect("solves");
        assert!(hb.jumps.is_empty(), "{:?}", hb.jumps);
    }

    #[test]
    fn the_cubic_model_jumps_on_the_way_down_and_not_at_the_same_speed_up() {
        // Validation README: the cubic run shows a jump whose position differs between run-up
        // and run-down.
        let (_, model, system) = load("zu_ji_cubic");
        let speeds: Vec<f64> = (0..121).map(|i| 60.0 + 2.0 * i as f64).collect();
        let run = |direction| {
            let hb = harmonic_balance(
                &model,
                &system,
                &speeds,
                &HarmonicOptions {
                    direction,
                    ..HarmonicOptions::default()
                },
            )
            .expect("solves");
            assert_eq!(hb.failed_at, None);
            hb.jumps
                .iter()
                .map(|&i| 0.5 * (hb.response.axis[i - 1] + hb.response.axis[i]))
                .collect::<Vec<f64>>()
        };
        let down = run(Direction::Down);
        let up = run(Direction::Up);
        assert!(!down.is_empty(), "no jump on the way down");
        for d in &down {
            assert!(
                up.iter().all(|u| (u - d).abs() > 2.0),
                "up {up:?} and down {down:?} jump at the same speed"
            );
        }
    }
}

#[test]
fn a_modal_frf_keeps_the_modes_a_force_reaches_only_through_the_gyroscopic_coupling() {
    // 5.9.5 with its left bearing stiffer in y: at rest the modes lie in the x–z or the y–z
    // plane, and an x force does no work on the y-plane ones. At 4000 rpm the gyroscopic
    // terms couple the planes, so the y response to an x force is not zero: the modal basis
    // must keep the y-plane modes, and then agrees with the direct solve.
    let (mut doc, _, _) = load("friswell_5_9_5");
    doc.bearings[0].kyy = Coef::Constant(2e6);
    let (model, system) = from_doc(&doc);
    let speed = 4000.0 * std::f64::consts::PI / 30.0;
    let freqs: Vec<f64> = (1..=300).map(|i| 5.0 * i as f64).collect();
    let input = Probe {
        node: model.node_index("D1").expect("D1"),
        dir: 0,
    };
    let out = Probe {
        node: model.node_index("D2").expect("D2"),
        dir: 1,
    };
    let direct = frf(
        &model,
        &system,
        speed,
        &freqs,
        input,
        &ResponseOptions::default(),
    )
    .expect("direct");
    let (yd, _) = direct.probe(out);
    let scale = yd.iter().copied().fold(0.0, f64::max);
    assert!(scale > 0.0, "the gyroscopic coupling gives a y response");
    let modal = frf(
        &model,
        &system,
        speed,
        &freqs,
        input,
        &ResponseOptions {
            method: ResponseMethod::Modal { modes: 12 },
        },
    )
    .expect("modal");
    let (ym, _) = modal.probe(out);
    for (i, (a, b)) in yd.iter().zip(&ym).enumerate() {
        assert!(
            (a - b).abs() < 0.05 * scale,
            "{} rad/s: direct {a} vs modal {b}",
            freqs[i]
        );
    }
}
