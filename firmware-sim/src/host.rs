//! Text output to the host's stdout through semihosting.
//!
//! cortex-m-semihosting's `hprintln!` keeps its stdout handle in a
//! `critical_section::Mutex<RefCell<..>>`, so every print links a panic path
//! (`core::cell::panic_already_borrowed`, reached if a print interrupted a print). The handle is
//! a `Copy` file descriptor, so here it lives in a `Mutex<Cell<..>>`: read and written whole,
//! no borrow flag, no panic.
use core::cell::Cell;
use core::fmt::{self, Write};

use cortex_m_semihosting::hio::{self, HostStream};
use critical_section::Mutex;

/// The host's stdout, opened on first use.
static STDOUT: Mutex<Cell<Option<HostStream>>> = Mutex::new(Cell::new(None));

/// Writes `args` to the host's stdout (output is dropped if the host refuses to open it).
pub fn print(args: fmt::Arguments) {
    let stream = critical_section::with(|cs| {
        let cell = STDOUT.borrow(cs);
        if cell.get().is_none() {
            cell.set(hio::hstdout().ok());
        }
        cell.get()
    });
    if let Some(mut s) = stream {
        let _ = s.write_fmt(args);
    }
}

/// `println!` to the host's stdout (see the module docs).
macro_rules! hprintln {
    ($($arg:tt)*) => {
        $crate::host::print(format_args!("{}\n", format_args!($($arg)*)))
    };
}
pub(crate) use hprintln;
