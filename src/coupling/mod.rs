//! The Rust half of the CFD-DEM coupling: the fluid mesh as OpenFOAM wrote it, particles
//! located in its cells, voidage, fluid-particle forces, averaging onto cells, and the MPI link
//! to the OpenFOAM side.
//!
//! Imports: `formulas`, `io` (the case), and `dem` only through [`dem_api`] (every call that
//! reads or changes DEM state) and in the driver's output stage (VTK, wall loads); the models
//! (`mesh`, `locate`, `weights`, `voidage`, `forces`, `averaging`, `resolved`) import nothing
//! from `dem`.

pub mod analytic;
pub mod averaging;
pub mod cartesian;
pub mod case_check;
pub mod coarse_grain;
pub mod dem_api;
#[cfg(feature = "mpi")]
pub mod driver;
pub mod dust_concentration;
#[cfg(feature = "mpi")]
pub mod face_alpha_sampler;
pub mod forces;
pub mod kernel_voidage;
#[cfg(feature = "mpi")]
pub mod link;
pub mod locate;
pub mod mesh;
pub mod particle_voidage;
#[cfg(feature = "mpi")]
pub mod prescribed;
pub mod protocol;
pub mod resolved;
#[cfg(feature = "mpi")]
pub mod smoothing;
pub mod trilinear;
pub mod voidage;
pub mod weights;
