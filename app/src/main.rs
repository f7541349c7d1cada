//! `whirl`: the command-line interface of the Whirl rotordynamics workbench.
//!
//! Exit status: 0 on success, 2 for a user mistake (bad model, bad argument), 1 for a solver
//! failure. Messages name the file, line and column, or the argument at fault.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::run()
}
