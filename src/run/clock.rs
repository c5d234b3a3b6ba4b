//! The run's clock and what it shows: `timing.csv`'s rows, the peak memory, the progress
//! bar.

use std::time::Instant;

use crate::solve::model::Counters;

/// Where run.json splits the cost per simulated ms: the blade's entry before, milling after.
pub(super) const SPLIT_TIME: f64 = 5e-3;

/// Header of `timing.csv`: per output row, the wall time since the previous row, its
/// steps, and the time of each stage of the step over them. Wall times are not results:
/// they differ from run to run, so they are kept out of `energy.csv` (which a resumed run
/// reproduces bitwise).
pub const TIMING_HEADER: &str =
    "time_s,wall_s,steps,bulk_s,erosion_s,cohesive_s,contact_s,ice_contact_s,nodes_s,other_s";

/// The wall clock of the output rows (see [`TIMING_HEADER`]).
pub(super) struct Clock {
    at: Instant,
    last: Counters,
}

impl Clock {
    pub(super) fn new(c: &Counters) -> Self {
        Clock {
            at: Instant::now(),
            last: *c,
        }
    }

    pub(super) fn row(&mut self, t: f64, c: &Counters) -> String {
        let wall = self.at.elapsed().as_secs_f64();
        let d = |a: std::time::Duration, b: std::time::Duration| a.saturating_sub(b).as_secs_f64();
        let l = &self.last;
        let stages = [
            d(c.bulk, l.bulk),
            d(c.erosion, l.erosion),
            d(c.cohesive, l.cohesive),
            d(c.contact, l.contact),
            d(c.ice_contact, l.ice_contact),
            d(c.nodes, l.nodes),
        ];
        let other = (wall - stages.iter().sum::<f64>()).max(0.0);
        let row = format!(
            "{t:.9e},{wall:.6e},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{other:.6e}",
            c.steps - l.steps,
            stages[0],
            stages[1],
            stages[2],
            stages[3],
            stages[4],
            stages[5]
        );
        self.at = Instant::now();
        self.last = *c;
        row
    }
}

/// Peak resident set size of this process in MB (`VmHWM` of /proc/self/status), where
/// the system has it.
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Leave a stopped run's bar where it stood, without an ETA (a finished bar's reads 0 s),
/// its line ended so that the message after it starts a line of its own.
pub(super) fn stop_bar(bar: &indicatif::ProgressBar) {
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:16}] {pos}/{len} us stopped {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.abandon();
    if !bar.is_hidden() {
        // indicatif leaves the cursor at the end of the bar's line.
        eprintln!();
    }
}

pub(super) fn progress(quiet: bool, end: f64) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    let bar = ProgressBar::with_draw_target(
        Some((end * 1e6) as u64),
        if quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            // At most 80 columns for a 0.2 s run (`00:01:23 [####    ] 123456/200000 us
            // ETA 00:12:34 step 123456 dt 7.36e-7`).
            "{elapsed_precise} [{bar:16}] {pos}/{len} us ETA {eta} {msg}",
        )
        .expect("template")
        .progress_chars("=> "),
    );
    bar
}
