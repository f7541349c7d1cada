//! The workbench driven as a user would: through egui_kittest by accessible labels, rendered
//! with the same wgpu pipelines as the window (on Mesa's lavapipe where there is no GPU).

use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::{Key, Modifiers, PointerButton, Pos2};
use egui_kittest::{
    Harness,
    kittest::{NodeT, Queryable},
};
use whirl::app::{View, WhirlApp};
use whirl::offscreen::{Offscreen, render_state};
use whirl::plots::{Axes, campbell_axes, stability_axes};
use whirl::scene::palette;
use whirl::worker::Sweep;
use whirl_solver::model::document::Coef;
use whirl_solver::units::SpeedUnit;

const SOLVE: Duration = Duration::from_secs(120);

fn harness(app: WhirlApp) -> Harness<'static, WhirlApp> {
    let rs =
        render_state().expect("a wgpu adapter (lavapipe: apt-get install mesa-vulkan-drivers)");
    Harness::builder()
        .with_size([1400.0, 900.0])
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs))
        .build_ui_state(|ui, app: &mut WhirlApp| app.ui(ui), app)
}

/// Steps the UI until the solver has answered everything asked so far.
fn settle(h: &mut Harness<'_, WhirlApp>) {
    h.run_steps(2);
    h.state_mut().wait_for_solver(SOLVE);
    h.run_steps(3);
}

fn first_critical(app: &WhirlApp) -> f64 {
    app.sweep
        .as_ref()
        .expect("a sweep")
        .criticals
        .iter()
        .find(|c| c.order == 1.0)
        .expect("a 1X critical speed")
        .speed
}

fn kxx(app: &WhirlApp) -> f64 {
    match app.doc.bearings[0].kxx {
        Coef::Constant(v) => v,
        Coef::Table(_) => panic!("constant expected"),
    }
}

#[test]
fn editing_a_bearing_moves_the_campbell_and_undo_restores_it() {
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    let before = first_critical(h.state());
    let k0 = kxx(h.state());

    // Stiffer left and right bearings (kxx and kyy of both) raise the first critical speed.
    for label in [
        "bearing 0 kxx",
        "bearing 0 kyy",
        "bearing 1 kxx",
        "bearing 1 kyy",
    ] {
        h.get_by_label(label).set_value_accesskit(4.0 * k0);
        h.run_steps(2);
    }
    settle(&mut h);
    assert_eq!(kxx(h.state()), 4.0 * k0);
    let after = first_critical(h.state());
    assert!(
        after > before * 1.05,
        "stiffer bearings must raise the first critical speed: {before} -> {after} rad/s"
    );

    // Ctrl+Z four times restores the old stiffness and the old Campbell diagram.
    for _ in 0..4 {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.run_steps(2);
    }
    settle(&mut h);
    assert_eq!(kxx(h.state()), k0);
    let undone = first_critical(h.state());
    assert!(
        (undone - before).abs() <= 1e-9 * before,
        "{undone} vs {before}"
    );
    // And redo brings the last edit back.
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    settle(&mut h);
    assert_eq!(
        match h.state().doc.bearings[0].kxx {
            Coef::Constant(v) => v,
            Coef::Table(_) => 0.0,
        },
        4.0 * k0
    );
}

/// The app on its default model, solved and still, with its Campbell axes (in rpm) and sweep.
fn still_and_solved() -> (Harness<'static, WhirlApp>, Axes, Arc<Sweep>) {
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    let a = h.state();
    let sweep = a.sweep.clone().expect("solved");
    let ax = campbell_axes(a.campbell_rect.expect("drawn"), &sweep, SpeedUnit::Rpm);
    (h, ax, sweep)
}

#[test]
fn clicking_a_campbell_point_selects_that_mode() {
    let (mut h, ax, sweep) = still_and_solved();
    // The fourth curve (a higher mode) at 70 % of the sweep.
    let curve = &sweep.campbell.curves[3];
    let i = curve.points.len() * 7 / 10;
    let pt = curve.points[i].clone();
    let at = ax.to_screen(
        SpeedUnit::Rpm.from_rad_s(pt.speed),
        SpeedUnit::Rpm.from_rad_s(pt.wd),
    );
    click(&mut h, at);
    settle(&mut h);
    let app = h.state();
    let sel = app.selection.expect("a selection");
    assert_eq!((sel.curve, sel.point), (curve.id, i));
    assert!((app.mode_speed - pt.speed).abs() < 1e-9);
    let m = app.current_mode().expect("a mode");
    assert!(
        (m.wd - pt.wd).abs() <= 1e-6 * pt.wd,
        "the selected mode ({} rad/s) must be the clicked point ({} rad/s)",
        m.wd,
        pt.wd
    );
    assert_eq!(m.whirl, pt.whirl);
}

/// The app on one of the shipped models, solved and still.
fn solved_model(file: &str) -> WhirlApp {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/models")
        .join(file);
    let text = std::fs::read_to_string(&path).expect("the model exists");
    let doc = whirl_solver::model::parse_document(&text, file).expect("parses");
    let mut app = WhirlApp::new(doc, Some(path), Arc::new(|| {}));
    app.anim.playing = false;
    app.resolve();
    app.wait_for_solver(SOLVE);
    app
}

#[test]
fn clicking_a_stability_point_selects_that_mode() {
    let mut h = harness(solved_model("friswell_5_9_5.toml"));
    settle(&mut h);
    let (rect, sweep) = {
        let a = h.state();
        let rect = a.stability_rect.expect("the stability view is on screen");
        (rect, a.sweep.clone().expect("solved"))
    };
    let ax = stability_axes(rect, &sweep, SpeedUnit::Rpm);
    let at = |p: &whirl_solver::analysis::CurvePoint| {
        ax.to_screen(SpeedUnit::Rpm.from_rad_s(p.speed), p.log_dec)
    };
    // A point of a higher curve that no other curve passes within 12 px of.
    let (curve, i) = sweep
        .campbell
        .curves
        .iter()
        .skip(1)
        .flat_map(|cv| (0..cv.points.len()).map(move |i| (cv, i)))
        .find(|(cv, i)| {
            let here = at(&cv.points[*i]);
            ax.rect.shrink(12.0).contains(here)
                && sweep
                    .campbell
                    .curves
                    .iter()
                    .filter(|o| o.id != cv.id)
                    .all(|o| o.points.iter().all(|q| at(q).distance(here) > 12.0))
        })
        .expect("a point clear of the other curves");
    let pt = curve.points[i].clone();
    click(&mut h, at(&pt));
    settle(&mut h);
    let app = h.state();
    let sel = app.selection.expect("a selection");
    assert_eq!((sel.curve, sel.point), (curve.id, i));
    let m = app.current_mode().expect("a mode");
    assert!(
        (m.wd - pt.wd).abs() <= 1e-6 * pt.wd && (m.log_dec - pt.log_dec).abs() <= 1e-6,
        "the selected mode (ω_d {}, log dec {}) must be the clicked point ({}, {})",
        m.wd,
        m.log_dec,
        pt.wd,
        pt.log_dec
    );
}

#[test]
fn the_stability_view_marks_the_instability_onset_on_the_zero_line() {
    let mut app = solved_model("jeffcott_internal_damping.toml");
    let img = rendered(&mut app, View::Stability, [900, 600]);
    let sweep = app.sweep.clone().expect("solved");
    let onset = sweep
        .onsets
        .first()
        .expect("internal damping drives a mode unstable within the sweep");
    let ax = stability_axes(app.stability_rect.expect("drawn"), &sweep, app.unit);
    let red = |p: Pos2| {
        let c = img.get_pixel(p.x.round() as u32, p.y.round() as u32).0;
        c[0] > 170 && c[1] < 90 && c[2] < 90
    };
    // The triangle stands on its point from 7 px above to 5 px below; the zero line it sits
    // on is 1.5 px thick.
    let at = ax.to_screen(app.unit.from_rad_s(onset.speed), 0.0);
    let up = egui::vec2(0.0, 4.0);
    assert!(
        red(at - up) && red(at + up),
        "no onset marker at {at:?} ({} rad/s)",
        onset.speed
    );
    // A fifth of the plot away, only the zero line is red.
    let dx = egui::vec2(0.2 * ax.rect.width(), 0.0);
    let away = if at.x - ax.rect.left() > dx.x {
        at - dx
    } else {
        at + dx
    };
    assert!(red(away) && !red(away - up) && !red(away + up));
}

#[test]
fn hovering_a_critical_speed_marker_tells_its_value() {
    let (mut h, ax, sweep) = still_and_solved();
    // The last 1X critical speed inside the plot (hovered on its marker's centre, which no
    // other marker's is nearer).
    let cs = sweep
        .criticals
        .iter()
        .rev()
        .filter(|c| c.order == 1.0)
        .find(|c| {
            let rpm = SpeedUnit::Rpm.from_rad_s(c.speed);
            ax.rect.shrink(4.0).contains(ax.to_screen(rpm, rpm))
        })
        .expect("a 1X critical speed inside the plot")
        .clone();
    let rpm = SpeedUnit::Rpm.from_rad_s(cs.speed);
    h.hover_at(ax.to_screen(rpm, rpm));
    h.run_steps(60);
    let want = format!("{rpm:.2} rpm");
    let text = h
        .query_all_by_label_contains("X critical speed ·")
        .find_map(|n| n.accesskit_node().label())
        .unwrap_or_else(|| panic!("no tooltip naming the critical speed at {rpm:.2} rpm"));
    assert!(
        text.contains(&want) && text.contains(cs.whirl.as_str()),
        "tooltip {text:?} should give {want} and {}",
        cs.whirl
    );
}

fn click(h: &mut Harness<'_, WhirlApp>, pos: Pos2) {
    h.hover_at(pos);
    h.run_steps(1);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
        h.run_steps(1);
    }
}

#[test]
fn the_ui_keeps_drawing_while_a_slow_solve_runs() {
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.wait_for_solver(SOLVE);
    app.solve_delay = Duration::from_millis(1500);
    app.resolve();
    let mut h = harness(app);
    let start = Instant::now();
    let mut frames_while_solving = 0;
    while start.elapsed() < Duration::from_millis(1000) {
        h.step();
        if h.state().solving() {
            frames_while_solving += 1;
        }
    }
    assert!(
        frames_while_solving >= 10,
        "only {frames_while_solving} frames in 1 s while the solver was busy"
    );
    settle(&mut h);
    assert!(!h.state().solving());
}

#[test]
fn bad_edits_show_the_error_at_the_field_and_keep_the_last_solution() {
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    let good = h.state().sweep.clone().expect("solved");

    // A negative outer diameter typed into station 1.
    h.get_by_label("station 1 OD").set_value_accesskit(-0.05);
    settle(&mut h);
    {
        let a = h.state();
        let e = a.model_error.as_ref().expect("the edit is rejected");
        assert_eq!(e.path.to_string(), "rotors[0].stations[1].od", "{e}");
        assert!(Arc::ptr_eq(a.sweep.as_ref().expect("kept"), &good));
    }
    // The message is on screen next to the field.
    h.get_by_label("must be positive (got -0.05)");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(&mut h);
    assert!(h.state().model_error.is_none());

    // Deleting the last station leaves the right bearing on a node that no longer exists.
    // (The lowest "del" button on screen is the last station's.)
    let last = h
        .get_all_by_label("del")
        .max_by(|a, b| a.rect().top().total_cmp(&b.rect().top()))
        .expect("station rows have del buttons");
    let at = last.rect().center();
    click(&mut h, at);
    h.run_steps(2);
    settle(&mut h);
    let a = h.state();
    let e = a
        .model_error
        .as_ref()
        .expect("a bearing on a deleted node is an error");
    assert!(e.path.to_string().starts_with("bearings[1]"), "{e}");
    assert!(a.sweep.is_some());
}

// ---------------------------------------------------------------------------------------------
// Images: snapshots of each view, and checks that only a right picture passes.

fn rendered(app: &mut WhirlApp, view: View, size: [u32; 2]) -> image::RgbaImage {
    let mut off = Offscreen::new().expect("a wgpu adapter");
    off.render(size, |ui| app.show_view(ui, view))
        .expect("render")
}

fn solved(speed_rpm: f64) -> WhirlApp {
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    app.mode_speed = SpeedUnit::Rpm.to_rad_s(speed_rpm);
    app.resolve();
    app.wait_for_solver(SOLVE);
    app
}

fn near(c: [u8; 4], target: [f32; 4], tol: i32) -> bool {
    (0..3).all(|k| (c[k] as i32 - (target[k] * 255.0) as i32).abs() <= tol)
}

fn count(img: &image::RgbaImage, target: [f32; 4]) -> usize {
    img.pixels().filter(|p| near(p.0, target, 40)).count()
}

#[test]
fn forward_and_backward_orbits_have_their_colours() {
    let mut app = solved(4000.0);
    let modes = app.modes.clone().expect("modes");
    let bw = modes
        .modes
        .modes
        .iter()
        .position(|m| m.whirl.as_str() == "BW")
        .expect("a BW mode");
    let fw = modes
        .modes
        .modes
        .iter()
        .position(|m| m.whirl.as_str() == "FW")
        .expect("a FW mode");
    // Orbit pixels: what the picture gains when the orbits are switched on (the legend and
    // the bearings have some of these colours too).
    let mut orbit_pixels = |mode: usize| {
        app.selected_mode = mode;
        app.anim.orbits = false;
        let off = rendered(&mut app, View::Mode, [640, 400]);
        app.anim.orbits = true;
        let on = rendered(&mut app, View::Mode, [640, 400]);
        let gain = |c| count(&on, c) as i64 - count(&off, c) as i64;
        (gain(palette::FORWARD), gain(palette::BACKWARD))
    };
    let (bf, bb) = orbit_pixels(bw);
    let (ff, fb) = orbit_pixels(fw);
    assert!(
        bb > 100 && bf < 10,
        "BW mode: {bb} backward, {bf} forward orbit pixels"
    );
    assert!(
        ff > 100 && fb < 10,
        "FW mode: {fb} backward, {ff} forward orbit pixels"
    );
}

#[test]
fn the_shaft_is_drawn_where_the_model_says() {
    let mut app = solved(4000.0);
    app.anim.amplitude = 0.0;
    app.anim.orbits = false;
    app.anim.ghost = false;
    let size = [800u32, 500];
    let img = rendered(&mut app, View::Mode, size);
    let rect = app.scene_rect.expect("drawn");
    let model = app.modes.as_ref().expect("modes").model.clone();
    let mesh = whirl::scene::build(&model, None, &Default::default());
    let px = |p: glam::Vec3| {
        let q = app
            .camera
            .project(p, mesh.center, mesh.radius, [rect.width(), rect.height()]);
        (rect.left() + q[0], rect.top() + q[1])
    };
    let bg = [250u8, 250, 252];
    let is_bg = |x: f32, y: f32| {
        let c = img.get_pixel(x.round() as u32, y.round() as u32).0;
        (0..3).all(|k| (c[k] as i32 - bg[k] as i32).abs() <= 6)
    };
    let mut on = 0;
    let mut checked = 0;
    for s in &model.shafts {
        let a = glam::Vec3::from_array(model.nodes[s.nodes[0]].pos.map(|v| v as f32));
        let b = glam::Vec3::from_array(model.nodes[s.nodes[1]].pos.map(|v| v as f32));
        // The middle of every element is covered by the shaft...
        let (x, y) = px((a + b) / 2.0);
        checked += 1;
        if !is_bg(x, y) {
            on += 1;
        }
        // ...and two shaft diameters above the axis (in y) is background where no disk is.
        let up = glam::Vec3::Y * s.od[0] as f32 * 2.5;
        let near_disk = model.disks.iter().any(|d| {
            let c = glam::Vec3::from_array(model.nodes[d.node].pos.map(|v| v as f32));
            (c - (a + b) / 2.0).length() < 0.2
        });
        if !near_disk {
            let (x, y) = px((a + b) / 2.0 + up);
            assert!(
                is_bg(x, y),
                "background expected off the shaft at ({x:.0}, {y:.0})"
            );
        }
    }
    assert_eq!(
        on, checked,
        "shaft pixels at {on} of {checked} element midpoints"
    );
}

#[test]
fn campbell_curves_cross_1x_at_the_critical_speeds() {
    let mut app = solved(4000.0);
    let size = [900u32, 600];
    let img = rendered(&mut app, View::Campbell, size);
    let sweep = app.sweep.clone().expect("solved");
    let ax = campbell_axes(app.campbell_rect.expect("drawn"), &sweep, app.unit);
    let u = app.unit;
    // A pixel in the colour of a lateral curve (forward, backward, mixed, planar). Where a
    // forward and a backward curve lie within a pixel of each other, either may be on top.
    use whirl_solver::analysis::Whirl;
    let curve_px = |x: i32, y: i32| {
        let c = img.get_pixel(x as u32, y as u32).0;
        [Whirl::Fw, Whirl::Bw, Whirl::Mx, Whirl::Ln]
            .iter()
            .any(|&w| {
                let want = whirl::plots::whirl_color(w);
                let rgb = [want.r(), want.g(), want.b()];
                (0..3).all(|k| (c[k] as i32 - rgb[k] as i32).abs() <= 60)
            })
    };
    let mut seen = 0;
    // Axial and torsional curves are grey like the order line itself: only lateral critical
    // speeds can be told apart by colour.
    for cs in sweep
        .criticals
        .iter()
        .filter(|c| c.order == 1.0 && c.whirl.is_lateral())
    {
        let p = ax.to_screen(u.from_rad_s(cs.speed), u.from_rad_s(cs.speed));
        if !ax.rect.shrink(4.0).contains(p) {
            continue;
        }
        seen += 1;
        let hit = (-3..=3).any(|dx| (-3..=3).any(|dy| curve_px(p.x as i32 + dx, p.y as i32 + dy)));
        assert!(
            hit,
            "no curve within 3 px of the 1X critical speed {} rad/s at {p:?}",
            cs.speed
        );
    }
    assert!(seen >= 3, "only {seen} critical speeds inside the plot");
}

fn compare_snapshot(name: &str, img: &image::RgbaImage) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots");
    let path = dir.join(format!("{name}.png"));
    if std::env::var_os("WHIRL_UPDATE_SNAPSHOTS").is_some() {
        std::fs::create_dir_all(&dir).expect("snapshot dir");
        img.save(&path).expect("write snapshot");
        return;
    }
    let want = image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (WHIRL_UPDATE_SNAPSHOTS=1 writes it)",
                path.display()
            )
        })
        .to_rgba8();
    assert_eq!(want.dimensions(), img.dimensions(), "{name}: size");
    let differ = want
        .pixels()
        .zip(img.pixels())
        .filter(|(a, b)| (0..3).any(|k| (a.0[k] as i32 - b.0[k] as i32).abs() > 48))
        .count();
    let total = (img.width() * img.height()) as usize;
    if differ * 200 > total {
        let out = std::env::temp_dir().join(format!("whirl-{name}-actual.png"));
        let _ = img.save(&out);
        panic!(
            "{name}: {differ} of {total} pixels differ from {} (actual in {})",
            path.display(),
            out.display()
        );
    }
}

#[test]
fn views_match_their_snapshots() {
    let mut app = solved(4000.0);
    app.selected_mode = whirl::app::first_forward(&app.modes.as_ref().expect("modes").modes.modes);
    for (name, view) in [
        ("mode", View::Mode),
        ("campbell", View::Campbell),
        ("stability", View::Stability),
        ("nc2o", View::Nc2o),
        ("app", View::App),
    ] {
        let img = rendered(&mut app, view, [960, 600]);
        compare_snapshot(name, &img);
    }
}

#[test]
fn the_window_opens_solved_on_the_first_forward_mode() {
    let mut h = harness(WhirlApp::with_default_model(Arc::new(|| {})));
    settle(&mut h);
    let app = h.state();
    assert!(app.sweep.is_some() && app.modes.is_some());
    let m = app.current_mode().expect("a mode");
    assert_eq!(m.whirl.as_str(), "FW");
    let first_fw = app
        .modes
        .as_ref()
        .expect("modes")
        .modes
        .modes
        .iter()
        .find(|m| m.whirl.as_str() == "FW")
        .expect("a FW mode");
    assert_eq!(m.wd, first_fw.wd);
    // It animates: the phase moves from frame to frame.
    let p0 = app.anim.phase;
    h.run_steps(3);
    assert_ne!(h.state().anim.phase, p0);
}

#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn dropping_a_model_file_opens_and_solves_it() {
    let mut h = harness(WhirlApp::with_default_model(Arc::new(|| {})));
    settle(&mut h);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/models/friswell_5_9_5.toml")
        .canonicalize()
        .expect("the model exists");
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(path.clone())));
    settle(&mut h);
    let app = h.state();
    assert_eq!(app.path.as_deref(), Some(path.as_path()));
    assert!(app.doc.title.contains("5.9.5"), "{}", app.doc.title);
    assert_eq!(app.recent.first(), Some(&path));
    // Damped bearings: the modes on screen carry damping now.
    let m = app.current_mode().expect("a mode");
    assert!(m.zeta > 1e-3, "ζ = {}", m.zeta);
    // A broken file is reported and the open model stays.
    let dir = std::env::temp_dir().join(format!("whirl-drop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("broken.toml");
    std::fs::write(&bad, "format = \"whirl/1\"\n[[rotors]]\nname = 3\n").expect("write");
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(bad.clone())));
    settle(&mut h);
    let app = h.state();
    assert_eq!(app.path.as_deref(), Some(path.as_path()));
    assert!(app.status.contains("broken.toml"), "{}", app.status);
}

#[test]
fn the_bode_peak_is_drawn_at_the_computed_peak_speed() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/models/friswell_5_9_5_unbalance.toml");
    let text = std::fs::read_to_string(&path).expect("model");
    let doc = whirl_solver::model::parse_document(&text, "friswell_5_9_5_unbalance.toml")
        .expect("parses");
    let mut app = WhirlApp::new(doc, None, Arc::new(|| {}));
    app.anim.playing = false;
    let top = SpeedUnit::Rpm.to_rad_s(5000.0);
    app.settings.speeds = (0..=50).map(|i| top * i as f64 / 50.0).collect();
    app.resolve();
    app.wait_for_solver(SOLVE);
    let size = [800u32, 500];
    let img = rendered(&mut app, View::Bode, size);
    let sweep = app.sweep.clone().expect("solved");
    let resp = sweep.response.as_ref().expect("a response");
    let (amp, _) = resp.probe(sweep.probe.expect("a probe"));
    let peak = whirl_solver::analysis::response::peaks(&resp.axis, &amp, None)[0];
    // The amplitude axes span the top half of the Bode rect (see plots::bode).
    let rect = app.response_rect.expect("drawn");
    let top_half = egui::Rect::from_min_max(rect.min, egui::pos2(rect.right(), rect.center().y));
    let area = whirl::plots::plot_area(top_half);
    // The highest curve pixel inside the amplitude axes.
    let mut best = (u32::MAX, 0u32);
    for y in area.top() as u32 + 2..area.bottom() as u32 {
        for x in area.left() as u32 + 2..area.right() as u32 - 2 {
            if near(img.get_pixel(x, y).0, palette::FORWARD, 30) && y < best.0 {
                best = (y, x);
            }
        }
    }
    assert!(best.0 < u32::MAX, "no curve drawn");
    let want_x =
        area.left() + (SpeedUnit::Rpm.from_rad_s(peak.speed) / 5000.0) as f32 * area.width();
    assert!(
        (best.1 as f32 - want_x).abs() <= 3.0,
        "peak drawn at x = {}, computed {want_x:.1} ({} rad/s)",
        best.1,
        peak.speed
    );
}

#[test]
fn the_run_up_waterfall_peaks_on_the_1x_line_near_the_critical_speed() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/models/friswell_5_9_5_unbalance.toml");
    let text = std::fs::read_to_string(&path).expect("model");
    let doc = whirl_solver::model::parse_document(&text, "friswell_5_9_5_unbalance.toml")
        .expect("parses");
    let top = SpeedUnit::Rpm.to_rad_s(3000.0);
    let settings = whirl::worker::Settings {
        speeds: (0..=50).map(|i| top * i as f64 / 50.0).collect(),
        ..Default::default()
    };
    let whirl::worker::Reply::Extras(ex) =
        whirl::worker::extras(1, &doc, &settings, Default::default())
    else {
        panic!("extras");
    };
    let (speeds, freqs, amps) = ex.waterfall.as_ref().expect("a waterfall");
    let mut best = (0.0, 0, 0);
    for (i, row) in amps.iter().enumerate() {
        for (j, a) in row.iter().enumerate() {
            if *a > best.0 {
                best = (*a, i, j);
            }
        }
    }
    let (_, i, j) = best;
    let bin = freqs[1] - freqs[0];
    // On the 1X line...
    assert!(
        (freqs[j] - speeds[i]).abs() <= 2.0 * bin,
        "{} vs {} rad/s",
        freqs[j],
        speeds[i]
    );
    // ...at the first forward critical speed of 5.9.5 (ω_d 87.3–88.4 rad/s in the validation
    // table), within one window's speed step (6.4 rad/s here). The 200-revolution run-up this
    // replaced was so fast that its peak came at 102 rad/s.
    let step = speeds[1] - speeds[0];
    assert!(
        (speeds[i] - 88.0).abs() <= step,
        "peak at {} rad/s, windows {step} rad/s apart",
        speeds[i]
    );
}

#[test]
fn every_campbell_marker_sits_on_a_curve_where_it_crosses_its_order_line() {
    use whirl::plots::{Marker, campbell_markers, off_curve_criticals};
    // 5.9.5: damped bearings, whose heavily damped modes (ζ up to 0.85) have synchronous roots
    // far from where their curves cross 1X.
    let app = solved_model("friswell_5_9_5.toml");
    let sweep = app.sweep.clone().expect("solved");
    let markers = campbell_markers(&sweep);
    assert_eq!(markers.len(), sweep.crossings.len());
    let wd_at = |cv: &whirl_solver::analysis::Curve, s: f64| {
        cv.points.windows(2).find_map(|w| {
            (w[0].speed <= s && s <= w[1].speed && w[1].speed > w[0].speed).then(|| {
                let t = (s - w[0].speed) / (w[1].speed - w[0].speed);
                w[0].wd + t * (w[1].wd - w[0].wd)
            })
        })
    };
    for m in &markers {
        let (order, speed) = m.at(&sweep);
        let gap = sweep
            .campbell
            .curves
            .iter()
            .filter_map(|cv| wd_at(cv, speed))
            .map(|wd| (wd - order * speed).abs() / (order * speed))
            .fold(f64::INFINITY, f64::min);
        assert!(
            gap < 0.02,
            "{m:?} at {speed} rad/s is {gap:.3} off every curve"
        );
        let label = whirl::plots::marker_label(*m, &sweep, whirl_solver::units::SpeedUnit::Rpm);
        match *m {
            Marker::Critical(i) => {
                let cs = &sweep.criticals[i];
                assert!(cs.zeta.is_finite());
                assert!(
                    label.ends_with(" rpm") && !label.starts_with('≈'),
                    "{label}"
                );
            }
            // No critical speed there, only a curve's crossing: marked approximate.
            Marker::Crossing(_) => assert!(label.starts_with('≈'), "{label}"),
        }
    }
    assert!(
        markers.iter().any(|m| matches!(m, Marker::Crossing(_))),
        "5.9.5 has heavily damped crossings"
    );
    // The lightly damped roots are all on the curves (they agree with the crossings to
    // O(ζ²)); what is off them is heavily damped, and there is some on this model.
    let off = off_curve_criticals(&sweep);
    for (i, cs) in sweep.criticals.iter().enumerate() {
        if cs.zeta.abs() < 0.1 && cs.speed < 0.98 * sweep.settings.speeds.last().unwrap() {
            assert!(!off.contains(&i), "{cs:?} is off the curves");
        }
    }
    assert!(!off.is_empty(), "no root off the curves");
    for &i in &off {
        let cs = &sweep.criticals[i];
        assert!(cs.zeta > 0.1, "{cs:?} is off the curves but lightly damped");
    }
}

#[test]
fn the_run_up_trace_is_drawn_as_one_joined_line() {
    let mut app = solved_model("friswell_5_9_5_unbalance.toml");
    assert!(
        app.extras.as_ref().is_some_and(|e| e.t.len() > 1000),
        "a run-up"
    );
    let img = rendered(&mut app, View::History, [800, 500]);
    // The rows of each column the blue trace reaches, antialiased edges included (the speed
    // line is orange, the grid and text grey).
    let bluish = |c: [u8; 4]| c[2] as i32 - c[0] as i32 > 40;
    let spans: Vec<Option<(u32, u32)>> = (0..img.width())
        .map(|x| {
            let ys: Vec<u32> = (0..img.height())
                .filter(|&y| bluish(img.get_pixel(x, y).0))
                .collect();
            Some((*ys.first()?, *ys.last()?))
        })
        .collect();
    let first = spans.iter().position(Option::is_some).expect("a trace");
    let last = spans.iter().rposition(Option::is_some).expect("a trace");
    assert!(last - first > 600, "the trace spans {first}..{last}");
    for x in first..last {
        let (Some(a), Some(b)) = (spans[x], spans[x + 1]) else {
            panic!("no trace in column {} (between {first} and {last})", x + 1);
        };
        assert!(
            b.0 <= a.1 + 2 && a.0 <= b.1 + 2,
            "the trace breaks between columns {x} ({a:?}) and {} ({b:?})",
            x + 1
        );
    }
}

#[test]
fn opening_a_nastran_deck_shows_its_import_report_and_solves_it() {
    // The hand-written deck of Friswell 5.9.1 opens like a model file: the report window lists
    // what was not carried over exactly, and the Campbell diagram is the TOML model's.
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    let builtin = first_critical(h.state());
    let deck = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/models/friswell_5_9_1.bdf");
    h.state_mut().open(&deck);
    settle(&mut h);
    let (title, lines) = h.state().import_report.clone().expect("an import report");
    assert!(title.contains("friswell_5_9_1.bdf"), "{title}");
    assert!(lines.iter().any(|l| l.contains("CAMPBLL")), "{lines:?}");
    h.get_by_label("Import report");
    // An imported model is never saved over the deck.
    assert!(h.state().path.is_none());
    let imported = first_critical(h.state());
    assert!(
        (imported - builtin).abs() <= 1e-6 * builtin,
        "{imported} vs {builtin}"
    );
    // The sweep is the deck's CAMPBLL list: DDVAL 40, 0 to 4000 rpm in steps of 500.
    let want: Vec<f64> = (0..=8)
        .map(|k| SpeedUnit::Rpm.to_rad_s(500.0 * k as f64))
        .collect();
    let got = &h.state().settings.speeds;
    assert_eq!(got.len(), want.len(), "{got:?}");
    assert!(
        got.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-9),
        "{got:?}"
    );
}

#[test]
fn a_rub_edited_in_the_editor_reaches_the_harmonic_balance() {
    // The shipped rubbing Jeffcott rotor: widening the seal clearance in the editor past the
    // free orbit (100 µm at the critical speed) leaves the up and down sweeps on one branch.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/models/jeffcott_rub.toml");
    let text = std::fs::read_to_string(&path).expect("model");
    let doc = whirl_solver::model::parse_document(&text, "jeffcott_rub.toml").expect("parses");
    let mut app = WhirlApp::new(doc, None, Arc::new(|| {}));
    app.anim.playing = false;
    let top = 500.0;
    app.settings.speeds = (0..=50).map(|i| top * i as f64 / 50.0).collect();
    app.resolve();
    let mut h = harness(app);
    settle(&mut h);
    let apart = |app: &WhirlApp| {
        let [up, down] = app
            .extras
            .as_ref()
            .and_then(|e| e.harmonic.clone())
            .expect("harmonic balance of a model with a rub");
        up.1.iter()
            .zip(&down.1)
            .map(|(u, d)| (u - d).abs() / u.max(*d).max(1e-30))
            .fold(0.0, f64::max)
    };
    assert!(apart(h.state()) > 0.05, "hysteresis with the rub");
    h.get_by_label("Nonlinear elements (1)").click();
    h.run_steps(2);
    h.get_by_label("rub 0 clearance").set_value_accesskit(5e-4);
    h.run_steps(2);
    settle(&mut h);
    assert_eq!(h.state().doc.rubs[0].clearance, 5e-4);
    assert!(apart(h.state()) < 1e-6, "no contact, no hysteresis");
}

// ---------------------------------------------------------------------------------------------
// Undo, opening and the editor: the user's work is never changed or lost behind their back.

/// Clicks a menu's entry: the menu by its name, then the entry by its label.
fn menu(h: &mut Harness<'_, WhirlApp>, name: &str, entry: &str) {
    h.get_by_label(name).click();
    h.run_steps(2);
    h.get_by_label(entry).click();
    h.run_steps(2);
}

#[test]
fn the_edit_menu_undoes_every_edit_in_turn_and_redoes_them() {
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    let k0 = kxx(h.state());
    for k in [2.0, 3.0] {
        h.get_by_label("bearing 0 kxx").set_value_accesskit(k * k0);
        h.run_steps(2);
    }
    // Each click on Edit ▸ Undo goes one edit further back (an undo done from the menu is not
    // itself recorded as an edit), down to the model as it opened.
    for want in [2.0 * k0, k0] {
        menu(&mut h, "Edit", "Undo  (Ctrl+Z)");
        assert_eq!(kxx(h.state()), want);
    }
    assert!(!h.state().dirty());
    for want in [2.0 * k0, 3.0 * k0] {
        menu(&mut h, "Edit", "Redo  (Ctrl+Shift+Z)");
        assert_eq!(kxx(h.state()), want);
    }
    settle(&mut h);
}

fn shipped(file: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/models")
        .join(file)
        .canonicalize()
        .expect("the model exists")
}

#[test]
fn opening_another_model_asks_before_discarding_edits_and_starts_a_new_history() {
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    let title = h.state().doc.title.clone();
    let k0 = kxx(h.state());
    h.get_by_label("bearing 0 kxx")
        .set_value_accesskit(2.0 * k0);
    settle(&mut h);
    assert!(h.state().dirty());

    // An example from the menu, with unsaved edits: the prompt comes first, and Cancel keeps
    // the edited model.
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Examples").hover();
    h.run_steps(2);
    h.get_by_label("jeffcott.toml").click();
    h.run_steps(2);
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert_eq!(h.state().doc.title, title);
    assert_eq!(kxx(h.state()), 2.0 * k0);

    // A dropped file: the prompt again; discarding opens it.
    let path = shipped("friswell_5_9_5.toml");
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(path.clone())));
    h.run_steps(2);
    assert_eq!(
        h.state().doc.title,
        title,
        "opened before the prompt was answered"
    );
    h.get_by_label("Discard and open").click();
    settle(&mut h);
    assert!(
        h.state().doc.title.contains("5.9.5"),
        "{}",
        h.state().doc.title
    );
    assert_eq!(h.state().path.as_deref(), Some(path.as_path()));
    assert!(!h.state().dirty());
    // Undo cannot bring the other file's model back under this file's name (Save would then
    // write it over this file).
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(
        h.state().doc.title.contains("5.9.5"),
        "{}",
        h.state().doc.title
    );
    assert_eq!(h.state().path.as_deref(), Some(path.as_path()));
    settle(&mut h);
}

/// A model that gives a material's G (not ν), a disk by its geometry without a bore, and
/// stations without names, one of which carries the right bearing by its default name.
const PLAIN_MODEL: &str = r#"
format = "whirl/1"
title = "plain"

[materials.alloy]
E = 1.1e11
G = 4.4e10
rho = 4400.0

[[rotors]]
name = "r"
material = "alloy"
stations = [
  { z = 0.0, od = 0.05 },
  { z = 0.3, od = 0.05, disk = { od = 0.25, width = 0.04 } },
  { z = 0.6, od = 0.05 },
  { z = 0.9 },
]

[[bearings]]
name = "left"
node = "r.0"
kxx = 1e6
kyy = 1e6

[[bearings]]
name = "right"
node = "r.3"
kxx = 1e6
kyy = 1e6
"#;

#[test]
fn showing_the_editor_never_changes_the_model_and_leaving_a_field_keeps_its_digits() {
    let doc = whirl_solver::model::parse_document(PLAIN_MODEL, "plain.toml").expect("parses");
    let mut app = WhirlApp::new(doc.clone(), None, Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    h.get_by_label("Materials (1)").click_accesskit();
    settle(&mut h);
    {
        let a = h.state();
        assert_eq!(a.doc, doc, "showing the model changed it");
        assert!(!a.dirty());
        assert!(a.model_error.is_none(), "{:?}", a.model_error);
    }
    // The material's G is the field shown, and an edit reaches it.
    h.get_by_label("alloy G").set_value_accesskit(4.0e10);
    h.run_steps(2);
    assert_eq!(h.state().doc.materials["alloy"].g, Some(4.0e10));
    assert_eq!(h.state().doc.materials["alloy"].nu, None);

    // A value with more digits than the field shows: clicking into the field and leaving it
    // (Enter) keeps every digit.
    let z = 0.312_345_678_9;
    h.get_by_label("station 1 z").set_value_accesskit(z);
    h.run_steps(2);
    h.get_by_label("station 1 z").click();
    h.run_steps(2);
    h.key_press(Key::Enter);
    h.run_steps(2);
    assert_eq!(h.state().doc.rotors[0].stations[1].z, z);
    settle(&mut h);
}

enum Extreme {
    First,
    Last,
}

/// The centre of the first or last station row's "dup" button.
fn dup_button(h: &Harness<'_, WhirlApp>, which: Extreme) -> Pos2 {
    let all = h.get_all_by_label("dup");
    let by_top = |a: &egui_kittest::Node<'_>, b: &egui_kittest::Node<'_>| {
        a.rect().top().total_cmp(&b.rect().top())
    };
    match which {
        Extreme::First => all.min_by(by_top),
        Extreme::Last => all.max_by(by_top),
    }
    .expect("station rows have dup buttons")
    .rect()
    .center()
}

#[test]
fn editor_edits_that_used_to_leave_a_model_that_cannot_be_fixed_from_the_editor() {
    // Duplicating the last station: the station copied now starts an element to the copy,
    // and takes the section of the element before it (it had none: "needs od").
    let mut h = harness(solved(4000.0));
    settle(&mut h);
    let last = dup_button(&h, Extreme::Last);
    click(&mut h, last);
    settle(&mut h);
    let a = h.state();
    assert_eq!(a.doc.rotors[0].stations.len(), 8);
    assert!(a.model_error.is_none(), "{:?}", a.model_error);
    assert_eq!(a.doc.rotors[0].stations[6].od, Some(0.05));
    // Duplicating a rotor gives its stations new names (they are node names).
    h.get_by_label("Duplicate rotor").click();
    settle(&mut h);
    let a = h.state();
    assert_eq!(a.doc.rotors.len(), 2);
    assert!(a.model_error.is_none(), "{:?}", a.model_error);
}

#[test]
fn the_lowest_top_speed_is_solved_once_not_on_every_frame() {
    let mut h = harness(solved(4000.0));
    settle(&mut h);
    // 1 rpm comes back from rad/s as 0.9999999999999999, which the field clamped to 1 and
    // took for a new edit on every frame, cancelling each sweep before it was done.
    h.get_by_label("top speed").set_value_accesskit(1.0);
    settle(&mut h);
    h.run_steps(5);
    h.state_mut().wait_for_solver(SOLVE);
    h.run_steps(2);
    let a = h.state();
    let top = a
        .sweep
        .as_ref()
        .expect("a sweep")
        .settings
        .speeds
        .last()
        .copied();
    let want = SpeedUnit::Rpm.to_rad_s(1.0);
    assert!(
        top.is_some_and(|t| (t - want).abs() < 1e-12),
        "the shown sweep goes to {top:?} rad/s, not 1 rpm"
    );
    assert!(!a.solving(), "still solving after the sweep came back");
}

#[test]
fn the_first_forward_mode_may_be_partly_forward() {
    // On the flexible pedestals the lowest modes at 4000 rpm whirl partly backward and partly
    // forward: the first forward one is the lowest FW or FP mode, not the BP mode below it
    // (where a picker that knew only FW fell back to).
    let app = solved_model("flexible_pedestals.toml");
    let modes = &app.modes.as_ref().expect("modes").modes.modes;
    let forward =
        |m: &whirl_solver::analysis::Mode| !m.rigid_body && matches!(m.whirl.as_str(), "FW" | "FP");
    let k = whirl::app::first_forward(modes);
    assert!(
        forward(&modes[k]),
        "{} at {} rad/s",
        modes[k].whirl,
        modes[k].wd
    );
    assert!(!modes[..k].iter().any(forward));
    let first_elastic = modes.iter().position(|m| !m.rigid_body).expect("elastic");
    assert_ne!(k, first_elastic, "the model no longer shows the case");
}

#[test]
fn a_nan_read_from_a_file_stays_as_the_file_says() {
    let text = whirl::cli::DEFAULT_MODEL.replacen("kxx = 1e6", "kxx = nan", 1);
    assert_ne!(text, whirl::cli::DEFAULT_MODEL, "the model has kxx = 1e6");
    let doc = whirl_solver::model::parse_document(&text, "nan.toml").expect("parses");
    let mut app = WhirlApp::new(doc, None, Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    let a = h.state();
    // Showing the editor turned it into +inf before, a new edit on every frame.
    assert!(kxx(a).is_nan(), "kxx is {}", kxx(a));
    assert!(!a.dirty(), "showing the model changed it");
    let e = a.model_error.as_ref().expect("a NaN stiffness is an error");
    assert!(e.to_string().contains("NaN"), "{e}");
}

#[test]
fn duplicating_a_station_keeps_the_bearings_on_their_stations() {
    let doc = whirl_solver::model::parse_document(PLAIN_MODEL, "plain.toml").expect("parses");
    let mut app = WhirlApp::new(doc, None, Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    // The right bearing sits on "r.3", the fourth station's default name, at z = 0.9.
    let top = dup_button(&h, Extreme::First);
    click(&mut h, top);
    settle(&mut h);
    let a = h.state();
    let stations = &a.doc.rotors[0].stations;
    assert_eq!(stations.len(), 5);
    let right = &a.doc.bearings[1].node;
    let at = stations
        .iter()
        .find(|s| s.name.as_deref() == Some(right.as_str()))
        .expect("the right bearing's station");
    assert_eq!(at.z, 0.9, "the bearing moved to another station");
    assert!(a.model_error.is_none(), "{:?}", a.model_error);
    // The copy has a name of its own.
    let names: std::collections::HashSet<_> = stations.iter().map(|s| s.name.clone()).collect();
    assert_eq!(names.len(), 5, "{names:?}");
}

#[test]
fn a_view_exported_from_the_window_is_drawn_as_the_window_shows_it() {
    use whirl::render::{Look, Request, solved_app};
    let doc =
        whirl_solver::model::parse_document(whirl::cli::DEFAULT_MODEL, "built-in").expect("parses");
    let mut req = Request::new(doc);
    req.view = View::Mode;
    req.mode = Some(10);
    // Without the window's settings, 8 modes: there is no mode 10.
    assert!(solved_app(&req).is_err());
    let app = WhirlApp::with_default_model(Arc::new(|| {}));
    let mut settings = app.settings.clone();
    settings.modes = 12;
    req.look = Some(Look {
        settings: settings.clone(),
        unit: SpeedUnit::Hz,
        nc2o_step: 3,
        selection: None,
        operating: Some((100.0, 200.0)),
        by_log_dec: true,
        camera: app.camera,
        anim: app.anim,
    });
    let shown = solved_app(&req).expect("the window's 12 modes have a mode 10");
    assert_eq!(shown.selected_mode, 10);
    assert_eq!(shown.settings, settings);
    assert_eq!(shown.unit, SpeedUnit::Hz);
    assert_eq!(shown.nc2o_step, 3);
    assert_eq!(shown.operating, Some((100.0, 200.0)));
    assert!(shown.by_log_dec);
}

#[test]
fn the_rendered_window_names_the_file_it_shows() {
    use whirl::render::{Request, solved_app};
    let file = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/models/friswell_5_9_9.toml"
    ));
    let text = std::fs::read_to_string(file).expect("the shipped model");
    let doc = whirl_solver::model::parse_document(&text, "friswell_5_9_9.toml").expect("parses");
    let mut req = Request::new(doc);
    req.path = Some(file.to_owned());
    let mut h = harness(solved_app(&req).expect("solves"));
    h.run_steps(2);
    // The menu bar names the file, not the built-in model.
    h.get_by_label(&file.display().to_string());
    assert!(
        h.query_by_label_contains("built in").is_none(),
        "the built-in model's name is shown for another file"
    );
}

#[test]
fn recovered_work_belongs_to_the_file_it_was_made_from() {
    use whirl::app::Recovery;
    let dir = std::env::temp_dir().join(format!("whirl-recovery-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let model = dir.join("rotor.toml");
    std::fs::write(&model, whirl::cli::DEFAULT_MODEL).expect("write");
    let rec = dir.join("recovery.toml");

    // The app editing rotor.toml autosaves its unsaved edit with the file's name.
    let doc = whirl_solver::model::parse_document(whirl::cli::DEFAULT_MODEL, "rotor.toml")
        .expect("parses");
    let mut app = WhirlApp::new(doc.clone(), Some(model.clone()), Arc::new(|| {}));
    app.autosave = Some(rec.clone());
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    let k0 = kxx(h.state());
    h.get_by_label("bearing 0 kxx")
        .set_value_accesskit(3.0 * k0);
    h.run_steps(2);
    let r = Recovery::read(&rec).expect("unsaved work in the recovery file");
    assert_eq!(r.source.as_deref(), Some(model.as_path()));

    // A later start on another (untitled) model restores it as rotor.toml's, unsaved.
    let mut other = WhirlApp::new(doc.clone(), None, Arc::new(|| {}));
    other.restore(r);
    assert_eq!(other.path.as_deref(), Some(model.as_path()));
    assert!(other.dirty());
    assert_eq!(kxx(&other), 3.0 * k0);

    // Saving leaves nothing to recover.
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run_steps(2);
    assert!(!h.state().dirty());
    assert!(Recovery::read(&rec).is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_that_reads_but_does_not_build_opens_with_the_error_at_its_field() {
    let mut h = harness(WhirlApp::with_default_model(Arc::new(|| {})));
    settle(&mut h);
    let dir = std::env::temp_dir().join(format!("whirl-open-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("typo.toml");
    // The right bearing names a station that does not exist: the file reads, the model
    // does not build. The user opens it to fix it.
    let text = PLAIN_MODEL.replace("node = \"r.3\"", "node = \"r.33\"");
    std::fs::write(&path, text).expect("write");
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(path.clone())));
    settle(&mut h);
    let a = h.state();
    assert_eq!(a.path.as_deref(), Some(path.as_path()));
    assert_eq!(a.doc.bearings[1].node, "r.33");
    let e = a.model_error.as_ref().expect("the build error");
    assert_eq!(e.path.to_string(), "bearings[1].node", "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_editor_hides_and_a_pane_is_maximised_from_the_keyboard() {
    // E hides the editor panel and the Campbell widens into the room it leaves; M over the
    // Campbell draws it alone over the whole central area, Esc brings the four panes back.
    let (mut h, _, _) = still_and_solved();
    let width = |h: &Harness<'_, WhirlApp>| h.state().campbell_rect.expect("drawn").width();
    let four = width(&h);
    assert!(h.query_by_label("Top speed").is_some());
    assert!(h.query_by_label("Modes at 4000 rpm").is_some());
    h.key_press(Key::E);
    h.run_steps(3);
    assert!(!h.state().editor_shown);
    assert!(
        h.query_by_label("Top speed").is_none(),
        "the editor is gone"
    );
    let wide = width(&h);
    assert!(wide > four * 1.2, "{wide} px against {four} px");
    let over = h.state().campbell_rect.expect("drawn").center();
    h.hover_at(over);
    h.key_press(Key::M);
    h.run_steps(3);
    assert_eq!(h.state().maximised, Some(whirl::app::Pane::Campbell));
    let alone = width(&h);
    assert!(alone > wide * 1.4, "{alone} px against {wide} px");
    assert!(
        h.query_by_label("Modes at 4000 rpm").is_none(),
        "the table is not drawn"
    );
    h.key_press(Key::Escape);
    h.key_press(Key::E);
    h.run_steps(3);
    assert_eq!(h.state().maximised, None);
    assert!((width(&h) - four).abs() < 1.0);
}

#[test]
fn the_bode_plot_shades_where_the_rotor_is_unstable() {
    // The internal-damping Jeffcott rotor with an unbalance goes unstable at
    // ω_n(1 + c_e/c_i) = 316.23 · 1.5 = 474.3 rad/s (SPEC §2): the amplitude plot is tinted from
    // there to the top speed of 1000 rad/s, and not below.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/models/jeffcott_internal_damping.toml");
    let text = std::fs::read_to_string(&path).expect("model")
        + "\n[[unbalances]]\nat = \"disk\"\nmass = 0.001\nradius = 0.1\nphase_deg = 0.0\n";
    let doc = whirl_solver::model::parse_document(&text, "jid_u.toml").expect("parses");
    let mut app = WhirlApp::new(doc, None, Arc::new(|| {}));
    app.anim.playing = false;
    app.settings.speeds = (0..=50).map(|i| 20.0 * i as f64).collect();
    app.resolve();
    app.wait_for_solver(SOLVE);
    let img = rendered(&mut app, View::Bode, [800, 500]);
    let rect = app.response_rect.expect("drawn");
    let top_half = egui::Rect::from_min_max(rect.min, egui::pos2(rect.right(), rect.center().y));
    let area = whirl::plots::plot_area(top_half);
    let onset = 316.227_766 * 1.5;
    let x_of = |w: f64| area.left() + (w / 1000.0) as f32 * area.width();
    // A background pixel of the plot (no curve, no grid line) at mid-height of the axes.
    let tinted = |x: f32| {
        let y = (area.top() + 0.3 * area.height()) as u32;
        let c = img.get_pixel(x as u32, y).0;
        c[0] as i32 - c[2] as i32 > 8
    };
    for w in [100.0, 300.0, 0.97 * onset] {
        assert!(!tinted(x_of(w) + 3.0), "tinted at {w} rad/s");
    }
    for w in [1.03 * onset, 700.0, 950.0] {
        assert!(tinted(x_of(w) + 3.0), "not tinted at {w} rad/s");
    }
}

#[test]
fn a_harmonic_balance_jump_is_drawn_as_a_drop_at_its_speed() {
    // Zu & Ji's cubic bearings: the sweep down jumps between two neighbouring speeds. The jump is
    // drawn as a dashed drop at their midpoint spanning both branches' amplitudes, not as a
    // sloped segment (which crossed that column over a few pixels only).
    let mut app = solved_model("zu_ji_cubic.toml");
    app.settings.speeds = (0..=50).map(|i| 6.0 * i as f64).collect();
    app.resolve();
    app.wait_for_solver(SOLVE);
    let size = [800u32, 500];
    let img = rendered(&mut app, View::Harmonic, size);
    let ex = app.extras.clone().expect("extras");
    let [up, down] = ex.harmonic.clone().expect("harmonic balance");
    let (s, a, jumps) = &down;
    let &(lo, hi) = jumps.first().expect("the sweep down jumps");
    let i = s
        .iter()
        .position(|v| *v == hi)
        .expect("jump speed in the sweep");
    let area = whirl::plots::plot_area(egui::Rect::from_min_size(
        egui::Pos2::ZERO,
        egui::vec2(size[0] as f32, size[1] as f32),
    ));
    let top = up.1.iter().chain(a).copied().fold(0.0, f64::max);
    let x0 = up.0[0];
    let x1 = *up.0.last().expect("speeds");
    let x = area.left() + ((0.5 * (lo + hi) - x0) / (x1 - x0)) as f32 * area.width();
    let y_of = |v: f64| area.bottom() - (v / (1.1 * top)) as f32 * area.height();
    let (ya, yb) = (y_of(a[i - 1]), y_of(a[i]));
    let (y0, y1) = (ya.min(yb) as u32 + 3, ya.max(yb) as u32 - 3);
    let column = |x: u32| {
        (y0..y1)
            .filter(|&y| near(img.get_pixel(x, y).0, palette::BACKWARD, 60))
            .count()
    };
    let best = (x as u32 - 1..=x as u32 + 1).map(column).max().unwrap_or(0);
    assert!(
        best as f32 >= 0.4 * (y1 - y0) as f32,
        "{best} of {} px between {:.2e} and {:.2e} m at x = {x:.1}",
        y1 - y0,
        a[i - 1],
        a[i]
    );
}

#[test]
fn axial_and_torsional_critical_speeds_are_kept_apart_from_the_unbalance_ones() {
    // 5.9.1's torsional mode crosses 1X: an unbalance does not excite it, so the header's 1X
    // list leaves it out and counts it apart. A torsional mode does not change with speed, so
    // its 1X critical speed is its natural frequency (the tracked TR curve's).
    let (h, _, sweep) = still_and_solved();
    let tr = sweep
        .criticals
        .iter()
        .find(|c| c.whirl == whirl_solver::analysis::Whirl::Tr)
        .expect("the torsional 1X critical speed");
    let wn = sweep
        .campbell
        .curves
        .iter()
        .find(|c| c.points[0].whirl == whirl_solver::analysis::Whirl::Tr && c.points[0].wd > 1.0)
        .expect("the torsional curve")
        .points[0]
        .wd;
    assert!((tr.speed - wn).abs() < 1e-6 * wn, "{} vs {wn}", tr.speed);
    let tr_rpm = format!("{:.0}", SpeedUnit::Rpm.from_rad_s(tr.speed));
    let list = h.get_by_label_contains("1X critical:");
    let node = list.accesskit_node();
    let text = node.value().or(node.label()).unwrap_or_default();
    assert!(!text.contains(&tr_rpm), "{text}");
    assert!(text.contains("825") && text.contains("5379"), "{text}");
    h.get_by_label("· 1 axial/torsional");
}

/// Opening a model of geared shafts adds each shaft's own 1X order (its speed ratio) to the
/// orders; orders the user typed stay as typed through later edits, and orders left at the
/// model's own follow an edited speed ratio.
#[test]
fn a_geared_shaft_brings_its_own_1x_order() {
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    assert_eq!(h.state().settings.orders, vec![1.0]);
    h.state_mut().open(&shipped("two_rotor_gearbox.toml"));
    settle(&mut h);
    let ratio = h.state().doc.rotors[1].speed_ratio;
    assert_ne!(ratio, 1.0);
    assert_eq!(h.state().settings.orders, vec![1.0, ratio]);
    let field = h.get_by_label("orders").accesskit_node();
    assert_eq!(field.value().unwrap_or_default(), format!("1, {ratio}"));
    // The output shaft's 1X critical speeds: every crossing of a curve with the order-β line
    // is a root of the synchronous problem at order β (SPEC §6), to 0.1 %.
    let sweep = h.state().sweep.clone().expect("a sweep");
    let on_beta: Vec<_> = sweep
        .crossings
        .iter()
        .filter(|c| c.order == ratio)
        .collect();
    assert!(!on_beta.is_empty());
    for x in on_beta {
        let near = sweep
            .criticals
            .iter()
            .filter(|c| c.order == ratio)
            .map(|c| (c.speed - x.speed).abs() / c.speed)
            .fold(f64::INFINITY, f64::min);
        assert!(near < 1e-3, "crossing at {} rad/s: {near:.2e}", x.speed);
    }

    // Orders left at the model's own follow its speed ratio.
    let before = h.state().doc.clone();
    h.state_mut().doc.rotors[1].speed_ratio = 3.0;
    h.state_mut().resolve();
    settle(&mut h);
    assert_eq!(h.state().settings.orders, vec![1.0, 3.0]);
    // Orders the user typed stay.
    h.get_by_label("orders").set_text_value_accesskit("1, 2");
    settle(&mut h);
    assert_eq!(h.state().settings.orders, vec![1.0, 2.0]);
    h.state_mut().doc = before;
    h.state_mut().resolve();
    settle(&mut h);
    assert_eq!(h.state().settings.orders, vec![1.0, 2.0]);
}

/// With shafts at different speeds the header lists each shaft's own 1X critical speeds: the
/// crossings of its speed-ratio order line by its own modes. The gearbox's shafts are not
/// coupled (no mesh stiffness), so the reference is each shaft modelled alone on its own
/// bearings: every value listed is a critical speed of that shaft alone at its order, none is
/// the other shaft's, and every crossing of that order by a mode of the shaft alone is listed.
#[test]
fn each_geared_shaft_lists_its_own_1x_critical_speeds() {
    use whirl_solver::analysis::{self, Whirl};
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    h.state_mut().open(&shipped("two_rotor_gearbox.toml"));
    settle(&mut h);
    let sweep = h.state().sweep.clone().expect("a sweep");
    let node = h.get_by_label_contains("1X critical ·").accesskit_node();
    let text = node.value().or(node.label()).unwrap_or_default();
    let top = 10_000.0 * std::f64::consts::PI / 30.0;
    let (doc, _) = whirl_solver::model::load_file(&shipped("two_rotor_gearbox.toml")).unwrap();
    // The critical speeds (rpm) of one shaft alone at its own order.
    let alone = |name: &str, prefix: &str| {
        let mut d = doc.clone();
        d.rotors.retain(|r| r.name == name);
        d.bearings.retain(|b| b.node.starts_with(prefix));
        let order = d.rotors[0].speed_ratio;
        let model = whirl_solver::model::FeModel::from_document(&d).unwrap();
        let system = whirl_solver::assembly::System::assemble(&model);
        let crit = analysis::critical_speeds(&model, &system, &[order], top).unwrap();
        let rpm: Vec<f64> = crit
            .iter()
            .filter(|c| !matches!(c.whirl, Whirl::Ax | Whirl::Tr))
            .map(|c| SpeedUnit::Rpm.from_rad_s(c.speed))
            .collect();
        (order, rpm)
    };
    let shafts = [alone("input", "in."), alone("output", "out.")];
    let listed = |name: &str| -> Vec<f64> {
        let part = text
            .split(" · ")
            .find_map(|p| p.strip_prefix(name))
            .unwrap_or_else(|| panic!("no list for {name}: {text}"));
        let part = part.split(':').nth(1).unwrap_or_default();
        part.split(',')
            .filter_map(|v| v.trim().trim_end_matches(" rpm").parse().ok())
            .collect()
    };
    let near = |v: f64, list: &[f64]| list.iter().any(|r| (r - v).abs() <= 0.51);
    for (k, name) in ["input", "output"].into_iter().enumerate() {
        let (order, own) = &shafts[k];
        let (_, other) = &shafts[1 - k];
        let got = listed(name);
        assert!(got.len() >= 2, "{name}: {got:?} in {text}");
        for v in &got {
            assert!(
                near(*v, own),
                "{name}: {v} rpm is no root of it alone {own:?}"
            );
            assert!(!near(*v, other), "{name}: {v} rpm is the other shaft's");
        }
        // Every crossing of this shaft's order by one of its own modes is in the list.
        for x in sweep.crossings.iter().filter(|x| x.order == *order) {
            let rpm = SpeedUnit::Rpm.from_rad_s(x.speed);
            let mine = own.iter().any(|r| (r - rpm).abs() < 1e-3 * r);
            if mine && x.whirl.is_lateral() {
                assert!(
                    got.iter().any(|v| (v - rpm).abs() < 1e-3 * rpm + 0.5),
                    "{name}: crossing at {rpm:.1} rpm not listed in {text}"
                );
            }
        }
    }
}

/// The analysis settings live in the model file: opening Zu & Ji's model sweeps its
/// `[analysis]` range (60–300 rad/s, the paper's) and shows its modes inside it; a change in the
/// Analysis panel is an edit of that section (saved with the model, undone as one, which brings
/// the file's settings back); a model without the section gets the defaults again.
#[test]
fn analysis_settings_are_kept_in_the_model_file() {
    let mut app = WhirlApp::with_default_model(Arc::new(|| {}));
    app.anim.playing = false;
    let mut h = harness(app);
    settle(&mut h);
    let defaults = h.state().settings.clone();
    h.state_mut().open(&shipped("zu_ji_cubic.toml"));
    settle(&mut h);
    let a = h.state();
    let s = &a.settings.speeds;
    assert_eq!((s[0], *s.last().unwrap()), (60.0, 300.0));
    assert_eq!(s.len(), defaults.speeds.len());
    assert!((60.0..=300.0).contains(&a.mode_speed), "{}", a.mode_speed);
    let sweep = a.sweep.clone().expect("a sweep");
    assert_eq!(sweep.settings.speeds, *s);
    assert!(!a.dirty(), "opening is no edit");

    // 3000 rpm typed as the top speed: the sweep runs 60 rad/s to 3000 rpm, the section says so.
    h.get_by_label("top speed").set_value_accesskit(3000.0);
    settle(&mut h);
    let top = SpeedUnit::Rpm.to_rad_s(3000.0);
    let a = h.state();
    let got = a.doc.analysis.speed_range.expect("a range in the section");
    assert_eq!(got[0], 60.0);
    assert!((got[1] - top).abs() < 1e-9 * top, "{got:?}");
    assert_eq!(a.doc.analysis.speed_count, Some(defaults.speeds.len()));
    assert!(a.dirty());
    let solved = a.sweep.as_ref().expect("a sweep").settings.speeds.clone();
    assert!((solved.last().unwrap() - top).abs() < 1e-9 * top);
    // Saved with the model, and read back the same.
    let dir = std::env::temp_dir().join(format!("whirl-analysis-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("zuji.toml");
    h.state_mut().save_to(&file).expect("saved");
    let (back, _) = whirl_solver::model::load_file(&file).unwrap();
    assert_eq!(back.analysis, h.state().doc.analysis);
    // Undo: the file's range again, in the settings too.
    h.state_mut().undo();
    settle(&mut h);
    let a = h.state();
    assert_eq!(a.doc.analysis.speed_range, Some([60.0, 300.0]));
    assert_eq!(*a.settings.speeds.last().unwrap(), 300.0);
    // A model without the section: the defaults.
    h.state_mut().open(&shipped("friswell_5_9_1.toml"));
    settle(&mut h);
    assert_eq!(h.state().settings.speeds, defaults.speeds);
    assert_eq!(h.state().settings.modes, defaults.modes);
}

/// The undamped critical speed map tab: ten stiffnesses a decade from two decades below the
/// bearings' decade (Friswell 5.9.1: 1 MN/m) to two above it, and where the bearings' line crosses the
/// map lie the model's own 1X critical speeds: 5.9.1 is undamped and its two bearings are
/// isotropic and equal, so the map at 1 MN/m equals the lowest four lateral critical speeds of
/// the sweep (to 1e-9). The view draws.
#[test]
fn the_ucs_tab_maps_critical_speeds_against_bearing_stiffness() {
    let app = solved(4000.0);
    let ex = app.extras.clone().expect("extras");
    let sweep = app.sweep.clone().expect("a sweep");
    let map = ex.ucs.clone().expect("a map");
    let (k0, k1) = (map.stiffness[0], *map.stiffness.last().unwrap());
    assert!(
        (k0 / 1e4 - 1.0).abs() < 1e-9 && (k1 / 1e9 - 1.0).abs() < 1e-9,
        "{k0} {k1}"
    );
    assert_eq!(map.stiffness.len(), 51);
    let i = map
        .stiffness
        .iter()
        .position(|&k| (k / 1e6 - 1.0).abs() < 1e-9)
        .expect("1 MN/m on the grid");
    let own: Vec<f64> = sweep
        .criticals
        .iter()
        .filter(|c| c.order == 1.0 && c.whirl.is_lateral())
        .map(|c| c.speed)
        .take(4)
        .collect();
    assert_eq!(own.len(), 4, "{own:?}");
    for (r, w) in own.iter().enumerate() {
        let m = map.critical_speeds[i][r];
        assert!(
            (m - w).abs() < 1e-9 * w,
            "critical {w} rad/s against the map's {m}"
        );
    }
    let mut app = app;
    let img = rendered(&mut app, View::Ucs, [800, 500]);
    let blue = [30.0 / 255.0, 60.0 / 255.0, 150.0 / 255.0, 1.0];
    assert!(
        count(&img, blue) > 200,
        "the first critical-speed line is drawn"
    );
    // Both bearings stand at 1 MN/m: their lines share a column, and each colour shows along
    // it (the second used to hide the first), below the key at the top. A line 1.5 px wide
    // is blended with the background at its edges, hence the wider tolerance.
    for (name, rgb) in [
        ("left", [220.0, 110.0, 20.0]),
        ("right", [40.0, 150.0, 60.0]),
    ] {
        let c = [rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0, 1.0];
        let below = img
            .enumerate_pixels()
            .filter(|(_, y, p)| *y > 250 && near(p.0, c, 60))
            .count();
        assert!(
            below > 40,
            "the {name} bearing's line shows ({below} pixels)"
        );
    }
}
