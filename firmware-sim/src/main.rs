//! cropdust on-board release-timing firmware (issue 5), run under QEMU.
//!
//! The firmware runs the core's release-timing decision for a built-in pass and reports, through
//! semihosting:
//! * the decision and its cost `Pi`, in decimal and as IEEE-754 bit patterns (so a host test can
//!   check that they are bit-identical to the host core's);
//! * the guest instructions the decision took: SysTick counts core-clock ticks, and with QEMU's
//!   `-icount shift=0` one guest instruction is exactly 1 ns of virtual time, so ticks are
//!   converted to instructions with a calibration loop of known length run at start-up (the
//!   DWT cycle counter reads 0 under QEMU, so these are instructions, not cycles);
//! * the stack high-water mark (cortex-m-rt `paint-stack`: the stack is painted at reset and
//!   the deepest word that lost its paint is found at exit).
//!
//! Static memory only: no allocator. Success exits QEMU with code 0; a panic or a hard fault
//! prints its reason and exits with failure.
#![no_std]
#![no_main]

use core::panic::PanicInfo;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::{SCB, SYST, syst::SystClkSource};
use cortex_m_rt::{ExceptionFrame, entry, exception};
use cortex_m_semihosting::debug;

mod host;
use host::hprintln;

// The stress build uses the planner and decision, not the built-in pass's report.
#[cfg_attr(feature = "stress", allow(dead_code))]
mod decision;
#[cfg(feature = "stress")]
mod stress;
#[cfg(feature = "stress")]
mod stress_cases;

#[cfg(feature = "defmt")]
use defmt_semihosting as _; // the defmt global logger

/// The board, for the report (`board_m0` is set by build.rs for `thumbv6m-*`).
const BOARD: &str = if cfg!(board_m0) {
    "lm3s6965evb -cpu cortex-m0 (Cortex-M0, no FPU)"
} else if cfg!(board_netduino) {
    "netduinoplus2 (STM32F405RG, Cortex-M4F, f32 in hardware)"
} else {
    "mps2-an386 (Cortex-M4F, f32 in hardware)"
};

/// SysTick reload: the full 24-bit range; wraps are counted by the SysTick handler.
const RELOAD: u32 = 0x00FF_FFFF;

/// Completed SysTick periods (written only by the SysTick handler).
static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    // Only this handler writes WRAPS (load + store: thumbv6m has no atomic read-modify-write).
    WRAPS.store(
        WRAPS.load(Ordering::Relaxed).wrapping_add(1),
        Ordering::Relaxed,
    );
}

/// Core-clock ticks since SysTick was started.
fn ticks() -> u64 {
    loop {
        let w1 = WRAPS.load(Ordering::Relaxed);
        let cur = SYST::get_current();
        let pending = SCB::is_pendst_pending();
        let w2 = WRAPS.load(Ordering::Relaxed);
        if w1 == w2 {
            // A wrap whose interrupt is still pending, read after the reload (the counter is
            // then near the top), has not been counted yet.
            let extra = u64::from(pending && cur > RELOAD / 2);
            return (u64::from(w1) + extra) * (u64::from(RELOAD) + 1) + u64::from(RELOAD - cur);
        }
    }
}

/// Runs `n` iterations of a two-instruction loop (`subs`, `bne`): `2 n` guest instructions.
#[inline(never)]
fn spin(n: u32) {
    // SAFETY: the loop only decrements r0 and branches.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs r0, #1",
            "bne 2b",
            inout("r0") n => _,
            options(nomem, nostack),
        );
    }
}

/// Guest instructions per `CAL_TICKS` ticks, measured: `(instructions, ticks)` of a loop of
/// 2 000 000 instructions (the difference of two loop lengths, so call overheads cancel).
fn calibrate() -> (u64, u64) {
    let t0 = ticks();
    spin(500_000);
    let t1 = ticks();
    spin(1_500_000);
    let t2 = ticks();
    (2_000_000, (t2 - t1).saturating_sub(t1 - t0))
}

unsafe extern "C" {
    static _stack_start: u32;
    static _stack_end: u32;
}

/// Bytes of stack used so far: from the top of the stack down to the deepest word that lost its
/// paint (`cortex_m_rt::STACK_PAINT_VALUE`).
pub fn stack_high_water() -> usize {
    let top = &raw const _stack_start as usize;
    let bottom = &raw const _stack_end as usize;
    let mut p = bottom;
    while p < top {
        // SAFETY: `p` is a word-aligned address inside the RAM region cortex-m-rt painted.
        let w = unsafe { core::ptr::read_volatile(p as *const u32) };
        if w != cortex_m_rt::STACK_PAINT_VALUE {
            break;
        }
        p += 4;
    }
    top - p
}

#[entry]
fn main() -> ! {
    // The planner (the target field and its grid, about 27 KB). cortex-m-rt turns a `static mut`
    // declared here into a safe `&'static mut`; `Planner::EMPTY` is all zeros, so it lands in
    // `.bss` and is filled in place (no stack copy).
    static mut PLANNER: decision::Planner = decision::Planner::EMPTY;

    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| fail("peripherals taken"));
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(RELOAD);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();
    // After `clear_current` the counter reads 0 until its first reload.
    while SYST::get_current() == 0 {}

    let (cal_insns, cal_ticks) = calibrate();
    if cal_ticks == 0 {
        fail("SysTick does not count (run QEMU with -icount shift=0)");
    }
    // Instructions per tick: the core clock is a whole number of instructions per tick under
    // icount (40 on mps2-an386 at 25 MHz, 80 on lm3s6965evb at 12.5 MHz); the calibration can be
    // off by one tick, so round.
    let ipt = (cal_insns + cal_ticks / 2) / cal_ticks;
    hprintln!("board: {}", BOARD);
    hprintln!(
        "SysTick: {} guest instructions per tick (calibration: {} instructions = {} ticks)",
        ipt,
        cal_insns,
        cal_ticks
    );

    if cfg!(feature = "panic-selftest") {
        panic!("panic-selftest: deliberate panic");
    }
    #[cfg(feature = "stress")]
    stress::run(PLANNER, ticks, ipt);
    #[cfg(not(feature = "stress"))]
    builtin_pass(PLANNER, ipt)
}

/// The normal firmware: the decision for the built-in pass, its cost in guest instructions
/// (`ipt` per SysTick tick) and the stack high-water mark; exits QEMU.
#[cfg(not(feature = "stress"))]
fn builtin_pass(planner: &mut decision::Planner, ipt: u64) -> ! {
    let t0 = ticks();
    let pass = decision::setup(planner).unwrap_or_else(|e| fail_with(e));
    let t1 = ticks();
    let report = decision::run(planner, &pass).unwrap_or_else(|e| fail_with(e));
    let t2 = ticks();
    let insns = |dt: u64| dt * ipt;
    report.print();
    hprintln!(
        "guest instructions per decision: {} (mission set-up, once: {})",
        insns(t2 - t1),
        insns(t1 - t0)
    );
    hprintln!("stack high-water: {} bytes", stack_high_water());
    debug::exit(debug::EXIT_SUCCESS);
    halt()
}

/// Prints the core's error and exits QEMU with failure.
#[cfg_attr(feature = "stress", allow(dead_code))]
fn fail_with(e: cropdust_core::Error) -> ! {
    hprintln!("error: {}", e);
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// Prints `why` and exits QEMU with failure.
fn fail(why: &str) -> ! {
    hprintln!("error: {}", why);
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// Parks the core (reached only if the semihosting exit returns).
fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    hprintln!("panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    hprintln!("hard fault at pc {:#010x}", ef.pc());
    debug::exit(debug::EXIT_FAILURE);
    halt()
}
