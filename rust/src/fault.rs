//! Test-only fault injection: with `ARM5DOF_TEST_PANIC=<site>` in the environment
//! the parallel worker at `site` panics, so the test suite can show that a panic
//! inside parallel work reaches Python as `InternalError` (and that the no-panic
//! tests, which accept input errors only, fail on it). The variable is read once
//! per process; unset, a site costs one load and compare per work item.

use std::sync::OnceLock;

/// The environment variable naming the site that panics.
pub const TEST_PANIC_VAR: &str = "ARM5DOF_TEST_PANIC";

/// Panics when [`TEST_PANIC_VAR`] names `site`.
#[inline]
pub(crate) fn panic_if_injected(site: &str) {
    static SITE: OnceLock<Option<String>> = OnceLock::new();
    let injected = SITE.get_or_init(|| std::env::var(TEST_PANIC_VAR).ok());
    if injected.as_deref() == Some(site) {
        panic!("a test panic injected at {site} by {TEST_PANIC_VAR}");
    }
}
