//! The Rust half of the CFD-DEM coupling: the fluid mesh as OpenFOAM wrote it, particles
//! located in its cells, voidage, fluid-particle forces, averaging onto cells, and the MPI link
//! to the OpenFOAM side.

pub mod averaging;
#[cfg(feature = "mpi")]
pub mod driver;
#[cfg(feature = "mpi")]
pub mod face_alpha_sampler;
pub mod forces;
#[cfg(feature = "mpi")]
pub mod link;
pub mod locate;
pub mod mesh;
#[cfg(feature = "mpi")]
pub mod prescribed;
#[cfg(feature = "mpi")]
pub mod smoothing;
pub mod voidage;
