//! The run's clock and what it shows: `timing.csv`'s rows, the peak memory, the progress
//! bar.

use std::time::Instant;

use crate::io::{Column, Num};
use crate::solve::model::Counters;

/// Where run.json splits the cost per simulated ms: the blade's entry before, milling after.
pub(super) const SPLIT_TIME: f64 = 5e-3;

/// One row of `timing.csv`: per output row, the wall time since the previous row, its
/// steps, and the time of each stage of the step over them. Wall times are not results:
/// they differ from run to run, so they are kept out of `energy.csv` (which a resumed run
/// reproduces bitwise).
pub struct TimingRow {
    pub time: f64,
    pub wall: f64,
    pub steps: u64,
    /// Bulk, erosion, cohesive, contact, ice-ice contact, nodes (s).
    pub stages: [f64; 6],
    /// The wall time outside the stages (outputs, checkpoints, the thin estimate).
    pub other: f64,
}

const fn col(name: &'static str, format: Num, get: fn(&TimingRow) -> f64) -> Column<TimingRow> {
    Column {
        name,
        unit: "s",
        format,
        get,
    }
}

/// `timing.csv`'s columns, in order.
pub const TIMING_COLUMNS: [Column<TimingRow>; 10] = [
    col("time_s", Num::Sci(9), |r| r.time),
    col("wall_s", Num::Sci(6), |r| r.wall),
    Column {
        name: "steps",
        unit: "1",
        format: Num::Count,
        get: |r| r.steps as f64,
    },
    col("bulk_s", Num::Sci(6), |r| r.stages[0]),
    col("erosion_s", Num::Sci(6), |r| r.stages[1]),
    col("cohesive_s", Num::Sci(6), |r| r.stages[2]),
    col("contact_s", Num::Sci(6), |r| r.stages[3]),
    col("ice_contact_s", Num::Sci(6), |r| r.stages[4]),
    col("nodes_s", Num::Sci(6), |r| r.stages[5]),
    col("other_s", Num::Sci(6), |r| r.other),
];

/// The wall clock of the output rows (see [`TIMING_COLUMNS`]).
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
        let row = crate::io::row(
            &TIMING_COLUMNS,
            &TimingRow {
                time: t,
                wall,
                steps: c.steps - l.steps,
                stages,
                other,
            },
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
