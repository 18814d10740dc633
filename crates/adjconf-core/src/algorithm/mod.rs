//! Kinematics and dynamics algorithms.
