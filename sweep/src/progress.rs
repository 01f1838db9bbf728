//! Progress of a run on stderr: an indicatif bar (jobs done/total,
//! collisions per second, ETA) when stderr is a terminal, plain log lines
//! (at most one every few seconds, plus one per failure and a last one)
//! otherwise. Workers only bump atomic counters; the writer thread drives
//! the display, so reporting never slows the engine.

use crate::errln;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Counters shared with the workers.
#[derive(Default)]
pub struct Counters {
    pub collisions: AtomicU64,
    /// Set to stop the run (a result could not be saved): workers take no
    /// new job, and the engine stops the running ones at its next report.
    pub cancel: AtomicBool,
}

/// Implements the engine's progress callback for one job.
pub struct JobProgress<'a>(pub &'a Counters);

impl engine::Progress for JobProgress<'_> {
    fn collisions(&self, n: u64) {
        self.0.collisions.fetch_add(n, Ordering::Relaxed);
    }
    fn cancelled(&self) -> bool {
        self.0.cancel.load(Ordering::Relaxed)
    }
}

/// Time left: per point, the measured mean time of its finished jobs, or
/// (before any finished) its expected cost scaled by the seconds per unit
/// cost measured so far on other points; summed over the jobs left and
/// divided by the workers.
#[derive(Clone, Debug)]
pub struct EtaModel {
    cost: Vec<f64>,
    left: Vec<usize>,
    seconds: Vec<f64>,
    finished: Vec<usize>,
    workers: usize,
}

impl EtaModel {
    /// `cost[p]` expected cost of one job of point p (any unit), `left[p]` jobs to run.
    pub fn new(cost: Vec<f64>, left: Vec<usize>, workers: usize) -> Self {
        let n = cost.len();
        Self {
            cost,
            left,
            seconds: vec![0.0; n],
            finished: vec![0; n],
            workers: workers.max(1),
        }
    }

    pub fn done(&mut self, point: usize, seconds: f64) {
        self.left[point] = self.left[point].saturating_sub(1);
        self.seconds[point] += seconds;
        self.finished[point] += 1;
    }

    pub fn seconds_left(&self) -> Option<f64> {
        let (mut sec, mut cost) = (0.0, 0.0);
        for p in 0..self.cost.len() {
            sec += self.seconds[p];
            cost += self.finished[p] as f64 * self.cost[p];
        }
        if sec <= 0.0 {
            return None;
        }
        let per_cost = if cost > 0.0 { sec / cost } else { 0.0 };
        let mut left = 0.0;
        for p in 0..self.cost.len() {
            let per_job = if self.finished[p] > 0 {
                self.seconds[p] / self.finished[p] as f64
            } else {
                self.cost[p] * per_cost
            };
            left += per_job * self.left[p] as f64;
        }
        Some(left / self.workers as f64)
    }
}

pub struct Reporter {
    bar: Option<ProgressBar>,
    total: usize,
    done: usize,
    /// Of `done`, the jobs that ended in an error.
    failed: usize,
    eta: EtaModel,
    start: Instant,
    last_line: Instant,
    last_rate: (Instant, u64),
    rate: f64,
    coll: u64,
    every: Duration,
    /// When the bar's message was last rebuilt (the ETA costs O(points)).
    last_message: Instant,
}

impl Reporter {
    /// `total` jobs to run; `plain` forces log lines even on a terminal.
    /// `total` jobs; `eta` models their cost.
    pub fn new(total: usize, eta: EtaModel, plain: bool) -> Self {
        let bar = (!plain && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template("{bar:30} {pos}/{len} jobs  {msg}")
                    .expect("valid template"),
            );
            b
        });
        let now = Instant::now();
        Self {
            bar,
            total,
            done: 0,
            failed: 0,
            eta,
            start: now,
            last_line: now,
            last_rate: (now, 0),
            rate: 0.0,
            coll: 0,
            every: Duration::from_secs(5),
            last_message: now,
        }
    }

    fn update_rate(&mut self, c: &Counters) {
        let now = Instant::now();
        let n = c.collisions.load(Ordering::Relaxed);
        self.coll = n;
        let dt = now.duration_since(self.last_rate.0).as_secs_f64();
        if dt >= 1.0 {
            self.rate = (n - self.last_rate.1) as f64 / dt;
            self.last_rate = (now, n);
        }
    }

    fn eta(&self) -> String {
        match self.eta.seconds_left() {
            Some(t) if self.done < self.total => format!(", ETA {}", crate::cost::human_seconds(t)),
            _ => String::new(),
        }
    }

    /// "done", or once a job has failed "ended (k failed)": the count is of
    /// jobs that ended either way ("4/4 jobs done (2 failed)" followed by
    /// "2 unfinished" read as a contradiction; found by an audit).
    fn ended(&self) -> String {
        match self.failed {
            0 => "done".to_string(),
            k => format!("ended ({k} failed)"),
        }
    }

    fn bar_message(&self) -> String {
        let avg = self.coll as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        format!(
            "{}{:.3e} collisions/s, elapsed {}{}",
            match self.failed {
                0 => String::new(),
                k => format!("{k} failed, "),
            },
            if self.rate > 0.0 { self.rate } else { avg },
            crate::cost::human_seconds(self.start.elapsed().as_secs_f64()),
            self.eta()
        )
    }

    fn line(&self) -> String {
        let el = self.start.elapsed().as_secs_f64();
        let eta = self.eta();
        format!(
            "sweep: {}/{} jobs {}, {:.3e} collisions/s (average), elapsed {}{eta}",
            self.done,
            self.total,
            self.ended(),
            self.coll as f64 / el.max(1e-9),
            crate::cost::human_seconds(el)
        )
    }

    /// Called periodically (also without completions).
    pub fn tick(&mut self, c: &Counters) {
        self.update_rate(c);
        if let Some(b) = &self.bar {
            b.set_message(self.bar_message());
        } else if self.last_line.elapsed() >= self.every * 6 {
            errln!("{}", self.line());
            self.last_line = Instant::now();
        }
    }

    /// One job of `point` finished (`ok`: without an error) after
    /// `seconds` in the engine.
    pub fn job_done(&mut self, c: &Counters, point: usize, seconds: f64, ok: bool) {
        self.done += 1;
        self.failed += usize::from(!ok);
        self.eta.done(point, seconds);
        self.update_rate(c);
        if let Some(b) = &self.bar {
            b.set_position(self.done as u64);
            if self.last_message.elapsed() >= Duration::from_millis(200) {
                b.set_message(self.bar_message());
                self.last_message = Instant::now();
            }
        } else if self.last_line.elapsed() >= self.every || self.done == self.total {
            errln!("{}", self.line());
            self.last_line = Instant::now();
        }
    }

    /// A message that must be seen (e.g. a failed job).
    pub fn println(&self, msg: &str) {
        match &self.bar {
            Some(b) => b.println(msg),
            None => errln!("{msg}"),
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
