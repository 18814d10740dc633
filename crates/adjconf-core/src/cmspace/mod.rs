//! Centre-of-mass-space planning of the planar 2R robot (SPEC §5).
