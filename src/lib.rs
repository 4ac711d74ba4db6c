//! foamdem: a DEM engine for spheres and the Rust half of a partitioned CFD-DEM coupling
//! with OpenFOAM.
//!
//! Layout mirrors the physics: `dem` (particles, contacts, walls, insertion, neighbours,
//! integration), `coupling` (fluid mesh, locating, voidage, fluid forces, averaging, the MPI
//! link), `io` (case input, VTK output, restart files), `formulas` (small formulas shared by models).

pub mod coupling;
pub mod dem;
pub mod formulas;
pub mod io;
pub mod run;
pub mod timers;
