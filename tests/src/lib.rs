//! Shared helpers for the workspace integration tests live in the test files themselves;
//! this crate exists so that `tests/` can hold tests that use both skylut and skylut-baker.
