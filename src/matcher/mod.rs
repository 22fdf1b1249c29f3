//! Matchers (placeholder, filled in below).
