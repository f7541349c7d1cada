//! The solver in the browser, where wasm32 has no threads: two Web Workers (`solver_worker.js`,
//! each a second instance of this same wasm module) stand in for the two solver threads.
//!
//! Why workers rather than slicing the solve between frames: every analysis the app runs (the
//! sweep, the critical speeds, the unbalance response, the run-up, the harmonic balance) then
//! runs unchanged and off the page's thread, however long it takes, and a running sweep is
//! cancelled at once by terminating its worker. The price is that jobs and replies cross as
//! bytes ([`WireJob`], [`WireReply`]).
//!
//! The page side keeps the native [`Worker`]'s contract: `submit` never blocks, a sweep cancels
//! the running sweep, queued jobs are coalesced (the newest of each kind survives; the others
//! are answered "superseded"), modes go before sweeps, and every job gets exactly one reply.

use std::cell::RefCell;
use std::rc::{Rc, Weak};
use std::sync::Arc;

use wasm_bindgen::JsCast;
use wasm_bindgen::closure::Closure;
use web_time::{Duration, Instant};

use super::{Job, Reply, WireJob, WireReply, decode, encode};

/// The worker script, next to the page.
const SCRIPT: &str = "./solver_worker.js";

/// Lane 0 runs sweeps and modes; lane 1 the run-up and harmonic balance, so that a long one
/// never holds up the next sweep while a bearing is being dragged.
const LANES: usize = 2;

fn lane_of(job: &Job) -> usize {
    usize::from(matches!(job, Job::Extras { .. }))
}

fn id_of(job: &Job) -> u64 {
    match job {
        Job::Sweep { id, .. } | Job::Modes { id, .. } | Job::Extras { id, .. } => *id,
    }
}

/// One Web Worker and the job it runs.
#[derive(Default)]
struct Lane {
    worker: Option<web_sys::Worker>,
    running: Option<Job>,
    handlers: Option<Handlers>,
}

/// The worker's callbacks, kept alive as long as it is.
struct Handlers {
    _message: Closure<dyn FnMut(web_sys::MessageEvent)>,
    _error: Closure<dyn FnMut(web_sys::Event)>,
}

impl Lane {
    fn stop(&mut self) {
        if let Some(w) = self.worker.take() {
            w.terminate();
        }
        self.handlers = None;
    }
}

#[derive(Default)]
struct Shared {
    lanes: [Lane; LANES],
    queue: Vec<Job>,
    replies: Vec<Reply>,
    progress: (usize, usize),
}

/// The UI's handle on the solver's Web Workers.
pub struct Worker {
    shared: Rc<RefCell<Shared>>,
    busy_since: Option<Instant>,
    pending: usize,
    repaint: Arc<dyn Fn() + Send + Sync>,
}

impl Worker {
    /// Makes the handle; the workers start with the first job. `repaint` is called whenever a
    /// reply is ready (wakes the UI).
    pub fn start(repaint: Arc<dyn Fn() + Send + Sync>) -> Self {
        Self {
            shared: Rc::new(RefCell::new(Shared::default())),
            busy_since: None,
            pending: 0,
            repaint,
        }
    }

    /// Queues a job. A sweep cancels the sweep now running.
    pub fn submit(&mut self, job: Job) {
        if matches!(job, Job::Sweep { .. }) {
            self.cancel();
        }
        {
            let mut sh = self.shared.borrow_mut();
            let kind = std::mem::discriminant(&job);
            if let Some(k) = sh
                .queue
                .iter()
                .position(|j| std::mem::discriminant(j) == kind)
            {
                let old = sh.queue.remove(k);
                sh.replies.push(Reply::Failed {
                    id: id_of(&old),
                    message: "superseded".into(),
                });
            }
            sh.queue.push(job);
        }
        self.pending += 1;
        self.busy_since.get_or_insert_with(Instant::now);
        dispatch(&self.shared, &self.repaint);
        (self.repaint)();
    }

    /// Stops the running sweep (the Cancel button): its worker is terminated and started again.
    pub fn cancel(&mut self) {
        let mut sh = self.shared.borrow_mut();
        let lane = &mut sh.lanes[0];
        if let Some(Job::Sweep { id, .. }) = lane.running {
            lane.stop();
            lane.running = None;
            sh.replies.push(Reply::Failed {
                id,
                message: "cancelled".into(),
            });
        }
    }

    /// Replies ready now (never blocks).
    pub fn poll(&mut self) -> Vec<Reply> {
        dispatch(&self.shared, &self.repaint);
        let out = std::mem::take(&mut self.shared.borrow_mut().replies);
        self.pending = self.pending.saturating_sub(out.len());
        if self.pending == 0 {
            self.busy_since = None;
        }
        out
    }

    /// Whether jobs are queued or running, and since when.
    pub fn busy(&self) -> Option<Instant> {
        self.busy_since
    }

    /// Progress of the running sweep: speeds done, and their number.
    pub fn progress(&self) -> (usize, usize) {
        self.shared.borrow().progress
    }

    /// The page cannot block: the replies ready now.
    pub fn wait_idle(&mut self, _timeout: Duration) -> Vec<Reply> {
        self.poll()
    }

    /// The page cannot block: the replies ready now (whether or not `done` accepts one).
    pub fn wait_for(&mut self, _timeout: Duration, _done: impl Fn(&Reply) -> bool) -> Vec<Reply> {
        self.poll()
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        for lane in &mut self.shared.borrow_mut().lanes {
            lane.stop();
        }
    }
}

/// Starts the next queued job on every idle lane (modes before sweeps).
fn dispatch(shared: &Rc<RefCell<Shared>>, repaint: &Arc<dyn Fn() + Send + Sync>) {
    let mut sh = shared.borrow_mut();
    for lane in 0..LANES {
        if sh.lanes[lane].running.is_some() {
            continue;
        }
        let next = sh
            .queue
            .iter()
            .position(|j| lane_of(j) == lane && matches!(j, Job::Modes { .. }))
            .or_else(|| sh.queue.iter().position(|j| lane_of(j) == lane));
        let Some(k) = next else { continue };
        let job = sh.queue.remove(k);
        if let Job::Sweep { settings, .. } = &job {
            sh.progress = (0, settings.speeds.len());
        }
        let sent = WireJob::new(&job).and_then(|wire| {
            if sh.lanes[lane].worker.is_none() {
                spawn(shared, &mut sh.lanes[lane], lane, repaint)?;
            }
            let bytes = js_sys::Uint8Array::from(encode(&wire).as_slice());
            sh.lanes[lane]
                .worker
                .as_ref()
                .ok_or("no solver worker")?
                .post_message(&bytes)
                .map_err(|e| format!("{e:?}"))
        });
        match sent {
            Ok(()) => sh.lanes[lane].running = Some(job),
            Err(message) => sh.replies.push(Reply::Failed {
                id: id_of(&job),
                message: format!("the solver worker did not start: {message}"),
            }),
        }
    }
}

/// Starts a lane's Web Worker on this wasm module.
fn spawn(
    shared: &Rc<RefCell<Shared>>,
    lane: &mut Lane,
    index: usize,
    repaint: &Arc<dyn Fn() + Send + Sync>,
) -> Result<(), String> {
    let opts = web_sys::WorkerOptions::new();
    opts.set_type(web_sys::WorkerType::Module);
    let worker = web_sys::Worker::new_with_options(SCRIPT, &opts).map_err(|e| format!("{e:?}"))?;
    // The compiled module, so that the worker instantiates it without fetching it again.
    worker
        .post_message(&wasm_bindgen::module())
        .map_err(|e| format!("{e:?}"))?;
    let weak = Rc::downgrade(shared);
    let wake = repaint.clone();
    let message =
        Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |e: web_sys::MessageEvent| {
            let bytes = js_sys::Uint8Array::new(&e.data()).to_vec();
            let reply = decode::<WireReply>(&bytes).unwrap_or_else(|e| WireReply::Failed {
                id: 0,
                message: format!("bad reply from the solver worker: {e}"),
            });
            finished(&weak, index, reply, &wake);
        });
    let weak = Rc::downgrade(shared);
    let wake = repaint.clone();
    // A script that fails to load fires a plain Event; a panic or a JS exception an ErrorEvent.
    let error = Closure::<dyn FnMut(web_sys::Event)>::new(move |e: web_sys::Event| {
        let what = e
            .dyn_ref::<web_sys::ErrorEvent>()
            .map_or_else(|| format!("{SCRIPT} did not load"), |e| e.message());
        let message = format!("the solver worker stopped: {what}");
        if let Some(sh) = weak.upgrade() {
            sh.borrow_mut().lanes[index].stop();
        }
        finished(&weak, index, WireReply::Failed { id: 0, message }, &wake);
    });
    worker.set_onmessage(Some(message.as_ref().unchecked_ref()));
    worker.set_onerror(Some(error.as_ref().unchecked_ref()));
    lane.worker = Some(worker);
    lane.handlers = Some(Handlers {
        _message: message,
        _error: error,
    });
    Ok(())
}

/// A message from lane `index`'s worker: progress, or the reply to its running job.
fn finished(
    shared: &Weak<RefCell<Shared>>,
    index: usize,
    reply: WireReply,
    repaint: &Arc<dyn Fn() + Send + Sync>,
) {
    let Some(shared) = shared.upgrade() else {
        return;
    };
    {
        let mut sh = shared.borrow_mut();
        if let WireReply::Progress(done, total) = reply {
            sh.progress = (done, total);
        } else if let Some(job) = sh.lanes[index].running.take() {
            let doc = match &job {
                Job::Sweep { doc, .. } | Job::Modes { doc, .. } | Job::Extras { doc, .. } => doc,
            };
            // The job's own id: a reply that could not be decoded carries none.
            let reply = match reply {
                WireReply::Failed { message, .. } => WireReply::Failed {
                    id: id_of(&job),
                    message,
                },
                r => r,
            };
            if let Some(r) = reply.into_reply(doc) {
                sh.replies.push(r);
            }
        }
    }
    dispatch(&shared, repaint);
    repaint();
}

/// The worker side: solves one encoded [`WireJob`] and returns the encoded [`WireReply`];
/// progress of a sweep is posted to the page as it goes.
pub fn solve_in_worker(job: &[u8]) -> Vec<u8> {
    let reply = match decode::<WireJob>(job) {
        Ok(job) => job.solve(|done, total| {
            let scope = js_sys::global().unchecked_into::<web_sys::DedicatedWorkerGlobalScope>();
            let bytes =
                js_sys::Uint8Array::from(encode(&WireReply::Progress(done, total)).as_slice());
            let _ = scope.post_message(&bytes);
        }),
        Err(message) => WireReply::Failed { id: 0, message },
    };
    encode(&reply)
}
