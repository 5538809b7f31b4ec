//! defmt's global logger: frames to the host's stdout through semihosting, without a panic path.
//!
//! The same job as `defmt-semihosting`, which panics when the logger is taken twice (and through
//! its file-descriptor wrapper): this one keeps the firmware panic-free (run.sh's panic-path
//! check). A frame is encoded (rzcobs, `defmt::Encoder`), buffered, and written to the stdout
//! handle (opened once, kept in a `Cell`, as a `Copy` handle needs no borrow flag); the host
//! decodes the stream with `defmt-print -e <elf>` (firmware-sim/qemu.sh). Each frame is written
//! inside a critical section. A frame started while another is being written (only a fault
//! handler can interrupt a critical section) is dropped rather than interleaved; output is dropped
//! if the host refuses to open stdout.
use core::cell::{Cell, UnsafeCell};
use core::sync::atomic::{AtomicU8, Ordering};

use cortex_m_semihosting::hio::{self, HostStream};
use critical_section::RestoreState;

#[defmt::global_logger]
struct Logger;

/// The logger's state, touched only by the owner of the critical section (see [`Logger`]).
struct State {
    encoder: defmt::Encoder,
    restore: RestoreState,
    stdout: Cell<Option<HostStream>>,
    buffer: [u8; 128],
    len: usize,
}

struct Shared(UnsafeCell<State>);

// SAFETY: `State` is only accessed between `acquire` and `release`, inside a critical section,
// by the one context that took the logger (DEPTH 0 -> 1).
unsafe impl Sync for Shared {}

static STATE: Shared = Shared(UnsafeCell::new(State {
    encoder: defmt::Encoder::new(),
    restore: RestoreState::invalid(),
    stdout: Cell::new(None),
    buffer: [0; 128],
    len: 0,
}));

/// Frames being written: 0 free, 1 taken, more: nested (dropped) frames.
static DEPTH: AtomicU8 = AtomicU8::new(0);

/// The logger's state.
///
/// # Safety
/// Only while the logger is taken (DEPTH == 1), by the context that took it.
#[allow(clippy::mut_from_ref)]
unsafe fn state() -> &'static mut State {
    // SAFETY: exclusive by the caller's contract.
    unsafe { &mut *STATE.0.get() }
}

impl State {
    /// Writes the buffered bytes to the host's stdout.
    fn flush(&mut self) {
        flush_to(&self.stdout, self.buffer.get(..self.len).unwrap_or(&[]));
        self.len = 0;
    }

    /// Encodes with the frame encoder into the buffer.
    fn encode(&mut self, f: impl FnOnce(&mut defmt::Encoder, &mut dyn FnMut(&[u8]))) {
        // The encoder and the buffer are disjoint fields.
        let State {
            encoder,
            stdout,
            buffer,
            len,
            ..
        } = self;
        let mut out = Out {
            stdout,
            buffer,
            len,
        };
        f(encoder, &mut |bytes| out.push(bytes));
    }
}

/// The buffer half of [`State`], borrowed beside the encoder.
struct Out<'a> {
    stdout: &'a Cell<Option<HostStream>>,
    buffer: &'a mut [u8; 128],
    len: &'a mut usize,
}

impl Out<'_> {
    fn push(&mut self, bytes: &[u8]) {
        for &b in bytes {
            if *self.len >= self.buffer.len() {
                flush_to(self.stdout, self.buffer);
                *self.len = 0;
            }
            if let Some(slot) = self.buffer.get_mut(*self.len) {
                *slot = b;
                *self.len += 1;
            }
        }
    }
}

/// Writes `bytes` to the host's stdout, opening it on first use.
fn flush_to(stdout: &Cell<Option<HostStream>>, bytes: &[u8]) {
    if stdout.get().is_none() {
        stdout.set(hio::hstdout().ok());
    }
    if let Some(mut s) = stdout.get() {
        let _ = s.write_all(bytes);
    }
}

// SAFETY: frames are written whole inside a critical section; nested frames are dropped.
unsafe impl defmt::Logger for Logger {
    fn acquire() {
        // SAFETY: released in `release`, in the same context (defmt's contract).
        let restore = unsafe { critical_section::acquire() };
        let depth = DEPTH.load(Ordering::Relaxed);
        DEPTH.store(depth.saturating_add(1), Ordering::Relaxed);
        if depth == 0 {
            // SAFETY: DEPTH is now 1: this context owns the state.
            let s = unsafe { state() };
            s.restore = restore;
            s.encode(|e, w| e.start_frame(w));
        } else {
            // Nested (a fault handler inside a frame): the outer frame keeps the section.
            // SAFETY: releasing the nested acquire right away, innermost first.
            unsafe { critical_section::release(restore) };
        }
    }

    unsafe fn flush() {
        if DEPTH.load(Ordering::Relaxed) == 1 {
            // SAFETY: taken by this context (defmt's contract).
            unsafe { state() }.flush();
        }
    }

    unsafe fn release() {
        let depth = DEPTH.load(Ordering::Relaxed);
        if depth == 1 {
            // SAFETY: taken by this context (defmt's contract).
            let s = unsafe { state() };
            s.encode(|e, w| e.end_frame(w));
            s.flush();
            let restore = s.restore;
            DEPTH.store(0, Ordering::Relaxed);
            // SAFETY: the restore state of the matching `acquire`.
            unsafe { critical_section::release(restore) };
        } else {
            DEPTH.store(depth.saturating_sub(1), Ordering::Relaxed);
        }
    }

    unsafe fn write(bytes: &[u8]) {
        if DEPTH.load(Ordering::Relaxed) == 1 {
            // SAFETY: taken by this context (defmt's contract).
            unsafe { state() }.encode(|e, w| e.write(bytes, w));
        }
    }
}
