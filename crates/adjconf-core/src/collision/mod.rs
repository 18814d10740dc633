//! Obstacles, link capsules and signed clearance (SPEC §2).

pub mod polygon;

pub use polygon::Polygon;
