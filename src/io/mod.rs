//! Input and output: the case's JSON input, VTK output, restart files, progress lines.

pub mod config;
pub mod progress;
pub mod restart;
pub mod stl;
pub mod vtk;
pub mod vtp;
