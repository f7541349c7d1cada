//! Subcommands: `check`, `modes`, `static`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use serde_json::{Value, json};
use whirl_solver::analysis::response::{self, Probe, Response, ResponseMethod, ResponseOptions};
use whirl_solver::analysis::transient::{
    ForceHistory, Scheme, SpeedProfile, TransientOptions, TransientResult,
};
use whirl_solver::analysis::{self, ModeOptions, Modes};
use whirl_solver::assembly::System;
use whirl_solver::interop;
use whirl_solver::model::{Document, FeModel, load_str};
use whirl_solver::units::{SpeedUnit, parse_speed, parse_speed_range};

/// Whirl: rotordynamics — complex modes, whirl, critical speeds.
#[derive(Parser)]
#[command(name = "whirl", version, about)]
struct Cli {
    /// Without a command: the workbench on the built-in Friswell 5.9.1 rotor (the default views
    /// as PNG files in `whirl-views/` when there is no display).
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a model and print its rotor summary (mass, CG, Ip, Id).
    Check {
        /// Model file (whirl/1 TOML); the built-in Friswell 5.9.1 rotor when omitted.
        model: Option<PathBuf>,
    },
    /// Complex modes at one speed: frequencies, damping, whirl labels, energy shares.
    Modes {
        /// Model file (whirl/1 TOML); the built-in Friswell 5.9.1 rotor when omitted.
        model: Option<PathBuf>,
        /// Reference speed with a unit: 4000rpm, 66.7Hz, 418.9rad/s (0 to 1e7 rad/s; for a
        /// rotor turning the other way, reverse its axis in the model).
        #[arg(long, default_value = "0rpm", allow_hyphen_values = true)]
        speed: String,
        /// Number of modes (lowest ω_d first); `all` for every mode.
        #[arg(long, default_value = "12", allow_hyphen_values = true)]
        count: String,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Unit for frequencies in the table: rpm, Hz or rad/s.
        #[arg(long, default_value = "rad/s")]
        unit: String,
        /// Eigensolver: dense (every mode; the reference) or sparse (the --count lowest elastic
        /// modes; for large models).
        #[arg(long, default_value = "dense")]
        method: String,
    },
    /// Campbell diagram: modes tracked over a speed range by their eigenvectors (NC2O).
    Campbell(CampbellArgs),
    /// Critical speeds from the synchronous eigenproblem, with their damping.
    Critical {
        /// Model file (whirl/1 TOML); the built-in Friswell 5.9.1 rotor when omitted.
        model: Option<PathBuf>,
        /// Excitation orders, e.g. 1,2,0.5 (each above 0, at most 1000) [default: the model's
        /// `analysis.orders`, else 1 and the speed ratio of each rotor geared to another ratio:
        /// every shaft's own 1X].
        #[arg(long, allow_hyphen_values = true)]
        orders: Option<String>,
        /// Highest speed reported, with a unit (above 0, at most 1e7 rad/s) [default: the top of
        /// the model's `analysis.speed_range`, else 30000rpm].
        #[arg(long, allow_hyphen_values = true)]
        max: Option<String>,
        /// Eigensolver: dense (every root; the reference), sparse (the lowest --modes per
        /// order), or auto (sparse above 300 DOFs).
        #[arg(long, default_value = "auto")]
        method: String,
        /// With the sparse solver: critical speeds per order.
        #[arg(long, default_value = "12", allow_hyphen_values = true)]
        modes: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Undamped critical speed map: 1X critical speeds against bearing stiffness.
    Ucs {
        /// Model file (whirl/1 TOML); the built-in Friswell 5.9.1 rotor when omitted.
        model: Option<PathBuf>,
        /// Stiffness range start:stop:count (N/m), log-spaced, e.g. 1e5:1e9:40: from 1e-3 to
        /// 1e15 N/m, 2 to 10000 values. The model needs bearings.
        #[arg(long, default_value = "1e5:1e9:40", allow_hyphen_values = true)]
        stiffness: String,
        /// Critical speeds per stiffness.
        #[arg(long, default_value = "4", allow_hyphen_values = true)]
        modes: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Benchmarks: median times of the standard cases against their targets.
    Bench {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Repetitions per case (the median is reported).
        #[arg(long, default_value = "5", allow_hyphen_values = true)]
        runs: String,
    },
    /// Synchronous unbalance response over a speed range: amplitude and phase at probes, peaks
    /// with their amplification factors (API 684 half-power method).
    Unbalance(UnbalanceArgs),
    /// Frequency response function at a fixed rotor speed: a unit force at one DOF, the
    /// response at another.
    Frf(FrfArgs),
    /// Transient response through a speed profile (run-up, coast-down, constant): Newmark
    /// average acceleration, unbalance forces with their Ω̇ terms.
    Transient(TransientArgs),
    /// Harmonic balance: the periodic unbalance response with the cubic bearing springs, swept
    /// up or down the speed range (jumps and hysteresis).
    Harmonic(HarmonicArgs),
    /// Opens the workbench window on a model.
    App {
        /// Model file (whirl/1 TOML); the built-in Friswell 5.9.1 rotor when omitted.
        model: Option<PathBuf>,
    },
    /// Renders a view off-screen (no window needed) to a PNG, or an animated GIF of the whirl.
    Render(RenderArgs),
    /// Imports a Nastran deck (.bdf/.dat/.nas) or a ROSS rotor file into a whirl/1 model and
    /// prints the import report (everything not carried over exactly).
    Import {
        /// Nastran deck or ROSS file.
        deck: PathBuf,
        /// Where to write the whirl/1 model (TOML); only the report is printed when omitted.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Exports a model as a Nastran SOL 107 deck or a ROSS rotor file; prints the export report.
    Export {
        /// Model file (any format Whirl reads).
        model: PathBuf,
        /// Target format: nastran or ross.
        #[arg(long)]
        to: String,
        /// Output file.
        out: PathBuf,
    },
    /// Static deflection under gravity and the bearing reactions.
    Static {
        /// Model file (whirl/1 TOML); the built-in Friswell 5.9.1 rotor when omitted.
        model: Option<PathBuf>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// Arguments of `whirl unbalance`.
#[derive(clap::Args)]
struct UnbalanceArgs {
    /// Model file (whirl/1 TOML) with `[[unbalances]]`.
    model: PathBuf,
    /// Speed range start:stop:count, e.g. 0:10000rpm:401 (0 to 1e7 rad/s) [default: the model's
    /// `analysis.speed_range` in 401 speeds, else 0:10000rpm:401].
    #[arg(long, allow_hyphen_values = true)]
    speeds: Option<String>,
    /// Output DOF NODE:x|y|z, a free one (repeatable); default: x and y at every disk and
    /// unbalance node.
    #[arg(long)]
    probe: Vec<String>,
    /// Operating speed range MIN:MAX with a unit (e.g. 3000:3600rpm; 0 < MIN < MAX ≤ 1e7
    /// rad/s), for separation margins [default: the model's `analysis.operating`].
    #[arg(long, allow_hyphen_values = true)]
    operating: Option<String>,
    #[command(flatten)]
    out: ResponseArgs,
}

/// The solver and output arguments `whirl unbalance` and `whirl frf` share.
#[derive(clap::Args)]
struct ResponseArgs {
    /// Solver: direct (the full dynamic stiffness) or modal (a reduced basis).
    #[arg(long, default_value = "direct")]
    method: String,
    /// Modes in the modal basis: the lowest elastic modes at rest that the applied forces
    /// excite (modes they do no work on, such as torsional or axial ones under unbalance, are
    /// passed over).
    #[arg(long, default_value = "20", allow_hyphen_values = true)]
    modes: String,
    /// Print one JSON object.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Write the swept variable, amplitude and phase of every probe to a CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// Arguments of `whirl harmonic`.
#[derive(clap::Args)]
struct HarmonicArgs {
    /// Model file (whirl/1 TOML) with nonlinear elements (`cubic` bearings, `[[rubs]]`,
    /// `[[squeeze_films]]`, `[[cracks]]`) and `[[unbalances]]`.
    model: PathBuf,
    /// Speed range start:stop:count, every speed above 0 and at most 1e7 rad/s [default: the
    /// model's `analysis.speed_range` in 241 speeds (a range from 0 starts one step above it),
    /// else 60:300rad/s:241].
    #[arg(long, allow_hyphen_values = true)]
    speeds: Option<String>,
    /// Harmonics of the rotor speed kept (1 to 50).
    #[arg(long, default_value = "3", allow_hyphen_values = true)]
    harmonics: String,
    /// Sweep direction: up, down or both.
    #[arg(long, default_value = "up")]
    sweep: String,
    /// Sub-harmonic order ν: the base frequency is the rotor speed over ν (1: none).
    #[arg(long, default_value = "1", allow_hyphen_values = true)]
    subharmonic: String,
    /// Include gravity as a static load (adds the constant term).
    #[arg(long)]
    gravity: bool,
    /// Output DOF NODE:x|y|z, a free one (repeatable); default: x and y at every disk and
    /// unbalance node.
    #[arg(long)]
    probe: Vec<String>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `whirl transient`.
#[derive(clap::Args)]
struct TransientArgs {
    /// Model file (whirl/1 TOML).
    model: PathBuf,
    /// Speed profile: ramp:FROM:TO:DURATION (e.g. ramp:0:10000rpm:5s), const:SPEED:DURATION,
    /// or table:FILE (CSV lines `time_s,speed_rad_s`, times increasing); speeds 0 to 1e7
    /// rad/s.
    #[arg(long)]
    profile: String,
    /// Time step, s (default: 1/40 of the period at the top speed, at most 1e-3); at most the
    /// profile's duration, and at most 2e7 steps.
    #[arg(long, allow_hyphen_values = true)]
    dt: Option<String>,
    /// Output DOF NODE:x|y|z, a free one (repeatable); default: x and y at every disk and
    /// unbalance node.
    #[arg(long)]
    probe: Vec<String>,
    /// Include gravity as a constant load.
    #[arg(long)]
    gravity: bool,
    /// HHT-α numerical damping, −1/3 ≤ α ≤ 0 (0: Newmark's average acceleration).
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    alpha: String,
    /// Adaptive step: keep the local error estimate below TOL times the largest displacement
    /// (the step given by --dt is then the largest).
    #[arg(long, allow_hyphen_values = true)]
    adaptive: Option<String>,
    /// External force history NODE:DIR:FILE (DIR x, y, z, rx, ry, rz, a free one; FILE CSV
    /// lines `time_s,value` in N or N·m, times increasing, held at its end values); repeatable.
    #[arg(long)]
    force: Vec<String>,
    /// Print one JSON object.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Write time, speed and the probes' displacements to a CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// Arguments of `whirl frf`.
#[derive(clap::Args)]
struct FrfArgs {
    /// Model file (whirl/1 TOML).
    model: PathBuf,
    /// Rotor (reference) speed with a unit (0 to 1e7 rad/s).
    #[arg(long, default_value = "0rpm", allow_hyphen_values = true)]
    speed: String,
    /// Excitation frequencies start:stop:count, e.g. 0:500Hz:1001 (0 to 1e7 rad/s). At 0 the
    /// receptance of a DOF that no stiffness holds (rigid-body motion) is unbounded: reported
    /// with a note, as null in JSON and inf in CSV.
    #[arg(long, default_value = "0:500Hz:1001", allow_hyphen_values = true)]
    freqs: String,
    /// Force input DOF NODE:x|y|z, a free one.
    #[arg(long)]
    input: String,
    /// Response DOF NODE:x|y|z, a free one (repeatable).
    #[arg(long, required = true)]
    output: Vec<String>,
    /// Unit for the excitation frequencies in the table: rpm, Hz or rad/s (JSON and CSV stay
    /// in rad/s).
    #[arg(long, default_value = "Hz")]
    unit: String,
    #[command(flatten)]
    out: ResponseArgs,
}

/// Arguments of `whirl render`.
#[derive(clap::Args)]
struct RenderArgs {
    /// Model file (whirl/1 TOML); the built-in Friswell 5.9.1 rotor when omitted.
    model: Option<PathBuf>,
    /// What to draw: mode, campbell, nc2o, stability, table, bode, polar, orbit, shape, waterfall,
    /// history, harmonic, ucs (the undamped critical speed map) or app (the whole window).
    #[arg(long, default_value = "app")]
    view: String,
    /// Speed of the mode shown, with a unit, 0 to 1e7 rad/s (default: 4000 rpm); the orbit
    /// and shape views show the nearest speed of their response sweep, named in their title.
    #[arg(long, allow_hyphen_values = true)]
    speed: Option<String>,
    /// Number of the mode shown at that speed, from 1 as `whirl modes` lists them (default: the
    /// first forward mode).
    #[arg(long, allow_hyphen_values = true)]
    mode: Option<String>,
    /// Animation phase as a fraction of a whirl period, 0 to 1.
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    phase: String,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720")]
    size: String,
    /// With a .gif output: the number of frames of one whirl period (default 32).
    #[arg(long, allow_hyphen_values = true)]
    frames: Option<String>,
    /// Top speed of the Campbell sweep, with a unit (above 0, at most 1e7 rad/s) [default: a
    /// Nastran deck's CAMPBLL speeds, else the model's `analysis.speed_range`, else 10000rpm]
    #[arg(long, allow_hyphen_values = true)]
    max: Option<String>,
    /// Output file (.png, or .gif with --frames).
    #[arg(long)]
    out: PathBuf,
}

/// A failure with its exit status.
struct Failure {
    code: u8,
    message: String,
}

fn user(message: impl Into<String>) -> Failure {
    Failure {
        code: 2,
        message: message.into(),
    }
}

fn solver(message: impl std::fmt::Display) -> Failure {
    Failure {
        code: 1,
        message: format!("error: {message}"),
    }
}

/// The fastest speed or frequency the command line takes, rad/s (9.5e7 rpm, 1.6 MHz). The
/// fastest machines spin near 1e6 rpm (1e5 rad/s), and no beam model has a meaningful mode near
/// 1e7 rad/s; far beyond it −ω²M swamps K to round-off (residuals of 2e7 at 1e20 rpm), so a
/// larger number is a typo, not a question the solver can answer.
const MAX_SPEED_RAD_S: f64 = 1e7;

/// The stiffness range `ucs --stiffness` takes, N/m. Below 1e-3 N/m a bearing holds nothing (a
/// 1 kg rotor on it would have ω_n ≈ 0.03 rad/s); above 1e15 N/m it is rigid far beyond any
/// shaft's own lateral stiffness (at most about 1e10 N/m), and the map only measures
/// round-off (the model files' own cap, 1e30, is for numbers of every kind).
const STIFFNESS_RANGE_N_M: (f64, f64) = (1e-3, 1e15);

/// The highest excitation order `--orders` takes: blade-passing and gear-mesh orders stay far
/// below it, and a higher one puts every critical speed below the round-off of the eigenvalues.
const MAX_ORDER: f64 = analysis::MAX_ORDER;

/// The most time steps a transient run from the command line takes (about an hour's run of a
/// small model; the library itself allows more, 5e7). Every step-count error says this one.
const MAX_STEPS: f64 = 2e7;

/// What a speed argument is, which decides its rule and how its errors read.
#[derive(Clone, Copy, PartialEq)]
enum Quantity {
    /// A rotor speed: 0 to [`MAX_SPEED_RAD_S`]. A rotor turning the other way is modelled by
    /// reversing its axis in the model, so that forward and backward whirl keep their meaning
    /// along a sweep (a Campbell through zero speed would swap them mid-curve).
    Speed,
    /// A rotor speed that must be above zero (a top speed, harmonic balance speeds).
    PositiveSpeed,
    /// An excitation frequency: 0 to [`MAX_SPEED_RAD_S`] (the response at −ω is the complex
    /// conjugate of the one at ω, so negative frequencies add nothing).
    Frequency,
}

impl Quantity {
    /// Whether `w` (rad/s) is allowed, and if not, why.
    fn check(self, w: f64) -> Result<(), String> {
        if self == Quantity::PositiveSpeed && (w.is_nan() || w <= 0.0) {
            return Err("speeds must be above zero".into());
        }
        if w < 0.0 {
            return Err(match self {
                Quantity::Frequency => {
                    "frequencies must not be negative (the response at −ω is the conjugate of \
                     the one at ω)"
                        .into()
                }
                _ => "speeds must not be negative (for a rotor turning the other way, reverse \
                      its axis in the model)"
                    .into(),
            });
        }
        if w.is_nan() || w > MAX_SPEED_RAD_S {
            return Err(format!(
                "speeds and frequencies are at most {MAX_SPEED_RAD_S:e} rad/s ({:.2e} rpm, \
                 {:.2e} Hz)",
                SpeedUnit::Rpm.from_rad_s(MAX_SPEED_RAD_S),
                SpeedUnit::Hz.from_rad_s(MAX_SPEED_RAD_S)
            ));
        }
        Ok(())
    }

    /// A parse error of the solver's, in this quantity's words.
    fn reword(self, message: &str) -> String {
        if self != Quantity::Frequency {
            return message.to_owned();
        }
        message
            .replace("speed range", "frequency range")
            .replace("e.g. 0:10000rpm:101", "e.g. 0:500Hz:1001")
            .replace(" speeds", " frequencies")
            .replace("speed '", "frequency '")
            .replace("e.g. 4000rpm", "e.g. 500Hz")
    }
}

/// One speed or frequency with a unit given to `flag`, in rad/s, within `what`'s rule.
fn speed_arg(flag: &str, s: &str, what: Quantity) -> Result<f64, Failure> {
    let w = parse_speed(s)
        .map_err(|e| user(format!("error: {flag}: {}", what.reword(&e.to_string()))))?;
    what.check(w)
        .map_err(|why| user(format!("error: {flag} '{s}': {why}")))?;
    Ok(w)
}

/// Most points of a response sweep's range (`--speeds`, `--freqs`).
const MAX_RANGE: usize = 100_000;

/// A range `start:stop:count` (at most `most` points) given to `flag`, in rad/s, every point
/// within `what`'s rule.
fn range_arg(flag: &str, s: &str, what: Quantity, most: usize) -> Result<Vec<f64>, Failure> {
    let range = parse_speed_range(s, most)
        .map_err(|e| user(format!("error: {flag}: {}", what.reword(&e))))?;
    for w in [range[0], range[range.len() - 1]] {
        what.check(w)
            .map_err(|why| user(format!("error: {flag} '{s}': {why}")))?;
    }
    Ok(range)
}

/// Parses the command line and runs it.
pub fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let command = cli.command.unwrap_or(Command::App { model: None });
    // No command writes over the model it reads (a `--csv` or `--out` naming it by mistake).
    let files: Option<(Option<&Path>, &Path)> = match &command {
        Command::Unbalance(a) => a.out.csv.as_deref().map(|o| (Some(a.model.as_path()), o)),
        Command::Frf(a) => a.out.csv.as_deref().map(|o| (Some(a.model.as_path()), o)),
        Command::Transient(a) => a.csv.as_deref().map(|o| (Some(a.model.as_path()), o)),
        Command::Campbell(a) => a.csv.as_deref().map(|o| (a.model.as_deref(), o)),
        Command::Render(a) => Some((a.model.as_deref(), a.out.as_path())),
        _ => None,
    };
    if let Some((Some(input), out)) = files
        && let Err(f) = refuse_overwrite(input, out)
    {
        eprintln!("{}", f.message);
        return ExitCode::from(f.code);
    }
    let result = match command {
        Command::App { model } => open_app(model.as_deref()),
        Command::Unbalance(args) => unbalance(&args),
        Command::Frf(args) => frf(&args),
        Command::Transient(args) => transient(&args),
        Command::Harmonic(args) => harmonic(&args),
        Command::Render(args) => render(&args),
        Command::Check { model } => check(model.as_deref()),
        Command::Modes {
            model,
            speed,
            count,
            json,
            unit,
            method,
        } => parse_method(&method)
            .and_then(|m| modes(model.as_deref(), &speed, &count, json, &unit, m)),
        Command::Static { model, json } => statics(model.as_deref(), json),
        Command::Ucs {
            model,
            stiffness,
            modes,
            json,
        } => ucs(model.as_deref(), &stiffness, &modes, json),
        Command::Bench { json, runs } => bench(json, &runs),
        Command::Critical {
            model,
            orders,
            max,
            method,
            modes,
            json,
        } => critical(
            model.as_deref(),
            orders.as_deref(),
            max.as_deref(),
            &method,
            &modes,
            json,
        ),
        Command::Campbell(args) => campbell(&args),
        Command::Import { deck, out } => import(&deck, out.as_deref()),
        Command::Export { model, to, out } => export(&model, &to, &out),
    };
    match result {
        Ok(text) => {
            // A closed pipe (`whirl … | head`) is not an error worth a panic.
            use std::io::Write;
            let _ = writeln!(std::io::stdout().lock(), "{text}");
            ExitCode::SUCCESS
        }
        Err(f) => {
            eprintln!("{}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// Why a fixed DOF (full index) can be neither probed nor loaded.
fn fixed_dof(model: &FeModel, full: usize) -> String {
    let dir = ["x", "y", "z", "rx", "ry", "rz"][full % 6];
    format!(
        "{}:{dir} is fixed in the model: it neither moves nor takes a force",
        model.nodes[full / 6].name
    )
}

/// `NODE:DIR` of `--probe`, `--input` and `--output`: a free translation of a node.
fn parse_probe(model: &FeModel, system: &System, flag: &str, s: &str) -> Result<Probe, Failure> {
    let bad = |why: &str| user(format!("error: {flag} '{s}': {why}"));
    let (node, dir) = s
        .rsplit_once(':')
        .ok_or_else(|| bad("expected NODE:DIR with DIR x, y or z (e.g. D1:x)"))?;
    let dir = match dir.trim() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        _ => return Err(bad("the direction must be x, y or z")),
    };
    let node = model.node_index(node.trim()).ok_or_else(|| {
        if node.contains(':') {
            bad("expected NODE:DIR with one colon and DIR x, y or z (e.g. D1:x)")
        } else {
            bad("no node of that name in the model")
        }
    })?;
    if system.dofs.combos[node * 6 + dir].is_empty() {
        return Err(bad(&fixed_dof(model, node * 6 + dir)));
    }
    Ok(Probe { node, dir })
}

fn parse_response_method(method: &str, modes: &str) -> Result<ResponseOptions, Failure> {
    let method = match method {
        "direct" => ResponseMethod::Direct,
        "modal" => ResponseMethod::Modal {
            modes: parse_positive("--modes", modes)?,
        },
        _ => {
            return Err(user(format!(
                "error: --method '{method}': expected direct or modal"
            )));
        }
    };
    Ok(ResponseOptions { method })
}

fn probe_name(model: &FeModel, p: Probe) -> String {
    format!("{}:{}", model.nodes[p.node].name, p.dir_name())
}

/// A bearing's name and its transmitted force amplitudes in a and b at every speed, N.
type BearingForces = (String, Vec<f64>, Vec<f64>);

/// The force amplitudes every bearing transmits at every entry of a response (the harmonics'
/// amplitudes added, as for the probes).
fn bearing_force_table(model: &FeModel, resp: &Response) -> Vec<BearingForces> {
    let mut out: Vec<BearingForces> = model
        .bearings
        .iter()
        .map(|b| (b.name.clone(), Vec::new(), Vec::new()))
        .collect();
    for (w, hs) in resp.axis.iter().zip(&resp.harmonics) {
        let mut sum = vec![[0.0; 2]; out.len()];
        for h in hs {
            for (k, (_, f)) in response::bearing_forces(model, h, *w).iter().enumerate() {
                sum[k][0] += f[0];
                sum[k][1] += f[1];
            }
        }
        for (o, f) in out.iter_mut().zip(&sum) {
            o.1.push(f[0]);
            o.2.push(f[1]);
        }
    }
    out
}

/// What a forced response sweeps, which names its output.
#[derive(Clone, Copy)]
enum Sweep {
    /// Unbalance response over rotor speeds: amplitudes in m, peaks with the API 684
    /// amplification factor and separation margin.
    Unbalance,
    /// FRF over excitation frequencies, shown in the unit given: receptances in m/N, peaks with
    /// their half-power quality factor ω/(ω₂ − ω₁) (no separation margin: there is no
    /// operating range of an excitation frequency).
    Frf(SpeedUnit),
}

impl Sweep {
    /// JSON key and CSV column of the swept variable.
    fn axis_key(self) -> &'static str {
        match self {
            Sweep::Unbalance => "speeds_rad_s",
            Sweep::Frf(_) => "freqs_rad_s",
        }
    }

    /// JSON key and CSV column suffix of a probe's magnitude.
    fn value_key(self) -> &'static str {
        match self {
            Sweep::Unbalance => "amplitude_m",
            Sweep::Frf(_) => "receptance_m_per_n",
        }
    }

    /// Unit of a probe's magnitude.
    fn value_unit(self) -> &'static str {
        match self {
            Sweep::Unbalance => "m",
            Sweep::Frf(_) => "m/N",
        }
    }
}

/// What the text and JSON say of an undamped resonance.
const UNBOUNDED_NOTE: &str = "undamped resonance: the response is unbounded there, so it has no \
     half-power points and no amplification (Q) factor";

/// A point of a response with no finite value, and why.
struct Unbounded {
    /// Index into the probes.
    probe: usize,
    /// Index on the swept axis.
    point: usize,
    /// Why, in a sentence that names the DOFs.
    why: String,
    /// Not known to be unbounded: the solve gave no finite value there (`nan` in CSV, "not
    /// computed" in the notes).
    unknown: bool,
}

/// Where an FRF's receptance at zero frequency is unbounded, for each output (why, or `None`
/// where it is finite). A static force at `input` that does work on a motion no stiffness
/// resists (a rigid-body mode of K̃ at the rotor speed) moves the model without limit: the
/// receptance goes as −Σ_r φ_r(o)·φ_r(i)/(φ_rᵀMφ_r)/ω², and it is unbounded at output `o`
/// unless that sum vanishes (a point that the rigid motions leave still, such as the centre of
/// percussion of a free rotor). The solve itself cannot tell: round-off turns the singular
/// factorisation into NaN or into a huge finite number (1e24 m/N). Models of more than 600
/// DOFs are left to the check for non-finite values. The sum takes the rigid motion's right
/// shape at the input too, which is its left one only where the stiffness is symmetric (a
/// cross-coupled bearing on an otherwise free model would need the left shape).
fn unbounded_at_rest(
    model: &FeModel,
    system: &System,
    speed: f64,
    input: Probe,
    outputs: &[Probe],
) -> Vec<Option<String>> {
    let none = vec![None; outputs.len()];
    let n = system.dofs.n();
    // The check is a dense eigensolve of the whole model (seconds at 1000 DOFs, minutes at
    // 1500): beyond 600 DOFs the 0 Hz point is left to the check for non-finite values.
    if n > 600 {
        return none;
    }
    let opts = ModeOptions {
        count: None,
        method: analysis::Method::Dense,
        ..ModeOptions::default()
    };
    let Ok(ms) = analysis::modes(model, system, speed, &opts) else {
        return none;
    };
    let m = system.at_speed(speed).m;
    let (cp, ri, val) = (m.col_ptr(), m.row_idx(), m.val());
    // Each rigid-body mode's shape (every node), label and modal mass φᵀMφ.
    let rigid: Vec<(&analysis::Mode, whirl_solver::c64)> = ms
        .modes
        .iter()
        .filter(|md| md.rigid_body)
        .map(|md| {
            let q = &md.right[..n];
            let mut mq = whirl_solver::c64::new(0.0, 0.0);
            for j in 0..n {
                for p in cp[j]..cp[j + 1] {
                    mq += q[ri[p]] * q[j] * val[p];
                }
            }
            (md, mq)
        })
        .filter(|(_, mq)| mq.norm() > 0.0)
        .collect();
    // The size of a rigid-body receptance on this model, against which a sum counts as zero.
    let scale: f64 = rigid
        .iter()
        .map(|(md, mq)| {
            let big = md
                .shape
                .iter()
                .flatten()
                .fold(0.0f64, |b, z| b.max(z.norm()));
            big * big / mq.norm()
        })
        .sum();
    let at = |md: &analysis::Mode, p: Probe| md.shape[p.node][p.dir];
    outputs
        .iter()
        .map(|&o| {
            let mut sum = whirl_solver::c64::new(0.0, 0.0);
            let mut labels: Vec<&str> = Vec::new();
            for (md, mq) in &rigid {
                let term = at(md, o) * at(md, input) / *mq;
                sum += term;
                if term.norm() > 1e-8 * scale && !labels.contains(&md.whirl.as_str()) {
                    labels.push(md.whirl.as_str());
                }
            }
            (sum.norm() > 1e-8 * scale).then(|| {
                format!(
                    "no stiffness holds the model against a static force at {}: it moves \
                     rigidly ({} rigid-body motion), so the receptance of {} is unbounded at \
                     zero frequency",
                    probe_name(model, input),
                    labels.join(", "),
                    probe_name(model, o)
                )
            })
        })
        .collect()
}

/// Probes as JSON and CSV, and the peak list (shared by unbalance and frf); `eval` solves one
/// probe at one point of the axis, to refine the peaks between samples. The points of
/// `unbounded`, and any other point whose solve gave no finite value, are reported as
/// unbounded (`null` in JSON, `inf` in CSV, a note in the text) and left out of the peaks and
/// the largest values.
#[allow(clippy::too_many_arguments)]
fn response_output(
    model: &FeModel,
    resp: &Response,
    probes: &[Probe],
    operating: Option<(f64, f64)>,
    sweep: Sweep,
    json: bool,
    csv: Option<&Path>,
    eval: &dyn Fn(Probe, f64) -> Option<f64>,
    bearings: &[BearingForces],
    mut unbounded: Vec<Unbounded>,
) -> Result<String, Failure> {
    let (axis_key, value_key, value_unit) =
        (sweep.axis_key(), sweep.value_key(), sweep.value_unit());
    let mut data: Vec<(Probe, Vec<f64>, Vec<f64>)> = probes
        .iter()
        .map(|&p| {
            let (a, ph) = resp.probe(p);
            (p, a, ph)
        })
        .collect();
    for (k, (_, a, _)) in data.iter().enumerate() {
        for (i, v) in a.iter().enumerate() {
            if !v.is_finite() && !unbounded.iter().any(|u| u.probe == k && u.point == i) {
                unbounded.push(Unbounded {
                    probe: k,
                    point: i,
                    why: "the solve gave no finite value: the dynamic stiffness is singular \
                          there (at 0 Hz, a rigid-body motion anywhere in the model, such as a \
                          free axial or torsional one, makes the whole static solve singular; \
                          start the frequencies just above 0)"
                        .into(),
                    unknown: true,
                });
            }
        }
    }
    unbounded.sort_by_key(|u| (u.probe, u.point));
    for u in &unbounded {
        data[u.probe].1[u.point] = if u.unknown { f64::NAN } else { f64::INFINITY };
        data[u.probe].2[u.point] = f64::NAN;
    }
    // Where a point of the axis is: "418.9 rad/s (4000 rpm)" for speeds, "66.667 Hz" for an
    // FRF's frequencies.
    let at = |w: f64| match sweep {
        Sweep::Unbalance => format!("{w:.1} rad/s ({:.0} rpm)", SpeedUnit::Rpm.from_rad_s(w)),
        Sweep::Frf(u) => format!("{:.3} {u}", u.from_rad_s(w)),
    };
    let unbounded_notes: Vec<String> = unbounded
        .iter()
        .map(|u| {
            format!(
                "{} at {}: {}: {}",
                probe_name(model, data[u.probe].0),
                at(resp.axis[u.point]),
                if u.unknown {
                    "not computed"
                } else {
                    "unbounded"
                },
                u.why
            )
        })
        .collect();
    let mut peak_list = Vec::new();
    for (p, a, _) in &data {
        // The peaks of the finite part of the sweep.
        let (xs, vs): (Vec<f64>, Vec<f64>) = resp
            .axis
            .iter()
            .zip(a)
            .filter(|(_, v)| v.is_finite())
            .map(|(x, v)| (*x, *v))
            .unzip();
        for pk in response::peaks_refined(&xs, &vs, operating, &|x| eval(*p, x)) {
            peak_list.push((*p, pk));
        }
    }
    if let Some(file) = csv {
        let mut out = axis_key.to_owned();
        for (p, _, _) in &data {
            let n = probe_name(model, *p);
            out += &format!(",{n} {value_key},{n} phase_rad");
        }
        out.push('\n');
        for (i, x) in resp.axis.iter().enumerate() {
            out += &x.to_string();
            for (_, a, ph) in &data {
                // An unbounded point: `inf`, and no phase; one not computed: `nan`.
                if a[i].is_finite() {
                    out += &format!(",{},{}", a[i], ph[i]);
                } else if a[i].is_nan() {
                    out += ",nan,";
                } else {
                    out += ",inf,";
                }
            }
            out.push('\n');
        }
        std::fs::write(file, out)
            .map_err(|e| user(format!("error: --csv {}: {e}", file.display())))?;
    }
    if json {
        let probes: Vec<Value> = data
            .iter()
            .map(|(p, a, ph)| {
                let mut v =
                    json!({"node": model.nodes[p.node].name, "dir": p.dir_name(), "phase_rad": ph});
                v[value_key] = json!(a);
                // The unbounded points (infinite) and those whose solve gave no finite value
                // (NaN): null in the values, listed by where they are on the axis.
                for (name, is) in [
                    ("unbounded", f64::is_infinite as fn(f64) -> bool),
                    ("not_computed", f64::is_nan),
                ] {
                    let at: Vec<f64> = resp
                        .axis
                        .iter()
                        .zip(a)
                        .filter(|(_, v)| is(**v))
                        .map(|(x, _)| *x)
                        .collect();
                    if !at.is_empty() {
                        v[format!("{name}_{axis_key}")] = json!(at);
                    }
                }
                v
            })
            .collect();
        let peaks: Vec<Value> = peak_list
            .iter()
            .map(|(p, k)| {
                // An unbounded peak has no amplitude, half-power band or factor to give.
                let finite = |v: Value| if k.unbounded { Value::Null } else { v };
                let mut v = json!({
                    "probe": probe_name(model, *p),
                    "half_power_rad_s": finite(json!([k.half_power.0, k.half_power.1])),
                    "unbounded": k.unbounded,
                });
                v[value_key] = finite(json!(k.amplitude));
                match sweep {
                    Sweep::Unbalance => {
                        v["speed_rad_s"] = json!(k.speed);
                        v["amplification_factor"] = finite(json!(k.amplification_factor));
                        v["separation_margin_pct"] = json!(k.separation_margin);
                    }
                    Sweep::Frf(_) => {
                        v["freq_rad_s"] = json!(k.speed);
                        v["q_factor"] = finite(json!(k.amplification_factor));
                    }
                }
                if k.unbounded {
                    v["note"] = json!(UNBOUNDED_NOTE);
                }
                v
            })
            .collect();
        let mut v =
            json!({"probes": probes, "peaks": peaks, "clamped_bearings": resp.clamped_bearings});
        if let Sweep::Unbalance = sweep {
            let bf: Vec<Value> = bearings
                .iter()
                .map(|(name, fa, fb)| json!({"bearing": name, "force_a_n": fa, "force_b_n": fb}))
                .collect();
            v["bearing_forces"] = json!(bf);
        }
        v[axis_key] = json!(resp.axis);
        if !unbounded_notes.is_empty() {
            v["notes"] = json!(unbounded_notes);
        }
        return Ok(v.to_string());
    }
    let mut out = String::new();
    for (p, a, _) in &data {
        let finite = a.iter().enumerate().filter(|(_, v)| v.is_finite());
        let largest = finite.fold(None, |b: Option<(usize, f64)>, (i, &v)| match b {
            Some((_, m)) if m >= v => b,
            _ => Some((i, v)),
        });
        let bounded = match a.iter().position(|v| !v.is_finite()) {
            None => String::new(),
            Some(i) => format!(" (unbounded at {}: see the note)", at(resp.axis[i])),
        };
        out += &match largest {
            Some((i, m)) => format!(
                "{:<14} largest {:.4e} {value_unit} at {}{bounded}\n",
                probe_name(model, *p),
                m,
                at(resp.axis[i])
            ),
            None => format!(
                "{:<14} unbounded at every point (see the note)\n",
                probe_name(model, *p)
            ),
        };
    }
    match sweep {
        Sweep::Unbalance => {
            out += &format!(
                "\n{:<14} {:>12} {:>10} {:>12} {:>9} {:>8}\n",
                "peaks", "rad/s", "rpm", "amplitude", "AF", "SM %"
            )
        }
        Sweep::Frf(u) => {
            out += &format!(
                "\n{:<14} {:>12} {:>16} {:>9}\n",
                "peaks",
                format!("freq [{u}]"),
                "receptance [m/N]",
                "Q"
            )
        }
    }
    if peak_list.is_empty() {
        out += "(none: no maximum with both half-power points in the range)\n";
    }
    let mut notes = String::new();
    for (p, k) in &peak_list {
        let (amplitude, factor) = if k.unbounded {
            notes += &format!(
                "note: {} at {}: {UNBOUNDED_NOTE}\n",
                probe_name(model, *p),
                at(k.speed)
            );
            ("unbounded".to_owned(), "-".to_owned())
        } else {
            (
                format!("{:.4e}", k.amplitude),
                format!("{:.2}", k.amplification_factor),
            )
        };
        out += &match sweep {
            Sweep::Unbalance => format!(
                "{:<14} {:>12.2} {:>10.0} {:>12} {:>9} {:>8}\n",
                probe_name(model, *p),
                k.speed,
                SpeedUnit::Rpm.from_rad_s(k.speed),
                amplitude,
                factor,
                k.separation_margin
                    .map_or("-".into(), |m| format!("{m:.1}"))
            ),
            Sweep::Frf(u) => format!(
                "{:<14} {:>12.3} {:>16} {:>9}\n",
                probe_name(model, *p),
                u.from_rad_s(k.speed),
                amplitude,
                factor
            ),
        };
    }
    out += &notes;
    for n in &unbounded_notes {
        out += &format!("note: {n}\n");
    }
    if !bearings.is_empty() {
        out += &format!(
            "\n{:<14} {:>12} {:>10} {:>12} {:>12}\n",
            "bearing force", "rad/s", "rpm", "a [N]", "b [N]"
        );
    }
    for (name, fa, fb) in bearings {
        let (i, _) = fa
            .iter()
            .zip(fb)
            .enumerate()
            .fold((0, 0.0), |b, (i, (x, y))| {
                if x.hypot(*y) > b.1 {
                    (i, x.hypot(*y))
                } else {
                    b
                }
            });
        if let Some(&w) = resp.axis.get(i) {
            out += &format!(
                "{:<14} {:>12.2} {:>10.0} {:>12.4e} {:>12.4e}\n",
                name,
                w,
                SpeedUnit::Rpm.from_rad_s(w),
                fa[i],
                fb[i]
            );
        }
    }
    if !resp.clamped_bearings.is_empty() {
        out += &format!(
            "note: bearing tables read outside their speed range: {}\n",
            resp.clamped_bearings.join(", ")
        );
    }
    Ok(out.trim_end().to_owned())
}

fn unbalance(a: &UnbalanceArgs) -> Result<String, Failure> {
    let given = a
        .speeds
        .as_deref()
        .map(|r| range_arg("--speeds", r, Quantity::Speed, MAX_RANGE))
        .transpose()?;
    let (model, system) = load(Some(&a.model))?;
    let speeds = given.unwrap_or_else(|| {
        let [lo, hi] = model
            .analysis
            .speed_range
            .unwrap_or([0.0, 10_000.0 * std::f64::consts::PI / 30.0]);
        whirl_solver::units::even_speeds(lo, hi, 401)
    });
    let opts = parse_response_method(&a.out.method, &a.out.modes)?;
    let mut probes = Vec::new();
    for p in &a.probe {
        probes.push(parse_probe(&model, &system, "--probe", p)?);
    }
    if probes.is_empty() {
        probes = default_probes(&model, &system)?;
    }
    let operating = match &a.operating {
        None => model.analysis.operating.map(|[lo, hi]| (lo, hi)),
        Some(s) => {
            let bad = || {
                user(format!(
                    "error: --operating '{s}': expected MIN:MAX with a unit, e.g. 3000:3600rpm"
                ))
            };
            let (lo, hi) = s.split_once(':').ok_or_else(bad)?;
            let hi_v = parse_speed(hi).map_err(|_| bad())?;
            let unit = hi
                .trim()
                .trim_start_matches(|c: char| c.is_ascii_digit() || ".+-eE".contains(c));
            let lo_v = parse_speed(lo)
                .or_else(|_| parse_speed(&format!("{}{unit}", lo.trim())))
                .map_err(|_| bad())?;
            if !(lo_v > 0.0 && hi_v > lo_v) {
                return Err(user(format!(
                    "error: --operating '{s}': MIN must lie above 0 and below MAX \
                     (e.g. 3000:3600rpm)"
                )));
            }
            Quantity::Speed
                .check(hi_v)
                .map_err(|why| user(format!("error: --operating '{s}': {why}")))?;
            Some((lo_v, hi_v))
        }
    };
    let resp =
        response::unbalance_response(&model, &system, &speeds, &opts).map_err(|e| match e {
            analysis::SolveError::Unsupported(m) => {
                user(format!("error: {}: {m}", a.model.display()))
            }
            e => solver(e),
        })?;
    let eval = |p: Probe, s: f64| {
        response::unbalance_response(&model, &system, &[s], &opts)
            .ok()
            .map(|r| r.probe(p).0[0])
    };
    for (lo, hi) in unstable_within(&model, &system, &speeds) {
        eprintln!(
            "note: {}: the rotor is unstable from {lo:.1} to {hi:.1} rad/s (a mode has negative \
             damping there; see `whirl campbell`): the steady response there is not what the \
             machine does, any disturbance grows",
            a.model.display()
        );
    }
    response_output(
        &model,
        &resp,
        &probes,
        operating,
        Sweep::Unbalance,
        a.out.json,
        a.out.csv.as_deref(),
        &eval,
        &bearing_force_table(&model, &resp),
        Vec::new(),
    )
}

/// The unstable speed ranges (rad/s) inside the span of `speeds`, from a 41-speed Campbell
/// sweep of the 8 lowest modes over it (none when the sweep cannot be made).
fn unstable_within(model: &FeModel, system: &System, speeds: &[f64]) -> Vec<(f64, f64)> {
    let (Some(&lo), Some(&hi)) = (speeds.first(), speeds.last()) else {
        return Vec::new();
    };
    if hi <= lo {
        return Vec::new();
    }
    let grid: Vec<f64> = (0..=40).map(|i| lo + (hi - lo) * i as f64 / 40.0).collect();
    let opts = analysis::CampbellOptions {
        modes: 8,
        ..Default::default()
    };
    analysis::campbell(model, system, &grid, &opts)
        .map(|c| analysis::unstable_ranges(&c))
        .unwrap_or_default()
}

fn frf(a: &FrfArgs) -> Result<String, Failure> {
    let (model, system) = load(Some(&a.model))?;
    let speed = speed_arg("--speed", &a.speed, Quantity::Speed)?;
    let freqs = range_arg("--freqs", &a.freqs, Quantity::Frequency, MAX_RANGE)?;
    let opts = parse_response_method(&a.out.method, &a.out.modes)?;
    let input = parse_probe(&model, &system, "--input", &a.input)?;
    let unit = SpeedUnit::parse(&a.unit)
        .ok_or_else(|| user(format!("error: --unit '{}': use rpm, Hz or rad/s", a.unit)))?;
    let mut outputs = Vec::new();
    for p in &a.output {
        outputs.push(parse_probe(&model, &system, "--output", p)?);
    }
    let resp =
        response::frf(&model, &system, speed, &freqs, input, &opts).map_err(|e| match e {
            analysis::SolveError::Unsupported(m) => user(format!("error: --input: {m}")),
            e => solver(e),
        })?;
    let eval = |p: Probe, f: f64| {
        response::frf(&model, &system, speed, &[f], input, &opts)
            .ok()
            .map(|r| r.probe(p).0[0])
    };
    // Frequencies are never negative, so only the first can be zero.
    let mut unbounded = Vec::new();
    if freqs[0] == 0.0 {
        for (k, why) in unbounded_at_rest(&model, &system, speed, input, &outputs)
            .into_iter()
            .enumerate()
        {
            if let Some(why) = why {
                unbounded.push(Unbounded {
                    probe: k,
                    point: 0,
                    why,
                    unknown: false,
                });
            }
        }
    }
    response_output(
        &model,
        &resp,
        &outputs,
        None,
        Sweep::Frf(unit),
        a.out.json,
        a.out.csv.as_deref(),
        &eval,
        &[],
        unbounded,
    )
}

fn harmonic(a: &HarmonicArgs) -> Result<String, Failure> {
    use whirl_solver::analysis::harmonic::{
        Direction, HarmonicOptions, constant_term, harmonic_balance, peak_over_period,
        synchronous_amplitude,
    };
    let given = a
        .speeds
        .as_deref()
        .map(|r| range_arg("--speeds", r, Quantity::PositiveSpeed, MAX_RANGE))
        .transpose()?;
    let (model, system) = load(Some(&a.model))?;
    let speeds = given.unwrap_or_else(|| match model.analysis.speed_range {
        // Every harmonic-balance speed lies above 0: a range from rest starts a step above.
        Some([0.0, hi]) => whirl_solver::units::even_speeds(hi / 241.0, hi, 241),
        Some([lo, hi]) => whirl_solver::units::even_speeds(lo, hi, 241),
        None => whirl_solver::units::even_speeds(60.0, 300.0, 241),
    });
    let nh = parse_positive("--harmonics", &a.harmonics)?;
    if nh > 50 {
        return Err(user(format!("error: --harmonics {nh}: at most 50")));
    }
    let dirs = match a.sweep.as_str() {
        "up" => vec![Direction::Up],
        "down" => vec![Direction::Down],
        "both" => vec![Direction::Up, Direction::Down],
        s => {
            return Err(user(format!(
                "error: --sweep '{s}': expected up, down or both"
            )));
        }
    };
    let nu = parse_positive("--subharmonic", &a.subharmonic)?;
    if nu > 8 {
        return Err(user(format!("error: --subharmonic {nu}: at most 8")));
    }
    let mut probes = Vec::new();
    for p in &a.probe {
        probes.push(parse_probe(&model, &system, "--probe", p)?);
    }
    if probes.is_empty() {
        probes = default_probes(&model, &system)?;
    }
    if whirl_solver::analysis::nonlinear::Nonlinear::new(&model, &system).is_empty() {
        eprintln!(
            "note: {}: no nonlinear element (cubic bearing, rub, squeeze film or crack); the \
             response is the linear one",
            a.model.display()
        );
    }
    let mut sweeps = Vec::new();
    let mut text = String::new();
    for d in dirs {
        let opts = HarmonicOptions {
            harmonics: nh,
            direction: d,
            subharmonic: nu,
            gravity: a.gravity,
            ..HarmonicOptions::default()
        };
        let r = harmonic_balance(&model, &system, &speeds, &opts).map_err(|e| match e {
            analysis::SolveError::Unsupported(m) => {
                user(format!("error: {}: {m}", a.model.display()))
            }
            e => solver(e),
        })?;
        let name = if d == Direction::Up { "up" } else { "down" };
        let resp = &r.response;
        // Per probe: the peak displacement over a period (static offset included), the 1X
        // amplitude, the constant term and the 1X phase.
        struct Probed {
            probe: Probe,
            peak: Vec<f64>,
            sync: Vec<f64>,
            offset: Vec<f64>,
            phase: Vec<f64>,
        }
        let data: Vec<Probed> = probes
            .iter()
            .map(|&p| {
                let dof = p.node * 6 + p.dir;
                let hs = &resp.harmonics;
                Probed {
                    probe: p,
                    peak: hs.iter().map(|h| peak_over_period(h, dof)).collect(),
                    sync: hs
                        .iter()
                        .map(|h| synchronous_amplitude(h, dof, nu))
                        .collect(),
                    offset: hs.iter().map(|h| constant_term(h, dof)).collect(),
                    // Phase of the synchronous (1X) harmonic: the ν-th multiple of the base.
                    phase: hs
                        .iter()
                        .map(|hs| {
                            let k = hs.iter().position(|h| h.omega > 0.0).unwrap_or(0) + nu - 1;
                            hs.get(k).map_or(0.0, |h| h.q[dof].arg())
                        })
                        .collect(),
                }
            })
            .collect();
        // The jumps are where the sweep changed branch (the solver's test: two solutions
        // coexist at the speed before), not merely where the amplitude changes fast; the
        // ratio is the factor (≥ 1) by which the peak displacement changes across the jump.
        let jumps: Vec<(Probe, f64, f64)> = data
            .iter()
            .flat_map(|d| {
                r.jumps.iter().filter_map(|&i| {
                    let (s0, s1) = (resp.axis.get(i.checked_sub(1)?)?, resp.axis.get(i)?);
                    let (a0, a1) = (d.peak[i - 1], d.peak[i]);
                    Some((d.probe, 0.5 * (s0 + s1), (a1 / a0).max(a0 / a1)))
                })
            })
            .collect();
        if let Some(f) = r.failed_at {
            eprintln!(
                "warning: sweep {name}: Newton did not converge at {f} rad/s; the results stop there"
            );
        }
        if a.json {
            let pv: Vec<Value> = data
                .iter()
                .map(|d| {
                    json!({"node": model.nodes[d.probe.node].name, "dir": d.probe.dir_name(),
                        "amplitude_m": d.peak, "amplitude_1x_m": d.sync, "static_m": d.offset,
                        "phase_rad": d.phase})
                })
                .collect();
            let jv: Vec<Value> = jumps
                .iter()
                .map(|(p, s, ratio)| json!({"probe": probe_name(&model, *p), "speed_rad_s": s, "ratio": ratio}))
                .collect();
            sweeps.push(
                json!({"sweep": name, "speeds_rad_s": resp.axis, "probes": pv, "jumps": jv,
                "newton_iterations": r.iterations, "failed_at_rad_s": r.failed_at, "harmonics": nh,
                "subharmonic": nu}),
            );
        } else {
            text += &format!(
                "HARMONIC BALANCE sweep {name}, {nh} harmonics{}, {} speeds\n",
                if nu > 1 {
                    format!(" of ω/{nu}")
                } else {
                    String::new()
                },
                resp.axis.len()
            );
            for d in &data {
                let (i, m) = d
                    .peak
                    .iter()
                    .enumerate()
                    .fold((0, 0.0), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
                let offset = d.offset.get(i).copied().unwrap_or(0.0);
                text += &format!(
                    "{:<14} largest |q(t)| {:.4e} m at {:.1} rad/s (1X {:.4e} m{})\n",
                    probe_name(&model, d.probe),
                    m,
                    resp.axis.get(i).copied().unwrap_or(0.0),
                    d.sync.get(i).copied().unwrap_or(0.0),
                    if offset != 0.0 {
                        format!(", static offset {offset:.4e} m included")
                    } else {
                        String::new()
                    }
                );
            }
            for (p, s, ratio) in &jumps {
                text += &format!(
                    "{:<14} jumps ×{ratio:.2} at {s:.1} rad/s\n",
                    probe_name(&model, *p)
                );
            }
            text.push('\n');
        }
    }
    if a.json {
        return Ok(if sweeps.len() == 1 {
            sweeps.remove(0).to_string()
        } else {
            json!({"sweeps": sweeps}).to_string()
        });
    }
    Ok(text.trim_end().to_owned())
}

/// x and y at every disk and unbalance node, where they are free.
/// The probes used when none is given: x and y at every disk and unbalance node that are
/// free. An error when there is none (a model whose only free lateral DOFs are elsewhere),
/// rather than a response with no rows.
fn default_probes(model: &FeModel, system: &System) -> Result<Vec<Probe>, Failure> {
    let mut nodes: Vec<usize> = model.disks.iter().map(|d| d.node).collect();
    nodes.extend(model.unbalances.iter().map(|u| u.node));
    nodes.sort_unstable();
    nodes.dedup();
    let probes: Vec<Probe> = nodes
        .into_iter()
        .flat_map(|n| [Probe { node: n, dir: 0 }, Probe { node: n, dir: 1 }])
        .filter(|p| !system.dofs.combos[p.node * 6 + p.dir].is_empty())
        .collect();
    if probes.is_empty() {
        return Err(user(
            "error: no --probe given, and no disk or unbalance node has a free x or y DOF to \
             probe by default: name one with --probe NODE:DIR",
        ));
    }
    Ok(probes)
}

fn parse_duration(s: &str) -> Option<f64> {
    let t = s.trim();
    let v = t
        .strip_suffix("ms")
        .map(|v| (v, 1e-3))
        .or_else(|| t.strip_suffix('s').map(|v| (v, 1.0)));
    let (num, scale) = v.unwrap_or((t, 1.0));
    num.trim()
        .parse::<f64>()
        .ok()
        .map(|x| x * scale)
        .filter(|x| x.is_finite() && *x > 0.0)
}

fn parse_profile(s: &str) -> Result<SpeedProfile, Failure> {
    let bad = |why: &str| {
        user(format!(
            "error: --profile '{s}': {why} (ramp:0:10000rpm:5s, const:3000rpm:2s or table:FILE)"
        ))
    };
    let parts: Vec<&str> = s.split(':').collect();
    // A bare number takes the unit of the other end (ramp:0:10000rpm:5s).
    let speed = |v: &str, unit_from: &str| {
        parse_speed(v)
            .or_else(|e| {
                let unit = unit_from
                    .trim()
                    .trim_start_matches(|c: char| c.is_ascii_digit() || ".+-eE".contains(c));
                match v.trim().parse::<f64>() {
                    Ok(_) if !unit.is_empty() => parse_speed(&format!("{}{unit}", v.trim())),
                    _ => Err(e),
                }
            })
            .map_err(|e| bad(&e.to_string()))
            .and_then(|w| {
                Quantity::Speed
                    .check(w)
                    .map(|()| w)
                    .map_err(|why| bad(&why))
            })
    };
    let profile = match parts.as_slice() {
        ["ramp", a, b, d] => {
            let to = speed(b, b)?;
            let from = speed(a, b)?;
            let d = parse_duration(d)
                .ok_or_else(|| bad("the duration must be a positive time, e.g. 5s"))?;
            SpeedProfile::ramp(from, to, d)
        }
        ["const", w, d] => {
            let w = speed(w, w)?;
            let d = parse_duration(d)
                .ok_or_else(|| bad("the duration must be a positive time, e.g. 2s"))?;
            SpeedProfile::constant(w, d)
        }
        ["table", file @ ..] => {
            let file = file.join(":");
            let rows = read_rows(&file, "time_s,speed_rad_s").map_err(|e| bad(&e))?;
            for &(ln, _, w) in &rows {
                Quantity::Speed
                    .check(w)
                    .map_err(|why| bad(&format!("{file}:{ln}: {why}")))?;
            }
            SpeedProfile {
                times: rows.iter().map(|r| r.1).collect(),
                speeds: rows.iter().map(|r| r.2).collect(),
            }
        }
        _ => return Err(bad("unknown form")),
    };
    profile.check().map_err(|e| bad(&e))?;
    Ok(profile)
}

fn transient(a: &TransientArgs) -> Result<String, Failure> {
    let (model, system) = load(Some(&a.model))?;
    let profile = parse_profile(&a.profile)?;
    let top = profile.speeds.iter().fold(0.0f64, |m, s| m.max(s.abs()));
    let dt = match &a.dt {
        Some(s) => parse_duration(s).ok_or_else(|| {
            user(format!(
                "error: --dt '{s}': expected a positive time step in s"
            ))
        })?,
        // (A profile shorter than the step is one step.)
        None => {
            let dt = if top > 0.0 {
                (std::f64::consts::TAU / top / 40.0).min(1e-3)
            } else {
                1e-3
            };
            dt.min(profile.end())
        }
    };
    let end = profile.end();
    // With `--adaptive` the step is only the largest one taken: one longer than the profile
    // is the profile.
    let dt = if a.adaptive.is_some() {
        dt.min(end)
    } else {
        dt
    };
    let steps = end / dt;
    match &a.dt {
        Some(s) if dt > end && a.adaptive.is_none() => {
            return Err(user(format!(
                "error: --dt '{s}': longer than the profile's {} s",
                short(end)
            )));
        }
        Some(s) if steps > MAX_STEPS => {
            return Err(user(format!(
                "error: --dt '{s}': {steps:.3e} steps over the profile's {} s; at most \
                 {MAX_STEPS:e} (a larger --dt or a shorter profile)",
                short(end)
            )));
        }
        None if steps > MAX_STEPS => {
            return Err(user(format!(
                "error: --profile '{}': {} s at the default step of {dt:.3e} s (1/40 of the \
                 period at the top speed, at most 1e-3 s) is {steps:.3e} steps; at most \
                 {MAX_STEPS:e} (a shorter profile, or a larger --dt)",
                a.profile,
                short(end)
            )));
        }
        _ => {}
    }
    let mut probes = Vec::new();
    for p in &a.probe {
        probes.push(parse_probe(&model, &system, "--probe", p)?);
    }
    if probes.is_empty() {
        probes = default_probes(&model, &system)?;
    }
    let alpha: f64 = a
        .alpha
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| (-1.0 / 3.0 - 1e-12..=0.0).contains(v))
        .ok_or_else(|| {
            user(format!(
                "error: --alpha '{}': expected a number from -1/3 (-0.3333) to 0",
                a.alpha
            ))
        })?;
    let adaptive = match &a.adaptive {
        Some(v) => Some(
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|t| t.is_finite() && *t > 0.0 && *t < 1.0)
                .ok_or_else(|| {
                    user(format!(
                        "error: --adaptive '{v}': expected a tolerance between 0 and 1, e.g. 1e-5"
                    ))
                })?,
        ),
        None => None,
    };
    let mut forces = Vec::new();
    for f in &a.force {
        forces.push(parse_force(&model, &system, f)?);
    }
    // At most about 20 000 samples in the output.
    // (An adaptive run keeps one step per the same span of time.)
    let every = ((steps / 20_000.0).ceil() as usize).max(1);
    let opts = TransientOptions {
        dt,
        gravity: a.gravity,
        every,
        scheme: if alpha == 0.0 {
            Scheme::Newmark
        } else {
            Scheme::Hht(alpha.max(-1.0 / 3.0))
        },
        adaptive,
        forces,
        ..TransientOptions::default()
    };
    let r = whirl_solver::analysis::transient::transient(&model, &system, &profile, &opts)
        .map_err(|e| match e {
            analysis::SolveError::Unsupported(m) => user(format!("error: {m}")),
            e => solver(e),
        })?;
    let out = transient_report(a, &model, &profile, dt, &probes, &r)?;
    match &r.failure {
        // What converged is printed; the failure is the error.
        Some(f) => {
            use std::io::Write;
            let _ = writeln!(std::io::stdout().lock(), "{out}");
            Err(user(format!(
                "error: {}: {f}; the output stops at the last step that converged",
                a.model.display()
            )))
        }
        None => Ok(out),
    }
}

/// One line of a `time,value` CSV file: its line number (from 1), the time and the value.
type Row = (usize, f64, f64);

/// A number for a message: plain where that is short, in e-notation otherwise.
fn short(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}

/// Two numbers per line of a CSV file (blank lines, `#` comments and a header starting with
/// `time` skipped), the times increasing; the error names the file and line and what a line
/// should hold. The file goes through the solver's bounded reader (a regular file of at most
/// 256 MiB), since a device or a pipe such as /dev/zero would never end.
fn read_rows(file: &str, expected: &str) -> Result<Vec<Row>, String> {
    let text = whirl_solver::interop::bulk::disk_reader(Path::new(file))
        .map_err(|e| format!("{file}: {e}"))?;
    let mut rows: Vec<Row> = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with("time") {
            continue;
        }
        let cols: Vec<&str> = line.split(',').collect();
        let num = |c: Option<&&str>| c.and_then(|v| v.trim().parse::<f64>().ok());
        match (num(cols.first()), num(cols.get(1))) {
            (Some(x), Some(y)) if x.is_finite() && y.is_finite() => {
                if let Some(&(pl, pt, _)) = rows.last()
                    && x <= pt
                {
                    return Err(format!(
                        "{file}:{}: time {x} s is not after {pt} s (line {pl}); times must \
                         increase",
                        ln + 1
                    ));
                }
                rows.push((ln + 1, x, y));
            }
            _ => return Err(format!("{file}:{}: expected {expected}", ln + 1)),
        }
    }
    Ok(rows)
}

/// Parses `NODE:DIR:FILE` of `--force`.
fn parse_force(model: &FeModel, system: &System, s: &str) -> Result<ForceHistory, Failure> {
    let bad = |why: &str| user(format!("error: --force '{s}': {why}"));
    let mut parts = s.splitn(3, ':');
    let (Some(node), Some(dir), Some(file)) = (parts.next(), parts.next(), parts.next()) else {
        return Err(bad("expected NODE:DIR:FILE"));
    };
    let node = model
        .node_index(node.trim())
        .ok_or_else(|| bad("no node of that name in the model"))?;
    let dof = ["x", "y", "z", "rx", "ry", "rz"]
        .iter()
        .position(|d| *d == dir.trim())
        .ok_or_else(|| bad("the direction must be x, y, z, rx, ry or rz"))?;
    let full = node * 6 + dof;
    if system.dofs.combos[full].is_empty() {
        return Err(bad(&fixed_dof(model, full)));
    }
    let rows = read_rows(file, "time_s,value").map_err(|e| bad(&e))?;
    if rows.is_empty() {
        return Err(bad(&format!("{file}: no time_s,value lines")));
    }
    Ok(ForceHistory {
        node,
        dof,
        times: rows.iter().map(|r| r.1).collect(),
        values: rows.iter().map(|r| r.2).collect(),
    })
}

/// The text, CSV or JSON output of a transient.
fn transient_report(
    a: &TransientArgs,
    model: &FeModel,
    profile: &SpeedProfile,
    dt: f64,
    probes: &[Probe],
    r: &TransientResult,
) -> Result<String, Failure> {
    let rubs: Vec<&str> = model.rubs.iter().map(|r| r.name.as_str()).collect();
    let histories: Vec<(Probe, Vec<f64>)> = probes
        .iter()
        .map(|&p| (p, r.history(p.node * 6 + p.dir)))
        .collect();
    // The largest excursion of each probe and the speed at which it happens.
    let peaks: Vec<(Probe, f64, f64, f64)> =
        histories
            .iter()
            .map(|(p, h)| {
                let (i, m) = h.iter().enumerate().fold((0, 0.0), |b, (i, x)| {
                    if x.abs() > b.1 { (i, x.abs()) } else { b }
                });
                (*p, m, r.speed[i], r.t[i])
            })
            .collect();
    if let Some(file) = &a.csv {
        let mut out = String::from("t_s,speed_rad_s");
        for (p, _) in &histories {
            out += &format!(",{} m", probe_name(model, *p));
        }
        for name in &rubs {
            out += &format!(",contact {name} N");
        }
        out.push('\n');
        for i in 0..r.t.len() {
            out += &format!("{},{}", r.t[i], r.speed[i]);
            for (_, h) in &histories {
                out += &format!(",{}", h[i]);
            }
            for c in &r.contact[i] {
                out += &format!(",{c}");
            }
            out.push('\n');
        }
        std::fs::write(file, out)
            .map_err(|e| user(format!("error: --csv {}: {e}", file.display())))?;
    }
    if a.json {
        let probes: Vec<Value> = histories
            .iter()
            .map(|(p, h)| json!({"node": model.nodes[p.node].name, "dir": p.dir_name(), "displacement_m": h}))
            .collect();
        let pk: Vec<Value> = peaks
            .iter()
            .map(|(p, m, w, t)| json!({"probe": probe_name(model, *p), "amplitude_m": m, "speed_rad_s": w, "t_s": t}))
            .collect();
        let contact: Vec<Value> = rubs
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let f: Vec<f64> = r.contact.iter().map(|c| c[k]).collect();
                json!({"rub": name, "force_n": f})
            })
            .collect();
        return Ok(
            json!({"t_s": r.t, "speed_rad_s": r.speed, "probes": probes, "peaks": pk,
            "dt_s": dt, "steps": r.steps, "rejected_steps": r.rejected, "contact": contact,
            "failure": r.failure.as_ref().map(|f| json!({"t_s": f.t, "speed_rad_s": f.speed,
                "message": f.message}))})
            .to_string(),
        );
    }
    let mut out = format!(
        "TRANSIENT {} steps of {}{:.3e} s over {:.3} s, {} factorisations{}\n{:<14} {:>12} {:>12} {:>10} {:>10}\n",
        r.steps,
        if a.adaptive.is_some() { "at most " } else { "" },
        dt,
        profile.end(),
        r.factorisations,
        if r.rejected > 0 {
            format!(", {} steps rejected", r.rejected)
        } else {
            String::new()
        },
        "probe",
        "peak [m]",
        "at [rad/s]",
        "[rpm]",
        "t [s]"
    );
    for (p, m, w, t) in &peaks {
        out += &format!(
            "{:<14} {:>12.4e} {:>12.2} {:>10.0} {:>10.4}\n",
            probe_name(model, *p),
            m,
            w,
            SpeedUnit::Rpm.from_rad_s(*w),
            t
        );
    }
    Ok(out.trim_end().to_owned())
}

fn read_doc(path: Option<&Path>) -> Result<Document, Failure> {
    read_doc_with_speeds(path).map(|(doc, _)| doc)
}

/// [`read_doc`] with the reference speeds the file asks for (a Nastran deck's CAMPBLL list).
fn read_doc_with_speeds(path: Option<&Path>) -> Result<(Document, Option<Vec<f64>>), Failure> {
    match path {
        Some(p) => load_any(p).map(|(i, _)| (i.doc, i.speeds)),
        None => Ok((
            load_str(DEFAULT_MODEL, DEFAULT_NAME)
                .map_err(|e| user(e.to_string()))?
                .0,
            None,
        )),
    }
}

fn open_app(path: Option<&Path>) -> Result<String, Failure> {
    let doc = read_doc(path)?;
    let headless = std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty());
    if !headless {
        match crate::app::run_window(doc.clone(), path.map(Path::to_owned)) {
            Ok(()) => return Ok(String::new()),
            Err(e) => eprintln!("whirl: cannot open a window ({e})"),
        }
    } else {
        eprintln!(
            "whirl: no display (DISPLAY is not set): rendering the default views off-screen instead"
        );
    }
    let dir = PathBuf::from("whirl-views");
    std::fs::create_dir_all(&dir).map_err(|e| user(format!("error: {}: {e}", dir.display())))?;
    let mut req = crate::render::Request::new(doc);
    req.path = path.map(Path::to_owned);
    let mut out = String::new();
    for view in ["app", "mode", "campbell", "stability", "nc2o"] {
        req.view = crate::app::View::parse(view).expect("known view");
        let file = dir.join(format!("{view}.png"));
        let note = crate::render::render_file(&req, &file).map_err(render_failure)?;
        out += &format!("wrote {} ({note})\n", file.display());
    }
    Ok(out.trim_end().to_owned())
}

fn render(a: &RenderArgs) -> Result<String, Failure> {
    let (doc, deck_speeds) = read_doc_with_speeds(a.model.as_deref())?;
    let mut req = crate::render::Request::new(doc);
    req.path = a.model.clone();
    req.view = crate::app::View::parse(&a.view).ok_or_else(|| {
        user(format!(
            "error: --view '{}': expected mode, campbell, nc2o, stability, table, bode, polar, orbit, shape, waterfall, history, harmonic, ucs or app",
            a.view
        ))
    })?;
    if let Some(s) = &a.speed {
        req.speed = Some(speed_arg("--speed", s, Quantity::Speed)?);
    }
    if let Some(m) = &a.mode {
        // Numbered from 1, as `whirl modes` numbers them.
        req.mode = match m.trim().parse::<usize>() {
            Ok(n) if n >= 1 => Some(n - 1),
            _ => {
                return Err(user(format!(
                    "error: --mode '{m}': expected a mode number (1, 2, ...; as `whirl modes` \
                     numbers them)"
                )));
            }
        };
    }
    req.phase = a
        .phase
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|p| p.is_finite() && (0.0..=1.0).contains(p))
        .ok_or_else(|| {
            user(format!(
                "error: --phase '{}': expected a number from 0 to 1",
                a.phase
            ))
        })?;
    req.size = parse_size(&a.size)?;
    match (&a.max, deck_speeds) {
        (Some(m), _) => req.max_speed = Some(speed_arg("--max", m, Quantity::PositiveSpeed)?),
        (None, Some(s)) if s.len() >= 2 => {
            req.max_speed = s.last().copied();
            req.speeds = Some(s);
        }
        (None, _) => {}
    }
    let gif = a
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    let png = a
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if a.out.is_dir() || !(gif || png) {
        return Err(user(format!(
            "error: --out {}: give a file name ending in .png (or .gif with --frames)",
            a.out.display()
        )));
    }
    use crate::app::View;
    if gif && !matches!(req.view, View::Mode | View::Orbit | View::App) {
        return Err(user(format!(
            "error: --out {}: the {} view does not move; an animated GIF is made of the mode, \
             orbit or app view (write this one as .png)",
            a.out.display(),
            a.view
        )));
    }
    if let Some(f) = &a.frames {
        let n = parse_positive("--frames", f)?;
        if n > 600 {
            return Err(user(format!("error: --frames {n}: at most 600")));
        }
        if !gif {
            return Err(user("error: --frames needs a .gif output file"));
        }
        req.frames = Some(n);
    } else if gif {
        req.frames = Some(32);
    }
    crate::render::render_file(&req, &a.out)
        .map(|note| format!("wrote {} ({note})", a.out.display()))
        .map_err(render_failure)
}

fn render_failure(e: crate::render::RenderError) -> Failure {
    match e {
        crate::render::RenderError::User(m) => user(format!("error: {m}")),
        crate::render::RenderError::Failed(m) => solver(m),
    }
}

fn parse_size(s: &str) -> Result<[u32; 2], Failure> {
    let bad = || {
        user(format!(
            "error: --size '{s}': expected WIDTHxHEIGHT, e.g. 1280x720, each 16 to 8192"
        ))
    };
    let (w, h) = s.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        return Err(bad());
    }
    Ok([w, h])
}

/// The Campbell JSON of the CLI contract (also what the app exports).
pub fn campbell_json(
    c: &analysis::Campbell,
    crossings: &[analysis::OrderCrossing],
    onsets: &[analysis::Onset],
    nc2o: bool,
) -> Value {
    let curves: Vec<Value> = c
        .curves
        .iter()
        .map(|cu| {
            let points: Vec<Value> = cu
                .points
                .iter()
                .map(|p| json!({"speed_rad_s": p.speed, "wd_rad_s": p.wd, "zeta": p.zeta + 0.0, "log_dec": p.log_dec + 0.0, "whirl": p.whirl.as_str()}))
                .collect();
            json!({"id": cu.id, "points": points})
        })
        .collect();
    let events: Vec<Value> = c
        .events
        .iter()
        .map(|e| json!({"step": e.step, "kind": e.kind.as_str(), "curves": e.curves}))
        .collect();
    let crit: Vec<Value> = crossings
        .iter()
        .map(|x| json!({"order": x.order, "speed_rad_s": x.speed, "curve": x.curve, "whirl": x.whirl.as_str()}))
        .collect();
    let ons: Vec<Value> = onsets
        .iter()
        .map(|o| json!({"curve": o.curve, "speed_rad_s": o.speed}))
        .collect();
    // Curves unstable where they start: no onset in the range, but unstable all the same.
    let from_start: Vec<Value> = analysis::unstable_from_start(c)
        .iter()
        .map(|o| json!({"curve": o.curve, "speed_rad_s": o.speed}))
        .collect();
    let mut v = json!({"speeds_rad_s": c.speeds, "curves": curves, "events": events, "critical_speeds": crit, "instability_onsets": ons, "unstable_from_start": from_start});
    if nc2o {
        v["nc2o"] = json!(c.nc2o.iter().map(|s| s.matrix.clone()).collect::<Vec<_>>());
    }
    v
}

/// The example models shipped in `assets/models`, embedded (the app's Examples menu).
pub const SHIPPED_MODELS: &[(&str, &str)] = &[
    (
        "friswell_5_9_1.toml",
        include_str!("../../assets/models/friswell_5_9_1.toml"),
    ),
    (
        "jeffcott_rub.toml",
        include_str!("../../assets/models/jeffcott_rub.toml"),
    ),
    (
        "friswell_5_9_5.toml",
        include_str!("../../assets/models/friswell_5_9_5.toml"),
    ),
    (
        "friswell_5_9_5_unbalance.toml",
        include_str!("../../assets/models/friswell_5_9_5_unbalance.toml"),
    ),
    (
        "friswell_5_9_9.toml",
        include_str!("../../assets/models/friswell_5_9_9.toml"),
    ),
    (
        "jeffcott.toml",
        include_str!("../../assets/models/jeffcott.toml"),
    ),
    (
        "jeffcott_internal_damping.toml",
        include_str!("../../assets/models/jeffcott_internal_damping.toml"),
    ),
    (
        "flexible_pedestals.toml",
        include_str!("../../assets/models/flexible_pedestals.toml"),
    ),
    (
        "pedestal_veering.toml",
        include_str!("../../assets/models/pedestal_veering.toml"),
    ),
    (
        "two_rotor_gearbox.toml",
        include_str!("../../assets/models/two_rotor_gearbox.toml"),
    ),
    (
        "zu_ji_cubic.toml",
        include_str!("../../assets/models/zu_ji_cubic.toml"),
    ),
];

/// The model used when none is named: Friswell et al. (2010) example 5.9.1.
pub const DEFAULT_MODEL: &str = include_str!("../../assets/models/friswell_5_9_1.toml");
/// How the default model is named in messages.
const DEFAULT_NAME: &str = "<built-in friswell_5_9_1>";

fn load(path: Option<&Path>) -> Result<(FeModel, System), Failure> {
    let (model, system, _) = load_with_speeds(path)?;
    Ok((model, system))
}

/// Any model file (whirl/1, Nastran deck, ROSS file; see `interop::detect`), with the speeds
/// a deck asks for (CAMPBLL). What an import could not carry over goes to stderr.
fn load_with_speeds(path: Option<&Path>) -> Result<(FeModel, System, Option<Vec<f64>>), Failure> {
    let (model, speeds) = match path {
        Some(p) => load_any(p).map(|(i, m)| (m, i)),
        None => {
            let (_, m) = load_str(DEFAULT_MODEL, DEFAULT_NAME).map_err(|e| user(e.to_string()))?;
            return Ok((m.clone(), System::assemble(&m), None));
        }
    }?;
    let system = System::assemble(&model);
    for line in held_fixed(&model, &system) {
        eprintln!("note: {}: {line}", shown(path));
    }
    require_free(path, &system)?;
    Ok((model, system, speeds.speeds))
}

/// One line per node with DOFs that nothing reaches, which the assembly holds fixed
/// ([`System::auto_fixed`]).
pub fn held_fixed(model: &FeModel, system: &System) -> Vec<String> {
    const NAMES: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];
    let mut out: Vec<(usize, Vec<&str>)> = Vec::new();
    for &f in &system.auto_fixed {
        let (node, d) = (f / 6, f % 6);
        match out.iter_mut().find(|(n, _)| *n == node) {
            Some((_, ds)) => ds.push(NAMES[d]),
            None => out.push((node, vec![NAMES[d]])),
        }
    }
    out.into_iter()
        .map(|(node, ds)| {
            format!(
                "node {}: {} {} no mass, stiffness or damping, and {} held fixed (give the \
                 node inertia or springs there to model that motion)",
                model.nodes[node].name,
                ds.join(", "),
                if ds.len() == 1 { "has" } else { "have" },
                if ds.len() == 1 { "is" } else { "are" },
            )
        })
        .collect()
}

/// Every analysis needs a free degree of freedom; without one the solvers would print empty
/// or zero tables.
fn require_free(path: Option<&Path>, system: &System) -> Result<(), Failure> {
    if system.dofs.n() == 0 {
        return Err(user(format!(
            "error: {}: the model has no free degrees of freedom (every DOF is fixed), so \
             there is nothing to solve",
            shown(path)
        )));
    }
    Ok(())
}

fn load_any(p: &Path) -> Result<(interop::Imported, FeModel), Failure> {
    let (imported, model) = interop::load_any(p).map_err(|e| format_context(p, e))?;
    let lossy = imported
        .report
        .lines
        .iter()
        .filter(|l| l.severity != interop::Severity::Note);
    for l in lossy {
        eprintln!("{l}");
    }
    Ok((imported, model))
}

fn import(deck: &Path, out: Option<&Path>) -> Result<String, Failure> {
    let (imported, _) = interop::load_any(deck).map_err(|e| format_context(deck, e))?;
    let mut text = format!(
        "{}: {} model, {} report lines ({} unsupported, {} approximated)\n{}",
        deck.display(),
        imported.format.as_str(),
        imported.report.lines.len(),
        imported.report.count(interop::Severity::Unsupported),
        imported.report.count(interop::Severity::Approximated),
        imported.report
    );
    if let Some(out) = out {
        let toml = toml::to_string(&imported.doc)
            .map_err(|e| solver(format!("cannot write TOML: {e}")))?;
        refuse_overwrite(deck, out)?;
        std::fs::write(out, toml).map_err(|e| user(format!("error: {}: {e}", out.display())))?;
        text.push_str(&format!("wrote {}", out.display()));
    }
    Ok(text.trim_end().to_owned())
}

fn export(model: &Path, to: &str, out: &Path) -> Result<String, Failure> {
    let doc = read_doc(Some(model))?;
    let (text, report) = match to {
        "nastran" => interop::export_nastran(&doc, &interop::NastranExportOptions::default()),
        "ross" => interop::export_ross(&doc),
        other => return Err(user(format!("error: --to '{other}': use nastran or ross"))),
    }
    .map_err(|e| user(format!("error: {e}")))?;
    refuse_overwrite(model, out)?;
    std::fs::write(out, text).map_err(|e| user(format!("error: {}: {e}", out.display())))?;
    Ok(format!("{report}wrote {}", out.display()))
}

/// A model file's error, with a word on the format where the file's name and its content
/// disagree: a `.ross` file with nothing of ROSS in it (an empty one, say) is read as whirl/1
/// (`interop::detect` goes by content for TOML), whose errors speak of fields such as `format`
/// that a ROSS file never has.
fn format_context(p: &Path, message: String) -> Failure {
    let ross_name = p
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ross"));
    if ross_name
        && let Ok(text) = interop::bulk::disk_reader(p)
        && interop::detect(p, &text) == interop::Format::Whirl
    {
        let what = if text.trim().is_empty() {
            "the file is empty, so it has"
        } else {
            "the file has"
        };
        return user(format!(
            "{}: {what} no ROSS content (no `ross_version`, no element tables such as \
             [ShaftElement_0]) and was read as a whirl/1 model: {message}",
            p.display()
        ));
    }
    user(message)
}

/// Refuses to write `out` over the `input` it was made from (the same file by its canonical
/// path, so `./a.toml`, `a.toml` and a link to it all count).
fn refuse_overwrite(input: &Path, out: &Path) -> Result<(), Failure> {
    let same_path = matches!(
        (input.canonicalize(), out.canonicalize()),
        (Ok(a), Ok(b)) if a == b
    );
    // A hard link is another path to the same file.
    #[cfg(unix)]
    let same_file = {
        use std::os::unix::fs::MetadataExt;
        matches!(
            (std::fs::metadata(input), std::fs::metadata(out)),
            (Ok(a), Ok(b)) if a.dev() == b.dev() && a.ino() == b.ino()
        )
    };
    #[cfg(not(unix))]
    let same_file = false;
    if same_path || same_file {
        return Err(user(format!(
            "error: {}: the output is the input file; write to another file",
            out.display()
        )));
    }
    Ok(())
}

fn shown(path: Option<&Path>) -> String {
    path.map_or_else(|| DEFAULT_NAME.to_owned(), |p| p.display().to_string())
}

fn check(path: Option<&Path>) -> Result<String, Failure> {
    let (model, system) = load(path)?;
    let mut out = format!(
        "{}: ok — {} nodes, {} DOFs ({} free), {} rotors, {} bearings, {} frame elements\n",
        shown(path),
        model.nodes.len(),
        system.dofs.n_full,
        system.dofs.n(),
        model.rotors.len(),
        model.bearings.len(),
        model.frames.len()
    );
    if !model.title.is_empty() {
        out += &format!("title: {}\n", model.title);
    }
    out += "\nROTOR SUMMARY\n";
    out += &format!(
        "{:<16} {:>11} {:>28} {:>12} {:>12} {:>8} {:>6} {:>8}\n",
        "rotor",
        "mass [kg]",
        "CG (x, y, z) [m]",
        "Ip [kg m2]",
        "Id [kg m2]",
        "L [m]",
        "elems",
        "ratio"
    );
    let summaries = analysis::rotor_summaries(&model, &system);
    // A rotor without mass may still have rotary inertia (a torsional drive train of
    // inertias on springs), so it is only without both that nothing of it can vibrate.
    if let Some(s) = summaries
        .iter()
        .find(|s| !(s.mass > 0.0 || s.ip > 0.0 || s.id > 0.0))
    {
        return Err(user(format!(
            "error: {}: rotor '{}' has neither mass nor rotary inertia: it has no modes",
            shown(path),
            s.name
        )));
    }
    for s in summaries {
        out += &format!(
            "{:<16} {:>11.4} {:>28} {:>12.5e} {:>12.5e} {:>8.4} {:>6} {:>8.4}\n",
            s.name,
            s.mass,
            format!("({:.4}, {:.4}, {:.4})", s.cg[0], s.cg[1], s.cg[2]),
            s.ip,
            s.id,
            s.length,
            s.elements,
            s.speed.0
        );
    }
    Ok(out.trim_end().to_owned())
}

fn parse_count(s: &str) -> Result<Option<usize>, Failure> {
    if s == "all" {
        return Ok(None);
    }
    match s.parse::<usize>() {
        Ok(0) | Err(_) => Err(user(format!(
            "error: --count '{s}' must be a positive whole number or 'all'"
        ))),
        Ok(n) => Ok(Some(n)),
    }
}

fn parse_method(s: &str) -> Result<analysis::Method, Failure> {
    match s {
        "dense" => Ok(analysis::Method::Dense),
        "sparse" => Ok(analysis::Method::Sparse),
        _ => Err(user(format!("error: --method '{s}': use dense or sparse"))),
    }
}

fn modes(
    path: Option<&Path>,
    speed: &str,
    count: &str,
    json: bool,
    unit: &str,
    method: analysis::Method,
) -> Result<String, Failure> {
    let omega = speed_arg("--speed", speed, Quantity::Speed)?;
    let count = parse_count(count)?;
    let unit = SpeedUnit::parse(unit)
        .ok_or_else(|| user(format!("error: --unit '{unit}': use rpm, Hz or rad/s")))?;
    let (model, system) = load(path)?;
    let opts = ModeOptions {
        count,
        method,
        ..ModeOptions::default()
    };
    let result = analysis::modes(&model, &system, omega, &opts).map_err(solver)?;
    if json {
        return Ok(modes_json(&model, &result).to_string());
    }
    Ok(modes_table(&model, &result, unit))
}

fn energy_json(model: &FeModel, m: &analysis::Mode) -> Value {
    let mut e = serde_json::Map::new();
    for (r, share) in model.rotors.iter().zip(&m.energy.rotors) {
        e.insert(r.name.clone(), json!(share));
    }
    e.insert("stator".into(), json!(m.energy.stator));
    Value::Object(e)
}

/// The `modes --json` contract: `{"speed_rad_s", "modes": [{"wd_rad_s", "wn_rad_s", "zeta",
/// "log_dec", "whirl", "residual", "energy": {...}}]}`, plus a few extra fields.
fn modes_json(model: &FeModel, r: &Modes) -> Value {
    let modes: Vec<Value> = r
        .modes
        .iter()
        .map(|m| {
            json!({
                "wd_rad_s": m.wd,
                "wn_rad_s": m.wn,
                "zeta": m.zeta + 0.0,
                "log_dec": m.log_dec + 0.0,
                "whirl": m.whirl.as_str(),
                "residual": m.residual,
                "energy": energy_json(model, m),
                "rigid_body": m.rigid_body,
                "sigma": m.lambda.re,
            })
        })
        .collect();
    json!({
        "speed_rad_s": r.omega_ref,
        "modes": modes,
        "clamped_bearings": r.clamped_bearings,
    })
}

fn modes_table(model: &FeModel, r: &Modes, unit: SpeedUnit) -> String {
    // Round-off of an undamped mode would print as "-0.00000".
    let mut out = if model.title.is_empty() {
        String::new()
    } else {
        format!("{}\n", model.title)
    };
    out += &format!(
        "COMPLEX MODES at {:.4} rad/s = {:.2} rpm\n{:>4} {:>14} {:>14} {:>10} {:>10} {:>5} {:>10}  energy\n",
        r.omega_ref,
        SpeedUnit::Rpm.from_rad_s(r.omega_ref),
        "mode",
        format!("wd [{unit}]"),
        format!("wn [{unit}]"),
        "zeta",
        "log dec",
        "whirl",
        "residual"
    );
    for (i, m) in r.modes.iter().enumerate() {
        let mut shares: Vec<String> = model
            .rotors
            .iter()
            .zip(&m.energy.rotors)
            .map(|(ro, s)| format!("{} {:.1}%", ro.name, 100.0 * s))
            .collect();
        if !model.frames.is_empty() || !model.springs.is_empty() || m.energy.stator > 0.0 {
            shares.push(format!("stator {:.1}%", 100.0 * m.energy.stator));
        }
        out += &format!(
            "{:>4} {:>14.4} {:>14.4} {:>10.5} {:>10.5} {:>5} {:>10.2e}  {}{}\n",
            i + 1,
            unit.from_rad_s(m.wd),
            unit.from_rad_s(m.wn),
            shown_zero(m.zeta, 5),
            shown_zero(m.log_dec, 5),
            m.whirl.as_str(),
            m.residual,
            shares.join(", "),
            if m.rigid_body { "  (rigid body)" } else { "" }
        );
    }
    let worst = r.max_residual();
    if worst > ModeOptions::default().residual_warning {
        out += &format!("warning: poor eigen residual {worst:.2e}; results may be inaccurate\n");
    }
    if !r.clamped_bearings.is_empty() {
        out += &format!(
            "note: speed outside the coefficient table of {}; end values used\n",
            r.clamped_bearings.join(", ")
        );
    }
    out.trim_end().to_owned()
}

fn statics(path: Option<&Path>, json: bool) -> Result<String, Failure> {
    let (model, system) = load(path)?;
    // A load along an unsupported freedom is the model's problem: status 2, naming the file.
    let r = analysis::static_gravity(&model, &system).map_err(|e| match e {
        analysis::SolveError::Unsupported(why) => user(format!("error: {}: {why}", shown(path))),
        e => solver(e),
    })?;
    if json {
        let nodes: Vec<Value> = model
            .nodes
            .iter()
            .zip(&r.displacement)
            .map(|(n, d)| json!({"node": n.name, "displacement": d}))
            .collect();
        let reactions: Vec<Value> = r
            .reactions
            .iter()
            .map(|b| json!({"bearing": b.name, "force_n": b.force, "moment_nm": b.moment}))
            .collect();
        return Ok(
            json!({"gravity_m_s2": model.gravity, "nodes": nodes, "reactions": reactions})
                .to_string(),
        );
    }
    let mut out = format!(
        "STATIC DEFLECTION under gravity ({}, {}, {}) m/s²\n{:<16} {:>12} {:>12} {:>12}\n",
        model.gravity[0],
        model.gravity[1],
        model.gravity[2],
        "node",
        "ux [mm]",
        "uy [mm]",
        "uz [mm]"
    );
    // Rotor by rotor (each along its stations), then the stator; a rounding residue prints as
    // 0, not -0.
    let mm = |v: f64| {
        let v = v * 1e3;
        if v.abs() < 5e-6 { 0.0 } else { v }
    };
    let mut order: Vec<usize> = (0..model.nodes.len()).collect();
    let axial = |i: usize| {
        let n = &model.nodes[i];
        n.rotor.map_or(0.0, |r| {
            let e = model.rotors[r].frame.e;
            n.pos[0] * e[0] + n.pos[1] * e[1] + n.pos[2] * e[2]
        })
    };
    // Stable: stator nodes keep the file's order, a rotor's go along its axis.
    order.sort_by(|&i, &j| {
        let r = |k: usize| model.nodes[k].rotor.unwrap_or(usize::MAX);
        r(i).cmp(&r(j)).then(axial(i).total_cmp(&axial(j)))
    });
    for &i in &order {
        let (n, d) = (&model.nodes[i], &r.displacement[i]);
        out += &format!(
            "{:<16} {:>12.5} {:>12.5} {:>12.5}\n",
            n.name,
            mm(d[0]),
            mm(d[1]),
            mm(d[2])
        );
    }
    // Each rotor's largest lateral deflection (the sag an engineer checks against clearances).
    for (ri, rot) in model.rotors.iter().enumerate() {
        let largest = order
            .iter()
            .filter(|&&i| model.nodes[i].rotor == Some(ri))
            .map(|&i| {
                // Off the spin axis e: |d − (d·e)e|.
                let (d, e) = (r.displacement[i], rot.frame.e);
                let along = d[0] * e[0] + d[1] * e[1] + d[2] * e[2];
                let off: f64 = (0..3).map(|k| (d[k] - along * e[k]).powi(2)).sum();
                (i, off.sqrt())
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, v)) = largest {
            out += &format!(
                "largest lateral deflection: {:.5} mm at {} (rotor \"{}\")\n",
                mm(v),
                model.nodes[i].name,
                rot.name
            );
        }
    }
    out += &format!(
        "\nBEARING REACTIONS (force on the rotor)\n{:<16} {:>12} {:>12} {:>12}\n",
        "bearing", "Fx [N]", "Fy [N]", "Fz [N]"
    );
    let newton = |v: f64| if v.abs() < 5e-4 { 0.0 } else { v };
    for b in &r.reactions {
        out += &format!(
            "{:<16} {:>12.3} {:>12.3} {:>12.3}\n",
            b.name,
            newton(b.force[0]),
            newton(b.force[1]),
            newton(b.force[2])
        );
    }
    Ok(out.trim_end().to_owned())
}

/// Arguments of `whirl campbell`.
#[derive(clap::Args)]
struct CampbellArgs {
    /// Model file (whirl/1 TOML); the built-in Friswell 5.9.1 rotor when omitted.
    model: Option<PathBuf>,
    /// Speed range start:stop:count, e.g. 0:10000rpm:101, 0 to 1e7 rad/s, 2 to 2001 speeds
    /// (default: a Nastran deck's CAMPBLL speeds, else the model's `analysis.speed_range` and
    /// `speed_count` (101 speeds unless it says), else 0:10000rpm:101). For a rotor turning the
    /// other way, reverse its axis in the model: a sweep through zero would swap forward and
    /// backward whirl mid-curve.
    #[arg(long, allow_hyphen_values = true)]
    speeds: Option<String>,
    /// Number of curves tracked (lowest modes, and the partner of a repeated eigenvalue
    /// that one of them belongs to; a note says so when the model has fewer) [default: the
    /// model's `analysis.modes`, else 12].
    #[arg(long, allow_hyphen_values = true)]
    modes: Option<String>,
    /// Excitation orders for crossings, e.g. 1,2,0.5 (each above 0, at most 1000) [default: the
    /// model's `analysis.orders`, else 1 and the speed ratio of each rotor geared to another
    /// ratio: every shaft's own 1X].
    #[arg(long, allow_hyphen_values = true)]
    orders: Option<String>,
    /// NC2O matching threshold in (0, 1].
    #[arg(long, default_value = "0.7", allow_hyphen_values = true)]
    threshold: String,
    /// Print one JSON object.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Write the curve points to a CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Include the NC2O matrix of every step in the JSON.
    #[arg(long)]
    nc2o: bool,
    /// Eigensolver: dense, sparse, or auto (sparse above 300 DOFs).
    #[arg(long, default_value = "auto")]
    method: String,
}

/// The excitation orders a model asks for: its `analysis.orders`, else every shaft's own 1X.
fn model_orders(model: &FeModel) -> Vec<f64> {
    model
        .analysis
        .orders
        .clone()
        .map(each_once)
        .unwrap_or_else(|| model.shaft_orders())
}

/// A positive whole number given to `flag`.
fn parse_positive(flag: &str, s: &str) -> Result<usize, Failure> {
    match s.parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(user(format!(
            "error: {flag} '{s}' must be a positive whole number"
        ))),
    }
}

/// `--method auto|dense|sparse`: `None` for auto.
fn parse_method_or_auto(s: &str) -> Result<Option<analysis::Method>, Failure> {
    match s {
        "auto" => Ok(None),
        m => parse_method(m)
            .map(Some)
            .map_err(|_| user(format!("error: --method '{m}': use auto, dense or sparse"))),
    }
}

/// `x` as a table shows it with `decimals` decimals, without the minus sign of a value that
/// rounds to zero there ("0.00000", not "-0.00000", for an undamped mode's −1e-17).
fn shown_zero(x: f64, decimals: i32) -> f64 {
    if x.abs() < 0.5 * 10f64.powi(-decimals) {
        0.0
    } else {
        x
    }
}

/// Excitation orders, each once, in the order first given.
fn parse_orders(s: &str) -> Result<Vec<f64>, Failure> {
    let all: Vec<f64> = s
        .split(',')
        .map(|o| match o.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 && v <= MAX_ORDER => Ok(v),
            Ok(v) if v > MAX_ORDER => Err(user(format!(
                "error: --orders: '{o}' is above the highest order, {MAX_ORDER}"
            ))),
            _ => Err(user(format!(
                "error: --orders: '{o}' is not a positive number (use e.g. 1,2,0.5)"
            ))),
        })
        .collect::<Result<_, _>>()?;
    Ok(each_once(all))
}

/// The excitation orders `v`, each once, in the order first given.
pub fn each_once(v: Vec<f64>) -> Vec<f64> {
    let mut once: Vec<f64> = Vec::with_capacity(v.len());
    for o in v {
        if !once.contains(&o) {
            once.push(o);
        }
    }
    once
}

fn campbell(a: &CampbellArgs) -> Result<String, Failure> {
    let path = a.model.as_deref();
    // The same bound as a model's `analysis.speed_count` and the app's sweep settings.
    let most = whirl_solver::model::document::AnalysisSpec::MAX_SPEEDS;
    let given_speeds = a
        .speeds
        .as_deref()
        .map(|r| range_arg("--speeds", r, Quantity::Speed, most))
        .transpose()?;
    let given_modes = a
        .modes
        .as_deref()
        .map(|m| parse_positive("--modes", m))
        .transpose()?;
    // Checked before the model is read; without --orders, the model's own orders once it is.
    let given_orders = a.orders.as_deref().map(parse_orders).transpose()?;
    let threshold = match a.threshold.parse::<f64>() {
        Ok(t) if t > 0.0 && t <= 1.0 => t,
        _ => {
            return Err(user(format!(
                "error: --threshold '{}' must lie in (0, 1]",
                a.threshold
            )));
        }
    };
    let method = parse_method_or_auto(&a.method)?;
    let (model, system, deck_speeds) = load_with_speeds(path)?;
    let orders = given_orders.unwrap_or_else(|| model_orders(&model));
    let modes = given_modes.or(model.analysis.modes).unwrap_or(12);
    let speeds = match (given_speeds, deck_speeds) {
        (Some(s), _) => s,
        (None, Some(d)) => {
            // The deck's speeds follow the same limits as --speeds.
            for &w in &d {
                Quantity::Speed.check(w).map_err(|why| {
                    user(format!(
                        "error: {}: the deck's Campbell speeds (CAMPBLL/DDVAL): {why}",
                        shown(path)
                    ))
                })?;
            }
            d
        }
        (None, None) => model.analysis.sweep(101).unwrap_or_else(|| {
            whirl_solver::units::even_speeds(0.0, 10_000.0 * std::f64::consts::PI / 30.0, 101)
        }),
    };
    let method = method.unwrap_or(if system.dofs.n() > analysis::AUTO_SPARSE_DOFS {
        analysis::Method::Sparse
    } else {
        analysis::Method::Dense
    });
    let opts = analysis::CampbellOptions {
        modes,
        threshold,
        method,
        ..Default::default()
    };
    let c = analysis::campbell(&model, &system, &speeds, &opts).map_err(solver)?;
    if c.curves.len() < modes {
        let asked = if given_modes.is_some() {
            format!("--modes {modes}")
        } else {
            format!("{modes} modes (the model's analysis.modes, or the default)")
        };
        eprintln!(
            "note: {asked}: the model gives only {} curves to track",
            c.curves.len()
        );
    }
    let crossings = analysis::order_crossings(&c, &orders);
    let onsets = analysis::instability_onsets(&c);
    if let Some(file) = &a.csv {
        let mut out = String::from("curve,speed_rad_s,wd_rad_s,sigma,zeta,log_dec,whirl\n");
        for cu in &c.curves {
            for p in &cu.points {
                out += &format!(
                    "{},{},{},{},{},{},{}\n",
                    cu.id, p.speed, p.wd, p.sigma, p.zeta, p.log_dec, p.whirl
                );
            }
        }
        std::fs::write(file, out)
            .map_err(|e| user(format!("error: --csv {}: {e}", file.display())))?;
    }
    if a.json {
        return Ok(campbell_json(&c, &crossings, &onsets, a.nc2o).to_string());
    }
    let rpm = |w: f64| SpeedUnit::Rpm.from_rad_s(w);
    let mut out = format!(
        "CAMPBELL {} speeds ({} after subdivision), {:.1}–{:.1} rpm, {} curves\n{:>5} {:>5} {:>14} {:>14}\n",
        speeds.len(),
        c.speeds.len(),
        rpm(speeds[0]),
        rpm(*speeds.last().unwrap_or(&0.0)),
        c.curves.len(),
        "curve",
        "whirl",
        "wd first [rad/s]",
        "wd last [rad/s]"
    );
    for cu in &c.curves {
        let (f, l) = (&cu.points[0], &cu.points[cu.points.len() - 1]);
        out += &format!(
            "{:>5} {:>5} {:>14.3} {:>14.3}\n",
            cu.id,
            l.whirl.as_str(),
            f.wd,
            l.wd
        );
    }
    for x in &crossings {
        out += &format!(
            "critical: {}X curve {} ({}) at {:.2} rpm = {:.3} rad/s\n",
            x.order,
            x.curve,
            x.whirl,
            rpm(x.speed),
            x.speed
        );
    }
    for o in &onsets {
        out += &format!(
            "instability onset: curve {} at {:.2} rpm = {:.3} rad/s\n",
            o.curve,
            rpm(o.speed),
            o.speed
        );
    }
    for o in analysis::unstable_from_start(&c) {
        let first = &c.curves[o.curve].points[0];
        out += &format!(
            "unstable from the start: curve {} ({}) is unstable where it starts, at {:.2} rpm = {:.3} rad/s (zeta {:.5}); its onset lies below\n",
            o.curve,
            first.whirl,
            rpm(o.speed),
            o.speed,
            first.zeta
        );
    }
    let count = |k: analysis::EventKind| c.events.iter().filter(|e| e.kind == k).count();
    out += &format!(
        "events: {} switched, {} veering, {} failed",
        count(analysis::EventKind::Switched),
        count(analysis::EventKind::Veering),
        count(analysis::EventKind::Failed)
    );
    Ok(out)
}

fn critical(
    path: Option<&Path>,
    orders: Option<&str>,
    max: Option<&str>,
    method: &str,
    modes: &str,
    json: bool,
) -> Result<String, Failure> {
    // Checked before the model is read; without --orders, the model's own orders once it is.
    let given_orders = orders.map(parse_orders).transpose()?;
    let given_max = max
        .map(|m| speed_arg("--max", m, Quantity::PositiveSpeed))
        .transpose()?;
    let method = parse_method_or_auto(method)?;
    let count = parse_positive("--modes", modes)?;
    let (model, system) = load(path)?;
    let orders = given_orders.unwrap_or_else(|| model_orders(&model));
    let max = given_max
        .or(model.analysis.speed_range.map(|r| r[1]))
        .unwrap_or(30_000.0 * std::f64::consts::PI / 30.0);
    let opts = analysis::CriticalOptions {
        max_speed: max,
        method,
        count,
    };
    let cs = analysis::critical_speeds_with(&model, &system, &orders, &opts).map_err(solver)?;
    if json {
        let list: Vec<Value> = cs
            .iter()
            .map(|c| json!({"order": c.order, "speed_rad_s": c.speed, "zeta": c.zeta + 0.0, "whirl": c.whirl.as_str(), "rotor": rotor_name(&model, c.rotor), "clamped_bearings": c.clamped_bearings}))
            .collect();
        return Ok(json!({"critical_speeds": list}).to_string());
    }
    // With several rotors, which one each mode lives on, and which shaft's 1X each order is.
    let several = model.rotors.len() > 1;
    let mut out = format!(
        "CRITICAL SPEEDS (synchronous eigenproblem)\n{:>6} {:>14} {:>12} {:>10} {:>6}{}\n",
        "order",
        "speed [rpm]",
        "[rad/s]",
        "zeta",
        "whirl",
        if several { "  rotor" } else { "" }
    );
    for c in &cs {
        let on = if several {
            format!("  {}", rotor_name(&model, c.rotor).unwrap_or("stator"))
        } else {
            String::new()
        };
        out += &format!(
            "{:>6} {:>14.2} {:>12.4} {:>10.5} {:>6}{on}\n",
            c.order,
            SpeedUnit::Rpm.from_rad_s(c.speed),
            c.speed,
            shown_zero(c.zeta, 5),
            c.whirl.as_str()
        );
    }
    if several {
        for g in crate::plots::shaft_groups(&model, &orders) {
            let own: Vec<&str> = g
                .rotors
                .iter()
                .map(|&r| model.rotors[r].name.as_str())
                .collect();
            out += &format!(
                "note: order {} is the 1X of {}: its unbalance excites the roots of its own \
                 modes (rotor column) and of the stator's on it, not another shaft's where the \
                 shafts are not coupled\n",
                g.order,
                own.join(", ")
            );
        }
    }
    for c in cs.iter().filter(|c| !c.clamped_bearings.is_empty()) {
        out += &format!(
            "note: at {:.4} rad/s the speed lies outside the coefficient table of {}; end values used\n",
            c.speed,
            c.clamped_bearings.join(", ")
        );
    }
    Ok(out.trim_end().to_owned())
}

/// The name of rotor `i` of the model.
fn rotor_name(model: &FeModel, i: Option<usize>) -> Option<&str> {
    i.and_then(|i| model.rotors.get(i)).map(|r| r.name.as_str())
}

fn parse_log_range(s: &str) -> Result<Vec<f64>, Failure> {
    let bad = || {
        user(format!(
            "error: --stiffness '{s}' must be start:stop:count with 0 < start < stop, count ≥ 2 (e.g. 1e5:1e9:40)"
        ))
    };
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(bad());
    }
    let (a, b) = (
        parts[0].trim().parse::<f64>().map_err(|_| bad())?,
        parts[1].trim().parse::<f64>().map_err(|_| bad())?,
    );
    let n: usize = parts[2].trim().parse().map_err(|_| bad())?;
    if !(a > 0.0 && b > a && b.is_finite()) {
        return Err(bad());
    }
    let (lo, hi) = STIFFNESS_RANGE_N_M;
    if !(a >= lo && b <= hi) {
        return Err(user(format!(
            "error: --stiffness '{s}': the stiffness must lie between {lo:e} and {hi:e} N/m"
        )));
    }
    if !(2..=10_000).contains(&n) {
        return Err(user(format!(
            "error: --stiffness '{s}': the count must be 2 to 10000, not {n}"
        )));
    }
    Ok((0..n)
        .map(|i| a * (b / a).powf(i as f64 / (n - 1) as f64))
        .collect())
}

fn ucs(path: Option<&Path>, stiffness: &str, modes: &str, json: bool) -> Result<String, Failure> {
    let ks = parse_log_range(stiffness)?;
    let count = parse_positive("--modes", modes)?;
    let (model, _) = load(path)?;
    if model.bearings.is_empty() {
        return Err(user(format!(
            "error: {}: the model has no bearings to sweep (the map varies the bearings' \
             stiffness)",
            shown(path)
        )));
    }
    let map = analysis::ucs_map(&model, &ks, count).map_err(solver)?;
    if map.shafts.is_empty() {
        return Err(user(format!(
            "error: {}: no rotor turns at a fixed ratio to the reference speed (speed_ratio 0 or \
             a speed offset), so no 1X is there to map",
            shown(path)
        )));
    }
    if json {
        let bearings: Vec<Value> = map
            .bearings
            .iter()
            .map(|b| {
                json!({"name": b.name, "rotor": model.rotors[b.rotor].name,
                       "speeds_rad_s": b.speeds, "kxx": b.kxx, "kyy": b.kyy})
            })
            .collect();
        let shafts: Vec<Value> = map
            .shafts
            .iter()
            .map(|s| {
                json!({"rotor": s.name, "order": s.order,
                       "critical_speeds_rad_s": s.critical_speeds})
            })
            .collect();
        return Ok(json!({"stiffness_n_m": map.stiffness, "critical_speeds_rad_s": map.critical_speeds, "shafts": shafts, "bearings": bearings}).to_string());
    }
    let mut out = String::from("UNDAMPED CRITICAL SPEED MAP (1X, isotropic bearings)\n");
    let left: Vec<&str> = model
        .rotors
        .iter()
        .enumerate()
        .filter(|(i, _)| !map.shafts.iter().any(|s| s.rotor == *i))
        .map(|(_, r)| r.name.as_str())
        .collect();
    if !left.is_empty() {
        out += &format!(
            "note: left out (at rest or at a speed offset, no 1X): {}\n",
            left.join(", ")
        );
    }
    // One table per shaft where the map goes shaft by shaft, each at its own 1X.
    let tables: Vec<(String, &Vec<Vec<f64>>)> = if map.per_shaft() {
        map.shafts
            .iter()
            .map(|s| {
                let head = format!(
                    "shaft {} (its 1X: {}X of the reference speed)",
                    s.name,
                    crate::plots::fmt_tick(s.order)
                );
                (head, &s.critical_speeds)
            })
            .collect()
    } else {
        vec![(String::new(), &map.critical_speeds)]
    };
    for (head, table) in tables {
        if !head.is_empty() {
            out += &format!("{head}\n");
        }
        out += "k [N/m]        critical speeds [rpm]\n";
        for (k, cs) in map.stiffness.iter().zip(table) {
            let list: Vec<String> = cs
                .iter()
                .map(|w| format!("{:.1}", SpeedUnit::Rpm.from_rad_s(*w)))
                .collect();
            out += &format!("{k:<14.4e} {}\n", list.join("  "));
        }
    }
    Ok(out.trim_end().to_owned())
}

fn bench(json: bool, runs: &str) -> Result<String, Failure> {
    use whirl_solver::bench;
    let runs = parse_positive("--runs", runs)?;
    let build = |doc: &whirl_solver::model::Document| -> Result<(FeModel, System), Failure> {
        let model = FeModel::from_document(doc).map_err(|e| solver(e.to_string()))?;
        let system = System::assemble(&model);
        Ok((model, system))
    };
    let rpm = std::f64::consts::PI / 30.0;
    let sweep = |n: usize, top: f64| -> Vec<f64> {
        (0..n)
            .map(|i| top * rpm * i as f64 / (n - 1) as f64)
            .collect()
    };
    let mut cases: Vec<(String, f64, f64, String)> = Vec::new();

    let (model, system) = build(&bench::compressor())?;
    let opts = analysis::CampbellOptions {
        modes: 12,
        method: analysis::Method::Sparse,
        ..Default::default()
    };
    let speeds = sweep(101, 20000.0);
    let t = time_median(runs, || {
        analysis::campbell(&model, &system, &speeds, &opts)
            .map(drop)
            .map_err(solver)
    })?;
    cases.push((
        "campbell_340dof_101x12".into(),
        t,
        0.05,
        format!("{} DOF, sparse", system.dofs.n()),
    ));
    eprintln!("bench: campbell_340dof_101x12 {t:.4} s");

    let copts = analysis::CriticalOptions {
        max_speed: 20000.0 * rpm,
        method: Some(analysis::Method::Sparse),
        count: 12,
    };
    let t = time_median(runs, || {
        analysis::critical_speeds_with(&model, &system, &[1.0], &copts)
            .map(drop)
            .map_err(solver)
    })?;
    cases.push((
        "critical_340dof_1x".into(),
        t,
        0.02,
        "sparse synchronous (real form), 12 roots".into(),
    ));
    eprintln!("bench: critical_340dof_1x {t:.4} s");

    let speeds = sweep(401, 20000.0);
    let t = time_median(runs, || {
        response::unbalance_response(&model, &system, &speeds, &ResponseOptions::default())
            .map(drop)
            .map_err(solver)
    })?;
    cases.push((
        "unbalance_340dof_401".into(),
        t,
        0.05,
        "direct sparse solve per speed, 3 unbalances".into(),
    ));
    eprintln!("bench: unbalance_340dof_401 {t:.4} s");

    let profile = SpeedProfile::ramp(0.0, 10000.0 * rpm, 5.0);
    let topts = TransientOptions {
        dt: 5e-5,
        every: 100,
        ..TransientOptions::default()
    };
    let t = time_median(runs.min(3), || {
        whirl_solver::analysis::transient::transient(&model, &system, &profile, &topts)
            .map(drop)
            .map_err(solver)
    })?;
    cases.push((
        "runup_340dof_5s_1e5steps".into(),
        t,
        3.0,
        "Newmark, 0 to 10 000 rpm in 5 s".into(),
    ));
    eprintln!("bench: runup_340dof_5s_1e5steps {t:.4} s");

    {
        use whirl_solver::analysis::harmonic::{Direction, HarmonicOptions, harmonic_balance};
        let (_, zuji) = load_str(
            include_str!("../../assets/models/zu_ji_cubic.toml"),
            "zu_ji_cubic.toml",
        )
        .map_err(|e| solver(e.to_string()))?;
        let zsys = System::assemble(&zuji);
        let zspeeds: Vec<f64> = (0..241).map(|i| 60.0 + i as f64).collect();
        let t = time_median(runs.min(3), || {
            for direction in [Direction::Up, Direction::Down] {
                let opts = HarmonicOptions {
                    harmonics: 5,
                    direction,
                    ..HarmonicOptions::default()
                };
                harmonic_balance(&zuji, &zsys, &zspeeds, &opts).map_err(solver)?;
            }
            Ok(())
        })?;
        cases.push((
            "harmonic_zuji_5h_241_updown".into(),
            t,
            2.0,
            "cubic bearings, 5 harmonics, both directions".into(),
        ));
        eprintln!("bench: harmonic_zuji_5h_241_updown {t:.4} s");
    }

    let (model, system) = build(&bench::rotor_in_casing(2000))?;
    let opts = analysis::CampbellOptions {
        modes: 20,
        method: analysis::Method::Sparse,
        ..Default::default()
    };
    let speeds = sweep(51, 10000.0);
    // One run: the case takes long enough to time on its own.
    let t = time_median(1, || {
        analysis::campbell(&model, &system, &speeds, &opts)
            .map(drop)
            .map_err(solver)
    })?;
    cases.push((
        "campbell_2000node_51x20".into(),
        t,
        5.0,
        format!("{} DOF, sparse", system.dofs.n()),
    ));

    workbench_bench(runs, &mut cases)?;

    if json {
        let list: Vec<Value> = cases
            .iter()
            .map(|(n, m, t, _)| json!({"name": n, "median_s": m, "target_s": t}))
            .collect();
        return Ok(json!({"cases": list}).to_string());
    }
    let mut out = format!(
        "{:<26} {:>12} {:>10}  {}\n",
        "case", "median [s]", "target", "notes"
    );
    for (n, m, t, note) in &cases {
        let flag = if m <= t { "" } else { "  (over target)" };
        out += &format!("{n:<26} {m:>12.4} {t:>10.3}  {note}{flag}\n");
    }
    Ok(out.trim_end().to_owned())
}

/// Median wall time of `runs` calls of `f`, in seconds.
/// The workbench's figures: an edit to the model until the new Campbell diagram is back from the
/// solver thread, and one frame of the 3D view off-screen.
fn workbench_bench(
    runs: usize,
    cases: &mut Vec<(String, f64, f64, String)>,
) -> Result<(), Failure> {
    use crate::worker::{Job, Reply, Settings, Worker};
    use std::time::Duration;
    use whirl_solver::model::document::Coef;
    let rpm = std::f64::consts::PI / 30.0;
    let friswell = load_str(DEFAULT_MODEL, DEFAULT_NAME)
        .map_err(|e| solver(e.to_string()))?
        .0;
    let compressor = whirl_solver::bench::compressor();
    let top = 20000.0 * rpm;
    let wide = Settings {
        speeds: (0..101).map(|i| top * i as f64 / 100.0).collect(),
        modes: 12,
        ..Settings::default()
    };
    for (name, doc, settings, target) in [
        (
            "edit_to_campbell_friswell",
            friswell,
            Settings::default(),
            0.15,
        ),
        ("edit_to_campbell_340dof_101", compressor.clone(), wide, 0.3),
    ] {
        let mut worker = Worker::start(std::sync::Arc::new(|| {}));
        let mut id = 0;
        let mut times = Vec::with_capacity(runs);
        for _ in 0..runs.max(1) {
            // Each edit from idle: the previous edit's extras (its run-up) finish first,
            // untimed.
            worker.wait_idle(Duration::from_secs(600));
            // A real edit each time: the first bearing's kxx changes.
            id += 1;
            let mut d = doc.clone();
            if let Some(b) = d.bearings.first_mut() {
                b.kxx = match &b.kxx {
                    Coef::Constant(v) => Coef::Constant(v * (1.0 + 0.01 * id as f64)),
                    c => c.clone(),
                };
            }
            // What the workbench queues on an edit: the sweep, the modes at the selected
            // speed and the extras (run-up), the last on their own thread; timed until the
            // sweep is back.
            let start = std::time::Instant::now();
            let sweep = id;
            worker.submit(Job::Sweep {
                id: sweep,
                doc: Box::new(d.clone()),
                settings: settings.clone(),
                delay: Duration::ZERO,
            });
            id += 1;
            worker.submit(Job::Modes {
                id,
                doc: Box::new(d.clone()),
                speed: 0.0,
                count: settings.modes.max(8),
            });
            id += 1;
            worker.submit(Job::Extras {
                id,
                doc: Box::new(d),
                settings: settings.clone(),
            });
            let replies = worker.wait_for(Duration::from_secs(600), |r| match r {
                Reply::Sweep(s) => s.id == sweep,
                Reply::Failed { id, .. } | Reply::Invalid { id, .. } => *id == sweep,
                _ => false,
            });
            match replies.last() {
                Some(Reply::Sweep(_)) => times.push(start.elapsed().as_secs_f64()),
                Some(Reply::Failed { message, .. }) => return Err(solver(message)),
                Some(Reply::Invalid { error, .. }) => return Err(solver(error)),
                _ => return Err(solver("the solver thread gave no answer")),
            }
        }
        worker.wait_idle(Duration::from_secs(600));
        times.sort_by(f64::total_cmp);
        let t = times[times.len() / 2];
        cases.push((
            name.into(),
            t,
            target,
            format!(
                "{} speeds, solver thread incl. critical speeds, with the edit's modes and extras queued",
                settings.speeds.len()
            ),
        ));
        eprintln!("bench: {name} {t:.4} s");
    }

    // One frame of the 3D view at 1280x720: geometry, the wgpu passes and the read-back.
    let mut req = crate::render::Request::new(compressor);
    req.view = crate::app::View::Mode;
    req.speed = Some(10000.0 * rpm);
    let mut app = crate::render::solved_app(&req).map_err(render_failure)?;
    match crate::offscreen::Offscreen::new() {
        Ok(mut off) => {
            let adapter = off.adapter();
            let mut k = 0;
            crate::render::draw(&mut off, &mut app, &req).map_err(solver)?;
            let t = time_median(runs.max(5), || {
                k += 1;
                app.anim.phase = 0.2 * k as f64;
                crate::render::draw(&mut off, &mut app, &req)
                    .map(drop)
                    .map_err(solver)
            })?;
            cases.push((
                "view3d_340dof_1280x720_frame".into(),
                t,
                1.0 / 15.0,
                format!(
                    "{adapter}; {:.0} fps, counting three egui passes and the read-back",
                    1.0 / t
                ),
            ));
        }
        Err(e) => eprintln!("bench: no 3D figure: {e}"),
    }
    Ok(())
}

fn time_median(runs: usize, mut f: impl FnMut() -> Result<(), Failure>) -> Result<f64, Failure> {
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = std::time::Instant::now();
        f()?;
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}
