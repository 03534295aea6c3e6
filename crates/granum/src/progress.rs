//! Progress display: a line rewritten in place on a terminal, a plain line
//! every few seconds otherwise.

use granum_run::run::ProgressInfo;
use std::io::{IsTerminal, Write};
use std::time::Instant;

pub struct Progress {
    tty: bool,
    last: Instant,
    label: String,
}

impl Progress {
    pub fn new(label: &str) -> Self {
        Self {
            tty: std::io::stderr().is_terminal(),
            last: Instant::now() - std::time::Duration::from_secs(3600),
            label: label.to_string(),
        }
    }

    pub fn show(&mut self, p: &ProgressInfo) {
        let every = if self.tty { 0.2 } else { 10.0 };
        if self.last.elapsed().as_secs_f64() < every {
            return;
        }
        self.last = Instant::now();
        let eta = p
            .eta_s
            .map(|s| format!(", ETA {}", fmt_secs(s)))
            .unwrap_or_default();
        let line = format!(
            "{} {:<5} t = {:>8.1} / {:<6} {:>6} particles, {:.2e} particle-steps/s{}",
            self.label,
            p.stage.name(),
            p.stage_time,
            if p.stage == granum_run::cell::Stage::Shear {
                format!("{:.0}", p.stage_target)
            } else {
                format!("<={:.0}", p.stage_target)
            },
            p.particles,
            p.particle_steps_per_s,
            eta
        );
        let mut e = std::io::stderr();
        if self.tty {
            let _ = write!(e, "\r\x1b[2K{line}");
        } else {
            let _ = writeln!(e, "{line}");
        }
        let _ = e.flush();
    }

    pub fn finish(&self) {
        if self.tty {
            eprintln!();
        }
    }
}

pub fn fmt_secs(s: f64) -> String {
    let s = s.max(0.0) as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}
