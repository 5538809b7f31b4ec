//! Shared helpers for the cross-crate tests (the tests are the `[[test]]` files beside it).
