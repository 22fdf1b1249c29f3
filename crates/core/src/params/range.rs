//! The allowed interval of a numeric parameter.

use std::fmt;

/// An interval of allowed values; each end open or closed. NaN is never inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end.
    pub min: f64,
    /// Upper end.
    pub max: f64,
    /// The lower end itself is excluded.
    pub min_open: bool,
    /// The upper end itself is excluded.
    pub max_open: bool,
}

impl Range {
    /// `[min, max]`.
    pub const fn closed(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            min_open: false,
            max_open: false,
        }
    }

    /// `(min, max]`.
    pub const fn above(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            min_open: true,
            max_open: false,
        }
    }

    /// `[min, max)`.
    pub const fn below(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            min_open: false,
            max_open: true,
        }
    }

    /// `(min, max)`.
    pub const fn open(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            min_open: true,
            max_open: true,
        }
    }

    /// Whether `value` lies inside.
    pub fn contains(&self, value: f64) -> bool {
        let above_min = if self.min_open {
            value > self.min
        } else {
            value >= self.min
        };
        let below_max = if self.max_open {
            value < self.max
        } else {
            value <= self.max
        };
        above_min && below_max
    }

    /// Whether the interval only holds whole numbers' ends (an integer parameter's range).
    pub fn is_integral(&self) -> bool {
        self.min.fract() == 0.0 && self.max.fract() == 0.0 && !self.min_open && !self.max_open
    }
}

impl fmt::Display for Range {
    /// `[0, 10]`, `(0, 16]`; integer ranges as `1..=150`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.min_open { '(' } else { '[' };
        let close = if self.max_open { ')' } else { ']' };
        write!(f, "{open}{}, {}{close}", self.min, self.max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_are_open_or_closed() {
        let r = Range::above(0.0, 16.0);
        assert!(!r.contains(0.0) && r.contains(1e-9) && r.contains(16.0) && !r.contains(16.5));
        assert!(!r.contains(f64::NAN) && !r.contains(f64::INFINITY));
        let r = Range::closed(0.0, 1.0);
        assert!(r.contains(0.0) && r.contains(1.0));
        let r = Range::open(0.0, 1.0);
        assert!(!r.contains(0.0) && !r.contains(1.0));
        assert!(Range::below(0.0, 1.0).contains(0.0));
        assert_eq!(Range::above(0.0, 16.0).to_string(), "(0, 16]");
        assert_eq!(Range::closed(1.0, 150.0).to_string(), "[1, 150]");
    }
}
