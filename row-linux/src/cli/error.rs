//! One error type for every subcommand: a sentence and an exit code.

use std::fmt;

/// A failure to report on stderr as one sentence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CliError {
    /// The user's input (file, key, value) is wrong: exit code 2.
    BadInput(String),
    /// Something failed while running: exit code 1.
    Runtime(String),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Runtime(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::BadInput(m) | CliError::Runtime(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for CliError {}
