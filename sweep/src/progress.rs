//! Progress of a run on stderr: an indicatif bar (jobs done/total,
//! collisions per second, ETA) when stderr is a terminal, plain log lines
//! (at most one every few seconds, plus one per failure and a last one)
//! otherwise. Workers only bump atomic counters; the writer thread drives
//! the display, so reporting never slows the engine.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Counters shared with the workers.
#[derive(Default)]
pub struct Counters {
    pub collisions: AtomicU64,
}

/// Implements the engine's progress callback for one job.
pub struct JobProgress<'a>(pub &'a Counters);

impl engine::Progress for JobProgress<'_> {
    fn collisions(&self, n: u64) {
        self.0.collisions.fetch_add(n, Ordering::Relaxed);
    }
}

pub struct Reporter {
    bar: Option<ProgressBar>,
    total: usize,
    done: usize,
    total_cost: f64,
    done_cost: f64,
    start: Instant,
    last_line: Instant,
    last_rate: (Instant, u64),
    rate: f64,
    coll: u64,
    every: Duration,
}

impl Reporter {
    /// `total` jobs to run; `plain` forces log lines even on a terminal.
    /// `total_cost` is the sum of the jobs' expected costs (any unit), used for the ETA.
    pub fn new(total: usize, total_cost: f64, plain: bool) -> Self {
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
            total_cost,
            done_cost: 0.0,
            start: now,
            last_line: now,
            last_rate: (now, 0),
            rate: 0.0,
            coll: 0,
            every: Duration::from_secs(5),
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
        let el = self.start.elapsed().as_secs_f64();
        if self.done_cost > 0.0 && self.done < self.total {
            let left = (self.total_cost - self.done_cost).max(0.0);
            format!(
                ", ETA {}",
                crate::cost::human_seconds(el / self.done_cost * left)
            )
        } else {
            String::new()
        }
    }

    fn bar_message(&self) -> String {
        let avg = self.coll as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        format!(
            "{:.3e} collisions/s, elapsed {}{}",
            if self.rate > 0.0 { self.rate } else { avg },
            crate::cost::human_seconds(self.start.elapsed().as_secs_f64()),
            self.eta()
        )
    }

    fn line(&self) -> String {
        let el = self.start.elapsed().as_secs_f64();
        let eta = self.eta();
        format!(
            "sweep: {}/{} jobs done, {:.3e} collisions/s (average), elapsed {}{eta}",
            self.done,
            self.total,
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
            eprintln!("{}", self.line());
            self.last_line = Instant::now();
        }
    }

    /// One job finished; `cost` is its expected cost (same unit as `total_cost`).
    pub fn job_done(&mut self, c: &Counters, cost: f64) {
        self.done += 1;
        self.done_cost += cost;
        self.update_rate(c);
        if let Some(b) = &self.bar {
            b.set_position(self.done as u64);
            b.set_message(self.bar_message());
        } else if self.last_line.elapsed() >= self.every || self.done == self.total {
            eprintln!("{}", self.line());
            self.last_line = Instant::now();
        }
    }

    /// A message that must be seen (e.g. a failed job).
    pub fn println(&self, msg: &str) {
        match &self.bar {
            Some(b) => b.println(msg),
            None => eprintln!("{msg}"),
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
