//! Placeholder: PLY reading, filled in by the foundation work.
