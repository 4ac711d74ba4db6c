//! foamdem: a DEM engine for spheres and the Rust half of a partitioned CFD-DEM coupling
//! with OpenFOAM.
//!
//! Layout mirrors the physics: `dem` (particles, contacts, walls, insertion, neighbours,
//! integration; imports neither of the next two), `coupling` (fluid mesh, locating, voidage,
//! fluid forces, averaging, the MPI link; drives the DEM through its public API), `case` (the
//! input schema: aggregates the models' specs, validates, builds the DEM's objects), `io`
//! (VTK output, restart files, progress), `run` (a DEM-only run's schedule), `formulas`
//! (small formulas shared by models: sphere volume, Reynolds number).

pub mod case;
pub mod coupling;
pub mod dem;
pub mod formulas;
pub mod io;
pub mod run;
pub mod signals;
pub mod timers;
