//! Progress of a study: a bar on a terminal, plain lines (at most one per [`LINE_EVERY`], and the last case) when
//! standard error is a log file or a pipe, nothing when asked to be quiet.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Shortest interval between two progress lines in a log.
pub const LINE_EVERY: Duration = Duration::from_secs(10);

pub enum Progress {
    Bar(indicatif::ProgressBar),
    Lines {
        done: AtomicU64,
        total: AtomicU64,
        started: Instant,
        last: Mutex<Instant>,
    },
    Hidden,
}

impl Progress {
    /// A bar when standard error is a terminal, lines otherwise; hidden unless `shown`.
    pub fn new(total: usize, shown: bool) -> Self {
        if !shown {
            return Progress::Hidden;
        }
        if std::io::stderr().is_terminal() {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} cases {elapsed} (ETA {eta}) {msg}",
            ) {
                b.set_style(style);
            }
            return Progress::Bar(b);
        }
        let now = Instant::now();
        Progress::Lines {
            done: AtomicU64::new(0),
            total: AtomicU64::new(total as u64),
            started: now,
            last: Mutex::new(now),
        }
    }

    /// One more case finished.
    pub fn inc(&self) {
        match self {
            Progress::Bar(b) => b.inc(1),
            Progress::Lines {
                done,
                total,
                started,
                last,
            } => {
                let k = done.fetch_add(1, Ordering::Relaxed) + 1;
                let n = total.load(Ordering::Relaxed);
                let Ok(mut last) = last.lock() else { return };
                if k == n || last.elapsed() >= LINE_EVERY {
                    *last = Instant::now();
                    let elapsed = started.elapsed().as_secs_f64();
                    let eta = if k > 0 {
                        elapsed * (n.saturating_sub(k)) as f64 / k as f64
                    } else {
                        f64::NAN
                    };
                    eprintln!(
                        "progress: {k}/{n} cases, {elapsed:.0} s elapsed, about {eta:.0} s to go"
                    );
                }
            }
            Progress::Hidden => {}
        }
    }

    /// `more` cases were added (front refinement).
    pub fn inc_length(&self, more: u64) {
        match self {
            Progress::Bar(b) => b.inc_length(more),
            Progress::Lines { total, .. } => {
                total.fetch_add(more, Ordering::Relaxed);
            }
            Progress::Hidden => {}
        }
    }

    pub fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}
