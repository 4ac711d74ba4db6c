//! The DEM engine: spheres, contact models, walls, insertion, neighbour search, integration.

pub mod contact;
pub mod insertion;
pub mod integration;
pub mod materials;
pub mod neighbours;
pub mod particles;
pub mod rng;
pub mod forces;
pub mod sim;
pub mod spec;
pub mod step;
pub mod state;
pub mod team;
pub mod timestep;
pub mod walls;
