//! Input and output: the case's JSON input, VTK output, restart files, progress lines.

pub mod progress;
pub mod restart;
pub mod vtk;

/// The case schema moved to `crate::case`; this alias keeps `crate::io::config::...` paths
/// working for code written before the move.
pub use crate::case as config;
