//! The workbench: model editor, background solver, 3D whirl view, Campbell, stability and NC2O
//! views and the mode table, in one egui UI that the window, the off-screen renderer and the
//! tests all drive through [`WhirlApp::ui`].

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};

use egui::{Color32, Key, KeyboardShortcut, Modifiers, RichText, Ui};
use web_time::{Duration, Instant};
use whirl_solver::analysis::Mode;
use whirl_solver::model::document::AnalysisSpec;
use whirl_solver::model::{Document, ModelError, parse_document};
use whirl_solver::units::SpeedUnit;

use crate::editor::Editor;
use crate::gpu::{Camera, SceneCallback};
use crate::plots::{self, CampbellStyle, freq_label, unit_label};
use crate::scene::{self, SceneOptions, palette};
use crate::worker::{Job, ModesAt, Reply, Settings, Sweep, Worker};

use crate::cli::DEFAULT_MODEL;

/// Speed the modes are first shown at: 4000 rpm, where the forward and backward modes of the
/// built-in model are well apart.
pub const DEFAULT_MODE_SPEED: f64 = 4000.0 * std::f64::consts::PI / 30.0;

/// The built-in model's display name.
pub const DEFAULT_NAME: &str = "friswell_5_9_1.toml (built in)";

/// The four panes of the central area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pane {
    /// Top left: the 3D view.
    Mode,
    /// Top right: the mode table.
    Table,
    /// Bottom left: the Campbell diagram.
    Campbell,
    /// Bottom right: stability, NC2O, response and run-up tabs.
    Tabs,
}

impl Pane {
    const ALL: [Pane; 4] = [Pane::Mode, Pane::Table, Pane::Campbell, Pane::Tabs];

    fn name(self) -> &'static str {
        match self {
            Pane::Mode => "3D view",
            Pane::Table => "Mode table",
            Pane::Campbell => "Campbell diagram",
            Pane::Tabs => "Stability, NC2O and response tabs",
        }
    }
}

/// The views the window shows, each of which renders on its own too.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// The 3D whirl animation of the selected mode.
    Mode,
    /// The Campbell diagram.
    Campbell,
    /// The NC2O matrix of a step.
    Nc2o,
    /// Log dec against speed.
    Stability,
    /// The mode table.
    Table,
    /// Unbalance response, amplitude and phase against speed.
    Bode,
    /// Unbalance response, polar plot.
    Polar,
    /// Unbalance orbits of every rotor node at the selected speed.
    Orbit,
    /// The deflected shape of the unbalance response at the selected speed.
    Shape,
    /// Run-up waterfall.
    Waterfall,
    /// Run-up time history.
    History,
    /// Harmonic-balance sweeps up and down.
    Harmonic,
    /// The undamped critical speed map.
    Ucs,
    /// The whole window.
    App,
}

impl View {
    /// From its command-line name.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "mode" => View::Mode,
            "campbell" => View::Campbell,
            "nc2o" => View::Nc2o,
            "stability" => View::Stability,
            "table" => View::Table,
            "bode" => View::Bode,
            "polar" => View::Polar,
            "orbit" => View::Orbit,
            "shape" => View::Shape,
            "waterfall" => View::Waterfall,
            "history" => View::History,
            "harmonic" => View::Harmonic,
            "ucs" => View::Ucs,
            "app" => View::App,
            _ => return None,
        })
    }
}

/// The selected mode: a point of a Campbell curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection {
    /// Curve id.
    pub curve: usize,
    /// Point index on the curve.
    pub point: usize,
}

/// Animation state of the 3D view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Animation {
    /// Running.
    pub playing: bool,
    /// Phase θ, rad.
    pub phase: f64,
    /// Whirl periods per second shown.
    pub rate: f64,
    /// Largest deflection as a fraction of the model length.
    pub amplitude: f64,
    /// Draw the orbits.
    pub orbits: bool,
    /// Draw the undeformed shape.
    pub ghost: bool,
}

impl Default for Animation {
    fn default() -> Self {
        Self {
            playing: true,
            phase: 0.0,
            rate: 0.5,
            amplitude: 0.12,
            orbits: true,
            ghost: true,
        }
    }
}

/// Files picked in a dialog (dialogs run on their own thread, or as a browser's promise).
/// A browser makes only `OpenText`; only a browser makes it.
#[allow(dead_code)]
enum Picked {
    Open(PathBuf),
    /// A file the browser read for us: its name and its text.
    OpenText(String, String),
    SaveAs(PathBuf),
    Export(PathBuf, ExportKind),
    ViewPng(PathBuf, View),
    /// The model as a Nastran deck (`true`) or a ROSS file.
    ExportModel(PathBuf, bool),
}

/// A model to open once the unsaved changes of the open one are saved or discarded.
#[derive(Clone, Debug)]
enum Opening {
    /// A file on disk: a whirl/1 model, a Nastran deck or a ROSS file.
    File(PathBuf),
    /// A file a browser read for us: its name and its text.
    Text(String, String),
    /// One of the shipped example models: its name and its text.
    Example(&'static str, &'static str),
}

impl Opening {
    fn name(&self) -> String {
        match self {
            Opening::File(p) => p.display().to_string(),
            Opening::Text(name, _) => name.clone(),
            Opening::Example(name, _) => name.to_string(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum ExportKind {
    CampbellCsv,
    CampbellJson,
    ModesCsv,
}

impl ExportKind {
    /// Default file name and extension.
    fn file_name(self) -> (&'static str, &'static str) {
        match self {
            ExportKind::CampbellCsv => ("campbell.csv", "csv"),
            ExportKind::CampbellJson => ("campbell.json", "json"),
            ExportKind::ModesCsv => ("modes.csv", "csv"),
        }
    }
}

/// The whole application state.
pub struct WhirlApp {
    /// The model being edited.
    pub doc: Document,
    /// Where it was loaded from.
    pub path: Option<PathBuf>,
    /// The document as last saved or loaded.
    saved: Document,
    undo: Vec<Document>,
    redo: Vec<Document>,
    editing: bool,
    /// What to solve.
    pub settings: Settings,
    worker: Worker,
    /// Wakes the UI (a browser file read finished).
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    repaint: Arc<dyn Fn() + Send + Sync>,
    next_id: u64,
    sweep_id: u64,
    modes_id: u64,
    /// The last good sweep (kept while the model is invalid).
    pub sweep: Option<Arc<Sweep>>,
    /// The last modes at the selected speed.
    pub modes: Option<Arc<ModesAt>>,
    /// The last run-up and harmonic balance.
    pub extras: Option<Arc<crate::worker::Extras>>,
    extras_id: u64,
    /// The error of the last build.
    pub model_error: Option<ModelError>,
    /// The error of the last solve.
    pub solve_error: Option<String>,
    /// The selected Campbell point.
    pub selection: Option<Selection>,
    /// Speed the modes are shown at, rad/s.
    pub mode_speed: f64,
    /// Index into the modes of the selected one.
    pub selected_mode: usize,
    /// The user chose the mode (else the first forward one is shown).
    pub mode_picked: bool,
    /// Display unit.
    pub unit: SpeedUnit,
    /// Animation.
    pub anim: Animation,
    /// Camera of the 3D view.
    pub camera: Camera,
    /// Campbell colouring.
    pub by_log_dec: bool,
    /// NC2O step shown.
    pub nc2o_step: usize,
    /// Operating speed range, rad/s.
    pub operating: Option<(f64, f64)>,
    /// Recently opened files.
    pub recent: Vec<PathBuf>,
    /// Recovery file written after edits.
    pub autosave: Option<PathBuf>,
    last_autosave: Option<Instant>,
    autosaved: Option<Document>,
    /// Frames drawn so far.
    pub frames: u64,
    /// A slow-solve delay given to every sweep (tests; demos).
    pub solve_delay: Duration,
    /// Last status line.
    pub status: String,
    /// Where the 3D view was last drawn (tests project model points with it).
    pub scene_rect: Option<egui::Rect>,
    /// Where the Campbell diagram was last drawn.
    pub campbell_rect: Option<egui::Rect>,
    /// Where the stability diagram was last drawn.
    pub stability_rect: Option<egui::Rect>,
    /// Where the Bode plot was last drawn.
    pub response_rect: Option<egui::Rect>,
    confirm_discard: Option<Opening>,
    /// The document was replaced this frame by undo, redo, an open or a restore, which keep
    /// their own history: the end of the frame must not record it as an edit.
    replaced: bool,
    /// Quit once the Save-as dialog this prompt opened has saved the model.
    quit_after_save: bool,
    /// Close the window at the next frame (the model is saved).
    quit_now: bool,
    /// A window close waits on the unsaved-changes prompt.
    pub confirm_close: bool,
    allow_close: bool,
    /// Work found in the recovery file at start, offered back.
    pub recovery_offer: Option<Recovery>,
    renders: Option<Receiver<String>>,
    /// Excitation orders as typed.
    orders_text: String,
    /// Every shaft's own 1X order of the model as last solved (1, and each geared rotor's
    /// speed ratio): while the orders are these, they follow the model's rotors.
    shaft_orders: Vec<f64>,
    /// The settings a model without an `[analysis]` section gets (the defaults, or an imported
    /// deck's CAMPBLL speeds); the section's fields override them ([`Self::settings_from_doc`]).
    base_settings: Settings,
    dialogs: Option<Receiver<Picked>>,
    screenshots: Option<Receiver<Arc<egui::ColorImage>>>,
    right_tab: View,
    /// Whether the model editor's side panel is shown (E).
    pub editor_shown: bool,
    /// The pane drawn over the whole central area, if any (M over a pane, Esc back).
    pub maximised: Option<Pane>,
    last_time: Option<f64>,
    scene_cache: Option<(u64, Arc<scene::Mesh>)>,
    /// What the last import or model export could not carry over: (title, lines), shown in
    /// a window beside the model until closed.
    pub import_report: Option<(String, Vec<String>)>,
}

/// Fonts and style every context of the app uses (window, off-screen, tests).
pub fn setup_context(ctx: &egui::Context) {
    ctx.set_theme(egui::Theme::Light);
    ctx.all_styles_mut(|s| {
        s.spacing.item_spacing = egui::vec2(6.0, 4.0);
    });
}

impl WhirlApp {
    /// The app on a parsed document; `repaint` wakes the UI when a solve finishes.
    pub fn new(doc: Document, path: Option<PathBuf>, repaint: Arc<dyn Fn() + Send + Sync>) -> Self {
        let mut app = Self {
            saved: doc.clone(),
            doc,
            path,
            undo: Vec::new(),
            redo: Vec::new(),
            editing: false,
            settings: Settings::default(),
            worker: Worker::start(repaint.clone()),
            repaint,
            next_id: 0,
            sweep_id: 0,
            modes_id: 0,
            sweep: None,
            modes: None,
            extras: None,
            extras_id: 0,
            model_error: None,
            solve_error: None,
            selection: None,
            mode_speed: DEFAULT_MODE_SPEED,
            selected_mode: 0,
            mode_picked: false,
            unit: SpeedUnit::Rpm,
            anim: Animation::default(),
            camera: Camera::default(),
            by_log_dec: false,
            nc2o_step: 0,
            operating: None,
            recent: Vec::new(),
            autosave: None,
            last_autosave: None,
            autosaved: None,
            frames: 0,
            solve_delay: Duration::ZERO,
            status: String::new(),
            scene_rect: None,
            campbell_rect: None,
            stability_rect: None,
            response_rect: None,
            confirm_discard: None,
            replaced: false,
            quit_after_save: false,
            quit_now: false,
            confirm_close: false,
            import_report: None,
            allow_close: false,
            recovery_offer: None,
            renders: None,
            orders_text: "1".into(),
            shaft_orders: vec![1.0],
            base_settings: Settings::default(),
            dialogs: None,
            screenshots: None,
            right_tab: View::Stability,
            editor_shown: true,
            maximised: None,
            last_time: None,
            scene_cache: None,
        };
        app.settings_from_doc();
        app.mode_speed = app.default_mode_speed();
        app.resolve();
        app
    }

    /// The app on the built-in model.
    pub fn with_default_model(repaint: Arc<dyn Fn() + Send + Sync>) -> Self {
        let doc = parse_document(DEFAULT_MODEL, DEFAULT_NAME).expect("the built-in model parses");
        Self::new(doc, None, repaint)
    }

    /// Starts a new sweep and modes solve of the current document.
    pub fn resolve(&mut self) {
        // Orders the user has not changed from the model's shaft orders follow them: opening a
        // gearbox, or editing a rotor's speed ratio, adds (or moves) that shaft's 1X line.
        let shafts = self.doc.shaft_orders();
        if self.doc.analysis.orders.is_none()
            && self.settings.orders == self.shaft_orders
            && shafts != self.shaft_orders
        {
            self.set_orders(shafts.clone());
        }
        self.shaft_orders = shafts;
        self.next_id += 1;
        self.sweep_id = self.next_id;
        self.worker.submit(Job::Sweep {
            id: self.sweep_id,
            doc: Box::new(self.doc.clone()),
            settings: self.settings.clone(),
            delay: self.solve_delay,
        });
        self.request_modes();
        self.next_id += 1;
        self.extras_id = self.next_id;
        self.worker.submit(Job::Extras {
            id: self.extras_id,
            doc: Box::new(self.doc.clone()),
            settings: self.settings.clone(),
        });
    }

    /// Sets the excitation orders, and the Orders field to show them.
    pub fn set_orders(&mut self, orders: Vec<f64>) {
        self.orders_text = orders
            .iter()
            .map(|o| o.to_string())
            .collect::<Vec<_>>()
            .join(", ");
        self.settings.orders = orders;
    }

    fn request_modes(&mut self) {
        self.next_id += 1;
        self.modes_id = self.next_id;
        self.worker.submit(Job::Modes {
            id: self.modes_id,
            doc: Box::new(self.doc.clone()),
            speed: self.mode_speed,
            count: self.settings.modes.max(8),
        });
    }

    /// Blocks until the solver thread has answered everything (never called by the UI itself:
    /// for the off-screen renderer and tests).
    pub fn wait_for_solver(&mut self, timeout: Duration) {
        let replies = self.worker.wait_idle(timeout);
        for r in replies {
            self.accept(r);
        }
    }

    /// Whether a solve is queued or running.
    pub fn solving(&self) -> bool {
        self.worker.busy().is_some()
    }

    fn accept(&mut self, r: Reply) {
        match r {
            Reply::Sweep(s) if s.id == self.sweep_id => {
                self.model_error = None;
                self.solve_error = None;
                self.status = format!(
                    "solved {} speeds × {} curves in {:.0} ms",
                    s.campbell.speeds.len(),
                    s.campbell.curves.len(),
                    s.elapsed.as_secs_f64() * 1e3
                );
                self.nc2o_step = self.nc2o_step.min(s.campbell.nc2o.len().saturating_sub(1));
                self.selection = self
                    .selection
                    .and_then(|sel| self.carried_selection(sel, &s));
                if self.selection.is_none() {
                    self.mode_picked = false;
                }
                self.sweep = Some(Arc::new(*s));
            }
            Reply::Extras(e) if e.id == self.extras_id => {
                self.extras = Some(Arc::new(*e));
            }
            Reply::Modes(m) if m.id == self.modes_id => {
                self.modes = Some(Arc::new(*m));
                self.scene_cache = None;
                self.pick_selected_mode();
            }
            Reply::Invalid { id, error } if id == self.sweep_id || id == self.modes_id => {
                self.status = format!("model error: {error}");
                self.model_error = Some(error);
            }
            Reply::Failed { id, message }
                if id == self.sweep_id && message != "superseded" && message != "cancelled" =>
            {
                self.status = format!("solve failed: {message}");
                self.solve_error = Some(message);
            }
            Reply::Failed { id, message } if id == self.sweep_id && message == "cancelled" => {
                self.status = "sweep cancelled".into();
            }
            // The modes at the selected speed failed: the 3D view and the table would show
            // the previous model's modes as this one's.
            Reply::Failed { id, message } if id == self.modes_id && message != "superseded" => {
                self.status = format!("modes failed: {message}");
                self.solve_error = Some(message);
                self.modes = None;
                self.scene_cache = None;
            }
            _ => {}
        }
    }

    /// The selection carried into a new sweep: the point at the same speed on the curve whose
    /// frequency there is nearest the selected point's (a re-solve after an edit renumbers
    /// curves, and a new speed grid moves the points). None when the new sweep has no point
    /// at that speed.
    fn carried_selection(&self, sel: Selection, new: &Sweep) -> Option<Selection> {
        let old = self.sweep.as_ref()?;
        let pt = old.campbell.curves.get(sel.curve)?.points.get(sel.point)?;
        let tol = 1e-9 * pt.speed.abs().max(1.0);
        new.campbell
            .curves
            .iter()
            .enumerate()
            .filter_map(|(c, curve)| {
                let k = curve
                    .points
                    .iter()
                    .position(|q| (q.speed - pt.speed).abs() <= tol)?;
                Some((c, k, (curve.points[k].wd - pt.wd).abs()))
            })
            .min_by(|a, b| a.2.total_cmp(&b.2))
            .map(|(curve, point, _)| Selection { curve, point })
    }

    /// With a Campbell point selected, the mode at that speed nearest to its frequency.
    fn pick_selected_mode(&mut self) {
        let (Some(sel), Some(sw), Some(m)) = (self.selection, &self.sweep, &self.modes) else {
            if let Some(m) = &self.modes {
                self.selected_mode = self
                    .selected_mode
                    .min(m.modes.modes.len().saturating_sub(1));
                if self.selection.is_none() && !self.mode_picked {
                    self.selected_mode = first_forward(&m.modes.modes);
                }
            }
            return;
        };
        let Some(pt) = sw
            .campbell
            .curves
            .get(sel.curve)
            .and_then(|c| c.points.get(sel.point))
        else {
            return;
        };
        if (m.modes.omega_ref - pt.speed).abs() > 1e-9 * pt.speed.abs().max(1.0) {
            return;
        }
        let best = m
            .modes
            .modes
            .iter()
            .enumerate()
            .filter(|(_, md)| !md.rigid_body)
            .min_by(|a, b| {
                let da = (a.1.wd - pt.wd).abs()
                    + if a.1.whirl == pt.whirl {
                        0.0
                    } else {
                        1e-6 * pt.wd
                    };
                let db = (b.1.wd - pt.wd).abs()
                    + if b.1.whirl == pt.whirl {
                        0.0
                    } else {
                        1e-6 * pt.wd
                    };
                da.total_cmp(&db)
            })
            .map(|(i, _)| i);
        if let Some(i) = best {
            self.selected_mode = i;
        }
    }

    /// Selects a Campbell point: the 3D view then animates that mode at that speed.
    pub fn select(&mut self, curve: usize, point: usize) {
        let Some(pt) = self
            .sweep
            .as_ref()
            .and_then(|s| s.campbell.curves.get(curve))
            .and_then(|c| c.points.get(point))
            .cloned()
        else {
            return;
        };
        self.selection = Some(Selection { curve, point });
        if let Some(sw) = &self.sweep {
            // The NC2O view follows: the step that ends at this point.
            if let Some(k) = sw.campbell.nc2o.iter().position(|s| s.step == pt.step) {
                self.nc2o_step = k;
            }
        }
        self.mode_speed = pt.speed;
        self.request_modes();
    }

    /// The mode the 3D view animates.
    pub fn current_mode(&self) -> Option<&Mode> {
        self.modes.as_ref()?.modes.modes.get(self.selected_mode)
    }

    /// Opens a model file (whirl/1, a Nastran deck or a ROSS file); errors name the file,
    /// line and field. An import's report opens beside the model; the imported model is saved
    /// as a new whirl/1 file, never over the deck.
    ///
    /// Only the reading happens here: a model that reads but does not build (a bearing on a
    /// missing node) opens, and the solver thread's build error shows at the field, to fix.
    pub fn open(&mut self, path: &Path) {
        match whirl_solver::interop::import_file(path) {
            Ok(imported) => self.adopt(imported, path),
            Err(e) => {
                self.status = format!("could not open: {e}");
                self.solve_error = Some(e.to_string());
            }
        }
    }

    /// Opens a model given as text (in a browser: a picked or dropped file, its name and its
    /// contents), of the format its name and text say. A Nastran deck's INCLUDEs cannot be
    /// read there.
    pub fn open_text(&mut self, path: &Path, text: &str) {
        use whirl_solver::interop;
        let name = path.display().to_string();
        let format = interop::detect(path, text);
        match interop::import_str(text, &name, Path::new(""), format) {
            Ok(imported) => self.adopt(imported, path),
            Err(e) => {
                self.status = format!("could not open: {e}");
                self.solve_error = Some(e.to_string());
            }
        }
    }

    /// Opens `what`, first asking whether to discard unsaved changes (the prompt then opens
    /// it). Every way of opening a model comes here: Open, Recent, Examples, drag-and-drop.
    fn request_open(&mut self, what: Opening) {
        if self.dirty() {
            self.confirm_discard = Some(what);
        } else {
            self.open_now(what);
        }
    }

    fn open_now(&mut self, what: Opening) {
        match what {
            Opening::File(p) => self.open(&p),
            Opening::Text(name, text) => self.open_text(Path::new(&name), &text),
            Opening::Example(name, text) => match parse_document(text, name) {
                Ok(doc) => {
                    self.import_report = None;
                    self.replace_document(doc, None);
                    self.status = format!("opened the example {name}");
                }
                Err(e) => self.status = e.to_string(),
            },
        }
    }

    /// Makes `doc` the open document, saved as it is at `path` (None: untitled), and solves
    /// it. The undo history starts anew: undoing into another file's model would let Save
    /// write that model over this file.
    fn replace_document(&mut self, doc: Document, path: Option<PathBuf>) {
        self.doc = doc.clone();
        self.saved = doc;
        self.path = path;
        self.undo.clear();
        self.redo.clear();
        self.replaced = true;
        self.selection = None;
        self.mode_picked = false;
        self.camera = Camera::default();
        self.settings_from_doc();
        self.mode_speed = self.default_mode_speed();
        self.resolve();
    }

    /// The speed whose modes are shown first: 4000 rpm, or the middle of the sweep where that
    /// lies outside it (a model whose `[analysis]` range ends below).
    fn default_mode_speed(&self) -> f64 {
        let s = &self.settings.speeds;
        match (s.first(), s.last()) {
            (Some(&lo), Some(&hi)) if !(lo..=hi).contains(&DEFAULT_MODE_SPEED) => 0.5 * (lo + hi),
            _ => DEFAULT_MODE_SPEED,
        }
    }

    /// The analysis settings of the document: its `[analysis]` section over the base settings
    /// (an open, an undo or a redo brings the file's settings with it; a field the section
    /// leaves out takes the base value).
    pub fn settings_from_doc(&mut self) {
        let a = self.doc.analysis.clone();
        let base = &self.base_settings;
        let n = a.speed_count.unwrap_or(base.speeds.len());
        let (lo, hi) = match a.speed_range {
            Some([lo, hi]) => (lo, hi),
            None => (
                base.speeds.first().copied().unwrap_or(0.0),
                base.speeds.last().copied().unwrap_or(1.0),
            ),
        };
        self.settings.speeds = if a.speed_range.is_none() && a.speed_count.is_none() {
            base.speeds.clone()
        } else {
            whirl_solver::units::even_speeds(lo, hi, n)
        };
        self.settings.modes = a.modes.unwrap_or(base.modes);
        let orders = a
            .orders
            .map(crate::cli::each_once)
            .unwrap_or_else(|| self.doc.shaft_orders());
        self.set_orders(orders);
        self.shaft_orders = self.doc.shaft_orders();
        self.operating = a.operating.map(|[lo, hi]| (lo, hi));
    }

    /// Writes the analysis settings shown into the document's `[analysis]` section (an edit:
    /// it is saved with the model, and undone as one).
    fn settings_to_doc(&mut self) {
        let s = &self.settings;
        let a = &mut self.doc.analysis;
        let (lo, hi) = (
            s.speeds.first().copied().unwrap_or(0.0),
            s.speeds.last().copied().unwrap_or(0.0),
        );
        a.speed_range = Some([lo, hi]);
        a.speed_count = Some(s.speeds.len());
        a.modes = Some(s.modes);
        // The operating range stays inside the sweep (the file's rule): a top speed moved below
        // it cuts it, or takes it away when nothing of it is left.
        self.operating = self
            .operating
            .map(|(x, y)| (x.max(lo), y.min(hi)))
            .filter(|&(x, y)| x > 0.0 && x < y);
        a.operating = self.operating.map(|(x, y)| [x, y]);
    }

    /// Takes an opened model as the document, solves it and shows its import report.
    fn adopt(&mut self, imported: whirl_solver::interop::Imported, path: &Path) {
        // A deck's CAMPBLL speeds are the sweep it asks for.
        // A new model starts from the default settings, which its `[analysis]` section (or
        // a deck's CAMPBLL speeds) overrides.
        self.base_settings = Settings::default();
        if let Some(s) = imported.speeds.filter(|s| s.len() >= 2) {
            self.base_settings.speeds = s;
        }
        let doc = imported.doc;
        let foreign = imported.format != whirl_solver::interop::Format::Whirl;
        self.import_report = foreign.then(|| {
            let title = format!(
                "Import report — {} ({})",
                path.display(),
                imported.format.as_str()
            );
            (
                title,
                imported
                    .report
                    .lines
                    .iter()
                    .map(|l| l.to_string())
                    .collect(),
            )
        });
        self.replace_document(doc, (!foreign).then(|| path.to_owned()));
        self.recent.retain(|p| p != path);
        self.recent.insert(0, path.to_owned());
        self.recent.truncate(8);
        if self.autosave.is_some() {
            save_recent(&self.recent);
        }
        self.status = format!("opened {}", path.display());
    }

    /// Saves to `path` (TOML, `whirl/1`).
    pub fn save_to(&mut self, path: &Path) -> Result<(), String> {
        let text = toml::to_string_pretty(&self.doc).map_err(|e| e.to_string())?;
        write_file(path, text.as_bytes(), "application/toml")?;
        self.saved = self.doc.clone();
        self.path = Some(path.to_owned());
        self.status = format!("saved {}", path.display());
        // Nothing is left to recover: a recovery file kept now would be offered at the next
        // start as unsaved work.
        if let Some(p) = &self.autosave {
            let _ = std::fs::remove_file(p);
        }
        self.autosaved = None;
        Ok(())
    }

    /// Unsaved changes?
    pub fn dirty(&self) -> bool {
        !same_document(&self.doc, &self.saved)
    }

    /// Records an edit: `before` is the document it changed. At most 200 steps are kept.
    fn record(&mut self, before: Document) {
        self.undo.push(before);
        if self.undo.len() > 200 {
            self.undo.remove(0);
        }
        self.redo.clear();
    }

    /// Undo the last edit.
    pub fn undo(&mut self) {
        if let Some(d) = self.undo.pop() {
            self.redo.push(std::mem::replace(&mut self.doc, d));
            self.replaced = true;
            self.settings_from_doc();
            self.resolve();
        }
    }

    /// Redo.
    pub fn redo(&mut self) {
        if let Some(d) = self.redo.pop() {
            self.undo.push(std::mem::replace(&mut self.doc, d));
            self.replaced = true;
            self.settings_from_doc();
            self.resolve();
        }
    }

    fn autosave_now(&mut self) {
        let Some(p) = &self.autosave else { return };
        if let Ok(text) = toml::to_string_pretty(&self.doc) {
            let _ = std::fs::write(p, Recovery::header(self.path.as_deref()) + &text);
        }
        self.last_autosave = Some(Instant::now());
        self.autosaved = Some(self.doc.clone());
    }

    /// Writes the recovery file at most every 5 s while there are unsaved changes.
    fn autosave_due(&mut self) {
        if self.autosave.is_some()
            && self.dirty()
            && self.autosaved.as_ref() != Some(&self.doc)
            && self
                .last_autosave
                .is_none_or(|t| t.elapsed() > Duration::from_secs(5))
        {
            self.autosave_now();
        }
    }

    fn shortcuts(&mut self, ui: &Ui) {
        let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
        let redo = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        let save = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
        let open = KeyboardShortcut::new(Modifiers::COMMAND, Key::O);
        // The longer shortcut first: Ctrl+Shift+Z also matches Ctrl+Z.
        if ui.input_mut(|i| i.consume_shortcut(&redo)) {
            self.redo();
        } else if ui.input_mut(|i| i.consume_shortcut(&undo)) {
            self.undo();
        }
        if ui.input_mut(|i| i.consume_shortcut(&save)) {
            self.save();
        }
        if ui.input_mut(|i| i.consume_shortcut(&open)) {
            self.dialog_open();
        }
        let typing = ui.memory(|m| m.focused().is_some());
        if !typing {
            if ui.input(|i| i.key_pressed(Key::Space)) {
                self.anim.playing = !self.anim.playing;
            }
            if ui.input(|i| i.key_pressed(Key::Home)) {
                self.camera = Camera::default();
            }
            if ui.input(|i| i.key_pressed(Key::E)) {
                self.editor_shown = !self.editor_shown;
            }
            for (k, unit) in [
                (Key::Num1, SpeedUnit::Rpm),
                (Key::Num2, SpeedUnit::Hz),
                (Key::Num3, SpeedUnit::RadPerS),
            ] {
                if ui.input(|i| i.key_pressed(k)) {
                    self.unit = unit;
                }
            }
            if ui.input(|i| i.key_pressed(Key::N)) {
                self.right_tab = if self.right_tab == View::Nc2o {
                    View::Stability
                } else {
                    View::Nc2o
                };
            }
        }
    }

    fn save(&mut self) {
        match self.path.clone() {
            Some(p) => {
                if let Err(e) = self.save_to(&p) {
                    self.status = format!("could not save: {e}");
                }
            }
            None => self.dialog_save_as(),
        }
    }

    #[cfg(target_arch = "wasm32")]
    fn dialog_open(&mut self) {
        let (tx, rx) = channel();
        self.dialogs = Some(rx);
        let wake = self.repaint.clone();
        wasm_bindgen_futures::spawn_local(async move {
            if let Some(f) = rfd::AsyncFileDialog::new()
                .add_filter("Whirl model", &["toml"])
                .pick_file()
                .await
            {
                let text = String::from_utf8_lossy(&f.read().await).into_owned();
                let _ = tx.send(Picked::OpenText(f.file_name(), text));
                wake();
            }
        });
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn dialog_open(&mut self) {
        let (tx, rx) = channel();
        self.dialogs = Some(rx);
        std::thread::spawn(move || {
            if let Some(p) = rfd::FileDialog::new()
                .add_filter(
                    "Models, Nastran decks, ROSS files",
                    &["toml", "bdf", "dat", "nas"],
                )
                .add_filter("Whirl model or ROSS rotor", &["toml"])
                .add_filter("Nastran deck", &["bdf", "dat", "nas"])
                .pick_file()
            {
                let _ = tx.send(Picked::Open(p));
            }
        });
    }

    /// In a browser "Save as" is a download of `model.toml` (the browser asks where, if set to).
    #[cfg(target_arch = "wasm32")]
    fn dialog_save_as(&mut self) {
        if let Err(e) = self.save_to(Path::new("model.toml")) {
            self.status = format!("could not save: {e}");
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn dialog_save_as(&mut self) {
        let (tx, rx) = channel();
        self.dialogs = Some(rx);
        std::thread::spawn(move || {
            if let Some(p) = rfd::FileDialog::new()
                .add_filter("Whirl model", &["toml"])
                .set_file_name("model.toml")
                .save_file()
            {
                let _ = tx.send(Picked::SaveAs(p));
            }
        });
    }

    /// In a browser the export is downloaded under its default name.
    #[cfg(target_arch = "wasm32")]
    fn dialog_export(&mut self, kind: ExportKind) {
        self.export_to(Path::new(kind.file_name().0), kind);
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn dialog_export(&mut self, kind: ExportKind) {
        let (name, ext) = kind.file_name();
        let (tx, rx) = channel();
        self.dialogs = Some(rx);
        std::thread::spawn(move || {
            if let Some(p) = rfd::FileDialog::new()
                .add_filter(ext, &[ext])
                .set_file_name(name)
                .save_file()
            {
                let _ = tx.send(Picked::Export(p, kind));
            }
        });
    }

    /// In a browser the model export is downloaded under its default name.
    #[cfg(target_arch = "wasm32")]
    fn dialog_export_model(&mut self, nastran: bool) {
        let name = if nastran {
            "model.bdf"
        } else {
            "rotor_ross.toml"
        };
        self.export_model(Path::new(name), nastran);
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn dialog_export_model(&mut self, nastran: bool) {
        let (tx, rx) = channel();
        self.dialogs = Some(rx);
        let (filter, name, ext) = if nastran {
            ("Nastran deck", "model.bdf", "bdf")
        } else {
            ("ROSS rotor", "rotor_ross.toml", "toml")
        };
        std::thread::spawn(move || {
            if let Some(p) = rfd::FileDialog::new()
                .add_filter(filter, &[ext])
                .set_file_name(name)
                .save_file()
            {
                let _ = tx.send(Picked::ExportModel(p, nastran));
            }
        });
    }

    /// Writes the model as a Nastran deck or ROSS file; what the format cannot hold is shown
    /// in the report window.
    pub fn export_model(&mut self, path: &Path, nastran: bool) {
        use whirl_solver::interop;
        let r = if nastran {
            interop::export_nastran(&self.doc, &interop::NastranExportOptions::default())
        } else {
            interop::export_ross(&self.doc)
        };
        match r.map_err(|e| e.to_string()).and_then(|(text, report)| {
            write_file(path, text.as_bytes(), "text/plain")?;
            Ok(report)
        }) {
            Ok(report) => {
                self.status = format!(
                    "exported {} ({} report lines)",
                    path.display(),
                    report.lines.len()
                );
                if !report.lines.is_empty() {
                    let title = format!("Export report — {}", path.display());
                    self.import_report =
                        Some((title, report.lines.iter().map(|l| l.to_string()).collect()));
                }
            }
            Err(e) => self.status = format!("export failed: {e}"),
        }
    }

    fn import_report_window(&mut self, ui: &mut Ui) {
        let Some((title, lines)) = &self.import_report else {
            return;
        };
        let mut open = true;
        egui::Window::new("Import report")
            .open(&mut open)
            .default_width(520.0)
            .anchor(egui::Align2::RIGHT_TOP, egui::vec2(-12.0, 40.0))
            .show(ui.ctx(), |ui| {
                ui.label(RichText::new(title).strong());
                ui.label(format!(
                    "{} lines — everything not carried over exactly:",
                    lines.len()
                ));
                egui::ScrollArea::vertical()
                    .max_height(360.0)
                    .show(ui, |ui| {
                        for l in lines {
                            let colour = if l.contains(": unsupported: ") {
                                Color32::from_rgb(220, 120, 60)
                            } else if l.contains(": approximated: ") {
                                Color32::from_rgb(200, 170, 60)
                            } else {
                                ui.visuals().text_color()
                            };
                            ui.label(RichText::new(l).color(colour).monospace());
                        }
                    });
            });
        if !open {
            self.import_report = None;
        }
    }

    fn save_screenshots(&mut self) {
        let Some(img) = self.screenshots.as_ref().and_then(|rx| rx.try_recv().ok()) else {
            return;
        };
        self.screenshots = None;
        let path = PathBuf::from(format!("whirl-screenshot-{}.png", self.frames));
        let r = image::RgbaImage::from_raw(
            img.size[0] as u32,
            img.size[1] as u32,
            img.as_raw().to_vec(),
        )
        .ok_or_else(|| "bad screenshot".to_owned())
        .and_then(|i| {
            let mut png = std::io::Cursor::new(Vec::new());
            i.write_to(&mut png, image::ImageFormat::Png)
                .map_err(|e| e.to_string())?;
            write_file(&path, png.get_ref(), "image/png")
        });
        self.status = match r {
            Ok(()) => format!("screenshot saved to {}", path.display()),
            Err(e) => format!("screenshot failed: {e}"),
        };
    }

    fn poll_dialogs(&mut self) {
        if let Some(msg) = self.renders.as_ref().and_then(|rx| rx.try_recv().ok()) {
            self.status = msg;
            self.renders = None;
        }
        let Some(rx) = &self.dialogs else { return };
        let p = match rx.try_recv() {
            Ok(p) => p,
            Err(std::sync::mpsc::TryRecvError::Empty) => return,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                // The dialog was cancelled: nothing was picked, and a quit that waited on a
                // Save-as is off.
                self.dialogs = None;
                self.quit_after_save = false;
                return;
            }
        };
        self.dialogs = None;
        match p {
            Picked::Open(p) => self.request_open(Opening::File(p)),
            Picked::OpenText(name, text) => self.request_open(Opening::Text(name, text)),
            Picked::SaveAs(p) => match self.save_to(&p) {
                Ok(()) if std::mem::take(&mut self.quit_after_save) => {
                    self.allow_close = true;
                    self.quit_now = true;
                }
                Ok(()) => {}
                Err(e) => {
                    self.quit_after_save = false;
                    self.status = format!("could not save: {e}");
                }
            },
            #[cfg(not(target_arch = "wasm32"))]
            Picked::ViewPng(p, view) => self.export_view(p, view),
            #[cfg(target_arch = "wasm32")]
            Picked::ViewPng(..) => {}
            Picked::ExportModel(p, nastran) => self.export_model(&p, nastran),
            Picked::Export(p, kind) => self.export_to(&p, kind),
        }
    }

    fn export_to(&mut self, p: &Path, kind: ExportKind) {
        let mime = match kind {
            ExportKind::CampbellJson => "application/json",
            _ => "text/csv",
        };
        let r = self
            .export(kind)
            .and_then(|t| write_file(p, t.as_bytes(), mime));
        self.status = match r {
            Ok(()) => format!("exported {}", p.display()),
            Err(e) => format!("export failed: {e}"),
        };
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn dialog_view_png(&mut self, view: View) {
        let (tx, rx) = channel();
        self.dialogs = Some(rx);
        std::thread::spawn(move || {
            if let Some(p) = rfd::FileDialog::new()
                .add_filter("PNG", &["png"])
                .set_file_name("whirl.png")
                .save_file()
            {
                let _ = tx.send(Picked::ViewPng(p, view));
            }
        });
    }

    /// Renders one view off-screen on a thread (the same pipelines, its own GPU context) and
    /// writes it to `path`.
    #[cfg(not(target_arch = "wasm32"))]
    fn export_view(&mut self, path: PathBuf, view: View) {
        let mut req = crate::render::Request::new(self.doc.clone());
        req.path = self.path.clone();
        req.view = view;
        req.speed = Some(self.mode_speed);
        req.mode = Some(self.selected_mode);
        req.phase = self.anim.phase / std::f64::consts::TAU;
        req.max_speed = self.settings.speeds.last().copied();
        req.look = Some(crate::render::Look {
            settings: self.settings.clone(),
            unit: self.unit,
            nc2o_step: self.nc2o_step,
            selection: self.selection,
            operating: self.operating,
            by_log_dec: self.by_log_dec,
            camera: self.camera,
            anim: self.anim,
        });
        let (tx, rx) = channel();
        self.renders = Some(rx);
        self.status = format!("rendering {}…", path.display());
        std::thread::spawn(move || {
            let msg = match crate::render::render_file(&req, &path) {
                Ok(note) => format!("wrote {} ({note})", path.display()),
                Err(e) => format!("could not render {}: {e}", path.display()),
            };
            let _ = tx.send(msg);
        });
    }

    fn export(&self, kind: ExportKind) -> Result<String, String> {
        match kind {
            ExportKind::CampbellCsv | ExportKind::CampbellJson => {
                let s = self.sweep.as_ref().ok_or("no Campbell diagram yet")?;
                if kind == ExportKind::CampbellCsv {
                    let mut out = String::from("curve,speed_rad_s,wd_rad_s,zeta,log_dec,whirl\n");
                    for c in &s.campbell.curves {
                        for p in &c.points {
                            out += &format!(
                                "{},{},{},{},{},{}\n",
                                c.id, p.speed, p.wd, p.zeta, p.log_dec, p.whirl
                            );
                        }
                    }
                    Ok(out)
                } else {
                    Ok(
                        crate::cli::campbell_json(&s.campbell, &s.crossings, &s.onsets, false)
                            .to_string(),
                    )
                }
            }
            ExportKind::ModesCsv => {
                let m = self.modes.as_ref().ok_or("no modes yet")?;
                let mut out = String::from(
                    "index,speed_rad_s,wd_rad_s,wn_rad_s,zeta,log_dec,whirl,residual\n",
                );
                for (i, md) in m.modes.modes.iter().enumerate() {
                    out += &format!(
                        "{i},{},{},{},{},{},{},{:e}\n",
                        m.modes.omega_ref, md.wd, md.wn, md.zeta, md.log_dec, md.whirl, md.residual
                    );
                }
                Ok(out)
            }
        }
    }

    /// One frame of the whole window.
    pub fn ui(&mut self, ui: &mut Ui) {
        self.frames += 1;
        for r in self.worker.poll() {
            self.accept(r);
        }
        self.poll_dialogs();
        self.shortcuts(ui);
        self.dropped_files(ui);
        let before = self.doc.clone();

        egui::Panel::top("menu").show(ui, |ui| self.menu(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        if self.editor_shown {
            // A third of a small window at most, so the views keep the larger part of it.
            let width = ui.available_rect_before_wrap().width();
            egui::Panel::left("editor")
                .resizable(true)
                .default_size((0.33 * width).clamp(240.0, 400.0))
                .max_size(520.0)
                .show(ui, |ui| {
                    egui::ScrollArea::both().show(ui, |ui| {
                        self.analysis_settings(ui);
                        ui.separator();
                        Editor {
                            error: self.model_error.as_ref(),
                            unit: self.unit,
                        }
                        .show(ui, &mut self.doc);
                    });
                });
        }
        egui::CentralPanel::default().show(ui, |ui| {
            let full = ui.available_rect_before_wrap();
            let split_x = full.left() + full.width() * 0.6;
            let split_y = full.top() + full.height() * 0.52;
            let quad = |x0: f32, y0: f32, x1: f32, y1: f32| {
                egui::Rect::from_min_max(egui::pos2(x0, y0), egui::pos2(x1, y1)).shrink(3.0)
            };
            let rect_of = |pane: Pane| match pane {
                Pane::Mode => quad(full.left(), full.top(), split_x, split_y),
                Pane::Table => quad(split_x, full.top(), full.right(), split_y),
                Pane::Campbell => quad(full.left(), split_y, split_x, full.bottom()),
                Pane::Tabs => quad(split_x, split_y, full.right(), full.bottom()),
            };
            // M over a pane draws it alone over the whole area; M again or Esc brings the
            // four back.
            let typing = ui.memory(|m| m.focused().is_some());
            if !typing {
                if ui.input(|i| i.key_pressed(Key::M)) {
                    let hover = ui.input(|i| i.pointer.hover_pos());
                    self.maximised = match self.maximised {
                        Some(_) => None,
                        None => hover
                            .and_then(|h| Pane::ALL.into_iter().find(|p| rect_of(*p).contains(h))),
                    };
                }
                if ui.input(|i| i.key_pressed(Key::Escape)) {
                    self.maximised = None;
                }
            }
            let place = |ui: &mut Ui, r: egui::Rect, f: &mut dyn FnMut(&mut Ui)| {
                ui.scope_builder(egui::UiBuilder::new().max_rect(r), |ui| {
                    ui.set_clip_rect(r);
                    f(ui)
                });
            };
            for pane in Pane::ALL {
                let rect = match self.maximised {
                    Some(m) if m == pane => full.shrink(3.0),
                    Some(_) => continue,
                    None => rect_of(pane),
                };
                match pane {
                    Pane::Mode => place(ui, rect, &mut |ui| self.view_mode(ui)),
                    Pane::Table => place(ui, rect, &mut |ui| {
                        // Solid bars: a table wider than its pane (energy columns of several
                        // rotors) shows that it scrolls.
                        ui.spacing_mut().scroll = egui::style::ScrollStyle::solid();
                        egui::ScrollArea::both()
                            .id_salt("table")
                            .show(ui, |ui| self.view_table(ui));
                    }),
                    Pane::Campbell => place(ui, rect, &mut |ui| self.view_campbell(ui)),
                    Pane::Tabs => place(ui, rect, &mut |ui| self.view_tabs(ui)),
                }
            }
        });
        self.discard_prompt(ui);
        self.import_report_window(ui);
        self.close_prompt(ui);
        self.recovery_prompt(ui);

        // Edits: one undo step per gesture (a drag or a focused text field), then a new solve.
        let gesture = ui.input(|i| i.pointer.any_down()) || ui.memory(|m| m.focused().is_some());
        if std::mem::take(&mut self.replaced) {
            // Undo, redo, an open or a restore: their history is kept already, and a text
            // field still focused starts a new undo step with its next keystroke.
            self.editing = false;
        } else if !same_document(&self.doc, &before) {
            if !self.editing {
                self.record(before);
            }
            self.editing = gesture;
            self.resolve();
            if self
                .last_autosave
                .is_none_or(|t| t.elapsed() > Duration::from_secs(5))
            {
                self.autosave_now();
            }
        } else if !gesture {
            self.editing = false;
        }
        self.autosave_due();
        if self.solving() || self.anim.playing {
            ui.ctx().request_repaint();
        } else if self.dirty() && self.autosaved.as_ref() != Some(&self.doc) {
            ui.ctx().request_repaint_after(Duration::from_secs(5));
        }
    }

    fn dropped_files(&mut self, ui: &Ui) {
        // A browser gives the dropped file's name and reads it asynchronously.
        #[cfg(target_arch = "wasm32")]
        if let Some(f) = ui.input(|i| i.raw.dropped_files.first().cloned()) {
            let (tx, rx) = channel();
            self.dialogs = Some(rx);
            let wake = self.repaint.clone();
            wasm_bindgen_futures::spawn_local(async move {
                if let Ok(bytes) = f.bytes_async().await {
                    let name = f.path().display().to_string();
                    let text = String::from_utf8_lossy(&bytes).into_owned();
                    let _ = tx.send(Picked::OpenText(name, text));
                    wake();
                }
            });
            return;
        }
        let dropped: Vec<PathBuf> = ui.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_owned())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        if let Some(p) = dropped.first() {
            self.request_open(Opening::File(p.clone()));
        }
    }

    fn close_prompt(&mut self, ui: &mut Ui) {
        if std::mem::take(&mut self.quit_now) {
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        if ui.input(|i| i.viewport().close_requested()) && self.dirty() && !self.allow_close {
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.confirm_close = true;
        }
        if !self.confirm_close {
            return;
        }
        let mut choice = None;
        egui::Window::new("Quit with unsaved changes?")
            .collapsible(false)
            .resizable(false)
            .show(ui.ctx(), |ui| {
                ui.label("The model has changes that are not saved.");
                ui.horizontal(|ui| {
                    if ui.button("Save and quit").clicked() {
                        choice = Some(0);
                    }
                    if ui.button("Quit without saving").clicked() {
                        choice = Some(1);
                    }
                    if ui.button("Cancel").clicked() {
                        choice = Some(2);
                    }
                });
            });
        match choice {
            Some(0) => {
                // An untitled model is saved through the Save-as dialog; the app quits once
                // that has saved it.
                self.quit_after_save = self.path.is_none();
                self.save();
                if !self.dirty() {
                    self.allow_close = true;
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
                self.confirm_close = false;
            }
            Some(1) => {
                // Discarded on purpose: nothing to recover next time.
                self.saved = self.doc.clone();
                if let Some(p) = &self.autosave {
                    let _ = std::fs::remove_file(p);
                }
                self.allow_close = true;
                self.confirm_close = false;
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
            Some(_) => self.confirm_close = false,
            None => {}
        }
    }

    fn recovery_prompt(&mut self, ui: &mut Ui) {
        let Some(offer) = &self.recovery_offer else {
            return;
        };
        let of = offer
            .source
            .as_ref()
            .map_or("an untitled model".to_owned(), |p| p.display().to_string());
        let mut choice = None;
        egui::Window::new("Recover unsaved work?")
            .collapsible(false)
            .resizable(false)
            .show(ui.ctx(), |ui| {
                let p = self
                    .autosave
                    .as_ref()
                    .map_or(String::new(), |p| p.display().to_string());
                ui.label(format!("Unsaved changes to {of} were found in {p}."));
                ui.horizontal(|ui| {
                    if ui.button("Restore it").clicked() {
                        choice = Some(true);
                    }
                    if ui.button("Discard it").clicked() {
                        choice = Some(false);
                    }
                });
            });
        match choice {
            Some(true) => {
                if let Some(r) = self.recovery_offer.take() {
                    self.restore(r);
                }
            }
            Some(false) => {
                self.recovery_offer = None;
                if let Some(p) = &self.autosave {
                    let _ = std::fs::remove_file(p);
                }
            }
            None => {}
        }
    }

    /// Takes the recovered work as the document, belonging to the file it was made from (so
    /// that Save writes it there, and not over whatever file this start opened), unsaved.
    pub fn restore(&mut self, r: Recovery) {
        let saved = r.source.as_deref().and_then(read_whirl);
        let before = self.doc.clone();
        self.replace_document(r.doc, None);
        match saved {
            Some(doc) => {
                self.saved = doc;
                self.path = r.source;
            }
            // Untitled (or its file is gone): unsaved against what this start opened.
            None => self.saved = before,
        }
        self.status = "restored the unsaved work".into();
    }

    fn discard_prompt(&mut self, ui: &mut Ui) {
        let Some(what) = self.confirm_discard.clone() else {
            return;
        };
        let mut choice = None;
        egui::Window::new("Unsaved changes")
            .collapsible(false)
            .resizable(false)
            .show(ui.ctx(), |ui| {
                ui.label(format!(
                    "Discard the unsaved changes and open {}?",
                    what.name()
                ));
                ui.horizontal(|ui| {
                    if ui.button("Discard and open").clicked() {
                        choice = Some(true);
                    }
                    if ui.button("Cancel").clicked() {
                        choice = Some(false);
                    }
                });
            });
        match choice {
            Some(true) => {
                self.confirm_discard = None;
                self.open_now(what);
            }
            Some(false) => self.confirm_discard = None,
            None => {}
        }
    }

    fn menu(&mut self, ui: &mut Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open…  (Ctrl+O)").clicked() {
                    self.dialog_open();
                }
                if ui.button("Save  (Ctrl+S)").clicked() {
                    self.save();
                }
                if ui.button("Save as…").clicked() {
                    self.dialog_save_as();
                }
                // A browser has no paths to remember, nor a second GPU context to render in.
                #[cfg(not(target_arch = "wasm32"))]
                ui.menu_button("Recent", |ui| {
                    if self.recent.is_empty() {
                        ui.label("none yet");
                    }
                    for p in self.recent.clone() {
                        if ui.button(p.display().to_string()).clicked() {
                            self.request_open(Opening::File(p));
                        }
                    }
                });
                ui.menu_button("Examples", |ui| {
                    for (name, text) in crate::cli::SHIPPED_MODELS {
                        if ui.button(*name).clicked() {
                            self.request_open(Opening::Example(name, text));
                        }
                    }
                });
                ui.separator();
                if ui.button("Export Campbell (CSV)…").clicked() {
                    self.dialog_export(ExportKind::CampbellCsv);
                }
                if ui.button("Export Campbell (JSON)…").clicked() {
                    self.dialog_export(ExportKind::CampbellJson);
                }
                if ui.button("Export modes (CSV)…").clicked() {
                    self.dialog_export(ExportKind::ModesCsv);
                }
                if ui.button("Export model as Nastran deck…").clicked() {
                    self.dialog_export_model(true);
                }
                if ui.button("Export model as ROSS rotor…").clicked() {
                    self.dialog_export_model(false);
                }
                #[cfg(not(target_arch = "wasm32"))]
                ui.menu_button("Export view (PNG)", |ui| {
                    for (name, v) in [
                        ("3D whirl view", View::Mode),
                        ("Campbell diagram", View::Campbell),
                        ("Stability diagram", View::Stability),
                        ("NC2O matrix", View::Nc2o),
                        ("Mode table", View::Table),
                        ("Bode plot", View::Bode),
                        ("Polar plot", View::Polar),
                        ("Unbalance orbits", View::Orbit),
                        ("Deflected shape", View::Shape),
                        ("Run-up waterfall", View::Waterfall),
                        ("Run-up history", View::History),
                        ("Harmonic balance", View::Harmonic),
                        ("Undamped critical speed map", View::Ucs),
                    ] {
                        if ui.button(name).clicked() {
                            self.dialog_view_png(v);
                        }
                    }
                });
                if ui.button("Screenshot of the window (PNG)").clicked() {
                    let (tx, rx) = channel();
                    self.screenshots = Some(rx);
                    ui.ctx()
                        .send_viewport_cmd(egui::ViewportCommand::Screenshot(
                            egui::ScreenshotCallback::new(move |img| {
                                let _ = tx.send(img);
                            }),
                        ));
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(!self.undo.is_empty(), egui::Button::new("Undo  (Ctrl+Z)"))
                    .clicked()
                {
                    self.undo();
                }
                if ui
                    .add_enabled(
                        !self.redo.is_empty(),
                        egui::Button::new("Redo  (Ctrl+Shift+Z)"),
                    )
                    .clicked()
                {
                    self.redo();
                }
            });
            ui.menu_button("View", |ui| {
                ui.label("Units (1 / 2 / 3)");
                ui.radio_value(&mut self.unit, SpeedUnit::Rpm, "rpm");
                ui.radio_value(&mut self.unit, SpeedUnit::Hz, "Hz");
                ui.radio_value(&mut self.unit, SpeedUnit::RadPerS, "rad/s");
                ui.separator();
                ui.checkbox(&mut self.by_log_dec, "Colour curves by log dec");
                ui.checkbox(&mut self.anim.orbits, "Orbits");
                ui.checkbox(&mut self.anim.ghost, "Undeformed shape");
                if ui.button("Reset camera  (Home)").clicked() {
                    self.camera = Camera::default();
                }
                ui.separator();
                ui.checkbox(&mut self.editor_shown, "Model editor  (E)");
                ui.label("Maximised  (M over a pane, Esc)");
                ui.radio_value(&mut self.maximised, None, "none: all four panes");
                for pane in Pane::ALL {
                    ui.radio_value(&mut self.maximised, Some(pane), pane.name());
                }
            });
            ui.separator();
            let name = self
                .path
                .as_ref()
                .map_or(DEFAULT_NAME.to_owned(), |p| p.display().to_string());
            ui.label(format!("{}{}", name, if self.dirty() { " •" } else { "" }));
        });
    }

    /// The bottom-right pane: a tab bar and the view of the tab picked.
    fn view_tabs(&mut self, ui: &mut Ui) {
        ui.horizontal_wrapped(|ui| {
            for (v, name) in [
                (View::Stability, "Stability"),
                (View::Nc2o, "NC2O  (N)"),
                (View::Bode, "Bode"),
                (View::Polar, "Polar"),
                (View::Orbit, "Orbits"),
                (View::Shape, "Shape"),
                (View::Waterfall, "Waterfall"),
                (View::History, "Run-up"),
                (View::Harmonic, "HB"),
                (View::Ucs, "UCS"),
            ] {
                ui.selectable_value(&mut self.right_tab, v, name);
            }
        });
        match self.right_tab {
            View::Nc2o => self.view_nc2o(ui),
            v @ (View::Bode | View::Polar | View::Orbit | View::Shape) => self.view_response(ui, v),
            v @ (View::Waterfall | View::History | View::Harmonic | View::Ucs) => {
                self.view_extras(ui, v)
            }
            _ => self.view_stability(ui),
        }
    }

    fn status_bar(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            if self.solving() {
                let (done, total) = self.worker.progress();
                let f = if total > 0 {
                    done as f32 / total as f32
                } else {
                    0.0
                };
                // No sweep waiting: the modes at the selected speed, or the run-up.
                let text = if total > 0 {
                    format!("{done}/{total} speeds")
                } else {
                    "solving…".to_owned()
                };
                ui.add(egui::ProgressBar::new(f).desired_width(160.0).text(text));
                if ui.button("Cancel").clicked() {
                    self.worker.cancel();
                }
            }
            ui.label(&self.status);
        });
    }

    fn analysis_settings(&mut self, ui: &mut Ui) {
        // Every field gets an accessible name: the label beside it in the grid is a separate
        // widget, and screen readers (and egui_kittest's accessibility check) need the name on
        // the field itself.
        ui.heading("Analysis");
        let u = self.unit;
        let mut top = u.from_rad_s(self.settings.speeds.last().copied().unwrap_or(0.0));
        let mut n = self.settings.speeds.len();
        let mut modes = self.settings.modes;
        let old = (top, n, modes);
        let old_operating = self.operating;
        let mut orders: Option<Vec<f64>> = None;
        egui::Grid::new("analysis").show(ui, |ui| {
            ui.label("Top speed");
            named(
                ui.add(
                    crate::editor::keep_digits(egui::DragValue::new(&mut top), old.0)
                        .speed(10.0)
                        .range(1.0..=1e7)
                        .suffix(format!(" {}", unit_label(u))),
                ),
                egui::Role::SpinButton,
                "top speed",
            );
            ui.end_row();
            ui.label("Speeds");
            named(
                ui.add(
                    egui::DragValue::new(&mut n)
                        .range(2..=AnalysisSpec::MAX_SPEEDS)
                        .speed(0.5),
                ),
                egui::Role::SpinButton,
                "speed count",
            );
            ui.end_row();
            ui.label("Tracked modes");
            named(
                ui.add(
                    egui::DragValue::new(&mut modes)
                        .range(1..=AnalysisSpec::MAX_MODES)
                        .speed(0.2),
                ),
                egui::Role::SpinButton,
                "tracked modes",
            );
            ui.end_row();
            ui.label("Orders");
            let r = ui
                .add(egui::TextEdit::singleline(&mut self.orders_text).desired_width(80.0))
                .on_hover_text(
                    "Excitation orders of the order lines and critical speeds, e.g. 1, 2, 0.5",
                );
            named(r.clone(), egui::Role::TextInput, "orders");
            // Checked every frame, so that the message stays while the text is wrong; taken
            // only when it changed and is right.
            let parsed: Result<Vec<f64>, _> = self
                .orders_text
                .split([',', ' '])
                .filter(|t| !t.trim().is_empty())
                .map(|t| t.trim().parse::<f64>())
                .collect();
            match parsed {
                Ok(v) if !v.is_empty() && v.iter().all(|n| n.is_finite() && *n > 0.0) => {
                    if r.changed() {
                        // Each order once: "1, 1" draws one line and lists each root once.
                        orders = Some(crate::cli::each_once(v));
                    }
                }
                _ => {
                    ui.colored_label(Color32::RED, "positive numbers, e.g. 1, 2");
                }
            }
            ui.end_row();
            ui.label("Operating range");
            ui.horizontal(|ui| {
                let mut on = self.operating.is_some();
                named(
                    ui.checkbox(&mut on, ""),
                    egui::Role::CheckBox,
                    "operating range",
                );
                if on {
                    let t = self.settings.speeds.last().copied().unwrap_or(1.0);
                    let (a, b) = self.operating.unwrap_or((0.6 * t, 0.8 * t));
                    let (mut au, mut bu) = (u.from_rad_s(a), u.from_rad_s(b));
                    let (a0, b0) = (au, bu);
                    named(
                        ui.add(
                            crate::editor::keep_digits(egui::DragValue::new(&mut au), a0)
                                .speed(10.0),
                        ),
                        egui::Role::SpinButton,
                        "operating range from",
                    );
                    named(
                        ui.add(
                            crate::editor::keep_digits(egui::DragValue::new(&mut bu), b0)
                                .speed(10.0)
                                .suffix(format!(" {}", unit_label(u))),
                        ),
                        egui::Role::SpinButton,
                        "operating range to",
                    );
                    // Taken only as a range inside what the solver accepts, from below to
                    // above; otherwise the last good one stays (and the fields show it again).
                    let (a, b) = (u.to_rad_s(au), u.to_rad_s(bu));
                    let ok = a.is_finite() && b.is_finite() && 0.0 < a && a < b && b <= 1e7;
                    self.operating = Some(if ok {
                        (a, b)
                    } else {
                        (u.to_rad_s(a0), u.to_rad_s(b0))
                    });
                } else {
                    self.operating = None;
                }
            });
            ui.end_row();
        });
        // Every change goes into the document's `[analysis]` section: an edit like any other
        // (one undo step, saved with the model), which the edit check after the frame solves.
        if let Some(o) = orders
            && o != self.settings.orders
        {
            self.settings.orders = o.clone();
            self.doc.analysis.orders = Some(o);
        }
        // A top speed counts as changed beyond round-off only: 1 rpm comes back from rad/s as
        // 0.9999999999999999, which the field's range clamps to 1, and an exact comparison
        // then re-solved (and cancelled the solve before) on every frame.
        let moved = (top - old.0).abs() > 1e-9 * old.0.abs().max(1.0);
        if moved || (n, modes) != (old.1, old.2) {
            let top = u.to_rad_s(top);
            let from = self.settings.speeds.first().copied().unwrap_or(0.0);
            let from = if top - from >= 1e-6 * top { from } else { 0.0 };
            self.settings.speeds = whirl_solver::units::even_speeds(from, top, n);
            self.settings.modes = modes.max(1);
            self.settings_to_doc();
        }
        // As the top speed: a change beyond the unit round trip's round-off only.
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1.0);
        match (self.operating, old_operating) {
            (Some(a), Some(b)) if close(a.0, b.0) && close(a.1, b.1) => self.operating = Some(b),
            (a, b) if a != b => self.settings_to_doc(),
            _ => {}
        }
    }

    /// The 3D view with its controls.
    pub fn view_mode(&mut self, ui: &mut Ui) {
        let dt = ui.input(|i| i.stable_dt).min(0.1) as f64;
        let now = ui.input(|i| i.time);
        if self.anim.playing && self.last_time.is_some() {
            self.anim.phase = (self.anim.phase + std::f64::consts::TAU * self.anim.rate * dt)
                % std::f64::consts::TAU;
        }
        self.last_time = Some(now);
        ui.horizontal_wrapped(|ui| {
            ui.spacing_mut().slider_width = 70.0;
            let label = self.mode_label();
            let list: Vec<String> = self
                .modes
                .as_ref()
                .map(|m| {
                    m.modes
                        .modes
                        .iter()
                        .enumerate()
                        .map(|(i, md)| self.mode_line(i, md))
                        .collect()
                })
                .unwrap_or_default();
            let combo = egui::ComboBox::from_id_salt("mode select")
                .selected_text(label)
                .width(220.0)
                .show_ui(ui, |ui| {
                    for (i, l) in list.iter().enumerate() {
                        if ui.selectable_value(&mut self.selected_mode, i, l).clicked() {
                            self.mode_picked = true;
                            self.scene_cache = None;
                        }
                    }
                });
            named(combo.response, egui::Role::ComboBox, "mode to animate");
            let play = if self.anim.playing { "Pause" } else { "Play" };
            if ui
                .button(play)
                .on_hover_text("Play / pause (Space)")
                .clicked()
            {
                self.anim.playing = !self.anim.playing;
            }
            ui.add(egui::Slider::new(&mut self.anim.amplitude, 0.0..=0.5).text("amplitude"));
            ui.add(
                egui::Slider::new(&mut self.anim.rate, 0.05..=3.0)
                    .logarithmic(true)
                    .text("speed"),
            );
            if ui
                .button("Reset view")
                .on_hover_text("Reset camera (Home)")
                .clicked()
            {
                self.camera = Camera::default();
            }
        });
        let (rect, response) =
            ui.allocate_exact_size(plots::fill_size(ui), egui::Sense::click_and_drag());
        if response.dragged_by(egui::PointerButton::Primary) {
            let d = response.drag_delta();
            self.camera.rotate(d.x, d.y);
        }
        if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            let d = response.drag_delta();
            self.camera.pan_by(d.x, d.y, rect.height());
        }
        if response.hovered() {
            let s = ui.input(|i| i.smooth_scroll_delta.y);
            if s != 0.0 {
                self.camera.zoom_by(s);
            }
        }
        self.scene_rect = Some(rect);
        let mesh = self.mesh();
        let ppp = ui.ctx().pixels_per_point();
        if let Some(mesh) = mesh {
            let cb = SceneCallback {
                view: 0,
                mesh,
                camera: self.camera,
                size: [
                    (rect.width() * ppp).round() as u32,
                    (rect.height() * ppp).round() as u32,
                ],
            };
            ui.painter()
                .add(eframe::egui_wgpu::Callback::new_paint_callback(rect, cb));
        }
        // Legend.
        let p = ui.painter_at(rect);
        let mut y = rect.top() + 8.0;
        for (name, c) in [
            ("forward whirl", palette::FORWARD),
            ("backward whirl", palette::BACKWARD),
            ("straight line (no sense)", palette::LINEAR),
            // The bearing rings are not orbits, though they circle the shaft as orbits do.
            ("bearing", palette::BEARING),
        ] {
            p.line_segment(
                [
                    egui::pos2(rect.left() + 8.0, y + 6.0),
                    egui::pos2(rect.left() + 26.0, y + 6.0),
                ],
                egui::Stroke::new(3.0, palette::egui(c)),
            );
            p.text(
                egui::pos2(rect.left() + 32.0, y + 6.0),
                egui::Align2::LEFT_CENTER,
                name,
                egui::FontId::proportional(11.0),
                Color32::from_gray(40),
            );
            y += 15.0;
        }
        if let Some(m) = self.current_mode() {
            p.text(
                rect.left_bottom() + egui::vec2(8.0, -8.0),
                egui::Align2::LEFT_BOTTOM,
                format!(
                    "{} at {:.0} {}: {:.2} {} · ζ {}",
                    m.whirl,
                    self.unit.from_rad_s(self.mode_speed),
                    unit_label(self.unit),
                    self.unit.from_rad_s(m.wd),
                    freq_label(self.unit),
                    plots::fixed(m.zeta, 4)
                ),
                egui::FontId::proportional(13.0),
                Color32::from_gray(30),
            );
        }
        response.on_hover_text("Drag: rotate · right-drag: pan · scroll: zoom · Home: reset");
    }

    fn mesh(&mut self) -> Option<Arc<scene::Mesh>> {
        let m = self.modes.as_ref()?;
        let key = {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            self.selected_mode.hash(&mut h);
            self.anim.phase.to_bits().hash(&mut h);
            self.anim.amplitude.to_bits().hash(&mut h);
            self.anim.orbits.hash(&mut h);
            self.anim.ghost.hash(&mut h);
            h.finish()
        };
        if let Some((k, mesh)) = &self.scene_cache
            && *k == key
        {
            return Some(mesh.clone());
        }
        let opts = SceneOptions {
            phase: self.anim.phase,
            amplitude: self.anim.amplitude,
            orbits: self.anim.orbits,
            ghost: self.anim.ghost,
        };
        let mesh = Arc::new(scene::build(
            &m.model,
            m.modes.modes.get(self.selected_mode),
            &opts,
        ));
        self.scene_cache = Some((key, mesh.clone()));
        Some(mesh)
    }

    /// A mode as the picker names it: numbered from 1, as `whirl modes` and `--mode` number it.
    fn mode_line(&self, i: usize, md: &Mode) -> String {
        let fu = freq_label(self.unit);
        format!(
            "{}: {} {:.2} {fu}, ζ {}",
            i + 1,
            md.whirl,
            self.unit.from_rad_s(md.wd),
            plots::fixed(md.zeta, 4)
        )
    }

    fn mode_label(&self) -> String {
        match self.current_mode() {
            Some(m) => self.mode_line(self.selected_mode, m),
            None => "no mode".into(),
        }
    }

    /// The header's critical speeds of a model of several shafts at different speeds: each
    /// shaft's own 1X (its speed ratio's order line) with the lateral modes it or the stator
    /// carries. Crossings of a mode another shaft carries are left out of its list (an unbalance
    /// of this shaft does not excite it where the shafts are not coupled) and named on hover.
    fn shaft_criticals(&self, ui: &mut Ui, s: &Sweep, shafts: &[plots::ShaftGroup], off: &[usize]) {
        const SHOWN: usize = 4;
        let u = unit_label(self.unit);
        let mut parts = Vec::new();
        let mut others = Vec::new();
        for g in shafts {
            let mut mine = Vec::new();
            for (i, c) in s.criticals.iter().enumerate() {
                if c.order != g.order || off.contains(&i) || plots::axial_or_torsional(c.whirl) {
                    continue;
                }
                match c.rotor {
                    Some(r) if !g.rotors.contains(&r) => others.push(format!(
                        "{}X {:.0} {u} {}: a mode of {}",
                        plots::fmt_tick(c.order),
                        self.unit.from_rad_s(c.speed),
                        c.whirl,
                        s.model.rotors.get(r).map_or("?", |r| r.name.as_str())
                    )),
                    _ => mine.push(format!("{:.0}", self.unit.from_rad_s(c.speed))),
                }
            }
            let more = match mine.len().saturating_sub(SHOWN) {
                0 => String::new(),
                n => format!(" +{n}"),
            };
            mine.truncate(SHOWN);
            let list = if mine.is_empty() {
                "none".to_owned()
            } else {
                format!("{}{more}", mine.join(", "))
            };
            let order = if g.order == 1.0 {
                String::new()
            } else {
                format!(" ({}X)", plots::fmt_tick(g.order))
            };
            parts.push(format!("{}{order}: {list}", g.names));
        }
        let r = ui.label(format!("1X critical · {} {u}", parts.join(" · ")));
        let mut tip = "Each shaft's own 1X critical speeds: the crossings of its speed-ratio \
                       order line by the lateral modes that shaft (or the stator) carries most \
                       energy in."
            .to_owned();
        if !others.is_empty() {
            tip.push_str(&format!(
                "\nLeft out, modes of another shaft on this shaft's order line (its unbalance \
                 does not excite them where the shafts are not coupled):\n{}",
                others.join("\n")
            ));
        }
        r.on_hover_text(tip);
    }

    /// The Campbell diagram with its toolbar.
    pub fn view_campbell(&mut self, ui: &mut Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.label("Units:");
            ui.selectable_value(&mut self.unit, SpeedUnit::Rpm, "rpm");
            ui.selectable_value(&mut self.unit, SpeedUnit::Hz, "Hz");
            ui.selectable_value(&mut self.unit, SpeedUnit::RadPerS, "rad/s");
            ui.separator();
            ui.checkbox(&mut self.by_log_dec, "colour by log dec");
            if let Some(s) = &self.sweep {
                ui.separator();
                // The first few 1X critical speeds on the curves; how many more there are
                // (their markers tell their values on hover), and the heavily damped roots
                // that no curve crosses near (listed on hover).
                const SHOWN: usize = 6;
                let off = plots::off_curve_criticals(s);
                let shafts = plots::shaft_groups(&s.model, &s.settings.orders);
                if shafts.len() > 1 {
                    self.shaft_criticals(ui, s, &shafts, &off);
                }
                let all: Vec<f64> = s
                    .criticals
                    .iter()
                    .enumerate()
                    .filter(|(i, c)| {
                        shafts.len() <= 1
                            && c.order == 1.0
                            && !off.contains(i)
                            && !plots::axial_or_torsional(c.whirl)
                    })
                    .map(|(_, c)| self.unit.from_rad_s(c.speed))
                    .collect();
                let twist: Vec<String> = s
                    .criticals
                    .iter()
                    .filter(|c| plots::axial_or_torsional(c.whirl))
                    .map(|c| {
                        format!(
                            "{}X {:.0} {} {}",
                            plots::fmt_tick(c.order),
                            self.unit.from_rad_s(c.speed),
                            unit_label(self.unit),
                            c.whirl
                        )
                    })
                    .collect();
                let crit: Vec<String> = all.iter().take(SHOWN).map(|v| format!("{v:.0}")).collect();
                let more = match all.len().saturating_sub(SHOWN) {
                    0 => String::new(),
                    n => format!(" and {n} more"),
                };
                if shafts.len() > 1 {
                } else if all.is_empty() {
                    ui.label("no 1X critical speed in range");
                } else {
                    ui.label(format!(
                        "1X critical: {} {}{more}",
                        crit.join(", "),
                        unit_label(self.unit)
                    ));
                }
                if !twist.is_empty() {
                    ui.label(format!("· {} axial/torsional", twist.len()))
                        .on_hover_text(format!(
                            "Critical speeds of axial and torsional modes (grey markers): an \
                             unbalance, a lateral force, does not excite them; an axial or \
                             torsional excitation at that order would.\n{}",
                            twist.join("\n")
                        ));
                }
                if !off.is_empty() {
                    let roots: Vec<String> = off
                        .iter()
                        .map(|&i| {
                            let c = &s.criticals[i];
                            format!(
                                "{}X {:.0} {} {} (ζ {})",
                                plots::fmt_tick(c.order),
                                self.unit.from_rad_s(c.speed),
                                unit_label(self.unit),
                                c.whirl,
                                plots::fixed(c.zeta, 2)
                            )
                        })
                        .collect();
                    ui.label(format!("· {} off the curves", off.len()))
                        .on_hover_text(format!(
                            "Synchronous critical speeds (λ = i·n·Ω) that no tracked curve \
                             crosses its order line within 1 % of: heavily damped modes, for \
                             which ω_d = nΩ and the synchronous root part.\n{}",
                            roots.join("\n")
                        ));
                }
            }
        });
        let Some(sweep) = self.sweep.clone() else {
            ui.label("Solving…");
            return;
        };
        let style = CampbellStyle {
            unit: self.unit,
            by_log_dec: self.by_log_dec,
            operating: self.operating,
            selected: self.selection.map(|s| (s.curve, s.point)),
        };
        let (rect, clicked) = plots::campbell(ui, &sweep, &style);
        self.campbell_rect = Some(rect);
        if let Some((c, i)) = clicked {
            self.select(c, i);
        }
    }

    /// Log dec against speed.
    pub fn view_stability(&mut self, ui: &mut Ui) {
        match self.sweep.clone() {
            Some(s) => {
                let selected = self.selection.map(|s| (s.curve, s.point));
                let (rect, clicked) = plots::stability(ui, &s, self.unit, selected);
                self.stability_rect = Some(rect);
                if let Some((c, i)) = clicked {
                    self.select(c, i);
                }
            }
            None => {
                ui.label("Solving…");
            }
        }
    }

    /// The unbalance response views (Bode, polar, orbits at the selected speed).
    pub fn view_response(&mut self, ui: &mut Ui, view: View) {
        let Some(s) = self.sweep.clone() else {
            ui.label("Solving…");
            return;
        };
        match view {
            View::Bode => {
                // The refined peaks of the extras job, when it solved this very model over
                // this very speed range.
                let ex = self.extras.clone();
                let refined = ex
                    .as_ref()
                    .filter(|e| *e.model == *s.model && e.settings.speeds == s.settings.speeds)
                    .and_then(|e| e.peaks.as_deref());
                self.response_rect = Some(plots::bode(ui, &s, self.unit, refined));
            }
            View::Polar => plots::polar(ui, &s, self.unit),
            View::Shape => plots::shape(ui, &s, self.mode_speed, self.unit),
            _ => {
                plots::orbits(ui, &s, self.mode_speed, self.unit, self.anim.phase);
                if self.anim.playing {
                    ui.ctx().request_repaint();
                }
            }
        }
    }

    /// Run-up waterfall, time history and harmonic balance.
    pub fn view_extras(&mut self, ui: &mut Ui, view: View) {
        let Some(ex) = self.extras.clone() else {
            ui.label("Solving the run-up…");
            return;
        };
        match view {
            View::Waterfall => plots::waterfall(ui, &ex, self.unit),
            View::History => plots::history(ui, &ex, self.unit),
            View::Ucs => plots::ucs(ui, &ex, self.unit),
            _ => plots::harmonic(ui, &ex, self.unit),
        }
    }

    /// The NC2O matrix of the selected step, with a step slider.
    pub fn view_nc2o(&mut self, ui: &mut Ui) {
        let Some(s) = self.sweep.clone() else {
            ui.label("Solving…");
            return;
        };
        let n = s.campbell.nc2o.len();
        if n > 0 {
            // The slider reads and takes the step numbers the title and the JSON use (from 1),
            // not the index into the list.
            let steps: Vec<usize> = s.campbell.nc2o.iter().map(|st| st.step).collect();
            let shown = steps.clone();
            ui.add(
                egui::Slider::new(&mut self.nc2o_step, 0..=n - 1)
                    .text("step")
                    .custom_formatter(move |v, _| {
                        shown
                            .get(v.round().max(0.0) as usize)
                            .map_or(String::new(), |st| st.to_string())
                    })
                    .custom_parser(move |t| {
                        let want: usize = t.trim().parse().ok()?;
                        steps.iter().position(|&st| st == want).map(|i| i as f64)
                    }),
            );
        }
        plots::nc2o(ui, &s, self.nc2o_step, self.unit);
    }

    /// The mode table at the selected speed.
    pub fn view_table(&mut self, ui: &mut Ui) {
        let Some(m) = self.modes.clone() else {
            ui.label("Solving…");
            return;
        };
        let u = self.unit;
        let fu = freq_label(u);
        ui.label(
            RichText::new(format!(
                "Modes at {:.0} {}",
                u.from_rad_s(m.modes.omega_ref),
                unit_label(u)
            ))
            .strong(),
        );
        egui::Grid::new("mode table").striped(true).show(ui, |ui| {
            let rotor_names: Vec<String> = m.model.rotors.iter().map(|r| r.name.clone()).collect();
            let mut heads = vec![
                "#".to_owned(),
                format!("ω_d ({fu})"),
                "ζ".into(),
                "log dec".into(),
                "whirl".into(),
            ];
            heads.extend(rotor_names.iter().map(|n| format!("E {n}")));
            heads.extend(["E stator".into(), "residual".into()]);
            for h in heads {
                ui.label(RichText::new(h).strong());
            }
            ui.end_row();
            for (i, md) in m.modes.modes.iter().enumerate() {
                let selected = i == self.selected_mode;
                if ui.selectable_label(selected, (i + 1).to_string()).clicked() {
                    self.selected_mode = i;
                    self.mode_picked = true;
                    self.scene_cache = None;
                }
                ui.label(format!("{:.3}", u.from_rad_s(md.wd)));
                ui.label(plots::fixed(md.zeta, 5));
                ui.label(plots::fixed(md.log_dec, 4));
                ui.colored_label(plots::whirl_color(md.whirl), md.whirl.as_str());
                for e in &md.energy.rotors {
                    ui.label(format!("{:.0} %", 100.0 * e));
                }
                ui.label(format!("{:.0} %", 100.0 * md.energy.stator));
                ui.label(format!("{:.1e}", md.residual));
                ui.end_row();
            }
        });
        if let Some(e) = &self.solve_error {
            ui.colored_label(Color32::RED, e);
        }
    }

    /// Draws one view alone (the off-screen renderer), with the same code as the window.
    pub fn show_view(&mut self, ui: &mut Ui, view: View) {
        match view {
            View::App => self.ui(ui),
            _ => {
                egui::CentralPanel::default().show(ui, |ui| match view {
                    View::Mode => self.view_mode(ui),
                    View::Campbell => self.view_campbell(ui),
                    View::Nc2o => self.view_nc2o(ui),
                    View::Stability => self.view_stability(ui),
                    View::Table => self.view_table(ui),
                    View::Bode | View::Polar | View::Orbit | View::Shape => {
                        self.view_response(ui, view)
                    }
                    View::Waterfall | View::History | View::Harmonic | View::Ucs => {
                        self.view_extras(ui, view)
                    }
                    View::App => {}
                });
            }
        }
    }
}

/// Whether two documents are the same model. A NaN read from a file is unequal to itself
/// under `==`, which would make every frame an edit and the file always unsaved: where `==`
/// says they differ, their TOML texts decide (NaN prints as `nan` in both).
pub fn same_document(a: &Document, b: &Document) -> bool {
    a == b
        || matches!(
            (toml::to_string(a), toml::to_string(b)),
            (Ok(x), Ok(y)) if x == y
        )
}

/// The first forward-whirling mode (what the app animates on start), else the first elastic one.
pub fn first_forward(modes: &[Mode]) -> usize {
    modes
        .iter()
        .position(|m| {
            use whirl_solver::analysis::Whirl;
            !m.rigid_body && matches!(m.whirl, Whirl::Fw | Whirl::Fp)
        })
        .or_else(|| modes.iter().position(|m| !m.rigid_body))
        .unwrap_or(0)
}

/// eframe's wrapper: the app plus its autosave on exit.
pub struct WindowApp(pub WhirlApp);

impl eframe::App for WindowApp {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        self.0.save_screenshots();
        self.0.ui(ui);
    }

    fn on_exit(&mut self) {
        if self.0.dirty() {
            self.0.autosave_now();
        } else if let Some(p) = &self.0.autosave {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// Writes a file; in a browser, offers it as a download under the path's file name.
fn write_file(path: &Path, bytes: &[u8], mime: &str) -> Result<(), String> {
    #[cfg(target_arch = "wasm32")]
    {
        let name = path
            .file_name()
            .map_or("whirl".into(), |n| n.to_string_lossy());
        crate::browser::download(&name, bytes, mime)
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        let _ = mime;
        std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// The app in a browser tab (the web crate's entry point): the built-in model, the 3D view's
/// pipelines installed in eframe's render state. The console and the status bar say which
/// graphics backend (WebGPU or WebGL2) it got.
#[cfg(target_arch = "wasm32")]
pub fn web_app(cc: &eframe::CreationContext<'_>) -> WindowApp {
    setup_context(&cc.egui_ctx);
    let graphics = cc.wgpu_render_state.as_ref().map_or_else(
        || "no wgpu render state".to_owned(),
        |rs| {
            let samples = crate::gpu::SceneRenderer::install(rs, 1);
            let info = rs.adapter.get_info();
            format!(
                "{:?} ({}), 3D view {samples}× MSAA",
                info.backend, info.name
            )
        },
    );
    web_sys::console::info_1(&format!("whirl: graphics {graphics}").into());
    let ctx = cc.egui_ctx.clone();
    let mut app = WhirlApp::with_default_model(Arc::new(move || ctx.request_repaint()));
    app.status = format!("graphics: {graphics}");
    WindowApp(app)
}

fn recent_path() -> PathBuf {
    recovery_path().with_file_name("recent.txt")
}

/// The recently opened files remembered from earlier sessions (those that still exist).
pub fn load_recent() -> Vec<PathBuf> {
    std::fs::read_to_string(recent_path())
        .unwrap_or_default()
        .lines()
        .map(PathBuf::from)
        .filter(|p| p.is_file())
        .take(8)
        .collect()
}

fn save_recent(list: &[PathBuf]) {
    let text: Vec<String> = list.iter().map(|p| p.display().to_string()).collect();
    let _ = std::fs::write(recent_path(), text.join("\n"));
}

/// Work found in the recovery file: the model, and the file it was made from (None: it was
/// untitled). The file's first line names that file.
#[derive(Clone, Debug)]
pub struct Recovery {
    /// The model as it was autosaved.
    pub doc: Document,
    /// The whirl/1 file the model was opened from or last saved to.
    pub source: Option<PathBuf>,
}

const RECOVERY_SOURCE: &str = "# whirl recovery of: ";

impl Recovery {
    fn header(source: Option<&Path>) -> String {
        // Absolute: the next start may run in another directory, with a file of that name.
        let source = source.map(|p| std::path::absolute(p).unwrap_or_else(|_| p.to_owned()));
        match source.map(|p| p.display().to_string()) {
            Some(s) if !s.contains('\n') => format!("{RECOVERY_SOURCE}{s}\n"),
            _ => String::new(),
        }
    }

    /// The recovery file at `path`, when it holds work that is not saved: None when there is
    /// none, when it does not read, or when its model equals its file's.
    pub fn read(path: &Path) -> Option<Recovery> {
        let text = std::fs::read_to_string(path).ok()?;
        let doc = parse_document(&text, &path.display().to_string()).ok()?;
        let source = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix(RECOVERY_SOURCE))
            .map(PathBuf::from);
        if let Some(s) = &source
            && read_whirl(s).as_ref() == Some(&doc)
        {
            return None;
        }
        Some(Recovery { doc, source })
    }
}

/// The whirl/1 model in the file at `path`, if it reads.
fn read_whirl(path: &Path) -> Option<Document> {
    let text = std::fs::read_to_string(path).ok()?;
    parse_document(&text, &path.display().to_string()).ok()
}

/// The recovery file next to the user's data.
pub fn recovery_path() -> PathBuf {
    let base = std::env::var_os("XDG_STATE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/state")))
        .unwrap_or_else(std::env::temp_dir);
    base.join("whirl").join("recovery.toml")
}

/// In a browser the page's canvas is the window (see [`web_app`]); the command line, which
/// calls this, is not part of the web build.
#[cfg(target_arch = "wasm32")]
pub fn run_window(_doc: Document, _path: Option<PathBuf>) -> Result<(), String> {
    Err("in a browser the workbench runs in the page's canvas".into())
}

/// Opens the window on `doc`. Returns an error when no window can be made (no display).
#[cfg(not(target_arch = "wasm32"))]
pub fn run_window(doc: Document, path: Option<PathBuf>) -> Result<(), String> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Whirl")
            .with_inner_size([1400.0, 860.0])
            // Below this the Campbell diagram shrinks to a few pixels.
            .with_min_inner_size([960.0, 600.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    eframe::run_native(
        "Whirl",
        options,
        Box::new(move |cc| {
            setup_context(&cc.egui_ctx);
            if let Some(rs) = &cc.wgpu_render_state {
                crate::gpu::SceneRenderer::install(rs, 1);
            }
            let ctx = cc.egui_ctx.clone();
            let mut app = WhirlApp::new(doc, path, Arc::new(move || ctx.request_repaint()));
            let rec = recovery_path();
            if let Some(dir) = rec.parent() {
                let _ = std::fs::create_dir_all(dir);
            }
            if let Some(r) = Recovery::read(&rec)
                && r.doc != app.doc
            {
                app.recovery_offer = Some(r);
            }
            app.autosave = Some(rec);
            let mut recent = load_recent();
            if let Some(p) = &app.path {
                recent.retain(|q| q != p);
                recent.insert(0, p.clone());
            }
            app.recent = recent;
            Ok(Box::new(WindowApp(app)))
        }),
    )
    .map_err(|e| e.to_string())
}

/// Gives a widget whose visible label is a separate widget its accessible name.
pub(crate) fn named(r: egui::Response, role: egui::Role, name: &str) -> egui::Response {
    r.widget_info(|| egui::WidgetInfo::labeled(role, true, name));
    r
}
