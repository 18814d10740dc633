//! What the unit tests share.

/// A seeded xorshift stream of uniform numbers in `[0, 1)`: random
/// configurations and clouds that are the same on every run and machine.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
