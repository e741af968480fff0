//! anacomp-guard: the safety net every other crate stands on.
//!
//! A patch is shared between people, so a file from a stranger must never
//! exhaust memory or time, overwrite what it was read from, leave
//! half-written files behind or drive the terminal. This crate holds the
//! few mechanisms that make that true everywhere at once, so no command can
//! forget one of them:
//!
//! - [`Budget`]: limits on steps, memory, grid points and the size of a
//!   patch file, checked before any work starts, whose errors name the
//!   number, the limit and the option that raises it (`--max-steps`,
//!   `--max-memory`, `--max-points`, `--max-patch-size`).
//! - [`read_capped`]: every file read has a size cap; a directory is
//!   refused and a device or pipe is read only up to the cap. Each file read
//!   is remembered as an input of the process (by device and inode).
//! - [`write_atomic`]: every output is a temporary file renamed into place,
//!   and is refused when it is one of the process's inputs
//!   ([`check_output`] for outputs written otherwise).
//! - [`cancel`]: SIGINT removes the temporary files and exits 130; long
//!   work that can keep what it finished asks to be told instead
//!   ([`cancel::cooperate`], [`cancel::interrupted`]).
//! - [`Progress`]: a counter long work advances and a progress bar reads.
//! - [`sanitize`]: text from a file, made safe to print on a terminal.
//!
//! It depends on nothing of anacomp's: it is the bottom of the graph.

mod budget;
pub mod cancel;
mod identity;
mod progress;
mod read;
mod text;
mod write;

pub use budget::{parse_bytes, parse_count, show_bytes, show_count, Budget, BudgetError, Resource};
pub use cancel::Interrupted;
pub use identity::{forget_input, is_input, register_input, FileId};
pub use progress::Progress;
pub use read::{read_capped, read_capped_text, ReadError, MAX_SHEET_BYTES};
pub use text::{has_control, sanitize};
pub use write::{check_output, write_atomic, OutputIsInput, WriteError};
