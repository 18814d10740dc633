//! Scenario files (TOML): robot, obstacles and one task.
