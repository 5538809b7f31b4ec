//! The CLI's error: one line naming the bad input, and an exit code.

use std::fmt;

/// An error the CLI reports as one line on stderr.
#[derive(Debug)]
pub struct CliError {
    message: String,
    code: i32,
}

impl CliError {
    /// Bad input (file, key, value): exit code 2.
    pub fn input(message: impl Into<String>) -> Self {
        CliError {
            message: message.into().replace('\n', " "),
            code: 2,
        }
    }

    /// A check that failed (for example a cross-check outside tolerance): exit code 1.
    pub fn failed(message: impl Into<String>) -> Self {
        CliError {
            message: message.into().replace('\n', " "),
            code: 1,
        }
    }

    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        self.code
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<cropdust_core::Error> for CliError {
    fn from(e: cropdust_core::Error) -> Self {
        CliError::input(e.to_string())
    }
}
