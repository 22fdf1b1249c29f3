//! File formats read and written at the edge of the library.

pub mod ply;
