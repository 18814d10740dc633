//! Integration tests, a module per topic.

mod adjacent;
mod cmspace;
mod collision;
mod collision_kernels;
mod common;
mod dynamics_derivatives;
mod dynamics_properties;
mod dynamics_reference;
mod fastest;
mod graph;
mod meshes;
mod mixed_obstacles;
mod model_errors;
mod optim;
mod plan_equivalence;
mod planning;
mod scenario;
mod self_collision;
mod smoothing;
mod spline;
mod topp;
mod trajectory;
mod urdf_benchmarks;
mod urdf_loader;
mod urdf_scenario;
mod velocity_limits;
