//! sim-world: the lab's physics and sensors as a library (sans-IO), driven by the
//! `sim-world` process in `main.rs`.

pub mod geometry;
pub mod integrator;
pub mod noise;
pub mod sensors;
pub mod suite;
pub mod vehicles;
pub mod wind;
pub mod world;
