//! The `whirl` command-line contract: output shapes, units, exit status and error format.

use std::process::{Command, Output};

use serde_json::Value;

fn whirl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whirl"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("run whirl")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(args: &[&str]) -> Value {
    let o = whirl(args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("one JSON object")
}

#[test]
fn modes_json_contract() {
    let v = json(&[
        "modes",
        "assets/models/friswell_5_9_5.toml",
        "--speed",
        "4000rpm",
        "--count",
        "12",
        "--json",
    ]);
    let speed = v["speed_rad_s"].as_f64().unwrap();
    assert!((speed - 4000.0 * std::f64::consts::PI / 30.0).abs() < 1e-9);
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 12);
    let mut prev = -1.0;
    for m in modes {
        for key in ["wd_rad_s", "wn_rad_s", "zeta", "log_dec", "residual"] {
            assert!(m[key].is_f64(), "{key} in {m}");
        }
        let wd = m["wd_rad_s"].as_f64().unwrap();
        assert!(wd >= prev, "sorted by ω_d, conjugates dropped");
        prev = wd;
        assert!(
            ["BW", "BP", "FW", "FP", "MX", "AX", "TR", "LN"]
                .contains(&m["whirl"].as_str().unwrap())
        );
        let e = m["energy"].as_object().unwrap();
        assert!(e.contains_key("rotor") && e.contains_key("stator"));
        assert!(m["residual"].as_f64().unwrap() < 1e-9);
    }
    // The published 4000 rpm lateral modes (Friswell 5.9.5) and the torsional mode are there.
    let lateral: Vec<(f64, &str)> = modes
        .iter()
        .filter(|m| !["AX", "TR"].contains(&m["whirl"].as_str().unwrap()))
        .map(|m| {
            (
                m["wd_rad_s"].as_f64().unwrap(),
                m["whirl"].as_str().unwrap(),
            )
        })
        .collect();
    let published = [
        (85.97, "BW"),
        (88.41, "FW"),
        (263.79, "BW"),
        (318.24, "FW"),
        (655.01, "BW"),
        (663.90, "FW"),
    ];
    for ((got, label), (want, want_label)) in lateral.iter().zip(published) {
        assert!((got - want).abs() / want < 5e-4, "{got} vs {want}");
        assert_eq!(*label, want_label);
    }
    assert!(
        modes
            .iter()
            .any(|m| m["whirl"] == "TR" && (m["wd_rad_s"].as_f64().unwrap() - 650.41).abs() < 0.1)
    );
}

#[test]
fn speed_units_agree() {
    let get = |s: &str| {
        json(&[
            "modes",
            "assets/models/friswell_5_9_9.toml",
            "--speed",
            s,
            "--count",
            "3",
            "--json",
        ])
    };
    let a = get("4000rpm");
    let b = get("66.66666666666667Hz");
    let c = get("418.8790204786391rad/s");
    for v in [&b, &c] {
        assert!(
            (v["speed_rad_s"].as_f64().unwrap() - a["speed_rad_s"].as_f64().unwrap()).abs() < 1e-9
        );
        assert!(
            (v["modes"][2]["wd_rad_s"].as_f64().unwrap()
                - a["modes"][2]["wd_rad_s"].as_f64().unwrap())
            .abs()
                < 1e-6
        );
    }
}

#[test]
fn check_prints_rotor_summary() {
    let o = whirl(&["check", "assets/models/friswell_5_9_1.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("ROTOR SUMMARY") && out.contains("rotor") && out.contains("Ip [kg m2]"),
        "{out}"
    );
}

#[test]
fn model_errors_name_file_line_and_column_and_exit_2() {
    let dir = std::env::temp_dir().join(format!("whirl-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/models/jeffcott.toml"
    ))
    .unwrap();
    std::fs::write(&bad, text.replace("node = \"disk\"", "node = \"nowhere\"")).unwrap();
    let o = whirl(&["modes", bad.to_str().unwrap(), "--speed", "100rpm"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    let expected = format!(
        "{}:30:8: bearings[0].node: unknown node \"nowhere\"",
        bad.display()
    );
    assert!(err.starts_with(&expected), "{err}");
    assert!(!err.contains("panicked") && !err.contains("backtrace"));
}

#[test]
fn argument_errors_exit_2_without_panic() {
    for args in [
        &["modes", "assets/models/jeffcott.toml", "--speed", "4000"][..],
        &["modes", "assets/models/jeffcott.toml", "--speed", "4000rps"],
        &["modes", "assets/models/jeffcott.toml", "--count", "0"],
        &["modes", "assets/models/jeffcott.toml", "--unit", "furlongs"],
        &["modes", "does/not/exist.toml"],
        &["nonsense"],
    ] {
        let o = whirl(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains("error"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn static_reports_reactions() {
    let v = json(&["static", "assets/models/jeffcott.toml", "--json"]);
    let fy = v["reactions"][0]["force_n"][1].as_f64().unwrap();
    assert!((fy - 10.0 * 9.81).abs() < 1e-9);
    // A shaft on no support: gravity pushes it along a free direction, a model error (status 2)
    // that names the file.
    let dir = temp_dir("static");
    let file = dir.join("floating.toml");
    std::fs::write(
        &file,
        "format = \"whirl/1\"\n[[rotors]]\nname = \"r\"\nmaterial = \"steel\"\nstations = [{ z = 0.0, od = 0.05 }, { z = 1.0 }]\n",
    )
    .unwrap();
    // The text: each rotor's largest sag, here m·g/k = 10 · 9.81 / 10⁶ m, and no "-0" left by
    // rounding.
    let o = whirl(&["static", "assets/models/jeffcott.toml"]);
    let text = stdout(&o);
    let sag = 10.0 * 9.81 / 1e6 * 1e3;
    assert!(
        text.contains(&format!(
            "largest lateral deflection: {sag:.5} mm at disk (rotor \"jeffcott\")"
        )),
        "{text}"
    );
    assert!(
        !text.contains("-0.000 ") && !text.ends_with("-0.000"),
        "{text}"
    );
    // Rotor nodes first (along the rotor), then the stator's.
    let o = whirl(&["static", "assets/models/flexible_pedestals.toml"]);
    let text = stdout(&o);
    let rows: Vec<&str> = text
        .lines()
        .skip(2)
        .take_while(|l| !l.is_empty() && !l.starts_with("largest"))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(rows.first(), Some(&"B1"), "{text}");
    assert_eq!(rows.last(), Some(&"housing.R"), "{text}");
    // Along the rotor, subdivision nodes included: the gearbox's output shaft overhangs its
    // impeller beyond the bearing B2 on a two-element segment.
    let o = whirl(&["static", "assets/models/two_rotor_gearbox.toml"]);
    let text = stdout(&o);
    let at = |name: &str| {
        text.lines()
            .position(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name}: {text}"))
    };
    assert!(
        at("out.B2") < at("out.B2.1") && at("out.B2.1") < at("out.impeller"),
        "{text}"
    );
    let o = whirl(&["static", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("floating.toml") && stderr(&o).contains("nothing supports"));
}

#[test]
fn campbell_json_contract() {
    let v = json(&[
        "campbell",
        "assets/models/friswell_5_9_1.toml",
        "--speeds",
        "0:4000rpm:21",
        "--modes",
        "6",
        "--orders",
        "1,2",
        "--json",
        "--nc2o",
    ]);
    let speeds = v["speeds_rad_s"].as_array().unwrap();
    assert!(speeds.len() >= 21);
    let curves = v["curves"].as_array().unwrap();
    assert!(curves.len() >= 6);
    for c in curves {
        assert!(c["id"].is_u64());
        for p in c["points"].as_array().unwrap() {
            for key in ["speed_rad_s", "wd_rad_s", "zeta", "log_dec"] {
                assert!(p[key].is_f64(), "{key}");
            }
            assert!(p["whirl"].is_string());
        }
    }
    for e in v["events"].as_array().unwrap() {
        assert!(
            ["switched", "failed", "veering", "entered", "ended"]
                .contains(&e["kind"].as_str().unwrap())
        );
        assert!(e["step"].is_u64() && e["curves"].is_array());
    }
    let crit = v["critical_speeds"].as_array().unwrap();
    assert!(crit.iter().any(|c| c["order"] == 1.0) && crit.iter().any(|c| c["order"] == 2.0));
    // The first forward curve rises from 86.66 (0 rpm) to 87.80 rad/s (4000 rpm, validation
    // table), so it meets ω = Ω between those two values.
    let fw = crit
        .iter()
        .find(|c| c["order"] == 1.0 && c["whirl"] == "FW")
        .unwrap();
    let w = fw["speed_rad_s"].as_f64().unwrap();
    assert!(w > 86.66 && w < 87.80, "{w}");
    assert!(
        v["instability_onsets"].as_array().unwrap().is_empty(),
        "undamped: no onsets"
    );
    assert_eq!(v["nc2o"].as_array().unwrap().len(), speeds.len() - 1);
}

#[test]
fn critical_and_ucs_json() {
    // Below 3000 rpm (314.2 rad/s) the validation table's curves give exactly four 1X
    // crossings, each between its 0 and 4000 rpm frequencies: BW1 85.39–86.66, FW1 86.66–87.80,
    // BW2 251.78–274.31, FW2 274.31–294.71 rad/s (the next pair starts at 716.79). Both
    // solvers find them.
    for method in ["dense", "sparse"] {
        let v = json(&[
            "critical",
            "assets/models/friswell_5_9_1.toml",
            "--orders",
            "1",
            "--max",
            "3000rpm",
            "--method",
            method,
            "--json",
        ]);
        let list = v["critical_speeds"].as_array().unwrap();
        assert_eq!(list.len(), 4, "{method}: {v}");
        for (c, (lo, hi)) in list.iter().zip([
            (85.39, 86.66),
            (86.66, 87.80),
            (251.78, 274.31),
            (274.31, 294.71),
        ]) {
            let w = c["speed_rad_s"].as_f64().unwrap();
            assert!(w > lo && w < hi, "{method}: {w} outside ({lo}, {hi})");
        }
    }
    let v = json(&[
        "ucs",
        "assets/models/jeffcott.toml",
        "--stiffness",
        "1e5:1e7:3",
        "--modes",
        "2",
        "--json",
    ]);
    let cs = v["critical_speeds_rad_s"].as_array().unwrap();
    assert!((cs[1][0].as_f64().unwrap() - (1e6f64 / 10.0).sqrt()).abs() < 1e-6);
    // A gearbox: each shaft's own map, at its own 1X, and each bearing's shaft.
    let v = json(&[
        "ucs",
        "assets/models/two_rotor_gearbox.toml",
        "--stiffness",
        "1e6:1e8:3",
        "--json",
    ]);
    let shafts = v["shafts"].as_array().unwrap();
    let named: Vec<(&str, f64)> = shafts
        .iter()
        .map(|s| (s["rotor"].as_str().unwrap(), s["order"].as_f64().unwrap()))
        .collect();
    assert_eq!(named, [("input", 1.0), ("output", 2.5)]);
    for s in shafts {
        assert_eq!(s["critical_speeds_rad_s"].as_array().unwrap().len(), 3);
    }
    let rotors: Vec<&str> = v["bearings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["rotor"].as_str().unwrap())
        .collect();
    assert_eq!(rotors, ["input", "input", "output", "output"]);
}

#[test]
fn sweep_argument_errors() {
    for args in [
        &["campbell", "--speeds", ""][..],
        &["campbell", "--speeds", "4000:0rpm:11"],
        &["campbell", "--speeds", "0:4000rpm:1"],
        &["campbell", "--modes", "0"],
        &["campbell", "--orders", "1,x"],
        &["campbell", "--orders", "-1"],
        &["campbell", "--threshold", "0"],
        &["campbell", "--threshold", "1.5"],
        &["critical", "--orders", "two"],
        &["critical", "--method", "qr"],
        &["critical", "--modes", "0"],
        &["ucs", "--stiffness", "1e9:1e5:10"],
        &["ucs", "--stiffness", "0:1e5:10"],
        &["modes", "--method", "qr"],
        &["campbell", "--method", "qr"],
    ] {
        let o = whirl(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = stderr(&o);
        assert!(err.starts_with("error: "), "{args:?}: {err}");
    }
    // A sweep of more speeds than a model's analysis.speed_count may hold (2001).
    for count in ["2002", "99999999999"] {
        let o = whirl(&["campbell", "--speeds", &format!("0:4000rpm:{count}")]);
        assert_eq!(o.status.code(), Some(2));
        assert!(stderr(&o).contains("at most 2001 speeds"), "{}", stderr(&o));
    }
}

#[test]
fn sparse_method_reproduces_the_published_modes() {
    let v = json(&[
        "modes",
        "assets/models/friswell_5_9_1.toml",
        "--speed",
        "4000rpm",
        "--count",
        "6",
        "--method",
        "sparse",
        "--json",
    ]);
    let wd: Vec<f64> = v["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["wd_rad_s"].as_f64().unwrap())
        .collect();
    for (got, want) in wd
        .iter()
        .zip([85.39, 87.80, 251.78, 294.71, 600.18, 650.41])
    {
        assert!((got - want).abs() / want < 5e-4, "{got} vs {want}");
    }
}

/// A critical speed outside a bearing's speed table says so (text note and JSON list), and the
/// table's end values are used: the Jeffcott critical speed stays √(k/m).
#[test]
fn critical_reports_clamped_tables() {
    let dir = std::env::temp_dir().join(format!("whirl-cli-clamp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("table.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/models/jeffcott.toml"
    ))
    .unwrap();
    let text = text.replace(
        "kxx = 1e6\nkyy = 1e6",
        "speeds = [0.0, 10.0]\nkxx = [1e6, 1e6]\nkyy = [1e6, 1e6]",
    );
    assert!(text.contains("speeds = [0.0, 10.0]"));
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let o = whirl(&["critical", p]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("outside the coefficient table of shaft"),
        "{}",
        stdout(&o)
    );
    let v = json(&["critical", p, "--json"]);
    let c = &v["critical_speeds"][0];
    assert!((c["speed_rad_s"].as_f64().unwrap() - (1e6f64 / 10.0).sqrt()).abs() < 1e-6);
    assert_eq!(c["clamped_bearings"][0], "shaft");
}

// ---------------------------------------------------------------------------------------------
// Off-screen rendering.

/// A shipped model, edited by `edit`, written to a temporary file named after `tag`.
fn shipped_variant(
    tag: &str,
    name: &str,
    edit: impl FnOnce(String) -> String,
) -> std::path::PathBuf {
    let text = std::fs::read_to_string(format!(
        "{}/../assets/models/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("shipped model");
    let path = temp_dir(tag).join(format!("{name}.toml"));
    std::fs::write(&path, edit(text)).expect("write");
    path
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("whirl-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Pixels that differ from the image's most common colour (the background).
fn non_background(img: &image::RgbaImage) -> usize {
    let mut counts = std::collections::HashMap::new();
    for p in img.pixels() {
        *counts.entry(p.0).or_insert(0usize) += 1;
    }
    let background = counts.values().copied().max().unwrap_or(0);
    (img.width() * img.height()) as usize - background
}

#[test]
fn render_writes_a_png_of_the_requested_size() {
    let dir = temp_dir("png");
    let out = dir.join("campbell.png");
    let o = whirl(&[
        "render",
        "assets/models/friswell_5_9_5.toml",
        "--view",
        "campbell",
        "--size",
        "640x400",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).starts_with("wrote "), "{}", stdout(&o));
    let img = image::open(&out).expect("a PNG").to_rgba8();
    assert_eq!(img.dimensions(), (640, 400));
    // Axes, curves and labels: far more than a blank picture.
    assert!(
        non_background(&img) > 5_000,
        "{} drawn pixels",
        non_background(&img)
    );
}

#[test]
fn render_gif_has_one_frame_per_phase_step() {
    use image::AnimationDecoder;
    let dir = temp_dir("gif");
    let out = dir.join("whirl.gif");
    let o = whirl(&[
        "render",
        "--view",
        "mode",
        "--speed",
        "4000rpm",
        "--frames",
        "4",
        "--size",
        "320x240",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let file = std::io::BufReader::new(std::fs::File::open(&out).expect("gif"));
    let frames = image::codecs::gif::GifDecoder::new(file)
        .expect("a GIF")
        .into_frames()
        .collect_frames()
        .expect("frames");
    assert_eq!(frames.len(), 4);
    // The rotor moves between frames.
    assert_ne!(frames[0].buffer().as_raw(), frames[1].buffer().as_raw());
}

#[test]
fn render_rejects_bad_arguments_with_status_2() {
    let dir = temp_dir("bad");
    let out = dir.join("x.png");
    let out = out.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["render", "--view", "bogus", "--out", out],
            "--view 'bogus'",
        ),
        (
            vec!["render", "--size", "10x10", "--out", out],
            "--size '10x10'",
        ),
        (
            vec!["render", "--size", "wide", "--out", out],
            "--size 'wide'",
        ),
        (vec!["render", "--phase", "2", "--out", out], "--phase '2'"),
        (
            vec!["render", "--view", "mode", "--mode", "999", "--out", out],
            "--mode 999",
        ),
        (
            vec!["render", "--frames", "3", "--out", out],
            "--frames needs a .gif",
        ),
        (vec!["render", "--speed", "fast", "--out", out], "--speed"),
        (
            vec!["render", "no/such/model.toml", "--out", out],
            "no/such/model.toml",
        ),
    ] {
        let o = whirl(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
}

#[test]
fn without_a_display_the_default_command_writes_the_default_views() {
    let dir = temp_dir("headless");
    let o = Command::new(env!("CARGO_BIN_EXE_whirl"))
        .current_dir(&dir)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run whirl");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("no display"), "{}", stderr(&o));
    for view in ["app", "mode", "campbell", "stability", "nc2o"] {
        let p = dir.join("whirl-views").join(format!("{view}.png"));
        let img = image::open(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(img.width(), 1280);
    }
}

// ---------------------------------------------------------------------------------------------
// Forced response.

#[test]
fn unbalance_json_contract() {
    let v = json(&[
        "unbalance",
        "assets/models/friswell_5_9_5_unbalance.toml",
        "--speeds",
        "0:3000rpm:301",
        "--probe",
        "D1:x",
        "--probe",
        "D2:y",
        "--operating",
        "2000:2500rpm",
        "--json",
    ]);
    let speeds = v["speeds_rad_s"].as_array().unwrap();
    assert_eq!(speeds.len(), 301);
    let probes = v["probes"].as_array().unwrap();
    assert_eq!(probes.len(), 2);
    assert_eq!(probes[0]["node"], "D1");
    assert_eq!(probes[0]["dir"], "x");
    assert_eq!(probes[1]["dir"], "y");
    for p in probes {
        assert_eq!(p["amplitude_m"].as_array().unwrap().len(), 301);
        assert_eq!(p["phase_rad"].as_array().unwrap().len(), 301);
    }
    // Both bearings' transmitted forces at every speed, zero at rest.
    let bf = v["bearing_forces"].as_array().unwrap();
    assert_eq!(bf.len(), 2);
    assert_eq!(bf[0]["bearing"], "left");
    let fa = bf[0]["force_a_n"].as_array().unwrap();
    assert_eq!(fa.len(), 301);
    assert_eq!(fa[0].as_f64(), Some(0.0));
    assert!(fa.iter().all(|f| f.as_f64().unwrap() >= 0.0));
    let peaks = v["peaks"].as_array().unwrap();
    assert_eq!(peaks.len(), 2, "{peaks:?}");
    // The first forward critical speed of 5.9.5 (validation table: 88.41 rad/s ω_d at 4000 rpm,
    // 87.26 at rest) lies between those, and its log dec 0.32–0.34 gives AF = π/δ ≈ 9.3–9.9.
    for p in peaks {
        let s = p["speed_rad_s"].as_f64().unwrap();
        assert!((86.0..90.0).contains(&s), "{p}");
        let af = p["amplification_factor"].as_f64().unwrap();
        assert!((8.5..10.5).contains(&af), "{p}");
        // Below the 2000 rpm operating minimum: SM = (N_min − N_c)/N_min.
        let sm = p["separation_margin_pct"].as_f64().unwrap();
        let nmin = 2000.0 * std::f64::consts::PI / 30.0;
        assert!((sm - 100.0 * (nmin - s) / nmin).abs() < 1e-9, "{p}");
    }
}

#[test]
fn frf_json_contract() {
    let v = json(&[
        "frf",
        "assets/models/jeffcott.toml",
        "--speed",
        "1000rpm",
        "--freqs",
        "0:30Hz:31",
        "--input",
        "disk:x",
        "--output",
        "disk:x",
        "--json",
    ]);
    let f = v["freqs_rad_s"].as_array().unwrap();
    assert_eq!(f.len(), 31);
    // A receptance, m/N, not a displacement.
    assert!(
        v["probes"][0].get("amplitude_m").is_none(),
        "{}",
        v["probes"][0]
    );
    let h = v["probes"][0]["receptance_m_per_n"].as_array().unwrap();
    // The static receptance 1/k of the 1 MN/m Jeffcott shaft.
    assert!((h[0].as_f64().unwrap() - 1e-6).abs() < 1e-15);
}

#[test]
fn frf_table_is_in_m_per_n_over_hz_without_unbalance_columns() {
    // The undamped Jeffcott rotor resonates at √(k/m)/2π = 50.33 Hz: an unbounded peak of the
    // receptance, listed at its frequency in Hz (the default unit) or in the unit asked for.
    let fn_hz = (1e6f64 / 10.0).sqrt() / std::f64::consts::TAU;
    let args = [
        "frf",
        "assets/models/jeffcott.toml",
        "--freqs",
        "0:100Hz:101",
        "--input",
        "disk:x",
        "--output",
        "disk:x",
    ];
    let o = whirl(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("m/N"), "{text}");
    assert!(text.contains("freq [Hz]"), "{text}");
    for stale in ["AF", "SM %", "rpm", "bearing force", " m at"] {
        assert!(!text.contains(stale), "{stale:?} in\n{text}");
    }
    let row = text
        .lines()
        .find(|l| l.starts_with("disk:x") && l.contains("unbounded"))
        .unwrap_or_else(|| panic!("no unbounded peak row in\n{text}"));
    let f: f64 = row.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!((f - fn_hz).abs() < 1.0, "{row}");
    let mut rad = args.to_vec();
    rad.extend(["--unit", "rad/s"]);
    let text = stdout(&whirl(&rad));
    assert!(text.contains("freq [rad/s]"), "{text}");
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let v = json(&json_args);
    let p = &v["peaks"][0];
    assert_eq!(p["unbounded"], true, "{p}");
    assert!(
        p["q_factor"].is_null() && p.get("separation_margin_pct").is_none(),
        "{p}"
    );
    let w = p["freq_rad_s"].as_f64().unwrap();
    assert!((w / std::f64::consts::TAU - fn_hz).abs() < 1.0, "{p}");
    let mut bad = args.to_vec();
    bad.extend(["--unit", "furlongs"]);
    let o = whirl(&bad);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--unit 'furlongs'"), "{}", stderr(&o));
}

#[test]
fn an_undamped_unbalance_peak_is_unbounded_whatever_the_grid() {
    // The shipped Jeffcott rotor has no damping: its response is infinite at √(k/m); no
    // amplification factor may be made up from where the samples fell.
    let wn = (1e6f64 / 10.0).sqrt();
    for count in ["601", "600"] {
        let speeds = format!("0:6000rpm:{count}");
        let args = [
            "unbalance",
            "assets/models/jeffcott.toml",
            "--speeds",
            &speeds,
        ];
        let step = 6000.0 * std::f64::consts::PI / 30.0 / (count.parse::<f64>().unwrap() - 1.0);
        let mut j = args.to_vec();
        j.extend(["--operating", "1000:2000rpm", "--json"]);
        let v = json(&j);
        let peaks = v["peaks"].as_array().unwrap();
        assert_eq!(peaks.len(), 2, "{peaks:?}");
        for p in peaks {
            assert_eq!(p["unbounded"], true, "{p}");
            assert!(p["amplification_factor"].is_null(), "{p}");
            assert!(
                p["amplitude_m"].is_null() && p["half_power_rad_s"].is_null(),
                "{p}"
            );
            assert!(p["note"].as_str().unwrap().contains("undamped"), "{p}");
            let s = p["speed_rad_s"].as_f64().unwrap();
            assert!((s - wn).abs() < step, "{count} speeds: {s} vs {wn}");
            // The margin is the distance from the operating range: (N_c − N_max)/N_max.
            let nmax = 2000.0 * std::f64::consts::PI / 30.0;
            let sm = p["separation_margin_pct"].as_f64().unwrap();
            assert!((sm - 100.0 * (s - nmax) / nmax).abs() < 1e-9, "{p}");
        }
        let text = stdout(&whirl(&args));
        assert!(text.contains("undamped resonance"), "{text}");
        assert!(
            text.lines().filter(|l| l.contains("unbounded")).count() >= 2,
            "{text}"
        );
    }
}

#[test]
fn harmonic_balance_of_a_linear_rotor_is_the_closed_form_and_never_jumps() {
    // The Jeffcott rotor with ζ = 0.05 and no nonlinear element: the amplitude is
    // (m_u r/m)·r²/√((1−r²)² + (2ζr)²) (validation README: the linear run equals the linear
    // response exactly), and a linear system cannot jump, however coarse the grid.
    let zeta = 0.05;
    let wn = (1e6f64 / 10.0).sqrt();
    let c = 2.0 * zeta * (1e6f64 * 10.0).sqrt();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/models/jeffcott.toml"
    ))
    .unwrap()
        + &format!("cxx = {c}\ncyy = {c}\n");
    let file = scratch("jeffcott_damped.toml");
    std::fs::write(&file, text).unwrap();
    let path = file.to_str().unwrap();
    for harmonics in ["1", "3"] {
        let v = json(&[
            "harmonic",
            path,
            "--speeds",
            "250:350rad/s:11",
            "--harmonics",
            harmonics,
            "--json",
        ]);
        assert!(v["jumps"].as_array().unwrap().is_empty(), "{}", v["jumps"]);
        let speeds = v["speeds_rad_s"].as_array().unwrap();
        for p in v["probes"].as_array().unwrap() {
            for key in ["amplitude_m", "amplitude_1x_m"] {
                for (w, a) in speeds.iter().zip(p[key].as_array().unwrap()) {
                    let r = w.as_f64().unwrap() / wn;
                    let want =
                        1e-5 * r * r / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
                    let a = a.as_f64().unwrap();
                    assert!(
                        (a - want).abs() <= 1e-9 * want,
                        "{key} at {w}: {a} vs {want}"
                    );
                }
            }
            assert!(p["static_m"].as_array().unwrap().iter().all(|s| s == 0.0));
        }
    }
    let o = whirl(&["harmonic", path, "--speeds", "250:350rad/s:11"]);
    assert!(!stdout(&o).contains("jumps"), "{}", stdout(&o));
}

#[test]
fn forced_response_argument_errors() {
    for (args, needle) in [
        (
            vec!["unbalance", "assets/models/friswell_5_9_5.toml"],
            "no unbalances",
        ),
        (
            vec![
                "unbalance",
                "assets/models/friswell_5_9_5_unbalance.toml",
                "--probe",
                "D9:x",
            ],
            "--probe 'D9:x'",
        ),
        (
            vec![
                "unbalance",
                "assets/models/friswell_5_9_5_unbalance.toml",
                "--probe",
                "D1:w",
            ],
            "x, y or z",
        ),
        (
            vec![
                "unbalance",
                "assets/models/friswell_5_9_5_unbalance.toml",
                "--method",
                "fast",
            ],
            "--method 'fast'",
        ),
        (
            vec![
                "unbalance",
                "assets/models/friswell_5_9_5_unbalance.toml",
                "--operating",
                "9:1rpm",
            ],
            "--operating",
        ),
        (
            vec![
                "frf",
                "assets/models/jeffcott.toml",
                "--input",
                "disk:z",
                "--output",
                "disk:x",
            ],
            "fixed",
        ),
        (
            vec![
                "frf",
                "assets/models/jeffcott.toml",
                "--input",
                "disk:x",
                "--output",
                "disk:x",
                "--freqs",
                "0:1Hz:1",
            ],
            "--freqs",
        ),
    ] {
        let o = whirl(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
    }
}

#[test]
fn transient_json_contract_and_run_up_peak() {
    let v = json(&[
        "transient",
        "assets/models/friswell_5_9_5_unbalance.toml",
        "--profile",
        "ramp:0:1500rpm:60s",
        "--probe",
        "D1:x",
        "--json",
    ]);
    let t = v["t_s"].as_array().unwrap();
    let w = v["speed_rad_s"].as_array().unwrap();
    assert_eq!(t.len(), w.len());
    assert!((t.last().unwrap().as_f64().unwrap() - 60.0).abs() < 1e-9);
    let d = v["probes"][0]["displacement_m"].as_array().unwrap();
    assert_eq!(d.len(), t.len());
    assert_eq!(v["probes"][0]["node"], "D1");
    // A slow run-up peaks near the first forward critical speed of 5.9.5 (ω_d 87.26 rad/s at
    // rest, 88.41 at 4000 rpm in the validation table).
    let peak = v["peaks"][0]["speed_rad_s"].as_f64().unwrap();
    assert!((86.0..91.0).contains(&peak), "{peak}");
}

#[test]
fn transient_argument_errors() {
    for (args, needle) in [
        (vec!["--profile", "ramp:0:fast:1s"], "--profile"),
        (vec!["--profile", "ramp:0:1000rpm:-1s"], "duration"),
        (vec!["--profile", "spin"], "unknown form"),
        (vec!["--profile", "table:/no/such.csv"], "/no/such.csv"),
        (vec!["--profile", "const:1000rpm:1s", "--dt", "0"], "--dt"),
        (
            vec!["--profile", "const:1000rpm:1000s", "--dt", "1e-9"],
            "at most",
        ),
        (
            vec!["--profile", "const:1000rpm:1s", "--probe", "X:y"],
            "--probe",
        ),
        (
            vec!["--profile", "const:1000rpm:1s", "--alpha", "-0.5"],
            "--alpha",
        ),
        (
            vec!["--profile", "const:1000rpm:1s", "--adaptive", "0"],
            "--adaptive",
        ),
        (
            vec!["--profile", "const:1000rpm:1s", "--force", "D1:q:f.csv"],
            "direction",
        ),
        (
            vec!["--profile", "const:1000rpm:1s", "--force", "D1:x"],
            "NODE:DIR:FILE",
        ),
        (
            vec![
                "--profile",
                "const:1000rpm:1s",
                "--force",
                "D1:x:/no/such.csv",
            ],
            "/no/such.csv",
        ),
    ] {
        let mut all = vec!["transient", "assets/models/friswell_5_9_5_unbalance.toml"];
        all.extend(args.iter());
        let o = whirl(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{all:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
    }
}

#[test]
fn transient_with_a_rub_a_force_history_and_a_failing_newton() {
    // The shipped rub example: contact forces come out with the history, zero before the
    // orbit reaches the 50 µm clearance and positive after.
    let v = json(&[
        "transient",
        "assets/models/jeffcott_rub.toml",
        "--profile",
        "ramp:0:500rad/s:2s",
        "--json",
    ]);
    assert!(v["failure"].is_null());
    let c = v["contact"][0]["force_n"].as_array().unwrap();
    assert_eq!(v["contact"][0]["rub"], "seal");
    assert_eq!(c[0].as_f64(), Some(0.0));
    assert!(c.iter().any(|f| f.as_f64().unwrap() > 0.0));
    // A step force read from a file, integrated with HHT-α and the adaptive step: the
    // undamped oscillator overshoots to twice the static deflection F/k = 1e-4 m.
    let dir = std::env::temp_dir().join(format!("whirl-force-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("step.csv");
    std::fs::write(&file, "time_s,force_n\n0,100\n").unwrap();
    let free = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/models/jeffcott.toml"
    ))
    .unwrap();
    let model = dir.join("undamped.toml");
    std::fs::write(&model, free).unwrap();
    let force = format!("disk:x:{}", file.display());
    let v = json(&[
        "transient",
        model.to_str().unwrap(),
        "--profile",
        "const:0rpm:0.05s",
        "--dt",
        "1e-3",
        "--adaptive",
        "1e-6",
        "--alpha",
        "-0.05",
        "--force",
        &force,
        "--probe",
        "disk:x",
        "--json",
    ]);
    let peak = v["peaks"][0]["amplitude_m"].as_f64().unwrap();
    assert!((peak - 2e-4).abs() < 2e-6, "{peak}");
    assert!(v["rejected_steps"].as_u64().unwrap() > 0);
    // A strongly softening spring runs away: exit 2, the step and speed named, and the
    // history up to there printed.
    let soft = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/models/jeffcott.toml"
    ))
    .unwrap()
    .replace("kyy = 1e6", "kyy = 1e6\ncubic = [-1e17, -1e17]");
    let soft_file = dir.join("soft.toml");
    std::fs::write(&soft_file, soft).unwrap();
    let o = whirl(&[
        "transient",
        soft_file.to_str().unwrap(),
        "--profile",
        "ramp:0rpm:400rad/s:1s",
        "--dt",
        "1e-4",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("rad/s") && stderr(&o).contains("t = "),
        "{}",
        stderr(&o)
    );
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(out["failure"]["t_s"].as_f64().unwrap() > 0.0);
    assert!(out["t_s"].as_array().unwrap().len() > 10);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn harmonic_json_contract_and_errors() {
    let v = json(&[
        "harmonic",
        "assets/models/zu_ji_cubic.toml",
        "--speeds",
        "60:300rad/s:121",
        "--harmonics",
        "3",
        "--sweep",
        "down",
        "--probe",
        "disk:x",
        "--json",
    ]);
    assert_eq!(v["sweep"], "down");
    assert_eq!(v["speeds_rad_s"].as_array().unwrap().len(), 121);
    assert!(v["failed_at_rad_s"].is_null());
    let amp = v["probes"][0]["amplitude_m"].as_array().unwrap();
    assert_eq!(amp.len(), 121);
    // The down sweep jumps up onto the other branch (validation README: a jump whose position
    // differs between run-up and run-down).
    assert!(!v["jumps"].as_array().unwrap().is_empty(), "{}", v["jumps"]);
    let both = json(&[
        "harmonic",
        "assets/models/zu_ji_cubic.toml",
        "--speeds",
        "60:300rad/s:61",
        "--sweep",
        "both",
        "--json",
    ]);
    assert_eq!(both["sweeps"].as_array().unwrap().len(), 2);
    for (args, needle) in [
        (vec!["--sweep", "sideways"], "--sweep 'sideways'"),
        (vec!["--harmonics", "0"], "--harmonics"),
        (vec!["--harmonics", "99"], "at most 50"),
        (vec!["--probe", "nowhere:x"], "--probe"),
    ] {
        let mut all = vec!["harmonic", "assets/models/zu_ji_cubic.toml"];
        all.extend(args.iter());
        let o = whirl(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{all:?}: {}", stderr(&o));
    }
}

#[test]
fn the_examples_menu_lists_every_shipped_model() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/models");
    let mut on_disk: Vec<String> = std::fs::read_dir(dir)
        .expect("assets/models")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = whirl::cli::SHIPPED_MODELS
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    listed.sort();
    assert_eq!(listed, on_disk);
    for (name, text) in whirl::cli::SHIPPED_MODELS {
        let on_file = std::fs::read_to_string(format!("{dir}/{name}")).expect("model");
        assert_eq!(*text, on_file, "{name}");
    }
}

/// Lateral ω_d of the first `n` modes of `whirl modes … --json`.
fn wds(model: &str, speed: &str) -> Vec<f64> {
    let v = json(&["modes", model, "--speed", speed, "--count", "10", "--json"]);
    v["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["wd_rad_s"].as_f64().unwrap())
        .filter(|w| *w > 1.0)
        .collect()
}

fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol * y.abs(), "{x} vs {y}");
    }
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("whirl-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn analysis_commands_read_decks_and_import_prints_the_report() {
    let toml = wds("assets/models/friswell_5_9_1.toml", "4000rpm");
    let deck = wds("assets/models/friswell_5_9_1.bdf", "4000rpm");
    assert_close(&deck, &toml, 1e-6);
    let ross = wds("tests/data/ross_v1_friswell.toml", "4000rpm");
    assert_close(&ross, &toml, 1e-9);

    let out = scratch("imported.toml");
    let o = whirl(&[
        "import",
        "assets/models/friswell_5_9_1.bdf",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("Nastran model"), "{text}");
    assert!(
        text.contains("EIGC 10") && text.contains(":"),
        "the report names cards: {text}"
    );
    assert_close(&wds(out.to_str().unwrap(), "4000rpm"), &toml, 1e-6);
    // The deck's evenly spaced CAMPBLL speeds (0, 500, …, 4000 rpm) stay with the imported
    // model as its [analysis] range and count: its Campbell diagram sweeps them too.
    assert!(
        text.contains("kept as the [analysis] speed_range"),
        "{text}"
    );
    let back = json(&["campbell", out.to_str().unwrap(), "--modes", "4", "--json"]);
    let from_deck = json(&[
        "campbell",
        "assets/models/friswell_5_9_1.bdf",
        "--modes",
        "4",
        "--json",
    ]);
    let speeds = |v: &Value| -> Vec<f64> {
        v["speeds_rad_s"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (a, b) = (speeds(&back), speeds(&from_deck));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-9 * y.max(1.0), "{x} vs {y}");
    }
}

#[test]
fn campbell_of_a_deck_uses_its_campbll_speeds() {
    let v = json(&[
        "campbell",
        "assets/models/friswell_5_9_1.bdf",
        "--modes",
        "4",
        "--json",
    ]);
    let speeds: Vec<f64> = v["speeds_rad_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_f64().unwrap())
        .collect();
    let rpm = std::f64::consts::PI / 30.0;
    // DDVAL 40: 0, 500, …, 4000 rpm (subdivision may add speeds in between).
    assert!(speeds.len() >= 9);
    assert!(speeds[0].abs() < 1e-12);
    assert!((speeds.last().unwrap() - 4000.0 * rpm).abs() < 1e-9);
    for k in 0..=8 {
        let s = 500.0 * k as f64 * rpm;
        assert!(speeds.iter().any(|x| (x - s).abs() < 1e-9), "{s}");
    }
    // --speeds still wins.
    let v = json(&[
        "campbell",
        "assets/models/friswell_5_9_1.bdf",
        "--speeds",
        "0:1000rpm:3",
        "--modes",
        "4",
        "--json",
    ]);
    let last = v["speeds_rad_s"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .as_f64()
        .unwrap();
    assert!((last - 1000.0 * rpm).abs() < 1e-9);
}

#[test]
fn export_to_nastran_and_ross_reads_back_to_the_same_modes() {
    let toml = wds("assets/models/friswell_5_9_5.toml", "4000rpm");
    for (to, name) in [("nastran", "f595.bdf"), ("ross", "f595_ross.toml")] {
        let out = scratch(name);
        let o = whirl(&[
            "export",
            "assets/models/friswell_5_9_5.toml",
            "--to",
            to,
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains("wrote"));
        assert_close(&wds(out.to_str().unwrap(), "4000rpm"), &toml, 1e-9);
    }
    let o = whirl(&[
        "export",
        "assets/models/friswell_5_9_5.toml",
        "--to",
        "ansys",
        "x.cdb",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("use nastran or ross"));
    // A malformed deck: exit 2, file and line.
    let bad = scratch("bad.bdf");
    std::fs::write(&bad, "BEGIN BULK\nGRID,1,,0.,0.,x\n").unwrap();
    let o = whirl(&["modes", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("bad.bdf:2: GRID field 6 (X3)"),
        "{}",
        stderr(&o)
    );
}

// ---------------------------------------------------------------------------------------------
// Bad input: limits, one sign rule, degenerate models, fixed DOFs, bounded readers.

/// Runs `whirl`, failing the test instead of hanging when it has not finished in `secs`.
fn whirl_within(args: &[&str], secs: u64) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_whirl"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run whirl");
    let start = std::time::Instant::now();
    while child.try_wait().expect("wait for whirl").is_none() {
        if start.elapsed().as_secs() > secs {
            let _ = child.kill();
            panic!("{args:?}: still running after {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.wait_with_output().expect("whirl output")
}

/// A scratch model: `model` with `from` replaced by `to` (which must be there).
fn variant(model: &str, name: &str, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(format!(
        "{}/../assets/models/{model}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    assert!(text.contains(from), "{from} in {model}");
    let path = scratch(name);
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path.to_str().unwrap().to_owned()
}

/// Exit status 2 with the needles in the message, and no panic.
fn assert_user_error(args: &[&str], needles: &[&str]) {
    let o = whirl(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: '{n}' not in {err}");
    }
    assert!(!err.contains("panicked"), "{args:?}: {err}");
}

#[test]
fn a_receptance_at_zero_frequency_that_no_stiffness_bounds_is_unbounded_not_nan() {
    // Friswell 5.9.1's bearings have no axial stiffness: a static axial force moves the rotor
    // without limit.
    let csv = scratch("frf_rest.csv");
    let args = [
        "frf",
        "assets/models/friswell_5_9_1.toml",
        "--input",
        "D1:z",
        "--output",
        "D1:z",
        "--freqs",
        "0:500Hz:11",
    ];
    let mut with_csv = args.to_vec();
    with_csv.extend(["--csv", csv.to_str().unwrap()]);
    let o = whirl(&with_csv);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let note = text
        .lines()
        .find(|l| l.starts_with("note: D1:z at 0.000 Hz: unbounded"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(note.contains("no stiffness holds"), "{note}");
    let largest = text.lines().find(|l| l.contains("largest")).unwrap();
    assert!(!largest.contains("m/N at 0.000 Hz"), "{largest}");
    let table = std::fs::read_to_string(&csv).unwrap();
    assert!(!table.to_ascii_lowercase().contains("nan"), "{table}");
    let first = table.lines().nth(1).unwrap();
    assert!(first.starts_with("0,inf,"), "{first}");

    let mut with_json = args.to_vec();
    with_json.push("--json");
    let v = json(&with_json);
    assert!(v["probes"][0]["receptance_m_per_n"][0].is_null());
    assert_eq!(
        v["probes"][0]["unbounded_freqs_rad_s"],
        serde_json::json!([0.0])
    );
    assert!(
        v["notes"][0].as_str().unwrap().contains("D1:z"),
        "{}",
        v["notes"]
    );

    // Without bearings the lateral receptance at rest is unbounded too, and no 1e24 m/N passes
    // as the largest value.
    let free = variant(
        "friswell_5_9_1.toml",
        "free_rotor.toml",
        "[[bearings]]",
        "[[nothing]]\n[[bearings]]",
    );
    let free = {
        // Drop every bearing table.
        let text = std::fs::read_to_string(&free).unwrap();
        let cut = text.find("[[nothing]]").unwrap();
        std::fs::write(&free, &text[..cut]).unwrap();
        free
    };
    let o = whirl(&[
        "frf",
        &free,
        "--input",
        "D1:x",
        "--output",
        "D1:x",
        "--freqs",
        "0:500Hz:11",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("note: D1:x at 0.000 Hz: unbounded"), "{text}");
    let largest = text.lines().find(|l| l.contains("largest")).unwrap();
    assert!(!largest.contains("m/N at 0.000 Hz"), "{largest}");

    // A DOF held by a spring has a finite receptance at rest, with no note.
    let o = whirl(&[
        "frf",
        "assets/models/jeffcott.toml",
        "--input",
        "disk:x",
        "--output",
        "disk:x",
        "--freqs",
        "0:100Hz:11",
        "--json",
    ]);
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(v["probes"][0]["receptance_m_per_n"][0].is_f64(), "{v}");
    assert!(v.get("notes").is_none(), "{v}");
}

#[test]
fn speeds_frequencies_and_stiffnesses_have_stated_limits() {
    let m = "assets/models/friswell_5_9_1.toml";
    let u = "assets/models/friswell_5_9_5_unbalance.toml";
    let z = "assets/models/zu_ji_cubic.toml";
    for (args, flag) in [
        (vec!["modes", m, "--speed", "1e20rpm"], "--speed"),
        (vec!["campbell", m, "--speeds", "0:1e40rpm:3"], "--speeds"),
        (vec!["critical", m, "--max", "1e9rpm"], "--max"),
        (
            vec![
                "frf",
                m,
                "--input",
                "D1:x",
                "--output",
                "D1:x",
                "--freqs",
                "0:1e40Hz:11",
            ],
            "--freqs",
        ),
        (
            vec![
                "frf", m, "--input", "D1:x", "--output", "D1:x", "--speed", "1e8rad/s",
            ],
            "--speed",
        ),
        (
            vec!["unbalance", u, "--operating", "1e40:1e41rpm"],
            "--operating",
        ),
        (vec!["unbalance", u, "--speeds", "0:1e30rpm:11"], "--speeds"),
        (
            vec!["harmonic", z, "--speeds", "60:1e40rad/s:11"],
            "--speeds",
        ),
        (
            vec!["transient", u, "--profile", "ramp:0:1e12rpm:1s"],
            "--profile",
        ),
    ] {
        assert_user_error(&args, &[flag, "at most 1e7 rad/s"]);
    }
    for s in ["1e5:1e300:3", "1e-9:1e5:3"] {
        assert_user_error(
            &["ucs", m, "--stiffness", s],
            &["--stiffness", "1e-3", "1e15"],
        );
    }
}

#[test]
fn negative_and_zero_speeds_follow_one_rule() {
    let m = "assets/models/friswell_5_9_1.toml";
    let z = "assets/models/zu_ji_cubic.toml";
    for (args, needles) in [
        (
            vec!["critical", m, "--max=-100rpm"],
            ["--max", "above zero"],
        ),
        (
            vec!["critical", m, "--max", "0rpm"],
            ["--max", "above zero"],
        ),
        (
            vec!["campbell", m, "--speeds=-1000:1000rpm:3"],
            ["--speeds", "negative"],
        ),
        (vec!["modes", m, "--speed=-100rpm"], ["--speed", "negative"]),
        (
            vec![
                "frf",
                m,
                "--input",
                "D1:x",
                "--output",
                "D1:x",
                "--freqs=-500:500Hz:11",
            ],
            ["--freqs", "negative"],
        ),
        (
            vec!["harmonic", z, "--speeds=-300:300rad/s:11"],
            ["--speeds", "above zero"],
        ),
        (
            vec!["harmonic", z, "--speeds", "0:300rad/s:11"],
            ["--speeds", "above zero"],
        ),
        (
            vec!["transient", z, "--profile=ramp:0:-100rad/s:1s"],
            ["--profile", "negative"],
        ),
    ] {
        assert_user_error(&args, &needles);
    }
    // Zero is a speed and a frequency like any other: sweeps may start there.
    for args in [
        vec!["campbell", m, "--speeds", "0:1000rpm:3", "--json"],
        vec!["critical", m, "--max", "1000rpm", "--json"],
    ] {
        json(&args);
    }
}

#[test]
fn degenerate_models_are_errors_in_check_and_every_analysis() {
    let fixed = variant(
        "jeffcott.toml",
        "all_fixed.toml",
        r#"fixed = ["uz", "rx", "ry", "rz"]"#,
        r#"fixed = ["all"]"#,
    );
    for args in [
        vec!["check", &fixed],
        vec!["modes", &fixed],
        vec!["static", &fixed],
        vec!["campbell", &fixed, "--speeds", "0:1000rpm:3"],
        vec!["critical", &fixed],
        vec!["ucs", &fixed],
        vec!["unbalance", &fixed],
        vec!["harmonic", &fixed],
        vec!["transient", &fixed, "--profile", "const:1000rpm:0.1s"],
        vec!["frf", &fixed, "--input", "disk:x", "--output", "disk:x"],
    ] {
        assert_user_error(&args, &["all_fixed.toml", "no free degrees of freedom"]);
    }
    let massless = variant("jeffcott.toml", "massless.toml", "m = 10.0", "m = 0.0");
    assert_user_error(
        &["check", &massless],
        &[
            "massless.toml",
            "jeffcott",
            "neither mass nor rotary inertia",
        ],
    );
    // The bearing-stiffness map needs bearings.
    let text = std::fs::read_to_string(&massless).unwrap();
    let cut = text.find("[[bearings]]").unwrap();
    let bare = scratch("no_bearings.toml");
    std::fs::write(&bare, text[..cut].replace("m = 0.0", "m = 10.0")).unwrap();
    assert_user_error(&["ucs", bare.to_str().unwrap()], &["no bearings to sweep"]);
}

#[test]
fn export_and_import_refuse_to_write_over_their_input() {
    let model = scratch("self.toml");
    let original = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/models/friswell_5_9_1.toml"
    ))
    .unwrap();
    std::fs::write(&model, &original).unwrap();
    let m = model.to_str().unwrap();
    let same = format!("{}/./self.toml", model.parent().unwrap().display());
    for args in [
        vec!["export", "--to", "nastran", m, m],
        vec!["export", "--to", "ross", m, &same],
        vec!["import", m, "--out", &same],
    ] {
        assert_user_error(&args, &["the output is the input"]);
        assert_eq!(std::fs::read_to_string(&model).unwrap(), original);
    }
    // Nor does any --csv or --out, nor a hard link to the model.
    let link = scratch("hard_link.toml");
    let _ = std::fs::remove_file(&link);
    std::fs::hard_link(&model, &link).unwrap();
    let l = link.to_str().unwrap();
    for args in [
        vec!["unbalance", m, "--speeds", "0:3000rpm:5", "--csv", m],
        vec!["campbell", m, "--speeds", "0:3000rpm:5", "--csv", &same],
        vec![
            "transient",
            m,
            "--profile",
            "const:1000rpm:0.01s",
            "--csv",
            m,
        ],
        vec!["frf", m, "--input", "D1:x", "--output", "D1:x", "--csv", m],
        vec!["render", m, "--view", "campbell", "--out", m],
        vec!["export", "--to", "ross", m, l],
    ] {
        assert_user_error(&args, &["the output is the input"]);
        assert_eq!(std::fs::read_to_string(&model).unwrap(), original);
    }
}

#[test]
fn an_frf_at_zero_frequency_is_finite_where_the_rigid_motion_does_not_reach() {
    // 5.9.1 is free axially: the static solve at 0 Hz is singular. An x force does no work on
    // the axial motion, so the x receptance there is the finite static one (within 0.1 % of
    // the next point's, 0.1 Hz on, far below the first mode at 13.6 Hz), and the axial output,
    // which the
    // solve cannot give, is "not computed", not claimed unbounded.
    let csv = scratch("frf_zero.csv");
    let o = whirl(&[
        "frf",
        "assets/models/friswell_5_9_1.toml",
        "--input",
        "D1:x",
        "--output",
        "D1:x",
        "--output",
        "D1:z",
        "--freqs",
        "0:1Hz:11",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let (x0, x1): (f64, f64) = (rows[0][1].parse().unwrap(), rows[1][1].parse().unwrap());
    assert!(x0.is_finite() && x0 > 0.0, "{:?}", rows[0]);
    assert!((x0 - x1).abs() < 1e-3 * x1, "{x0} vs {x1}");
    assert_eq!(rows[0][3], "nan", "{:?}", rows[0]);
    assert!(stdout(&o).contains("not computed"), "{}", stdout(&o));
    assert!(
        !stdout(&o).contains("D1:z at 0.000 Hz: unbounded"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn a_massless_torsional_train_with_inertia_checks_ok_and_an_adaptive_step_may_exceed_the_profile() {
    let model = scratch("torsion.toml");
    std::fs::write(
        &model,
        r#"format = "whirl/1"
[[nodes]]
name = "a"
pos = [0.0, 0.0, 0.0]
fixed = ["ux", "uy", "uz", "rx", "ry"]
[[rotors]]
name = "train"
axis = [0.0, 0.0, 1.0]
nodes = ["a"]
[[rotors.disks]]
at = "a"
m = 0.0
Ip = 2.0
Id = 1.0
[[bearings]]
name = "coupling"
node = "a"
ktors = 6e4
"#,
    )
    .unwrap();
    let m = model.to_str().unwrap();
    let o = whirl(&["check", m]);
    assert!(o.status.success(), "{}", stderr(&o));
    // √(k/Ip) = √(6e4/2) = 173.2 rad/s.
    let o = whirl(&["modes", m, "--speed", "0rpm"]);
    assert!(stdout(&o).contains("173.20"), "{}", stdout(&o));
    // Its disk has no free x or y: a response without --probe has nothing to show, and says
    // so instead of printing no rows.
    let with_unbalance = scratch("torsion_unbalance.toml");
    let text = std::fs::read_to_string(&model).unwrap()
        + "[[unbalances]]\nat = \"a\"\nmass = 0.001\nradius = 0.1\n";
    std::fs::write(&with_unbalance, text).unwrap();
    assert_user_error(
        &[
            "unbalance",
            with_unbalance.to_str().unwrap(),
            "--speeds",
            "0:1000rpm:5",
        ],
        &["--probe NODE:DIR"],
    );
    let o = whirl(&[
        "transient",
        "assets/models/jeffcott.toml",
        "--profile",
        "const:1000rpm:0.01s",
        "--dt",
        "0.02",
        "--adaptive",
        "1e-5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn fixed_dofs_are_neither_probed_nor_loaded() {
    let j = "assets/models/jeffcott.toml";
    let force = scratch("force.csv");
    std::fs::write(&force, "0,0\n1,10\n").unwrap();
    let f = format!("disk:rz:{}", force.display());
    for (args, flag) in [
        (
            vec!["unbalance", j, "--probe", "disk:z"],
            "--probe 'disk:z'",
        ),
        (vec!["harmonic", j, "--probe", "disk:z"], "--probe 'disk:z'"),
        (
            vec![
                "transient",
                j,
                "--profile",
                "const:1000rpm:0.1s",
                "--probe",
                "disk:z",
            ],
            "--probe 'disk:z'",
        ),
        (
            vec![
                "transient",
                j,
                "--profile",
                "const:1000rpm:0.1s",
                "--force",
                &f,
            ],
            "--force",
        ),
        (
            vec!["frf", j, "--input", "disk:x", "--output", "disk:z"],
            "--output 'disk:z'",
        ),
    ] {
        assert_user_error(&args, &[flag, "is fixed"]);
    }
}

#[test]
fn argument_messages_name_the_argument_and_the_rule() {
    let m = "assets/models/friswell_5_9_1.toml";
    let u = "assets/models/friswell_5_9_5_unbalance.toml";
    // A profile too long for the default step names the profile and the default step, not a
    // --dt that was never given.
    let o = whirl(&["transient", u, "--profile", "const:3000rpm:1e9s"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("--profile") && err.contains("default step"),
        "{err}"
    );
    assert!(!err.contains("--dt "), "{err}");
    // A tiny step: a short message in e-notation, one step limit.
    let o = whirl(&[
        "transient",
        u,
        "--profile",
        "const:3000rpm:1s",
        "--dt",
        "1e-300",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(err.len() < 300 && err.contains("at most 2e7"), "{err}");
    assert_user_error(
        &[
            "transient",
            u,
            "--profile",
            "const:3000rpm:0.4s",
            "--dt",
            "1",
        ],
        &["--dt '1'", "longer than the profile"],
    );
    assert_user_error(&["critical", m, "--orders", "1e308"], &["--orders", "1000"]);
    assert_user_error(
        &["frf", m, "--input", "D1:x:y", "--output", "D1:x"],
        &["--input 'D1:x:y'", "NODE:DIR"],
    );
    let o = whirl(&[
        "frf", m, "--input", "D1:x", "--output", "D1:x", "--freqs", "0:500Hz",
    ]);
    assert!(stderr(&o).contains("frequency range"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("speed"), "{}", stderr(&o));
    let table = scratch("backwards.csv");
    std::fs::write(&table, "# time, speed\n0,0\n0.1,300\n0.05,500\n").unwrap();
    let p = format!("table:{}", table.display());
    assert_user_error(
        &["transient", u, "--profile", &p],
        &[&format!("{}:4:", table.display()), "increase"],
    );
    assert_user_error(
        &["ucs", m, "--stiffness", "1e5:1e9:1000000"],
        &["--stiffness", "count", "10000"],
    );
    let ross = scratch("empty.ross");
    std::fs::write(&ross, "").unwrap();
    assert_user_error(
        &["import", ross.to_str().unwrap()],
        &["empty", "ROSS", "whirl/1"],
    );
    let o = whirl(&[
        "campbell",
        m,
        "--modes",
        "100000",
        "--speeds",
        "0:1000rpm:2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("note: --modes 100000"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn profile_and_force_tables_are_read_only_from_regular_files() {
    let u = "assets/models/friswell_5_9_5_unbalance.toml";
    for args in [
        vec!["transient", u, "--profile", "table:/dev/zero"],
        vec![
            "transient",
            u,
            "--profile",
            "const:1000rpm:0.1s",
            "--force",
            "D1:x:/dev/zero",
        ],
    ] {
        let o = whirl_within(&args, 15);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("/dev/zero"), "{}", stderr(&o));
        assert!(stderr(&o).contains("regular file"), "{}", stderr(&o));
    }
}

#[test]
fn check_names_the_dofs_it_holds_fixed_because_nothing_reaches_them() {
    // A pedestal point mass on translational springs: its rotations have nothing at all.
    let path = shipped_variant("autospc", "friswell_5_9_1", |text| {
        text.replace("node = \"B1\"", "node = \"B1\"\nto = \"housing\"")
            + r#"
[[nodes]]
name = "housing"
pos = [0.0, 0.0, 0.0]

[stator]
[[stator.masses]]
at = "housing"
m = 25.0

[[stator.springs]]
from = "housing"
k = [1e7, 1e7, 1e7, 0.0, 0.0, 0.0]
"#
    });
    let o = whirl(&["check", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("node housing: rx, ry, rz have no mass, stiffness or damping")
            && err.contains("held fixed"),
        "{err}"
    );
    let o = whirl(&["check", "assets/models/friswell_5_9_1.toml"]);
    assert!(!stderr(&o).contains("held fixed"), "{}", stderr(&o));
}

#[test]
fn negative_values_out_paths_and_repeated_orders_get_their_own_answers() {
    // A negative value reaches its own check instead of clap's "unexpected argument '-1'".
    for (args, want) in [
        (
            &["modes", "--speed", "-100rpm"][..],
            "--speed '-100rpm': speeds must not be negative",
        ),
        (&["modes", "--count", "-1"][..], "--count '-1'"),
        (
            &["render", "--phase", "-0.5", "--out", "x.png"][..],
            "--phase '-0.5'",
        ),
        (
            &["render", "--out", "assets"][..],
            "give a file name ending in .png",
        ),
        (
            &["render", "--view", "campbell", "--out", "c.gif"][..],
            "the campbell view does not move",
        ),
        (
            &[
                "unbalance",
                "assets/models/friswell_5_9_5_unbalance.toml",
                "--operating",
                "3600:3000rpm",
            ][..],
            "MIN must lie above 0 and below MAX",
        ),
    ] {
        let o = whirl(args);
        assert!(!o.status.success(), "{args:?}");
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
    // An order given twice is one order: each root once.
    let once = stdout(&whirl(&["critical", "--orders", "1"]));
    let twice = stdout(&whirl(&["critical", "--orders", "1,1"]));
    assert!(once.lines().count() > 3, "{once}");
    assert_eq!(once, twice);
}

#[test]
fn unbalance_says_where_the_rotor_is_unstable() {
    // Internal damping: unstable above ω_n(1 + c_e/c_i) = 474.3 rad/s (SPEC §2).
    let path = shipped_variant("unstable", "jeffcott_internal_damping", |text| {
        text + "\n[[unbalances]]\nat = \"disk\"\nmass = 0.001\nradius = 0.1\nphase_deg = 0.0\n"
    });
    let o = whirl(&[
        "unbalance",
        path.to_str().unwrap(),
        "--speeds",
        "0:1000rad/s:201",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let at = err
        .split("unstable from ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no note: {err}"));
    assert!((at - 474.34).abs() < 0.005 * 474.34, "{err}");
    let o = whirl(&["unbalance", "assets/models/friswell_5_9_5_unbalance.toml"]);
    assert!(!stderr(&o).contains("unstable"), "{}", stderr(&o));
}

#[test]
fn render_numbers_modes_from_one_as_modes_does() {
    let o = whirl(&["render", "--mode", "0", "--out", "x.png"]);
    assert!(
        stderr(&o).contains("expected a mode number (1, 2, ..."),
        "{}",
        stderr(&o)
    );
    let dir = temp_dir("mode-number");
    let out = dir.join("m.png");
    let o = whirl(&["render", "--mode", "99", "--out", out.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("--mode 99: there are 8 modes at this speed (1 to 8)"),
        "{}",
        stderr(&o)
    );
    let o = whirl(&["render", "--mode", "8", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn an_undamped_rotor_reads_zero_damping_without_a_minus_sign() {
    // Friswell 5.9.1 is undamped: its ζ and log dec are round-off (±1e-17) around zero.
    for args in [&["critical"][..], &["modes", "--speed", "4000rpm"][..]] {
        let out = stdout(&whirl(args));
        assert!(out.contains("0.00000"), "{args:?}: {out}");
        assert!(!out.contains("-0.00000"), "{args:?}: {out}");
    }
    for args in [&["critical", "--json"][..], &["modes", "--json"][..]] {
        let out = stdout(&whirl(args));
        assert!(
            !out.contains(":-0.0,") && !out.contains(":-0.0}"),
            "{args:?}: {out}"
        );
    }
}

/// Without --orders, `critical` and `campbell` take every shaft's own 1X: order 1 and the
/// output shaft's speed ratio (read from the model file) for the gearbox. Each critical speed
/// names the rotor its mode lives on, and at each order-β root the output shaft's own mode
/// turns at β times the reference speed (the definition of its 1X critical speed).
#[test]
fn a_geared_shaft_brings_its_own_1x_order() {
    let file = "assets/models/two_rotor_gearbox.toml";
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/models/two_rotor_gearbox.toml"
    ))
    .unwrap();
    let doc = whirl_solver::model::parse_document(&text, file).unwrap();
    let beta = doc.rotors[1].speed_ratio;
    assert_ne!(beta, 1.0);
    let v = json(&["critical", file, "--max", "6000rpm", "--json"]);
    let list = v["critical_speeds"].as_array().unwrap();
    let orders: Vec<f64> = list.iter().map(|c| c["order"].as_f64().unwrap()).collect();
    assert!(
        orders.contains(&1.0) && orders.contains(&beta),
        "{orders:?}"
    );
    assert!(orders.iter().all(|o| *o == 1.0 || *o == beta));
    // The same roots as asked for by name.
    let named = json(&[
        "critical",
        file,
        "--max",
        "6000rpm",
        "--orders",
        &beta.to_string(),
        "--json",
    ]);
    let by_default: Vec<&Value> = list.iter().filter(|c| c["order"] == beta).collect();
    assert_eq!(
        by_default.len(),
        named["critical_speeds"].as_array().unwrap().len()
    );
    let output = &doc.rotors[1].name;
    let lateral: Vec<&&Value> = by_default
        .iter()
        .filter(|c| &c["rotor"] == output && ["FW", "BW"].contains(&c["whirl"].as_str().unwrap()))
        .collect();
    assert!(!lateral.is_empty(), "{by_default:?}");
    for c in lateral {
        let w = c["speed_rad_s"].as_f64().unwrap();
        let m = json(&[
            "modes",
            file,
            "--speed",
            &format!("{w}rad/s"),
            "--count",
            "all",
            "--json",
        ]);
        let near = m["modes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| (m["wd_rad_s"].as_f64().unwrap() - beta * w).abs() / (beta * w))
            .fold(f64::INFINITY, f64::min);
        assert!(near < 1e-3, "no mode at {beta}·{w} rad/s ({near:.2e})");
    }
    // The text table names the rotors and says whose 1X each order is.
    let o = whirl(&["critical", file, "--max", "6000rpm"]);
    let t = stdout(&o);
    assert!(
        t.contains("rotor") && t.contains(&format!("order {beta} is the 1X of {output}")),
        "{t}"
    );
    let c = json(&["campbell", file, "--speeds", "0:6000rpm:61", "--json"]);
    assert!(
        c["critical_speeds"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x["order"] == beta),
        "{c}"
    );
}

/// A model's `[analysis]` section gives the commands their defaults: the Campbell speeds,
/// tracked modes and orders, the critical speeds' top and orders, the unbalance sweep and
/// operating range, a Nastran export's CAMPBLL speeds. Each equals the run with the same values
/// given as flags, and a flag wins over the section.
#[test]
fn the_models_analysis_section_gives_the_commands_defaults() {
    let path = shipped_variant("analysis", "friswell_5_9_5_unbalance", |t| {
        t + "\n[analysis]\nspeed_range = [0.0, 200.0]\nspeed_count = 21\nmodes = 6\n\
             orders = [1.0, 2.0]\noperating = [120.0, 150.0]\n"
    });
    let m = path.to_str().unwrap();
    let c = json(&["campbell", m, "--json"]);
    let speeds: Vec<f64> = c["speeds_rad_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(speeds.len(), 21);
    assert_eq!((speeds[0], speeds[20]), (0.0, 200.0));
    assert!((speeds[1] - 10.0).abs() < 1e-12);
    let flagged = json(&[
        "campbell",
        m,
        "--speeds",
        "0:200rad/s:21",
        "--modes",
        "6",
        "--orders",
        "1,2",
        "--json",
    ]);
    assert_eq!(c, flagged);
    assert!(
        c["critical_speeds"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x["order"] == 2.0),
        "{}",
        c["critical_speeds"]
    );
    // Flags win.
    let own = json(&[
        "campbell",
        m,
        "--speeds",
        "0:100rad/s:11",
        "--orders",
        "1",
        "--json",
    ]);
    assert_eq!(own["speeds_rad_s"].as_array().unwrap().len(), 11);
    assert!(
        own["critical_speeds"]
            .as_array()
            .unwrap()
            .iter()
            .all(|x| x["order"] == 1.0)
    );

    let crit = json(&["critical", m, "--json"]);
    assert_eq!(
        crit,
        json(&[
            "critical", m, "--max", "200rad/s", "--orders", "1,2", "--json"
        ])
    );
    let list = crit["critical_speeds"].as_array().unwrap();
    assert!(
        list.iter()
            .all(|x| x["speed_rad_s"].as_f64().unwrap() <= 200.0)
    );
    assert!(list.iter().any(|x| x["order"] == 2.0));

    let u = json(&["unbalance", m, "--probe", "D1:x", "--json"]);
    assert_eq!(
        u,
        json(&[
            "unbalance",
            m,
            "--probe",
            "D1:x",
            "--speeds",
            "0:200rad/s:401",
            "--operating",
            "120:150rad/s",
            "--json"
        ])
    );
    let peaks = u["peaks"].as_array().unwrap();
    assert!(!peaks.is_empty());
    assert!(
        peaks.iter().all(|p| p["separation_margin_pct"].is_f64()),
        "{peaks:?}"
    );

    // A Nastran export writes the section's sweep as its CAMPBLL speeds and notes the rest.
    let deck = temp_dir("analysis-deck").join("f595.bdf");
    let o = whirl(&["export", m, "--to", "nastran", deck.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("tracked modes, orders, operating range of the [analysis] section"),
        "{}",
        stdout(&o)
    );
    let back = json(&["campbell", deck.to_str().unwrap(), "--json"]);
    let got: Vec<f64> = back["speeds_rad_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(got.len(), 21);
    for (a, b) in got.iter().zip(&speeds) {
        assert!((a - b).abs() < 1e-6 * b.max(1.0), "{a} vs {b}");
    }

    // The harmonic balance sweeps the section's range in 241 speeds, all above rest: a range
    // from 0 starts one step above it. Zu & Ji's own section gives the paper's 60–300 rad/s.
    let zj = shipped_variant("analysis-hb", "zu_ji_cubic", |t| {
        t.replace("speed_range = [60.0, 300.0]", "speed_range = [0.0, 241.0]")
    });
    let hb = json(&["harmonic", zj.to_str().unwrap(), "--json"]);
    let s = hb["speeds_rad_s"].as_array().unwrap();
    assert_eq!(s.len(), 241);
    assert!((s[0].as_f64().unwrap() - 1.0).abs() < 1e-12, "{}", s[0]);
    assert!((s[240].as_f64().unwrap() - 241.0).abs() < 1e-12);
    let paper = json(&["harmonic", "assets/models/zu_ji_cubic.toml", "--json"]);
    let s = paper["speeds_rad_s"].as_array().unwrap();
    assert_eq!((s[0].as_f64(), s[240].as_f64()), (Some(60.0), Some(300.0)));

    // A bad section: exit 2 with the file, line and field.
    let bad = shipped_variant("analysis-bad", "friswell_5_9_5_unbalance", |t| {
        t + "\n[analysis]\nmodes = 0\n"
    });
    let o = whirl(&["campbell", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("analysis.modes: 0 must be 1 to 200"),
        "{}",
        stderr(&o)
    );
}

/// A curve unstable at the sweep's first speed has no onset in the range, yet the rotor is
/// unstable there: the Jeffcott rotor with internal damping goes unstable at
/// ω_n(1 + c_e/c_i) = 474.3 rad/s, so a sweep from 5000 rpm (523.6 rad/s) starts with its
/// forward curve unstable. JSON lists it under `unstable_from_start`, the text says so; a sweep
/// from rest gives the onset instead.
#[test]
fn a_curve_unstable_from_the_first_speed_is_reported() {
    let m = "assets/models/jeffcott_internal_damping.toml";
    let onset = (1e6f64 / 10.0).sqrt() * (1.0 + 200.0 / 400.0);
    let v = json(&["campbell", m, "--speeds", "5000:8000rpm:31", "--json"]);
    assert_eq!(v["instability_onsets"].as_array().unwrap().len(), 0);
    let from = v["unstable_from_start"].as_array().unwrap();
    assert_eq!(from.len(), 1, "{from:?}");
    let first = 5000.0 * std::f64::consts::PI / 30.0;
    assert!(first > onset);
    assert!((from[0]["speed_rad_s"].as_f64().unwrap() - first).abs() < 1e-9);
    let id = from[0]["curve"].as_u64().unwrap() as usize;
    let curve = v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"].as_u64() == Some(id as u64))
        .expect("the curve");
    assert_eq!(curve["points"][0]["whirl"], "FW");
    assert!(curve["points"][0]["zeta"].as_f64().unwrap() < 0.0);
    let text = stdout(&whirl(&["campbell", m, "--speeds", "5000:8000rpm:31"]));
    assert!(
        text.contains(&format!("unstable from the start: curve {id} (FW)")),
        "{text}"
    );
    // From rest: the onset, and nothing unstable at the start.
    let v = json(&["campbell", m, "--speeds", "0:8000rpm:81", "--json"]);
    assert_eq!(v["unstable_from_start"].as_array().unwrap().len(), 0);
    let ons = v["instability_onsets"].as_array().unwrap();
    assert_eq!(ons.len(), 1);
    let got = ons[0]["speed_rad_s"].as_f64().unwrap();
    assert!((got - onset).abs() < 5e-3 * onset, "{got} vs {onset}");
}
