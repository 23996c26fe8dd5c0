//! What the unit tests share: seeded random numbers (Knuth's MMIX linear congruential
//! generator), so that a test draws the same numbers on every machine.

fn step(state: &mut u64) -> u64 {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    *state
}

/// Uniform numbers in [0, 1) from `seed`.
pub fn uniform(mut state: u64) -> impl FnMut() -> f64 {
    move || (step(&mut state) >> 11) as f64 / (1u64 << 53) as f64
}

/// Uniform integers in 0..n (n given at each call) from `seed`.
pub fn below(mut state: u64) -> impl FnMut(u64) -> u32 {
    move |n| ((step(&mut state) >> 33) % n) as u32
}
