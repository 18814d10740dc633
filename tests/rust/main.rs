//! Integration tests, a module per topic.

mod cmspace;
mod common;
mod dynamics_properties;
mod dynamics_reference;
mod model_errors;
mod optim;
