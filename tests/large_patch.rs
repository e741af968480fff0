//! tests/large_patch.rs (test target `large_patch` of anacomp-cli): a large
//! generated patch (`crates/cli/examples/big_patch.rs`) goes through every
//! stage with no quadratic step, and past the size at which the YAML
//! parser's fixed node budget used to refuse it (about 22k elements).
//!
//! Nothing here is timed (times belong to the criterion bench
//! `crates/cli/benches/large_patch.rs`). The test counts work instead, at 10k
//! and 30k elements: the elements compared by name lookups
//! ([`anacomp_netlist::name_scan_work`]) and the heap allocations and bytes
//! of this thread, over load, validation, compilation and a run (the
//! command's summary, whose peak rows were once found by a scan each, is
//! covered by the end-to-end run below and by the bench). Linear work grows 3 × from 10k to 30k; one scan per element would
//! grow 9 ×.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::process::Command;

use anacomp_netlist::{name_scan_work, validate, ValidateOptions};
use anacomp_program::Program;
use anacomp_run::{run, RunOptions};

#[path = "../crates/cli/examples/big_patch.rs"]
mod big_patch;

/// Counts this thread's allocations (tests run on several threads at once).
struct Counting;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator unchanged; the
// counters are const-initialised thread-locals, which do not allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        let _ = BYTES.try_with(|c| c.set(c.get() + l.size() as u64));
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        let _ = BYTES.try_with(|c| c.set(c.get() + new as u64));
        System.realloc(p, l, new)
    }
}

#[global_allocator]
static A: Counting = Counting;

#[derive(Debug, Clone, Copy)]
struct Work {
    lookups: u64,
    allocs: u64,
    bytes: u64,
}

/// What `anacomp run` does with a patch of `blocks` blocks, and its work.
fn pipeline(blocks: usize) -> Work {
    let text = big_patch::big_patch(blocks);
    let (l0, a0, b0) = (name_scan_work(), ALLOCS.get(), BYTES.get());
    let p = anacomp_patch::load_str("big.yaml", &text).unwrap_or_else(|e| panic!("{e}"));
    let (net, _) = validate(&p, ValidateOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let prog = Program::compile(&net).unwrap();
    let r = run(&net, &prog, &RunOptions::default()).unwrap();
    assert_eq!(r.peaks.len(), 6 * blocks, "every amplifier has a peak row");
    assert_eq!(net.elements.len(), 1 + 10 * blocks);
    Work {
        lookups: name_scan_work() - l0,
        allocs: ALLOCS.get() - a0,
        bytes: BYTES.get() - b0,
    }
}

#[test]
fn load_validate_compile_and_run_do_linear_work() {
    let small = pipeline(1_000);
    let large = pipeline(3_000);
    let ratio = |a: u64, b: u64| b as f64 / a.max(1) as f64;
    let (rl, ra, rb) = (
        ratio(small.lookups, large.lookups),
        ratio(small.allocs, large.allocs),
        ratio(small.bytes, large.bytes),
    );
    eprintln!("10k → 30k elements: {small:?} → {large:?}; ratios lookups {rl:.2}, allocations {ra:.2}, bytes {rb:.2}");
    // Linear is 3; a growth-by-doubling vector adds up to ~2 % here. A
    // quadratic stage of even 10 % of the work would give 3.6.
    // A few scans of set-up code are linear; one per element is not. The
    // allowance of one scan of the large patch covers a first lookup that
    // the small run did not make.
    assert!(
        large.lookups as f64 <= 3.3 * small.lookups as f64 + 30_001.0,
        "name lookups grow {rl:.2} × for 3 × the elements ({} → {})",
        small.lookups,
        large.lookups
    );
    assert!(
        ra <= 3.3,
        "allocations grow {ra:.2} × for 3 × the elements (at most 3.3)"
    );
    assert!(
        rb <= 3.3,
        "allocated bytes grow {rb:.2} × for 3 × the elements (at most 3.3)"
    );
}

#[test]
fn a_30k_element_patch_runs_end_to_end_under_the_default_limits() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.yaml");
    std::fs::write(&path, big_patch::big_patch(3_000)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args(["run", "big.yaml", "--out", "out"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("stop: completed at t = 1 s"), "{text}");
    assert!(dir.path().join("out/traces.csv").exists());
    // Under a cap smaller than the file, the error names the flag to raise.
    let out = Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args(["--max-patch-size", "1M", "check", "big.yaml"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(
        text.contains(
            "over the 1048576-byte limit for a patch file (raise it with --max-patch-size 5M"
        ),
        "{text}"
    );
}
