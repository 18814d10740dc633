//! Integration tests, a module per topic.
mod optim;
