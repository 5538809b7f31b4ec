//! The stress build (cargo feature `stress`): instead of the built-in pass, runs
//! [`CASES`] random and malformed passes ([`crate::stress_cases`]) through the same on-board
//! decision as the normal firmware (`decision::decide`, the planner in the same static memory),
//! prints the tally, and exits QEMU with failure on any violation (a result that is neither a
//! typed error nor finite and in range). A panic exits with failure through the firmware's
//! panic handler.
use crate::clock::{self, Calibration};
use crate::decision::{self, Planner};
use crate::stress_cases::run_all;

/// Stress cases per run: 1000 (measured by run.sh: 1.08 G guest instructions on the Cortex-M4F
/// in f32, 3.7 G in fixed point; 8.3 G on the Cortex-M0 in fixed point), 200 on the Cortex-M0
/// in software f32 (24 M instructions per case: 200 take 4.8 G, about 20 s of QEMU).
pub const CASES: u32 = if cfg!(board_m0) && !cfg!(real_fixed) {
    200
} else {
    1000
};

/// Runs the stress cases on `planner`, prints the tally, the guest instructions they took
/// (SysTick counts converted with `calibration`) and the stack high-water mark, and exits QEMU:
/// with failure if any result violated the contract. The tally's text is formatted on the
/// device (`Display2Format`: the same text the host test builds with `Display`).
pub fn run(planner: &mut Planner, calibration: Calibration) -> ! {
    let t0 = clock::counts();
    let tally = run_all(CASES, planner, decision::decide, decision::bits);
    let insns = calibration.instructions(clock::counts() - t0);
    defmt::println!("real: {=str}", decision::REAL);
    defmt::println!("{}", defmt::Display2Format(&tally));
    defmt::println!(
        "guest instructions: {=u64} for {=u32} cases ({=u64} per case)",
        insns,
        tally.cases,
        insns / u64::from(tally.cases.max(1))
    );
    defmt::println!(
        "stack high-water: {=usize} bytes",
        crate::stack_high_water()
    );
    crate::exit(tally.violations == 0)
}
