//! cropdust on-board release-timing firmware, run under QEMU.
//!
//! The normal build is a real-time application (RTIC 2, src/flight.rs): a 5 Hz task that each
//! tick runs the planner work for the current state and publishes the commands. Everything it
//! reports goes through defmt (src/log.rs: frames on the host's stdout through semihosting;
//! decode them with `defmt-print -e <elf>`, as firmware-sim/qemu.sh does for run.sh and the
//! tests):
//! * per tick and at the end: the decision and its cost `Pi`, in decimal and as IEEE-754 bit
//!   patterns (so a host test can check that they are bit-identical to the host core's);
//! * the guest instructions per tick and per decision (src/clock.rs: SysTick under
//!   `-icount shift=0`), and the deadline margin on a 168 MHz flight controller;
//! * on the main M4F image (mps2-an386, `f32`): the planner's figures for five named passes
//!   (straight in a uniform and in a log-law wind, turning, turning and rolling, climbing),
//!   each decided in bounded steps, with its guest instructions per decision and per step;
//! * the stack high-water mark (cortex-m-rt `paint-stack`: the stack is painted at reset and the
//!   deepest word that lost its paint is found at exit).
//!
//! Other builds (cargo features): `stress` (src/stress.rs: random and malformed passes instead
//! of the application), `panic-selftest` (panics at start-up) and `stack-overflow-selftest`
//! (recurses until the stack overflows: with flip-link as the linker the stack sits below the
//! statics, so the overflow faults at the bottom of RAM instead of overwriting them).
//!
//! Static memory only: no allocator. Success exits QEMU with code 0; a panic or a hard fault
//! logs its reason and exits with failure.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m_semihosting::debug;

// The stress build has no RTIC application: the device description and some report figures
// are unused there.
#[cfg_attr(feature = "stress", allow(dead_code, unused_imports))]
mod board;
#[cfg_attr(feature = "stress", allow(dead_code))]
mod clock;
mod log; // the defmt global logger
// The stress build uses the planner and decision, not the application's reports.
#[cfg_attr(feature = "stress", allow(dead_code))]
mod decision;
#[cfg(not(feature = "stress"))]
mod flight;
#[cfg(feature = "stress")]
mod stress;
#[cfg(feature = "stress")]
mod stress_cases;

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

/// Recurses until the stack overflows (feature `stack-overflow-selftest`): 256 bytes a frame,
/// kept alive by `black_box`. Does not return: the access below the stack faults (the depth it
/// would return is for the caller to report as a failure).
#[cfg(feature = "stack-overflow-selftest")]
pub fn overflow_the_stack() -> u32 {
    #[inline(never)]
    fn deeper(depth: u32) -> u32 {
        let mut frame = [0u8; 256];
        frame[(depth % 256) as usize] = depth as u8;
        let frame = core::hint::black_box(frame);
        if core::hint::black_box(true) {
            deeper(depth + 1).wrapping_add(u32::from(frame[7]))
        } else {
            depth
        }
    }
    defmt::println!("stack-overflow-selftest: recursing until the stack overflows");
    deeper(0)
}

/// Exits QEMU (semihosting), with success or failure.
pub fn exit(success: bool) -> ! {
    debug::exit(if success {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    halt()
}

/// Logs the core's error and exits QEMU with failure.
#[cfg_attr(feature = "stress", allow(dead_code))]
pub fn fail_with(e: cropdust_core::Error) -> ! {
    defmt::println!("error: {}", defmt::Display2Format(&e));
    exit(false)
}

/// Logs `why` and exits QEMU with failure.
pub fn fail(why: &str) -> ! {
    defmt::println!("error: {=str}", why);
    exit(false)
}

/// Parks the core (reached only if the semihosting exit returns).
pub fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    defmt::println!("panic: {}", defmt::Display2Format(info));
    exit(false)
}

/// The HardFault vector (it replaces cortex-m-rt's): a stack overflow reaches it with the stack
/// pointer below the stack, where the handler could not push a frame, so it first moves the
/// stack pointer back to the top of the stack, passing the faulting one to [`hard_fault`].
#[unsafe(no_mangle)]
#[unsafe(naked)]
unsafe extern "C" fn HardFault() -> ! {
    core::arch::naked_asm!(
        "mrs r0, msp",
        "ldr r1, ={top}",
        "msr msp, r1",
        "ldr r1, ={handler}",
        "bx r1",
        top = sym _stack_start,
        handler = sym hard_fault,
    )
}

/// Logs the fault (the faulting stack pointer `sp` and, if its exception frame lies inside the
/// stack, the faulting pc) and exits QEMU with failure.
extern "C" fn hard_fault(sp: u32) -> ! {
    let bottom = &raw const _stack_end as u32;
    let top = &raw const _stack_start as u32;
    if sp >= bottom && sp.saturating_add(32) <= top {
        // SAFETY: the 8-word exception frame lies inside the stack; word 6 is the return pc.
        let pc = unsafe { core::ptr::read_volatile((sp as *const u32).add(6)) };
        defmt::println!("hard fault at pc {=u32:#010x} (sp {=u32:#010x})", pc, sp);
    } else {
        defmt::println!(
            "hard fault: stack overflow (sp {=u32:#010x}, stack {=u32:#010x}..{=u32:#010x})",
            sp,
            bottom,
            top
        );
    }
    exit(false)
}

/// The stress build's entry (the normal build's is RTIC's, src/flight.rs).
#[cfg(feature = "stress")]
#[cortex_m_rt::entry]
fn main() -> ! {
    // The planner (the target field and its grid, about 27 KB): all zeros, so in `.bss`.
    static mut PLANNER: decision::Planner = decision::Planner::EMPTY;
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| fail("peripherals taken"));
    let calibration = clock::Calibration::measure(&mut cp.SYST)
        .unwrap_or_else(|| fail("SysTick does not count (run QEMU with -icount shift=0)"));
    defmt::println!("board: {=str}", board::NAME);
    clock::Mono::start(cp.SYST, board::CLOCK_HZ);
    stress::run(PLANNER, calibration)
}
