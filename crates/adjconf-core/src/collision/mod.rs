//! Obstacles, link capsules and signed clearance (SPEC §2).
