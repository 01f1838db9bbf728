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
    start: Instant,
    last_line: Instant,
    last_rate: (Instant, u64),
    rate: f64,
    every: Duration,
}

impl Reporter {
    /// `total` jobs to run; `plain` forces log lines even on a terminal.
    pub fn new(total: usize, plain: bool) -> Self {
        let bar = (!plain && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template("{bar:30} {pos}/{len} jobs  {msg}  elapsed {elapsed}  ETA {eta}")
                    .expect("valid template"),
            );
            b
        });
        let now = Instant::now();
        Self {
            bar,
            total,
            done: 0,
            start: now,
            last_line: now,
            last_rate: (now, 0),
            rate: 0.0,
            every: Duration::from_secs(5),
        }
    }

    fn update_rate(&mut self, c: &Counters) {
        let now = Instant::now();
        let n = c.collisions.load(Ordering::Relaxed);
        let dt = now.duration_since(self.last_rate.0).as_secs_f64();
        if dt >= 1.0 {
            self.rate = (n - self.last_rate.1) as f64 / dt;
            self.last_rate = (now, n);
        }
    }

    fn line(&self) -> String {
        let el = self.start.elapsed().as_secs_f64();
        let eta = if self.done > 0 && self.done < self.total {
            format!(", ETA {}", crate::cost::human_seconds(el / self.done as f64 * (self.total - self.done) as f64))
        } else {
            String::new()
        };
        format!(
            "sweep: {}/{} jobs done, {:.3e} collisions/s, elapsed {}{eta}",
            self.done,
            self.total,
            self.rate,
            crate::cost::human_seconds(el)
        )
    }

    /// Called periodically (also without completions).
    pub fn tick(&mut self, c: &Counters) {
        self.update_rate(c);
        if let Some(b) = &self.bar {
            b.set_message(format!("{:.3e} collisions/s", self.rate));
        } else if self.last_line.elapsed() >= self.every * 6 {
            eprintln!("{}", self.line());
            self.last_line = Instant::now();
        }
    }

    pub fn job_done(&mut self, c: &Counters) {
        self.done += 1;
        self.update_rate(c);
        if let Some(b) = &self.bar {
            b.set_position(self.done as u64);
            b.set_message(format!("{:.3e} collisions/s", self.rate));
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
