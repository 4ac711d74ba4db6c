//! Output and persistence: VTK files, restart files, progress lines. (The case's JSON input
//! is the schema in `crate::case`.)
//!
//! May import: `dem` (the state it writes and reads back: particles' columns, walls, lists).

pub mod atomic;
pub mod progress;
pub mod restart;
pub mod stl;
pub mod vtk;
pub mod vtp;

/// The case schema moved to `crate::case`; this alias keeps `crate::io::config::...` paths
/// working for code written before the move.
pub use crate::case as config;
