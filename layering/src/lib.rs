//! The pure layers of floorplan_localizer compiled from their own source files without the
//! adapter dependencies (see Cargo.toml): the method (`core`), and the message-driven engine
//! with what it builds on (typed messages and their CDR codec, parameters, reconstruction
//! and matcher backends).
#![allow(missing_docs, dead_code, unused_imports)]

#[path = "../../src/core/mod.rs"]
pub mod core;
#[path = "../../src/engine/mod.rs"]
pub mod engine;
#[path = "../../src/matcher/mod.rs"]
pub mod matcher;
#[path = "../../src/messages/mod.rs"]
pub mod messages;
#[path = "../../src/named_enum.rs"]
pub mod named_enum;
#[path = "../../src/params/mod.rs"]
pub mod params;
#[path = "../../src/reconstruction/mod.rs"]
pub mod reconstruction;
