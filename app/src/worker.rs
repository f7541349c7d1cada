//! The background solver: one thread owns every solve; the UI sends jobs and polls for results,
//! so no solver call ever runs on the UI thread.
//!
//! A new sweep job cancels the running one ([`SweepControl::cancel`]) and jobs queued while a
//! solve runs are coalesced: only the newest of each kind is solved. That is the debounce that
//! lets a dragged bearing stiffness re-solve live.
//!
//! In the browser (wasm32) there are no threads: the same jobs run in two Web Workers instead
//! ([`web`]), which receive the model as TOML and send the results back encoded ([`WireJob`],
//! [`WireReply`]); cancelling a sweep terminates its worker.

use std::sync::Arc;
#[cfg(not(target_arch = "wasm32"))]
use std::sync::mpsc::{Receiver, Sender, channel};
#[cfg(not(target_arch = "wasm32"))]
use std::thread::JoinHandle;

use serde::{Deserialize, Serialize};
use web_time::{Duration, Instant};

use whirl_solver::analysis::response::{
    Peak, Probe, Response, ResponseOptions, peaks_refined, unbalance_response,
    unbalance_response_resolved,
};
use whirl_solver::analysis::transient;
use whirl_solver::analysis::{
    self, Campbell, CampbellError, CampbellOptions, CriticalOptions, CriticalSpeed, Method,
    ModeOptions, Modes, Onset, OrderCrossing, SweepControl,
};
use whirl_solver::assembly::System;
use whirl_solver::model::{Document, FeModel, ModelError, parse_document};

#[cfg(target_arch = "wasm32")]
mod web;
#[cfg(target_arch = "wasm32")]
pub use web::{Worker, solve_in_worker};

/// What the analysis settings ask for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Reference speeds of the sweep, rad/s.
    pub speeds: Vec<f64>,
    /// Tracked curves.
    pub modes: usize,
    /// Excitation orders of the order lines and critical speeds.
    pub orders: Vec<f64>,
    /// NC2O threshold.
    pub threshold: f64,
}

impl Default for Settings {
    fn default() -> Self {
        let top = 10_000.0 * std::f64::consts::PI / 30.0;
        Self {
            speeds: (0..=50).map(|i| top * i as f64 / 50.0).collect(),
            modes: 8,
            orders: vec![1.0],
            threshold: 0.7,
        }
    }
}

/// A job for the solver thread.
#[derive(Debug, Clone)]
pub enum Job {
    /// Build the model and sweep it.
    Sweep {
        /// Job number; results carry it back.
        id: u64,
        /// The model as edited.
        doc: Box<Document>,
        /// What to compute.
        settings: Settings,
        /// Sleep this long before solving (tests and demos of a slow solve).
        delay: Duration,
    },
    /// Run-up and harmonic balance (solved last: they take longest and nothing waits on them).
    Extras {
        /// Job number.
        id: u64,
        /// The model as edited.
        doc: Box<Document>,
        /// What to compute.
        settings: Settings,
    },
    /// The complex modes (with shapes) at one speed, for the 3D view and the mode table.
    Modes {
        /// Job number.
        id: u64,
        /// The model as edited.
        doc: Box<Document>,
        /// Reference speed, rad/s.
        speed: f64,
        /// How many modes.
        count: usize,
    },
}

impl Job {
    /// The job's number.
    pub fn id(&self) -> u64 {
        match self {
            Job::Sweep { id, .. } | Job::Modes { id, .. } | Job::Extras { id, .. } => *id,
        }
    }
}

/// Time-domain and nonlinear results: a run-up through the speed range (with its waterfall)
/// and, for models with nonlinear elements, harmonic-balance sweeps up and down.
#[derive(Debug, Clone)]
pub struct Extras {
    /// The job it answers.
    pub id: u64,
    /// The model.
    pub model: Arc<FeModel>,
    /// The settings it was solved with (its speed range).
    pub settings: Settings,
    /// The probe (first unbalance node, x).
    pub probe: Option<Probe>,
    /// Run-up: times, s.
    pub t: Vec<f64>,
    /// Run-up: speeds, rad/s.
    pub speed: Vec<f64>,
    /// Run-up: probe displacement, m.
    pub history: Vec<f64>,
    /// Waterfall: window centre speeds (rad/s), frequencies (rad/s), amplitude [window][freq].
    pub waterfall: Option<Waterfall>,
    /// Harmonic balance up and down: (speeds, amplitude) each.
    pub harmonic: Option<[HbBranch; 2]>,
    /// Unbalance-response peaks of the probe over the sweep's range, refined between the
    /// samples (peak and half-power speeds solved for, not interpolated).
    pub peaks: Option<Vec<Peak>>,
    /// The undamped critical speed map ([`ucs_stiffness`]), with the bearings' curves.
    pub ucs: Option<whirl_solver::analysis::UcsMap>,
}

/// Stiffnesses of the workbench's undamped critical speed map: ten a decade, from two whole
/// decades below the decade of the softest bearing's direct stiffness to two above the
/// stiffest's decade, six decades at most (1e5–1e9 N/m without bearings; 1e4–1e9 for
/// bearings of 1–9.9 MN/m). Whole decades keep the grid while a stiffness is dragged within
/// one, and with it the map ([`ucs_cached`]).
pub fn ucs_stiffness(model: &FeModel) -> Vec<f64> {
    let ks: Vec<f64> = model
        .bearings
        .iter()
        .flat_map(|b| b.rows.iter().flat_map(|r| [r.0[0], r.0[3]]))
        .filter(|k| k.is_finite() && *k > 0.0)
        .collect();
    let (lo, hi) = if ks.is_empty() {
        (5, 9)
    } else {
        let lo = ks.iter().copied().fold(f64::INFINITY, f64::min).log10();
        let hi = ks.iter().copied().fold(0.0, f64::max).log10();
        let lo = lo.floor() as i32;
        (lo - 2, (hi.floor() as i32 + 3).min(lo + 4))
    };
    let n = 10 * (hi - lo) as usize + 1;
    (0..n)
        .map(|i| 10f64.powf(lo as f64 + i as f64 / 10.0))
        .collect()
}

std::thread_local! {
    /// The last map's model (with the bearings' lateral coefficients left out: the map
    /// replaces them) and stiffnesses, and the map.
    static UCS: std::cell::RefCell<Option<(Document, Vec<f64>, whirl_solver::analysis::UcsMap)>> =
        const { std::cell::RefCell::new(None) };
}

/// The undamped critical speed map of `doc`, solved again only when something it depends on
/// changed: an edit of a bearing's lateral stiffness or damping (a drag) keeps the map and
/// redraws the bearings' lines over it.
fn ucs_cached(doc: &Document, model: &FeModel) -> Option<whirl_solver::analysis::UcsMap> {
    use whirl_solver::model::document::Coef;
    let mut key = doc.clone();
    key.analysis = Default::default();
    for b in &mut key.bearings {
        b.speeds.clear();
        for c in [
            &mut b.kxx, &mut b.kxy, &mut b.kyx, &mut b.kyy, &mut b.cxx, &mut b.cxy, &mut b.cyx,
            &mut b.cyy,
        ] {
            *c = Coef::Constant(0.0);
        }
    }
    let ks = ucs_stiffness(model);
    let hit = UCS.with(|c| {
        c.borrow()
            .as_ref()
            .filter(|(d, k, _)| *d == key && *k == ks)
            .map(|(_, _, m)| m.clone())
    });
    let map = match hit {
        Some(mut m) => {
            m.bearings = whirl_solver::analysis::ucs_map(model, &[], 4)
                .ok()?
                .bearings;
            m
        }
        None => whirl_solver::analysis::ucs_map(model, &ks, 4).ok()?,
    };
    UCS.with(|c| *c.borrow_mut() = Some((key, ks, map.clone())));
    Some(map)
}

/// A harmonic-balance sweep in ascending speed: speeds (rad/s), peak displacement of the probe
/// (m), and the jumps as the pairs of neighbouring speeds between which the sweep went from one
/// branch to another (the solver's `jumps`).
pub type HbBranch = (Vec<f64>, Vec<f64>, Vec<(f64, f64)>);

/// Window centre speeds (rad/s), frequencies (rad/s), amplitude per window and frequency (m).
pub type Waterfall = (Vec<f64>, Vec<f64>, Vec<Vec<f64>>);

/// A finished sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The job it answers.
    pub id: u64,
    /// The model it was solved for.
    pub model: Arc<FeModel>,
    /// The settings it was solved with.
    pub settings: Settings,
    /// Tracked curves, events and NC2O matrices.
    pub campbell: Campbell,
    /// Curves crossing the order lines.
    pub crossings: Vec<OrderCrossing>,
    /// Critical speeds from the synchronous problem.
    pub criticals: Vec<CriticalSpeed>,
    /// Instability onsets.
    pub onsets: Vec<Onset>,
    /// Unbalance response over the speed range (401 speeds, and more around its peaks), when
    /// the model has unbalances.
    pub response: Option<Response>,
    /// Its probe: the first unbalance's node, x.
    pub probe: Option<Probe>,
    /// Wall time of the solve.
    pub elapsed: Duration,
}

/// A finished modes job.
#[derive(Debug, Clone)]
pub struct ModesAt {
    /// The job it answers.
    pub id: u64,
    /// The model.
    pub model: Arc<FeModel>,
    /// The modes.
    pub modes: Modes,
}

/// What the solver thread sends back.
#[derive(Debug, Clone)]
pub enum Reply {
    /// A sweep finished.
    Sweep(Box<Sweep>),
    /// Modes at a speed.
    Modes(Box<ModesAt>),
    /// Run-up and harmonic balance.
    Extras(Box<Extras>),
    /// The model does not build: the field at fault.
    Invalid {
        /// The job.
        id: u64,
        /// The error.
        error: ModelError,
    },
    /// The solver failed.
    Failed {
        /// The job.
        id: u64,
        /// Message.
        message: String,
    },
}

/// The UI's handle on the solver thread.
#[cfg(not(target_arch = "wasm32"))]
pub struct Worker {
    tx: Option<Sender<Job>>,
    /// The run-up and harmonic balance go to a second thread, so that a long one never holds
    /// up the next sweep while a bearing is being dragged.
    tx_slow: Option<Sender<Job>>,
    /// Sweeps submitted and not yet answered. The extras thread starts a job only when there
    /// are none: an edit queues a sweep and its extras together, and a run-up solved beside
    /// the sweep would take half the machine from it (the edit-to-Campbell time is the figure
    /// a user dragging a stiffness sees).
    sweeps: Arc<std::sync::atomic::AtomicUsize>,
    /// Stops the running extras job: a new edit makes its run-up stale.
    extras_cancel: Arc<std::sync::Mutex<transient::Cancel>>,
    rx: Receiver<Reply>,
    control: Arc<std::sync::Mutex<SweepControl>>,
    /// Sweeps and extras jobs of this number or lower are cancelled (the Cancel button): the
    /// one running stops, and those still queued are answered as cancelled, not started.
    cancelled_upto: Arc<std::sync::atomic::AtomicU64>,
    /// The highest job number submitted.
    last_id: u64,
    thread: Option<JoinHandle<()>>,
    slow_thread: Option<JoinHandle<()>>,
    busy_since: Option<Instant>,
    pending: usize,
    repaint: Arc<dyn Fn() + Send + Sync>,
}

#[cfg(not(target_arch = "wasm32"))]
impl Worker {
    /// Starts the thread; `repaint` is called whenever a reply is ready (wakes the UI).
    pub fn start(repaint: Arc<dyn Fn() + Send + Sync>) -> Self {
        let (tx, jobs) = channel::<Job>();
        let (out, rx) = channel::<Reply>();
        let control = Arc::new(std::sync::Mutex::new(SweepControl::default()));
        let shared = control.clone();
        let wake = repaint.clone();
        let (tx_slow, slow_jobs) = channel::<Job>();
        let out_slow = out.clone();
        let wake_slow = repaint.clone();
        let sweeps = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let (done, waits) = (sweeps.clone(), sweeps.clone());
        let extras_cancel = Arc::new(std::sync::Mutex::new(transient::Cancel::default()));
        let slot = extras_cancel.clone();
        let cancelled_upto = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let (upto, upto_slow) = (cancelled_upto.clone(), cancelled_upto.clone());
        let thread = std::thread::Builder::new()
            .name("whirl-solver".into())
            .spawn(move || serve(&jobs, &out, &shared, &*wake, Gate::Count(&done), &upto))
            .ok();
        let slow_thread = std::thread::Builder::new()
            .name("whirl-solver-extras".into())
            .spawn(move || {
                let unused = std::sync::Mutex::new(SweepControl::default());
                serve(
                    &slow_jobs,
                    &out_slow,
                    &unused,
                    &*wake_slow,
                    Gate::WaitFor(&waits, &slot),
                    &upto_slow,
                )
            })
            .ok();
        Self {
            tx: Some(tx),
            tx_slow: Some(tx_slow),
            sweeps,
            extras_cancel,
            rx,
            control,
            cancelled_upto,
            last_id: 0,
            thread,
            slow_thread,
            busy_since: None,
            pending: 0,
            repaint,
        }
    }

    /// Queues a job. A sweep cancels the sweep now running.
    pub fn submit(&mut self, job: Job) {
        self.last_id = self.last_id.max(job.id());
        if matches!(job, Job::Sweep { .. })
            && let Ok(c) = self.control.lock()
        {
            c.cancel();
        }
        let sweep = matches!(job, Job::Sweep { .. });
        if (sweep || matches!(job, Job::Extras { .. }))
            && let Ok(c) = self.extras_cancel.lock()
        {
            c.cancel();
        }
        let tx = if matches!(job, Job::Extras { .. }) {
            &self.tx_slow
        } else {
            &self.tx
        };
        if sweep {
            self.sweeps
                .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        }
        if let Some(tx) = tx
            && tx.send(job).is_ok()
        {
            self.pending += 1;
            self.busy_since.get_or_insert_with(Instant::now);
        } else if sweep {
            self.sweeps
                .fetch_sub(1, std::sync::atomic::Ordering::SeqCst);
        }
        (self.repaint)();
    }

    /// Stops the running sweep and run-up, and every one queued (the Cancel button). The
    /// quick modes job at the selected speed still runs.
    pub fn cancel(&mut self) {
        self.cancelled_upto
            .store(self.last_id, std::sync::atomic::Ordering::SeqCst);
        if let Ok(c) = self.control.lock() {
            c.cancel();
        }
        if let Ok(c) = self.extras_cancel.lock() {
            c.cancel();
        }
    }

    /// Replies ready now (never blocks).
    pub fn poll(&mut self) -> Vec<Reply> {
        let mut out = Vec::new();
        while let Ok(r) = self.rx.try_recv() {
            self.pending = self.pending.saturating_sub(1);
            out.push(r);
        }
        if self.pending == 0 {
            self.busy_since = None;
        }
        out
    }

    /// Whether jobs are queued or running, and since when.
    pub fn busy(&self) -> Option<Instant> {
        self.busy_since
    }

    /// Progress of the running sweep: speeds done, and their number; (0, 0) when no sweep is
    /// waiting to be answered (the last one's count is not this one's).
    pub fn progress(&self) -> (usize, usize) {
        if self.sweeps.load(std::sync::atomic::Ordering::SeqCst) == 0 {
            return (0, 0);
        }
        self.control.lock().map_or((0, 0), |c| c.progress())
    }

    /// Waits (off the UI: the benchmark) until `done` accepts a reply or `timeout` passes;
    /// returns the replies received, the accepted one last.
    pub fn wait_for(&mut self, timeout: Duration, done: impl Fn(&Reply) -> bool) -> Vec<Reply> {
        let start = Instant::now();
        let mut out = Vec::new();
        while self.pending > 0 && start.elapsed() < timeout {
            if let Ok(r) = self.rx.recv_timeout(Duration::from_millis(20)) {
                self.pending = self.pending.saturating_sub(1);
                let stop = done(&r);
                out.push(r);
                if stop {
                    break;
                }
            }
        }
        if self.pending == 0 {
            self.busy_since = None;
        }
        out
    }

    /// Waits (off the UI: tests and the off-screen renderer) until every queued job is answered.
    pub fn wait_idle(&mut self, timeout: Duration) -> Vec<Reply> {
        let start = Instant::now();
        let mut out = Vec::new();
        while self.pending > 0 && start.elapsed() < timeout {
            match self.rx.recv_timeout(Duration::from_millis(20)) {
                Ok(r) => {
                    self.pending = self.pending.saturating_sub(1);
                    out.push(r);
                }
                Err(_) => continue,
            }
        }
        if self.pending == 0 {
            self.busy_since = None;
        }
        out
    }
}

#[cfg(not(target_arch = "wasm32"))]
impl Drop for Worker {
    fn drop(&mut self) {
        self.cancel();
        if let Ok(c) = self.extras_cancel.lock() {
            c.cancel();
        }
        self.tx = None;
        self.tx_slow = None;
        for t in [self.thread.take(), self.slow_thread.take()]
            .into_iter()
            .flatten()
        {
            let _ = t.join();
        }
    }
}

/// How a solver thread takes part in running sweeps first: the sweep thread counts down
/// the sweeps it answers, the extras thread waits until that count is zero.
#[cfg(not(target_arch = "wasm32"))]
enum Gate<'a> {
    Count(&'a std::sync::atomic::AtomicUsize),
    /// The count to wait for, and where the running extras job's stop flag is kept (a newer
    /// edit stops it).
    WaitFor(
        &'a std::sync::atomic::AtomicUsize,
        &'a std::sync::Mutex<transient::Cancel>,
    ),
}

/// Longest the extras thread waits for sweeps before starting anyway (a user dragging a
/// stiffness for minutes still gets a run-up).
#[cfg(not(target_arch = "wasm32"))]
const EXTRAS_WAIT: Duration = Duration::from_secs(10);

/// The solver thread's loop: take the newest job of each kind, solve, reply.
#[cfg(not(target_arch = "wasm32"))]
fn serve(
    jobs: &Receiver<Job>,
    out: &Sender<Reply>,
    control: &std::sync::Mutex<SweepControl>,
    wake: &(dyn Fn() + Send + Sync),
    gate: Gate<'_>,
    cancelled_upto: &std::sync::atomic::AtomicU64,
) {
    use std::sync::atomic::Ordering;
    let answered = || {
        if let Gate::Count(c) = gate {
            c.fetch_sub(1, Ordering::SeqCst);
        }
    };
    let mut queue: Vec<Job> = Vec::new();
    loop {
        if queue.is_empty() {
            match jobs.recv() {
                Ok(j) => queue.push(j),
                Err(_) => return,
            }
        }
        // The extras thread waits for the sweeps before it looks at its queue, so that the
        // newest edit's extras are the ones it takes.
        if let Gate::WaitFor(c, _) = gate {
            let until = Instant::now() + EXTRAS_WAIT;
            while c.load(Ordering::SeqCst) > 0 && Instant::now() < until {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        while let Ok(j) = jobs.try_recv() {
            queue.push(j);
        }
        // Coalesce: the newest sweep and the newest modes job survive; the others are answered
        // as superseded so that the UI's count of pending jobs stays right.
        let last_sweep = queue.iter().rposition(|j| matches!(j, Job::Sweep { .. }));
        let last_modes = queue.iter().rposition(|j| matches!(j, Job::Modes { .. }));
        let last_extras = queue.iter().rposition(|j| matches!(j, Job::Extras { .. }));
        let mut keep = Vec::new();
        for (i, j) in queue.drain(..).enumerate() {
            if Some(i) == last_sweep || Some(i) == last_modes || Some(i) == last_extras {
                keep.push(j);
            } else {
                if matches!(j, Job::Sweep { .. }) {
                    answered();
                }
                let _ = out.send(Reply::Failed {
                    id: j.id(),
                    message: "superseded".into(),
                });
            }
        }
        // Modes first: they are quick and the 3D view waits on them; extras last.
        keep.sort_by_key(|j| match j {
            Job::Modes { .. } => 0,
            Job::Sweep { .. } => 1,
            Job::Extras { .. } => 2,
        });
        let job = keep.remove(0);
        queue = keep;
        let is_sweep = matches!(job, Job::Sweep { .. });
        let cancelled = match &job {
            Job::Sweep { id, .. } | Job::Extras { id, .. } => {
                *id <= cancelled_upto.load(Ordering::SeqCst)
            }
            Job::Modes { .. } => false,
        };
        let job_id = job.id();
        // A bug in the solver must not take the thread down with it: the UI (and the
        // off-screen renderer waiting for this reply) would wait forever.
        let run = std::panic::AssertUnwindSafe(|| match job {
            Job::Sweep { id, .. } | Job::Extras { id, .. } if cancelled => Reply::Failed {
                id,
                message: "cancelled".into(),
            },
            Job::Sweep {
                id,
                doc,
                settings,
                delay,
            } => {
                let c = SweepControl::default();
                if let Ok(mut slot) = control.lock() {
                    *slot = c.clone();
                }
                // A Cancel pressed since the check above reached the previous token.
                if id <= cancelled_upto.load(Ordering::SeqCst) {
                    c.cancel();
                }
                // A job queued behind this one supersedes it: look before the long part.
                if !delay.is_zero() {
                    let until = Instant::now() + delay;
                    while Instant::now() < until && !c.is_cancelled() {
                        std::thread::sleep(Duration::from_millis(5));
                    }
                }
                sweep(id, &doc, settings, c)
            }
            Job::Modes {
                id,
                doc,
                speed,
                count,
            } => modes_at(id, &doc, speed, count),
            Job::Extras { id, doc, settings } => {
                let cancel = transient::Cancel::default();
                if let Gate::WaitFor(_, slot) = gate
                    && let Ok(mut s) = slot.lock()
                {
                    *s = cancel.clone();
                }
                if id <= cancelled_upto.load(Ordering::SeqCst) {
                    cancel.cancel();
                }
                extras(id, &doc, &settings, cancel)
            }
        });
        let reply = std::panic::catch_unwind(run).unwrap_or_else(|e| Reply::Failed {
            id: job_id,
            message: format!(
                "internal error in the solver ({}); please report it with the model",
                e.downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| e.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "panic".into())
            ),
        });
        if is_sweep {
            answered();
        }
        if out.send(reply).is_err() {
            return;
        }
        wake();
    }
}

/// A job as sent to a Web Worker: the model as TOML text (the file format, so nothing but the
/// text crosses), the rest as it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum WireJob {
    /// [`Job::Sweep`] (a worker does not sleep: no delay).
    Sweep {
        /// Job number.
        id: u64,
        /// The model, TOML.
        model: String,
        /// What to compute.
        settings: Settings,
    },
    /// [`Job::Extras`].
    Extras {
        /// Job number.
        id: u64,
        /// The model, TOML.
        model: String,
        /// What to compute.
        settings: Settings,
    },
    /// [`Job::Modes`].
    Modes {
        /// Job number.
        id: u64,
        /// The model, TOML.
        model: String,
        /// Reference speed, rad/s.
        speed: f64,
        /// How many modes.
        count: usize,
    },
}

/// A [`Reply`] (or a progress report) as a Web Worker sends it back. The model is not sent:
/// the page rebuilds it from the document of the job ([`WireReply::into_reply`]), and the
/// error of an invalid model likewise.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum WireReply {
    /// Speeds of the running sweep done, and their number.
    Progress(usize, usize),
    /// [`Reply::Sweep`] without its model.
    Sweep {
        /// The job.
        id: u64,
        /// The settings it was solved with.
        settings: Settings,
        /// Tracked curves.
        campbell: Campbell,
        /// Order crossings.
        crossings: Vec<OrderCrossing>,
        /// Critical speeds.
        criticals: Vec<CriticalSpeed>,
        /// Instability onsets.
        onsets: Vec<Onset>,
        /// Unbalance response.
        response: Option<Response>,
        /// Its probe.
        probe: Option<Probe>,
        /// Wall time of the solve, s.
        elapsed: f64,
    },
    /// [`Reply::Modes`] without its model.
    Modes {
        /// The job.
        id: u64,
        /// The modes.
        modes: Modes,
    },
    /// [`Reply::Extras`] without its model.
    Extras {
        /// The job.
        id: u64,
        /// The settings it was solved with.
        settings: Settings,
        /// The probe.
        probe: Option<Probe>,
        /// Run-up times, s.
        t: Vec<f64>,
        /// Run-up speeds, rad/s.
        speed: Vec<f64>,
        /// Run-up probe displacement, m.
        history: Vec<f64>,
        /// Waterfall.
        waterfall: Option<Waterfall>,
        /// Harmonic balance up and down.
        harmonic: Option<[HbBranch; 2]>,
        /// Refined unbalance-response peaks.
        peaks: Option<Vec<Peak>>,
        /// The undamped critical speed map.
        ucs: Option<whirl_solver::analysis::UcsMap>,
    },
    /// [`Reply::Invalid`]: the page builds the model again for the error.
    Invalid {
        /// The job.
        id: u64,
    },
    /// [`Reply::Failed`].
    Failed {
        /// The job.
        id: u64,
        /// Message.
        message: String,
    },
}

impl WireJob {
    /// The job to send for `job`.
    pub fn new(job: &Job) -> Result<Self, String> {
        let text = |doc: &Document| toml::to_string(doc).map_err(|e| e.to_string());
        Ok(match job {
            Job::Sweep {
                id, doc, settings, ..
            } => WireJob::Sweep {
                id: *id,
                model: text(doc)?,
                settings: settings.clone(),
            },
            Job::Extras { id, doc, settings } => WireJob::Extras {
                id: *id,
                model: text(doc)?,
                settings: settings.clone(),
            },
            Job::Modes {
                id,
                doc,
                speed,
                count,
            } => WireJob::Modes {
                id: *id,
                model: text(doc)?,
                speed: *speed,
                count: *count,
            },
        })
    }

    /// Solves it here (inside the Web Worker), reporting sweep progress to `progress`.
    pub fn solve(self, progress: impl Fn(usize, usize) + Send + Sync + 'static) -> WireReply {
        let (id, model) = match &self {
            WireJob::Sweep { id, model, .. }
            | WireJob::Extras { id, model, .. }
            | WireJob::Modes { id, model, .. } => (*id, model),
        };
        let doc = match parse_document(model, "model") {
            Ok(d) => d,
            Err(e) => {
                return WireReply::Failed {
                    id,
                    message: e.to_string(),
                };
            }
        };
        let reply = match self {
            WireJob::Sweep { settings, .. } => sweep(
                id,
                &doc,
                settings,
                SweepControl::default().on_progress(progress),
            ),
            WireJob::Extras { settings, .. } => {
                extras(id, &doc, &settings, transient::Cancel::default())
            }
            WireJob::Modes { speed, count, .. } => modes_at(id, &doc, speed, count),
        };
        WireReply::from(reply)
    }
}

impl From<Reply> for WireReply {
    fn from(r: Reply) -> Self {
        match r {
            Reply::Sweep(s) => WireReply::Sweep {
                id: s.id,
                settings: s.settings,
                campbell: s.campbell,
                crossings: s.crossings,
                criticals: s.criticals,
                onsets: s.onsets,
                response: s.response,
                probe: s.probe,
                elapsed: s.elapsed.as_secs_f64(),
            },
            Reply::Modes(m) => WireReply::Modes {
                id: m.id,
                modes: m.modes,
            },
            Reply::Extras(e) => WireReply::Extras {
                id: e.id,
                settings: e.settings,
                probe: e.probe,
                t: e.t,
                speed: e.speed,
                history: e.history,
                waterfall: e.waterfall,
                harmonic: e.harmonic,
                peaks: e.peaks,
                ucs: e.ucs,
            },
            Reply::Invalid { id, .. } => WireReply::Invalid { id },
            Reply::Failed { id, message } => WireReply::Failed { id, message },
        }
    }
}

impl WireReply {
    /// The reply to the job on `doc` (None for a progress report).
    pub fn into_reply(self, doc: &Document) -> Option<Reply> {
        let id = match &self {
            WireReply::Progress(..) => return None,
            WireReply::Sweep { id, .. }
            | WireReply::Modes { id, .. }
            | WireReply::Extras { id, .. }
            | WireReply::Invalid { id }
            | WireReply::Failed { id, .. } => *id,
        };
        if let WireReply::Failed { message, .. } = self {
            return Some(Reply::Failed { id, message });
        }
        let model = match build(id, doc) {
            Ok(m) => m,
            Err(r) => return Some(r),
        };
        Some(match self {
            WireReply::Sweep {
                settings,
                campbell,
                crossings,
                criticals,
                onsets,
                response,
                probe,
                elapsed,
                ..
            } => Reply::Sweep(Box::new(Sweep {
                id,
                model,
                settings,
                campbell,
                crossings,
                criticals,
                onsets,
                response,
                probe,
                elapsed: Duration::from_secs_f64(elapsed.max(0.0)),
            })),
            WireReply::Modes { modes, .. } => Reply::Modes(Box::new(ModesAt { id, model, modes })),
            WireReply::Extras {
                settings,
                probe,
                t,
                speed,
                history,
                waterfall,
                harmonic,
                peaks,
                ucs,
                ..
            } => Reply::Extras(Box::new(Extras {
                id,
                model,
                settings,
                probe,
                t,
                speed,
                history,
                waterfall,
                harmonic,
                peaks,
                ucs,
            })),
            WireReply::Invalid { .. } => Reply::Failed {
                id,
                message: "the solver worker could not build the model".into(),
            },
            WireReply::Progress(..) | WireReply::Failed { .. } => return None,
        })
    }
}

/// Encodes a wire message (postcard: compact, and exact for every f64, NaN included).
pub fn encode<T: Serialize>(msg: &T) -> Vec<u8> {
    postcard::to_allocvec(msg).unwrap_or_default()
}

/// Decodes a wire message.
pub fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<T, String> {
    postcard::from_bytes(bytes).map_err(|e| e.to_string())
}

fn build(id: u64, doc: &Document) -> Result<Arc<FeModel>, Reply> {
    FeModel::from_document(doc)
        .map(Arc::new)
        .map_err(|error| Reply::Invalid { id, error })
}

/// Sweeps a model: Campbell, order crossings, critical speeds and onsets.
pub fn sweep(id: u64, doc: &Document, settings: Settings, control: SweepControl) -> Reply {
    let model = match build(id, doc) {
        Ok(m) => m,
        Err(r) => return r,
    };
    let start = Instant::now();
    let system = System::assemble(&model);
    // The sparse solver at every size: on the built-in 42-DOF model it sweeps 5× faster than
    // dense QZ and gives the same curves (tests/campbell.rs compares them on every shipped
    // model); rigid-body modes, which it skips, have no place on a Campbell diagram.
    let method = Method::Sparse;
    let opts = CampbellOptions {
        modes: settings.modes,
        threshold: settings.threshold,
        method,
        control: Some(control),
        ..CampbellOptions::default()
    };
    let mut result = analysis::campbell(&model, &system, &settings.speeds, &opts);
    // Where the sparse eigensolver fails (its shifted matrix singular, as with a bearing
    // stiffness edited to 0 on a one-node rotor, or no convergence), a model small enough for
    // the dense QZ, which needs no shift, is swept by it.
    if matches!(
        &result,
        Err(CampbellError::Solve(
            whirl_solver::analysis::SolveError::Eigen(_)
        ))
    ) && system.dofs.n() <= analysis::AUTO_SPARSE_DOFS
    {
        let dense = CampbellOptions {
            method: Method::Dense,
            ..opts.clone()
        };
        result = analysis::campbell(&model, &system, &settings.speeds, &dense);
    }
    let campbell = match result {
        Ok(c) => c,
        Err(CampbellError::Cancelled) => {
            return Reply::Failed {
                id,
                message: "cancelled".into(),
            };
        }
        Err(e) => {
            return Reply::Failed {
                id,
                message: e.to_string(),
            };
        }
    };
    let top = settings.speeds.last().copied().unwrap_or(0.0);
    let crossings = analysis::order_crossings(&campbell, &settings.orders);
    let first = settings.speeds.first().copied().unwrap_or(0.0);
    let fine = response_speeds(first, top);
    // The critical speeds and the unbalance response side by side: the sweep's threads are
    // done, and the critical-speed search runs on one.
    let (criticals, response) = side_by_side(
        || {
            analysis::critical_speeds_with(
                &model,
                &system,
                &settings.orders,
                &CriticalOptions {
                    max_speed: top,
                    ..CriticalOptions::default()
                },
            )
            .unwrap_or_default()
        },
        || {
            (!model.unbalances.is_empty())
                .then(|| {
                    unbalance_response_resolved(&model, &system, &fine, &ResponseOptions::default())
                        .ok()
                })
                .flatten()
        },
    );
    let onsets = analysis::instability_onsets(&campbell);
    let probe = model.unbalances.first().map(|u| Probe {
        node: u.node,
        dir: 0,
    });
    Reply::Sweep(Box::new(Sweep {
        id,
        model,
        settings,
        campbell,
        crossings,
        criticals,
        onsets,
        response,
        probe,
        elapsed: start.elapsed(),
    }))
}

/// `a()` on a thread of its own beside `b()` (one after the other on wasm32, which has no
/// threads to spawn); a panic in `a` gives its default.
fn side_by_side<A: Send + Default, B>(
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B,
) -> (A, B) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        std::thread::scope(|s| {
            let h = s.spawn(a);
            let rb = b();
            (h.join().unwrap_or_default(), rb)
        })
    }
    #[cfg(target_arch = "wasm32")]
    {
        (a(), b())
    }
}

/// The 401 speeds of the unbalance response shown with a sweep (before the speeds added around
/// its peaks).
fn response_speeds(first: f64, top: f64) -> Vec<f64> {
    (0..401)
        .map(|i| first + (top - first) * i as f64 / 400.0)
        .collect()
}

/// Complex modes with shapes at one speed.
pub fn modes_at(id: u64, doc: &Document, speed: f64, count: usize) -> Reply {
    let model = match build(id, doc) {
        Ok(m) => m,
        Err(r) => return r,
    };
    let system = System::assemble(&model);
    let method = if system.dofs.n() > analysis::AUTO_SPARSE_DOFS {
        Method::Sparse
    } else {
        Method::Dense
    };
    let opts = ModeOptions {
        count: Some(count),
        method,
        ..ModeOptions::default()
    };
    match analysis::modes(&model, &system, speed, &opts) {
        Ok(modes) => Reply::Modes(Box::new(ModesAt { id, model, modes })),
        Err(e) => Reply::Failed {
            id,
            message: e.to_string(),
        },
    }
}

/// The largest model the app runs the run-up and harmonic balance for on every edit.
pub const EXTRAS_MAX_DOFS: usize = 400;

/// Length of the workbench's run-up in periods of the top speed. Each of the waterfall's
/// [`WATERFALL_WINDOWS`] half-overlapping windows then holds about 80 of them, so that its
/// frequency resolution (the Hann window's main lobe, about ±2/T) is one bin of the plot,
/// 1/40 of the top speed; at 200 the 1X ridge was ten bins wide.
pub const RUN_UP_REVOLUTIONS: f64 = 2000.0;

/// Run-up through the sweep's range (its waterfall, nonlinear elements included) and harmonic
/// balance when the model has nonlinear elements (cubic bearings, rubs, squeeze films, cracks).
pub fn extras(id: u64, doc: &Document, settings: &Settings, cancel: transient::Cancel) -> Reply {
    use whirl_solver::analysis::harmonic::{
        Direction, HarmonicOptions, harmonic_balance, peak_over_period,
    };
    use whirl_solver::analysis::transient::{SpeedProfile, TransientOptions, transient};
    let model = match build(id, doc) {
        Ok(m) => m,
        Err(r) => return r,
    };
    let system = System::assemble(&model);
    let probe = model.unbalances.first().map(|u| Probe {
        node: u.node,
        dir: 0,
    });
    let mut out = Extras {
        id,
        model: model.clone(),
        settings: settings.clone(),
        probe,
        t: Vec::new(),
        speed: Vec::new(),
        history: Vec::new(),
        waterfall: None,
        harmonic: None,
        peaks: None,
        ucs: None,
    };
    if system.dofs.n() <= EXTRAS_MAX_DOFS && !model.bearings.is_empty() {
        out.ucs = ucs_cached(doc, &model);
    }
    let (Some(p), true) = (probe, system.dofs.n() <= EXTRAS_MAX_DOFS) else {
        return Reply::Extras(Box::new(out));
    };
    let top = settings.speeds.last().copied().unwrap_or(0.0).abs();
    let first = settings.speeds.first().copied().unwrap_or(0.0);
    let fine = response_speeds(first, settings.speeds.last().copied().unwrap_or(0.0));
    let ropts = ResponseOptions::default();
    if let Ok(resp) = unbalance_response(&model, &system, &fine, &ropts) {
        let (amp, _) = resp.probe(p);
        let eval = |w: f64| {
            unbalance_response(&model, &system, &[w], &ropts)
                .ok()
                .map(|r| r.probe(p).0[0])
        };
        out.peaks = Some(peaks_refined(&resp.axis, &amp, None, &eval));
    }
    if top > 0.0 {
        // 30 steps per top-speed period, every third kept: ten samples per period, above
        // the Nyquist rate of the waterfall's highest frequency (3X the top speed).
        let period = std::f64::consts::TAU / top;
        let profile = SpeedProfile::ramp(0.0, top, RUN_UP_REVOLUTIONS * period);
        let opts = TransientOptions {
            dt: period / 30.0,
            every: 3,
            cancel,
            ..TransientOptions::default()
        };
        if let Ok(r) = transient(&model, &system, &profile, &opts) {
            let h = r.history(p.node * 6 + p.dir);
            out.waterfall = Some(waterfall(&r.t, &r.speed, &h, 3.0 * top));
            out.t = r.t;
            out.speed = r.speed;
            out.history = h;
        }
    }
    if !whirl_solver::analysis::nonlinear::Nonlinear::new(&model, &system).is_empty() {
        let speeds = &settings.speeds;
        let run = |direction| {
            let opts = HarmonicOptions {
                harmonics: 3,
                direction,
                ..HarmonicOptions::default()
            };
            harmonic_balance(&model, &system, speeds, &opts)
                .ok()
                .map(|r| {
                    let axis = &r.response.axis;
                    let mut pts: Vec<(f64, f64)> = axis
                        .iter()
                        .zip(&r.response.harmonics)
                        .map(|(w, hs)| (*w, peak_over_period(hs, p.node * 6 + p.dir)))
                        .collect();
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let jumps: Vec<(f64, f64)> = r
                        .jumps
                        .iter()
                        .filter(|&&i| i > 0 && i < axis.len())
                        .map(|&i| (axis[i - 1].min(axis[i]), axis[i - 1].max(axis[i])))
                        .collect();
                    let (s, a): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
                    (s, a, jumps)
                })
        };
        if let (Some(up), Some(down)) = (run(Direction::Up), run(Direction::Down)) {
            out.harmonic = Some([up, down]);
        }
    }
    Reply::Extras(Box::new(out))
}

/// Windows of the run-up waterfall.
pub const WATERFALL_WINDOWS: usize = 48;

/// Spectra of a run-up history in [`WATERFALL_WINDOWS`] windows (Hann, half overlap): (window
/// speeds, frequencies, amplitude per window and frequency).
pub fn waterfall(
    t: &[f64],
    speed: &[f64],
    x: &[f64],
    f_max: f64,
) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    const WINDOWS: usize = WATERFALL_WINDOWS;
    const FREQS: usize = 120;
    let n = x.len().min(t.len());
    let len = (2 * n / (WINDOWS + 1)).max(8);
    let freqs: Vec<f64> = (1..=FREQS)
        .map(|k| f_max * k as f64 / FREQS as f64)
        .collect();
    let mut speeds = Vec::new();
    let mut amps = Vec::new();
    for w in 0..WINDOWS {
        let start = w * len / 2;
        if start + len > n {
            break;
        }
        let seg = start..start + len;
        speeds.push(speed[start + len / 2]);
        let norm: f64 = (0..len)
            .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / (len - 1) as f64).cos())
            .sum();
        let row: Vec<f64> = freqs
            .iter()
            .map(|&f| {
                let (mut re, mut im) = (0.0, 0.0);
                for (i, k) in seg.clone().enumerate() {
                    let hann =
                        0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / (len - 1) as f64).cos();
                    let ph = f * t[k];
                    re += hann * x[k] * ph.cos();
                    im -= hann * x[k] * ph.sin();
                }
                2.0 * (re * re + im * im).sqrt() / norm
            })
            .collect();
        amps.push(row);
    }
    (speeds, freqs, amps)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An edit queues its sweep and its extras together; the extras (run-up) start only once
    /// the sweep is answered, so that they do not take half the machine from it. With a slow
    /// sweep (300 ms of delay) the quick extras of the built-in model would otherwise come
    /// back first.
    /// A bearing stiffness edited to 0 on the one-node Jeffcott rotor makes the sparse
    /// solver's shifted matrix singular; the sweep then comes from the dense solver instead of
    /// an error the editor cannot act on. Its 1X crossing is the y direction's, near
    /// √(k_yy/m) = 316.2 rad/s (within 3 %: the damping, ζ ≈ 0.03 outside and the internal
    /// damping, moves it).
    #[test]
    fn a_sweep_the_sparse_solver_cannot_shift_is_solved_dense() {
        let text = include_str!("../../assets/models/jeffcott_internal_damping.toml").replacen(
            "kxx = 1e6",
            "kxx = 0.0",
            1,
        );
        let doc = parse_document(&text, "jeffcott.toml").unwrap();
        let settings = Settings {
            speeds: (0..=20).map(|i| 30.0 * i as f64).collect(),
            ..Settings::default()
        };
        match sweep(1, &doc, settings, SweepControl::default()) {
            Reply::Sweep(s) => {
                assert!(!s.campbell.curves.is_empty());
                assert!(
                    s.crossings
                        .iter()
                        .any(|c| (c.speed - 1e5f64.sqrt()).abs() < 0.03 * 1e5f64.sqrt()),
                    "{:?}",
                    s.crossings
                );
            }
            Reply::Failed { message, .. } => panic!("{message}"),
            _ => panic!("not a sweep"),
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    #[test]
    fn extras_wait_for_the_sweep() {
        let doc = parse_document(crate::cli::DEFAULT_MODEL, "built-in").unwrap();
        let mut w = Worker::start(Arc::new(|| {}));
        w.submit(Job::Sweep {
            id: 1,
            doc: Box::new(doc.clone()),
            settings: Settings::default(),
            delay: Duration::from_millis(300),
        });
        w.submit(Job::Extras {
            id: 2,
            doc: Box::new(doc),
            settings: Settings::default(),
        });
        let replies = w.wait_idle(Duration::from_secs(120));
        let at = |want: u64| {
            replies.iter().position(|r| match r {
                Reply::Sweep(s) => s.id == want,
                Reply::Extras(e) => e.id == want,
                _ => false,
            })
        };
        let (sweep, extras) = (at(1).expect("a sweep"), at(2).expect("extras"));
        assert!(sweep < extras, "extras answered before the sweep");
    }

    /// Cancel stops the sweep and the run-up of the last edit even while they are still
    /// queued behind another job; the quick modes job still answers, and the next edit's
    /// sweep runs again.
    #[cfg(not(target_arch = "wasm32"))]
    #[test]
    fn cancel_stops_queued_sweeps_and_extras() {
        let doc = parse_document(crate::cli::DEFAULT_MODEL, "built-in").unwrap();
        let mut w = Worker::start(Arc::new(|| {}));
        // The thread is busy with a slow sweep while the next edit's jobs queue behind it.
        let slow = |id| Job::Sweep {
            id,
            doc: Box::new(doc.clone()),
            settings: Settings::default(),
            delay: Duration::from_millis(400),
        };
        w.submit(slow(1));
        std::thread::sleep(Duration::from_millis(100));
        w.submit(Job::Modes {
            id: 2,
            doc: Box::new(doc.clone()),
            speed: 400.0,
            count: 8,
        });
        w.submit(slow(3));
        w.submit(Job::Extras {
            id: 4,
            doc: Box::new(doc.clone()),
            settings: Settings::default(),
        });
        w.cancel();
        let replies = w.wait_idle(Duration::from_secs(120));
        let cancelled = |want: u64| {
            replies.iter().any(
                |r| matches!(r, Reply::Failed { id, message } if *id == want && message == "cancelled"),
            )
        };
        assert!(cancelled(3), "the queued sweep ran");
        assert!(cancelled(4), "the queued run-up ran");
        assert!(!replies.iter().any(|r| matches!(r, Reply::Sweep(_))));
        assert!(
            replies
                .iter()
                .any(|r| matches!(r, Reply::Modes(m) if m.id == 2))
        );
        assert_eq!(w.progress(), (0, 0), "no sweep is waiting");
        // A new edit after the cancel is solved.
        w.submit(Job::Sweep {
            id: 5,
            doc: Box::new(doc),
            settings: Settings::default(),
            delay: Duration::ZERO,
        });
        let replies = w.wait_idle(Duration::from_secs(120));
        assert!(
            replies
                .iter()
                .any(|r| matches!(r, Reply::Sweep(s) if s.id == 5))
        );
    }

    /// What a Web Worker does with a job, done here: the wire round trip gives the same
    /// results as the solver thread, and the sweep's progress is reported.
    #[test]
    fn jobs_and_replies_survive_the_wire() {
        let doc = parse_document(crate::cli::DEFAULT_MODEL, "built-in").unwrap();
        let settings = Settings {
            speeds: Settings::default().speeds.into_iter().step_by(5).collect(),
            ..Settings::default()
        };
        let n = settings.speeds.len();
        let job = Job::Sweep {
            id: 7,
            doc: Box::new(doc.clone()),
            settings: settings.clone(),
            delay: Duration::ZERO,
        };
        let wire: WireJob = decode(&encode(&WireJob::new(&job).unwrap())).unwrap();
        let seen = Arc::new(std::sync::Mutex::new(0));
        let log = seen.clone();
        let reply = wire.solve(move |done, total| {
            assert_eq!(total, n);
            *log.lock().unwrap() = done;
        });
        assert_eq!(*seen.lock().unwrap(), n);
        let back: WireReply = decode(&encode(&reply)).unwrap();
        let Some(Reply::Sweep(s)) = back.into_reply(&doc) else {
            panic!("not a sweep");
        };
        let Reply::Sweep(direct) = sweep(7, &doc, settings, SweepControl::default()) else {
            panic!("the direct sweep failed");
        };
        assert_eq!(s.id, 7);
        assert_eq!(s.campbell, direct.campbell);
        assert_eq!(s.criticals, direct.criticals);
        assert_eq!(s.response, direct.response);
        assert_eq!(s.model.rotors.len(), direct.model.rotors.len());

        let job = Job::Modes {
            id: 8,
            doc: Box::new(doc.clone()),
            speed: 400.0,
            count: 8,
        };
        let wire: WireJob = decode(&encode(&WireJob::new(&job).unwrap())).unwrap();
        let back: WireReply = decode(&encode(&wire.solve(|_, _| {}))).unwrap();
        let Some(Reply::Modes(m)) = back.into_reply(&doc) else {
            panic!("not modes");
        };
        assert_eq!(m.modes.modes.len(), 8);
        assert!(m.modes.modes[0].right.iter().all(|z| z.re.is_finite()));
    }

    /// An invalid model comes back as the page's own error for it.
    #[test]
    fn an_invalid_model_is_reported_with_its_error() {
        let text = crate::cli::DEFAULT_MODEL.replacen(r#"node = "B1""#, r#"node = "B9""#, 1);
        let doc = parse_document(&text, "bad").unwrap();
        let job = Job::Modes {
            id: 3,
            doc: Box::new(doc.clone()),
            speed: 0.0,
            count: 4,
        };
        let reply = WireJob::new(&job).unwrap().solve(|_, _| {});
        assert!(matches!(reply, WireReply::Invalid { id: 3 }), "{reply:?}");
        assert!(matches!(
            reply.into_reply(&doc),
            Some(Reply::Invalid { id: 3, .. })
        ));
    }

    /// The map is kept through an edit of a bearing's lateral stiffness within its decade (the
    /// map replaces those coefficients), with the bearing's line moved; an edit it depends on
    /// (a shaft diameter) solves it again, equal to a new map of the edited model.
    #[test]
    fn the_ucs_map_is_kept_through_a_bearing_drag_only() {
        use whirl_solver::model::document::Coef;
        let doc = parse_document(crate::cli::DEFAULT_MODEL, "m.toml").unwrap();
        let model = FeModel::from_document(&doc).unwrap();
        let first = ucs_cached(&doc, &model).expect("a map");
        let mut dragged = doc.clone();
        dragged.bearings[0].kxx = Coef::Constant(2e6);
        let dm = FeModel::from_document(&dragged).unwrap();
        let kept = ucs_cached(&dragged, &dm).expect("a map");
        assert_eq!(kept.stiffness, first.stiffness);
        assert_eq!(kept.critical_speeds, first.critical_speeds);
        assert_eq!(kept.bearings[0].kxx, vec![2e6]);
        let fresh = whirl_solver::analysis::ucs_map(&dm, &ucs_stiffness(&dm), 4).unwrap();
        assert_eq!(kept, fresh);
        let mut heavier = doc.clone();
        let od = heavier.rotors[0]
            .stations
            .iter_mut()
            .find_map(|st| st.od.as_mut())
            .expect("a shaft diameter");
        *od *= 1.2;
        let hm = FeModel::from_document(&heavier).unwrap();
        let again = ucs_cached(&heavier, &hm).expect("a map");
        assert_ne!(again.critical_speeds, first.critical_speeds);
        assert_eq!(
            again,
            whirl_solver::analysis::ucs_map(&hm, &ucs_stiffness(&hm), 4).unwrap()
        );
    }
}
