//! `whirl`: the Whirl rotordynamics workbench. Without a command it opens the window on the
//! built-in model (or, with no display, renders the default views off-screen); with one it runs
//! that command (see `whirl --help`).
//!
//! Exit status: 0 on success, 2 for a user mistake (bad model, bad argument), 1 for a solver
//! failure. Messages name the file, line and column, or the argument at fault.

use std::process::ExitCode;

fn main() -> ExitCode {
    whirl::cli::run()
}
