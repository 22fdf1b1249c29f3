//! Rate-limited warnings: a repeated problem (every depth image without a CameraInfo) is said
//! once, then counted, and the count is reported when asked (diagnostics, end of input). The
//! key is the topic and a stable reason; the first message keeps its details. Memory is
//! bounded: at most [`MAX_KEYS`] distinct problems are tracked, later ones share one counter.

use std::collections::BTreeMap;

/// The most distinct warning keys kept.
pub const MAX_KEYS: usize = 256;

/// One tracked problem.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WarningCount {
    /// The first message said.
    pub first_message: String,
    /// How often it happened (the first time included).
    pub count: u64,
}

/// Says each distinct warning once and counts repeats.
#[derive(Debug, Clone, Default)]
pub struct RateLimitedWarnings {
    seen: BTreeMap<(String, String), WarningCount>,
    overflow: u64,
    total: u64,
    last_message: Option<String>,
}

impl RateLimitedWarnings {
    /// Records a warning about `topic` for `reason`; returns the line to log the first time,
    /// `None` for a repeat.
    pub fn warn(&mut self, topic: &str, reason: &str, message: String) -> Option<String> {
        self.total += 1;
        self.last_message = Some(message.clone());
        let key = (topic.to_string(), reason.to_string());
        if let Some(entry) = self.seen.get_mut(&key) {
            entry.count += 1;
            return None;
        }
        if self.seen.len() >= MAX_KEYS {
            self.overflow += 1;
            return None;
        }
        self.seen.insert(
            key,
            WarningCount {
                first_message: message.clone(),
                count: 1,
            },
        );
        Some(message)
    }

    /// Warnings recorded, repeats included.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Warnings not logged (repeats and overflow).
    pub fn suppressed(&self) -> u64 {
        self.seen.values().map(|w| w.count - 1).sum::<u64>() + self.overflow
    }

    /// The latest warning, logged or not.
    pub fn last_message(&self) -> Option<&str> {
        self.last_message.as_deref()
    }

    /// One line per warning that repeated: `"<first message> (N times)"`, in key order.
    pub fn repeat_summary(&self) -> Vec<String> {
        self.seen
            .values()
            .filter(|w| w.count > 1)
            .map(|w| format!("{} ({} times in all)", w.first_message, w.count))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn says_once_then_counts() {
        let mut w = RateLimitedWarnings::default();
        assert_eq!(
            w.warn("/d", "no info", "first".into()),
            Some("first".into())
        );
        assert_eq!(w.warn("/d", "no info", "second".into()), None);
        assert_eq!(w.warn("/d", "no info", "third".into()), None);
        assert_eq!(
            w.warn("/d", "bad enc", "other".into()),
            Some("other".into())
        );
        assert_eq!(w.total(), 4);
        assert_eq!(w.suppressed(), 2);
        assert_eq!(w.last_message(), Some("other"));
        assert_eq!(
            w.repeat_summary(),
            vec!["first (3 times in all)".to_string()]
        );
    }

    #[test]
    fn bounded_keys() {
        let mut w = RateLimitedWarnings::default();
        for i in 0..(MAX_KEYS + 10) {
            w.warn("/t", &i.to_string(), format!("m{i}"));
        }
        assert_eq!(w.suppressed(), 10);
        assert_eq!(w.total(), (MAX_KEYS + 10) as u64);
    }
}
