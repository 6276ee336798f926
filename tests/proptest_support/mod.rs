//! Deterministic configuration of the property tests (`#![proptest_config(proptest_support::config(n))]`).
//!
//! proptest seeds its generator randomly by default, so a CI run could fail (or pass) on cases no
//! other run sees. Every property test here uses the fixed [`SEED`] instead; the saved
//! `*.proptest-regressions` cases are still replayed first. To explore other cases locally, set
//! `PROPTEST_RNG_SEED=<u64>`: an explicit seed from the environment takes precedence.

use proptest::test_runner::{Config, RngSeed};

/// Seed of every property test unless `PROPTEST_RNG_SEED` is set.
pub const SEED: u64 = 0x6765_6172_746f_6c01;

/// `cases` cases from the fixed seed (other fields from proptest's defaults and `PROPTEST_*`).
pub fn config(cases: u32) -> Config {
    let default = Config::default();
    Config {
        cases,
        rng_seed: match default.rng_seed {
            RngSeed::Random => RngSeed::Fixed(SEED),
            explicit => explicit,
        },
        ..default
    }
}
