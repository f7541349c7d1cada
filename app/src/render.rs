//! `whirl render`: a view of the app drawn off-screen after a full solve, to PNG or (the whirl
//! animation over one period) to an animated GIF.

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use image::RgbaImage;
use whirl_solver::model::Document;

use crate::app::{Animation, Selection, View, WhirlApp, first_forward};
use crate::gpu::Camera;
use crate::offscreen::Offscreen;
use crate::worker::Settings;
use whirl_solver::units::SpeedUnit;

/// Why a render failed.
#[derive(Debug, Clone, PartialEq)]
pub enum RenderError {
    /// The model or an argument is at fault (exit status 2).
    User(String),
    /// No adapter, a GPU or file error (exit status 1).
    Failed(String),
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::User(m) | RenderError::Failed(m) => f.write_str(m),
        }
    }
}

/// What to render.
#[derive(Debug, Clone)]
pub struct Request {
    /// The model.
    pub doc: Document,
    /// The file the model came from, named in the window's menu bar (the built-in model's
    /// name when None).
    pub path: Option<std::path::PathBuf>,
    /// Which view.
    pub view: View,
    /// Speed of the mode shown, rad/s.
    pub speed: Option<f64>,
    /// Mode index at that speed.
    pub mode: Option<usize>,
    /// Phase, fraction of a period.
    pub phase: f64,
    /// Pixels.
    pub size: [u32; 2],
    /// GIF frames over one period.
    pub frames: Option<usize>,
    /// Top speed of the sweep, rad/s, when given (else the model's `analysis.speed_range`, else
    /// the workbench's default).
    pub max_speed: Option<f64>,
    /// The sweep's speeds (rad/s), when they are given (a Nastran deck's CAMPBLL list) rather
    /// than spread evenly up to `max_speed`.
    pub speeds: Option<Vec<f64>>,
    /// How the window shows its views, when the export comes from the window: the picture
    /// is then the one on screen (its sweep, units, camera, NC2O step and selection).
    pub look: Option<Look>,
}

/// What the window's views are drawn with besides the model.
#[derive(Debug, Clone)]
pub struct Look {
    /// The analysis settings (speeds, tracked modes, orders).
    pub settings: Settings,
    /// The speed unit of the plots.
    pub unit: SpeedUnit,
    /// The NC2O step shown.
    pub nc2o_step: usize,
    /// The selected Campbell point.
    pub selection: Option<Selection>,
    /// The operating speed range shaded, rad/s.
    pub operating: Option<(f64, f64)>,
    /// Campbell curves coloured by log dec.
    pub by_log_dec: bool,
    /// The 3D view's camera.
    pub camera: Camera,
    /// Amplitude scale, orbits and ghost of the 3D view (it is drawn still).
    pub anim: Animation,
}

impl Request {
    /// Defaults: the whole window at 1280×720, 0–10 000 rpm.
    pub fn new(doc: Document) -> Self {
        Self {
            doc,
            path: None,
            view: View::App,
            speed: None,
            mode: None,
            phase: 0.0,
            size: [1280, 720],
            frames: None,
            max_speed: None,
            speeds: None,
            look: None,
        }
    }
}

/// The app solved for a request, ready to draw (no window; the solver thread still does the
/// solving).
pub fn solved_app(req: &Request) -> Result<WhirlApp, RenderError> {
    let mut app = WhirlApp::new(req.doc.clone(), req.path.clone(), Arc::new(|| {}));
    app.anim.playing = false;
    if let Some(look) = &req.look {
        app.settings = look.settings.clone();
        app.set_orders(look.settings.orders.clone());
        app.unit = look.unit;
        app.operating = look.operating;
        app.by_log_dec = look.by_log_dec;
        app.camera = look.camera;
        app.anim = Animation {
            playing: false,
            ..look.anim
        };
    } else if let Some(s) = &req.speeds {
        app.settings.speeds = s.clone();
    } else if let Some(top) = req.max_speed {
        let n = app.settings.speeds.len();
        app.settings.speeds = whirl_solver::units::even_speeds(0.0, top, n);
    }
    if let Some(s) = req.speed {
        app.mode_speed = s;
    }
    app.resolve();
    app.wait_for_solver(Duration::from_secs(300));
    if let Some(e) = &app.model_error {
        return Err(RenderError::User(format!("model error: {e}")));
    }
    if let Some(e) = &app.solve_error {
        return Err(RenderError::Failed(e.clone()));
    }
    let count = app.modes.as_ref().map_or(0, |m| m.modes.modes.len());
    match req.mode {
        Some(m) if m >= count => {
            return Err(RenderError::User(format!(
                "--mode {}: there are {count} modes at this speed (1 to {count})",
                m + 1
            )));
        }
        Some(m) => app.selected_mode = m,
        None => {
            if let Some(ms) = &app.modes {
                app.selected_mode = first_forward(&ms.modes.modes);
            }
        }
    }
    app.anim.phase = req.phase * std::f64::consts::TAU;
    if let (Some(look), Some(sw)) = (&req.look, &app.sweep) {
        // The same model and settings give the same sweep: the window's indices hold.
        app.nc2o_step = look.nc2o_step.min(sw.campbell.nc2o.len().saturating_sub(1));
        app.selection = look.selection.filter(|s| {
            sw.campbell
                .curves
                .get(s.curve)
                .is_some_and(|c| s.point < c.points.len())
        });
    }
    Ok(app)
}

/// Renders the request's view of a solved app.
pub fn draw(off: &mut Offscreen, app: &mut WhirlApp, req: &Request) -> Result<RgbaImage, String> {
    let view = req.view;
    off.render(req.size, |ui| app.show_view(ui, view))
}

/// Renders to `out` (PNG, or GIF when `req.frames` is set); returns a note with the timing.
pub fn render_file(req: &Request, out: &Path) -> Result<String, RenderError> {
    let start = Instant::now();
    let mut app = solved_app(req)?;
    let mut off = Offscreen::new().map_err(RenderError::Failed)?;
    let shown = |e: image::ImageError| RenderError::Failed(format!("{}: {e}", out.display()));
    let failed = RenderError::Failed;
    match req.frames {
        None => {
            let img = draw(&mut off, &mut app, req).map_err(failed)?;
            img.save(out).map_err(shown)?;
        }
        Some(n) => {
            use image::codecs::gif::{GifEncoder, Repeat};
            let file = std::fs::File::create(out)
                .map_err(|e| RenderError::Failed(format!("{}: {e}", out.display())))?;
            let mut enc = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
            enc.set_repeat(Repeat::Infinite).map_err(shown)?;
            for k in 0..n {
                app.anim.phase = std::f64::consts::TAU * (req.phase + k as f64 / n as f64);
                let img = draw(&mut off, &mut app, req).map_err(failed)?;
                let frame = image::Frame::from_parts(
                    img,
                    0,
                    0,
                    image::Delay::from_saturating_duration(Duration::from_millis(40)),
                );
                enc.encode_frame(frame).map_err(shown)?;
            }
        }
    }
    Ok(format!(
        "{:.2} s on {}",
        start.elapsed().as_secs_f64(),
        off.adapter()
    ))
}
