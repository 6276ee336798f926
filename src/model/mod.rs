//! The deterministic gear–bearing model (MODEL.md §1–8).

pub mod geometry;
pub mod mesh_stiffness;
