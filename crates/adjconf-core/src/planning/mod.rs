//! The discrete configuration space and its minimum-time path (SPEC §3–4).
