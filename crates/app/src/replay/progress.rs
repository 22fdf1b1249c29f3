//! A progress bar on stderr while a replay runs, only when stderr is a terminal
//! (`std::io::IsTerminal`); quiet otherwise, so logs and CI output stay clean.

use std::io::{IsTerminal, Write};

/// Width of the bar in characters.
const BAR_WIDTH: usize = 30;

/// Draws `[=====>    ]  42% 1234/2900 messages` in place.
#[derive(Debug)]
pub struct Progress {
    enabled: bool,
    total: u64,
    last_percent: Option<u64>,
}

impl Progress {
    /// A bar for `total` messages (0 = unknown), drawn only if `wanted` and stderr is a
    /// terminal.
    pub fn new(total: u64, wanted: bool) -> Self {
        Self {
            enabled: wanted && std::io::stderr().is_terminal(),
            total,
            last_percent: None,
        }
    }

    /// Redraws after `done` messages, when the percentage changed.
    pub fn update(&mut self, done: u64) {
        if !self.enabled {
            return;
        }
        let percent = (done * 100).checked_div(self.total).unwrap_or(0).min(100);
        if self.last_percent == Some(percent) {
            return;
        }
        self.last_percent = Some(percent);
        let filled = (percent as usize * BAR_WIDTH) / 100;
        let bar: String = (0..BAR_WIDTH)
            .map(|i| match i.cmp(&filled) {
                std::cmp::Ordering::Less => '=',
                std::cmp::Ordering::Equal => '>',
                std::cmp::Ordering::Greater => ' ',
            })
            .collect();
        let mut err = std::io::stderr();
        let _ = write!(err, "\r[{bar}] {percent:3}% {done}/{} messages", self.total);
        let _ = err.flush();
    }

    /// Clears the line.
    pub fn finish(&mut self) {
        if self.enabled && self.last_percent.is_some() {
            let mut err = std::io::stderr();
            let _ = write!(err, "\r{}\r", " ".repeat(BAR_WIDTH + 40));
            let _ = err.flush();
        }
    }
}
