//! Unit tests of the interface from Rust (the C program in `tests/c/` drives it from C).

use super::*;

#[test]
fn sizes() {
    std::println!(
        "workspace {} bytes (align {}), planner {}, search {}",
        size_of::<Workspace>(),
        align_of::<Workspace>(),
        size_of::<Onboard>(),
        size_of::<OnboardSearch>()
    );
}
