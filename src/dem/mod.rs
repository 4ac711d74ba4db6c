//! The DEM engine: spheres, contact models, walls, insertion, neighbour search, integration.

pub mod contact;
pub mod insertion;
pub mod materials;
pub mod neighbours;
pub mod particles;
pub mod rng;
pub mod sim;
pub mod team;
pub mod timestep;
pub mod walls;
pub mod wear;
