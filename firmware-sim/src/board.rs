//! The boards: their names, core clocks, and the minimal device description RTIC needs.
//!
//! The QEMU machines have no peripheral access crate in common (`mps2-an386` has none at all), and
//! the firmware uses no peripheral but the core's (SysTick, NVIC, SCB), so this module is the
//! "device" of the RTIC application ([`pac`]): the number of NVIC priority bits and one external
//! interrupt, IRQ 0, that RTIC uses to dispatch the software task. IRQ 0 exists on every board
//! (a UART or watchdog line there; its device is never enabled), so it fires only when RTIC
//! pends it. The vector table's interrupt part (`__INTERRUPTS`) is this one entry; build.rs
//! writes the matching `device.x` (`PROVIDE(IRQ0 = DefaultHandler)`).

/// The board, for the report (`board_m0` and `board_netduino` are set by build.rs).
pub const NAME: &str = if cfg!(board_m0) {
    "lm3s6965evb -cpu cortex-m0 (Cortex-M0, no FPU)"
} else if cfg!(board_netduino) {
    "netduinoplus2 (STM32F405RG, Cortex-M4F, f32 in hardware)"
} else {
    "mps2-an386 (Cortex-M4F, f32 in hardware)"
};

/// The core clock QEMU models (SysTick's clock source), in Hz: checked against the calibration
/// at start-up. Under `-icount shift=0` a guest instruction is 1 ns, so SysTick counts one per
/// 1e9 / CLOCK_HZ instructions: 40 on mps2-an386, 80 on lm3s6965evb, 5.95 on netduinoplus2.
pub const CLOCK_HZ: u32 = if cfg!(board_m0) {
    12_500_000
} else if cfg!(board_netduino) {
    168_000_000
} else {
    25_000_000
};

/// The flight controller the deadline margin is reported for: an STM32F405/F427 at 168 MHz (the
/// netduinoplus2's MCU, PX4 FMUv2 and most F4 flight controllers), whatever board runs the code.
pub const FLIGHT_MCU_HZ: u64 = 168_000_000;

/// The device description RTIC's `#[app(device = ...)]` reads.
pub mod pac {
    /// Priority bits the NVIC implements: 2 on the Cortex-M0 (ARMv6-M), 3 on the M4F boards (the
    /// CMSDK M4 of mps2-an386 has 3, the STM32F405 4; RTIC's priorities are then multiples of 32,
    /// valid on both).
    pub const NVIC_PRIO_BITS: u8 = if cfg!(board_m0) { 2 } else { 3 };

    /// The external interrupts RTIC may use: IRQ 0 only (the software-task dispatcher).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    #[repr(u16)]
    pub enum Interrupt {
        /// External interrupt 0.
        IRQ0 = 0,
    }

    /// The name RTIC looks the dispatchers up under (as a peripheral crate exports it).
    pub use self::Interrupt as interrupt;

    // SAFETY: the enum's values are valid interrupt numbers of every board's NVIC.
    unsafe impl cortex_m::interrupt::InterruptNumber for Interrupt {
        #[inline(always)]
        fn number(self) -> u16 {
            self as u16
        }
    }

    unsafe extern "C" {
        fn IRQ0();
    }

    /// The interrupt part of the vector table (cortex-m-rt's feature `device` places it right
    /// after the exceptions): IRQ 0, RTIC's dispatcher (or `DefaultHandler`, see `device.x`).
    #[unsafe(link_section = ".vector_table.interrupts")]
    #[unsafe(no_mangle)]
    pub static __INTERRUPTS: [unsafe extern "C" fn(); 1] = [IRQ0];
}
