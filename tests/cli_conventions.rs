//! End-to-end tests of the command line's conventions (docs/cli.md): the
//! defaults follow the patch, not the working directory; one naming scheme
//! for files, folders and observed amplifiers; completions and a man page;
//! every `--help` example runs as printed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// Runs anacomp in `dir` (a fresh shell somewhere else than the repository).
fn anacomp_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args(args)
        .current_dir(dir)
        .env_remove("NO_COLOR")
        .output()
        .expect("run anacomp")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn both(o: &Output) -> String {
    format!("{}{}", stdout(o), stderr(o))
}

fn fig16() -> String {
    root()
        .join("patchboards/er1193-fig16.yaml")
        .display()
        .to_string()
}

#[test]
fn scale_reverse_runs_outside_the_repository_on_the_built_in_sheets() {
    let dir = tempfile::tempdir().unwrap();
    let o = anacomp_in(dir.path(), &["scale", "reverse"]);
    assert!(o.status.success(), "{}", both(&o));
    let out = stdout(&o);
    assert!(out.starts_with("COEFFICIENT"), "{out}");
    assert!(
        out.contains("every used pot is reproduced within its printed precision"),
        "{out}"
    );
    // The same numbers as the repository's own sheets give from the repository.
    let here = anacomp_in(&root(), &["scale", "reverse"]);
    assert_eq!(stdout(&here), out);
    let err = stderr(&o);
    assert!(
        err.contains("pot sheet scaling/er1193-pots.yaml (built in)")
            && err.contains("max-value sheet scaling/er1193-max-values.yaml (built in)")
            && err.contains("--pots, --max name others"),
        "{err}"
    );
    assert_eq!(
        err.lines().count(),
        1,
        "one line says where the defaults came from: {err}"
    );
    // A sheet named on the command line is not announced.
    let pots = root().join("scaling/er1193-pots.yaml");
    let max = root().join("scaling/er1193-max-values.yaml");
    let o = anacomp_in(
        dir.path(),
        &[
            "scale",
            "reverse",
            "--pots",
            pots.to_str().unwrap(),
            "--max",
            max.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", both(&o));
    assert_eq!(stdout(&o), out);
    assert_eq!(stderr(&o), "");
}

#[test]
fn sweep_over_a_coefficient_runs_outside_the_repository() {
    let dir = tempfile::tempdir().unwrap();
    let o = anacomp_in(
        dir.path(),
        &[
            "sweep",
            &fig16(),
            "--input",
            "I",
            "--intensity",
            "3.141592653589793",
            "--observe",
            "BM",
            "--vary",
            "g2=0.016:0.043:4",
            "--csv",
            "g2.csv",
        ],
    );
    assert!(o.status.success(), "{}", both(&o));
    let out = stdout(&o);
    assert_eq!(
        out.lines().filter(|l| l.contains(" BM ")).count(),
        4,
        "{out}"
    );
    assert!(stderr(&o).contains("coefficient sheet scaling/er1193-coefficients.yaml (built in)"));
    assert!(dir.path().join("g2.csv").is_file());
}

#[test]
fn a_patch_names_its_own_sheets_relative_to_itself() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("boards")).unwrap();
    std::fs::create_dir_all(d.join("sheets")).unwrap();
    // A coefficient sheet of its own: the ER-1193 one with g2 doubled.
    let coef = std::fs::read_to_string(root().join("scaling/er1193-coefficients.yaml")).unwrap();
    std::fs::write(d.join("sheets/coef.yaml"), &coef).unwrap();
    let mut patch = std::fs::read_to_string(fig16()).unwrap();
    patch.push_str("sheets:\n  coefficients: ../sheets/coef.yaml\n");
    std::fs::write(d.join("boards/p.yaml"), &patch).unwrap();
    // Run from somewhere else again: the path is the patch's, not the cwd's.
    let elsewhere = tempfile::tempdir().unwrap();
    let p = d.join("boards/p.yaml");
    let args = [
        "scale",
        "forward",
        "--patch",
        p.to_str().unwrap(),
        "-o",
        "new.yaml",
    ];
    let o = anacomp_in(elsewhere.path(), &args);
    assert!(o.status.success(), "{}", both(&o));
    let err = stderr(&o);
    assert!(
        err.contains("boards/../sheets/coef.yaml (the patch's sheets: coefficients)"),
        "{err}"
    );
    assert!(
        err.contains("pot sheet scaling/er1193-pots.yaml (built in)"),
        "{err}"
    );
    // The file named is the one read: a broken one is an error that says where it was named.
    std::fs::write(d.join("sheets/coef.yaml"), "coefficients: [1, 2\n").unwrap();
    let o = anacomp_in(elsewhere.path(), &args);
    assert_eq!(o.status.code(), Some(2), "{}", both(&o));
    assert!(stderr(&o).contains("coef.yaml"), "{}", stderr(&o));
    std::fs::remove_file(d.join("sheets/coef.yaml")).unwrap();
    let o = anacomp_in(elsewhere.path(), &args);
    assert_eq!(o.status.code(), Some(2), "{}", both(&o));
    let line = patch.lines().count();
    assert!(
        stderr(&o).contains(&format!("p.yaml:{line}:17: sheets: coefficients:")),
        "{}",
        stderr(&o)
    );
    // An absolute path is refused: a shared patch is a folder with its sheets.
    let abs = patch.replace(
        "../sheets/coef.yaml",
        root()
            .join("scaling/er1193-coefficients.yaml")
            .to_str()
            .unwrap(),
    );
    std::fs::write(d.join("boards/p.yaml"), abs).unwrap();
    let o = anacomp_in(elsewhere.path(), &args);
    assert_eq!(o.status.code(), Some(2), "{}", both(&o));
    assert!(stderr(&o).contains("is an absolute path"), "{}", stderr(&o));
}

#[test]
fn old_flag_spellings_still_work_and_warn() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // --output for the observed amplifier: the same result as --observe, and a warning.
    let q = |flag: &str| {
        anacomp_in(
            d,
            &[
                "stats",
                &fig16(),
                "--input",
                "I",
                flag,
                "BM",
                "--intensity",
                "3.141592653589793",
                "--json",
            ],
        )
    };
    let new = q("--observe");
    let old = q("--output");
    assert!(
        new.status.success() && old.status.success(),
        "{}{}",
        both(&new),
        both(&old)
    );
    assert_eq!(stdout(&new), stdout(&old));
    assert!(!stderr(&new).contains("deprecated"), "{}", stderr(&new));
    assert!(
        stderr(&old).contains(
            "warning: `--output` is deprecated here; use `--observe AMPLIFIER` for the observed amplifier"
        ),
        "{}",
        stderr(&old)
    );
    // adjoint: `--output` is the amplifier's old name, `-o` the file.
    let o = anacomp_in(
        d,
        &[
            "adjoint",
            &fig16(),
            "--input",
            "I",
            "--output",
            "BM",
            "-o",
            "bm.yaml",
        ],
    );
    assert!(o.status.success(), "{}", both(&o));
    assert!(d.join("bm.yaml").is_file());
    assert!(
        stderr(&o).contains("`--observe AMPLIFIER`"),
        "{}",
        stderr(&o)
    );
    // draw: `--output FILE` is now -o/--output-file.
    let o = anacomp_in(d, &["draw", &fig16(), "--output", "f.dot"]);
    assert!(o.status.success(), "{}", both(&o));
    assert!(d.join("f.dot").is_file());
    assert!(
        stderr(&o).contains("use `-o`/`--output-file FILE`"),
        "{}",
        stderr(&o)
    );
    // run: `-o DIR` is now --out DIR.
    let damped = root().join("patchboards/damped-oscillator.yaml");
    let o = anacomp_in(
        d,
        &["run", damped.to_str().unwrap(), "-o", "o1", "--no-png"],
    );
    assert!(o.status.success(), "{}", both(&o));
    assert!(d.join("o1").is_dir());
    assert!(stderr(&o).contains("use `--out DIR`"), "{}", stderr(&o));
    // --help shows only the new names.
    for cmd in ["stats", "sweep", "adjoint", "console"] {
        let h = stdout(&anacomp_in(d, &[cmd, "--help"]));
        assert!(h.contains("--observe <AMPLIFIER>"), "{cmd}: {h}");
        assert!(
            !h.contains("--output <") && !h.contains("--output B"),
            "{cmd}: {h}"
        );
    }
    for cmd in [&["draw"][..], &["scale", "time"], &["merge"], &["stats"]] {
        let mut args = cmd.to_vec();
        args.push("--help");
        let h = stdout(&anacomp_in(d, &args));
        assert!(h.contains("-o, --output-file <"), "{cmd:?}: {h}");
    }
    let h = stdout(&anacomp_in(d, &["run", "--help"]));
    assert!(h.contains("--out <DIR>") && !h.contains("-o, "), "{h}");
}

#[test]
fn completions_for_three_shells_name_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let commands = [
        "run",
        "check",
        "claims",
        "pots",
        "scale",
        "adjoint",
        "draw",
        "stats",
        "sweep",
        "optimize",
        "merge",
        "slurm",
        "spice",
        "variants",
        "console",
        "completions",
        "man",
    ];
    for shell in ["bash", "zsh", "fish"] {
        let o = anacomp_in(dir.path(), &["completions", shell]);
        assert!(o.status.success(), "{shell}: {}", both(&o));
        let s = stdout(&o);
        for c in commands {
            assert!(s.contains(c), "{shell} completions lack `{c}`");
        }
        // The new flag names are completed; the hidden old ones are not.
        assert!(
            s.contains("observe") && s.contains("output-file"),
            "{shell}"
        );
    }
    let bash = stdout(&anacomp_in(dir.path(), &["completions", "bash"]));
    assert!(bash.contains("complete -F _anacomp"), "{bash}");
    let o = anacomp_in(dir.path(), &["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn man_page_on_stdout_and_one_page_per_command() {
    let dir = tempfile::tempdir().unwrap();
    let o = anacomp_in(dir.path(), &["man"]);
    assert!(o.status.success(), "{}", both(&o));
    let page = stdout(&o);
    assert!(page.contains(".TH anacomp 1"), "{page}");
    assert!(
        page.contains(".SH SUBCOMMANDS") && page.contains("anacomp\\-sweep"),
        "{page}"
    );
    let o = anacomp_in(dir.path(), &["man", "--out", "man1"]);
    assert!(o.status.success(), "{}", both(&o));
    let run = std::fs::read_to_string(dir.path().join("man1/anacomp-run.1")).unwrap();
    assert!(run.contains(".TH anacomp-run 1"), "{run}");
    assert!(
        run.contains("Examples"),
        "the help's examples are in the page: {run}"
    );
    let n = std::fs::read_dir(dir.path().join("man1")).unwrap().count();
    assert_eq!(n, 18, "anacomp.1 and one page per command");
}

#[test]
fn colour_only_when_asked_for_by_the_terminal_and_never_with_no_color() {
    let dir = tempfile::tempdir().unwrap();
    let run = |env: &[(&str, &str)], args: &[&str]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_anacomp"));
        c.args(args)
            .current_dir(dir.path())
            .env_remove("NO_COLOR")
            .env_remove("CLICOLOR_FORCE");
        for (k, v) in env {
            c.env(k, v);
        }
        let o = c.output().unwrap();
        both(&o).contains('\u{1b}')
    };
    // Piped (as here): plain text, for help and for errors.
    assert!(!run(&[], &["run", "--help"]));
    assert!(!run(&[], &["run"]));
    // Colour exists (clap's help and errors, as on a terminal) ...
    assert!(run(&[("CLICOLOR_FORCE", "1")], &["run", "--help"]));
    // ... and NO_COLOR wins over everything.
    assert!(!run(
        &[("CLICOLOR_FORCE", "1"), ("NO_COLOR", "1")],
        &["run", "--help"]
    ));
    assert!(!run(
        &[("CLICOLOR_FORCE", "1"), ("NO_COLOR", "1")],
        &["run"]
    ));
}

/// The commands of `anacomp --help`, and `scale`'s own.
fn command_paths() -> Vec<Vec<String>> {
    let top = stdout(&anacomp_in(&root(), &["--help"]));
    let names = |help: &str| -> Vec<String> {
        help.lines()
            .skip_while(|l| !l.starts_with("Commands:"))
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .filter_map(|l| l.split_whitespace().next().map(String::from))
            .filter(|n| n != "help")
            .collect()
    };
    let mut paths = vec![vec![]];
    for n in names(&top) {
        let sub = stdout(&anacomp_in(&root(), &[&n, "--help"]));
        for s in names(&sub) {
            paths.push(vec![n.clone(), s]);
        }
        paths.push(vec![n]);
    }
    paths
}

/// The examples of one help text: the lines under `Examples:` up to the first
/// blank line; a line indented two spaces starts a command, a deeper one
/// continues it (after a `\`).
fn examples(help: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for l in help
        .lines()
        .skip_while(|l| l.trim() != "Examples:")
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
    {
        if l.starts_with("   ") {
            let last = out.last_mut().expect("a continuation line after a command");
            last.push('\n');
            last.push_str(l);
        } else {
            out.push(l.trim().to_string());
        }
    }
    out
}

/// The exit status an example's comment promises (`exits 3`), else 0.
fn expected_exit(example: &str) -> i32 {
    example
        .split_once(" exits ")
        .and_then(|(_, r)| r.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}

/// A folder as the repository's root looks to an example: a copy of the
/// shipped patches, and nothing else.
fn scratch_root() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.path().join("patchboards")).unwrap();
    for e in std::fs::read_dir(root().join("patchboards")).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            std::fs::copy(
                &p,
                d.path().join("patchboards").join(p.file_name().unwrap()),
            )
            .unwrap();
        }
    }
    d
}

fn shell(dir: &Path, line: &str) -> Command {
    let bin = Path::new(env!("CARGO_BIN_EXE_anacomp")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg(line)
        .current_dir(dir)
        .env("PATH", path)
        .env_remove("NO_COLOR");
    c
}

/// A console example: it must start and print its URL; then it is stopped.
fn run_console(dir: &Path, example: &str) {
    use std::io::BufRead;
    let mut child = shell(dir, &format!("exec {example}"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let out = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for l in std::io::BufReader::new(out).lines().map_while(Result::ok) {
            let _ = tx.send(l);
        }
    });
    let start = std::time::Instant::now();
    let mut seen = String::new();
    let mut ok = false;
    while start.elapsed() < std::time::Duration::from_secs(30) {
        match rx.recv_timeout(std::time::Duration::from_millis(200)) {
            Ok(l) => {
                seen.push_str(&l);
                seen.push('\n');
                if l.contains("http://127.0.0.1:") && l.contains("token=") {
                    ok = true;
                    break;
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if let Ok(Some(s)) = child.try_wait() {
                    panic!("`{example}` ended ({s}) before serving:\n{seen}");
                }
            }
            Err(_) => break,
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(ok, "`{example}` printed no URL within 30 s:\n{seen}");
}

/// One command's examples, run in order in a scratch copy of the repository's root.
fn run_examples_of(path: &[String]) -> usize {
    let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
    args.push("--help");
    let help = stdout(&anacomp_in(&root(), &args));
    let exs = examples(&help);
    let dir = scratch_root();
    for ex in &exs {
        assert!(
            ex.starts_with("anacomp ") || ex.starts_with("for "),
            "{path:?}: an example that is not a command: {ex}"
        );
        let command = ex.split_once(" # ").map_or(ex.as_str(), |c| c.0);
        assert!(
            !command.contains("PATCH") && !command.contains('…') && !command.contains("patch.yaml"),
            "{path:?}: a placeholder in `{ex}`"
        );
        if ex.starts_with("anacomp console ") {
            run_console(dir.path(), ex);
            println!("ok (served, then stopped): {ex}");
            continue;
        }
        if ex.contains("--run") && ex.starts_with("anacomp spice") {
            let has = Command::new("sh")
                .args(["-c", "command -v ngspice"])
                .output()
                .is_ok_and(|o| o.status.success());
            if !has {
                println!("SKIPPED (ngspice is not installed; .ci/run's machine has it): {ex}");
                continue;
            }
        }
        let o = shell(dir.path(), ex).output().unwrap();
        let want = expected_exit(ex);
        assert_eq!(
            o.status.code(),
            Some(want),
            "{path:?}: `{ex}` exited {:?}, the help promises {want}:\n{}",
            o.status.code(),
            both(&o)
        );
        assert!(
            !stderr(&o).contains("is deprecated"),
            "{path:?}: `{ex}` uses an old flag name:\n{}",
            stderr(&o)
        );
        println!("ok (exit {want}): {ex}");
    }
    exs.len()
}

#[test]
fn every_help_example_runs_as_printed() {
    let paths = command_paths();
    assert!(paths.len() >= 20, "{paths:?}");
    let mut total = 0;
    let mut without = Vec::new();
    for p in &paths {
        let n = run_examples_of(p);
        if n == 0 {
            without.push(p.join(" "));
        }
        total += n;
    }
    println!("{total} examples ran; commands without examples: {without:?}");
    assert!(total >= 50, "{total}");
    // Every top-level command shows at least one example (scale's are on `scale --help`).
    for p in paths.iter().filter(|p| p.len() == 1) {
        assert!(
            !without.contains(&p[0]),
            "`anacomp {} --help` has no example",
            p[0]
        );
    }
}

fn manifest(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap()
}

fn files_of(m: &serde_json::Value) -> Vec<String> {
    m["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_results_folder_has_a_manifest_and_a_rerun_removes_only_its_stale_files() {
    let dir = scratch_root();
    let d = dir.path();
    let patch = "patchboards/damped-oscillator.yaml";
    let o = anacomp_in(d, &["run", patch, "--out", "out", "--xy", "A2,A1"]);
    assert!(o.status.success(), "{}", both(&o));
    let m = manifest(&d.join("out"));
    let files = files_of(&m);
    assert_eq!(
        files,
        ["traces.csv", "traces.png", "phase.png", "xy-2.png"],
        "{m}"
    );
    for f in &files {
        assert!(d.join("out").join(f).is_file(), "{f}");
    }
    assert_eq!(m["anacomp"], env!("CARGO_PKG_VERSION"));
    assert_eq!(m["patch"], patch);
    assert_eq!(m["variant"], serde_json::Value::Null);
    assert_eq!(m["seed"], serde_json::Value::Null);
    let line: Vec<&str> = m["command_line"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    assert_eq!(&line[1..], ["run", patch, "--out", "out", "--xy", "A2,A1"]);
    // The hash is the patch file's SHA-256, as sha256sum computes it.
    let sum = Command::new("sha256sum")
        .arg(patch)
        .current_dir(d)
        .output()
        .unwrap();
    let sum = stdout(&sum);
    assert_eq!(
        m["patch_sha256"].as_str().unwrap(),
        sum.split_whitespace().next().unwrap()
    );
    assert!(
        stdout(&o).contains("out/manifest.json"),
        "the summary names it"
    );

    // A file of the user's in the folder, and one the manifest does not list.
    std::fs::write(d.join("out/notes.txt"), "mine").unwrap();
    // The rerun without --xy and without the chart: xy-2.png and the PNGs go, notes.txt stays.
    let o = anacomp_in(d, &["run", patch, "--out", "out", "--no-png", "--json"]);
    assert!(o.status.success(), "{}", both(&o));
    let m2 = manifest(&d.join("out"));
    assert_eq!(files_of(&m2), ["traces.csv"]);
    let mut left: Vec<String> = std::fs::read_dir(d.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["manifest.json", "notes.txt", "traces.csv"]);
    assert!(
        stderr(&o).contains("removed out/xy-2.png"),
        "{}",
        stderr(&o)
    );
    // --json names the files it wrote, the manifest among them.
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        j["outputs"],
        serde_json::json!(["out/traces.csv", "out/manifest.json"])
    );

    // A manifest that names files outside the folder or an input removes none of them.
    std::fs::write(
        d.join("out/manifest.json"),
        r#"{"anacomp":"0","command_line":[],"patch":"","patch_sha256":"","variant":null,"seed":null,
           "files":["../patchboards/damped-oscillator.yaml","notes.txt","/etc/hostname","p.yaml"]}"#,
    )
    .unwrap();
    std::fs::copy(d.join(patch), d.join("out/p.yaml")).unwrap();
    let o = anacomp_in(d, &["run", "out/p.yaml", "--out", "out", "--no-png"]);
    assert!(o.status.success(), "{}", both(&o));
    assert!(d.join(patch).is_file() && d.join("out/p.yaml").is_file());
    assert!(
        !d.join("out/notes.txt").exists(),
        "a file the manifest listed is removed"
    );
}

#[test]
fn spice_names_its_data_file_and_lists_it_in_the_manifest() {
    let has = Command::new("sh")
        .args(["-c", "command -v ngspice"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has {
        println!("SKIPPED: ngspice is not installed (.ci/run's machine has it)");
        return;
    }
    let dir = scratch_root();
    let d = dir.path();
    let o = anacomp_in(
        d,
        &[
            "spice",
            "patchboards/er1193-fig1.yaml",
            "--out",
            "out",
            "--run",
        ],
    );
    assert!(o.status.success(), "{}", both(&o));
    let out = stdout(&o);
    assert!(out.contains(".data (ngspice's raw output)"), "{out}");
    let files = files_of(&manifest(&d.join("out")));
    assert_eq!(files.len(), 4, "{files:?}");
    assert!(files.iter().any(|f| f.ends_with(".data")), "{files:?}");
    for f in &files {
        assert!(d.join("out").join(f).is_file(), "{f}");
    }
}

#[test]
fn traces_in_a_notebook_format_with_the_signals_asked_for() {
    let dir = scratch_root();
    let d = dir.path();
    let fig16 = "patchboards/er1193-fig16.yaml";
    // --signals: a recorder label, then an element the recorder does not carry.
    let o = anacomp_in(
        d,
        &[
            "run",
            fig16,
            "--signals",
            "Yd,BM,A1",
            "--no-png",
            "--out",
            "c",
        ],
    );
    assert!(o.status.success(), "{}", both(&o));
    let csv = std::fs::read_to_string(d.join("c/traces.csv")).unwrap();
    assert_eq!(csv.lines().next().unwrap(), "t,Yd,BM,A1");
    let rows = csv.lines().count();
    // The units in the header, behind a flag; the numbers are the same.
    let o = anacomp_in(
        d,
        &[
            "run",
            fig16,
            "--signals",
            "Yd,BM",
            "--units-in-header",
            "--no-png",
            "--out",
            "u",
        ],
    );
    assert!(o.status.success(), "{}", both(&o));
    let u = std::fs::read_to_string(d.join("u/traces.csv")).unwrap();
    assert_eq!(u.lines().next().unwrap(), "t [s],Yd [m/s],BM [N*m]");
    assert_eq!(u.lines().nth(7).unwrap(), {
        let l = csv.lines().nth(7).unwrap();
        l[..l.rfind(',').unwrap()].to_string()
    });
    // `--out -`: the one stream on stdout, the same bytes.
    let o = anacomp_in(
        d,
        &[
            "run",
            fig16,
            "--signals",
            "Yd,BM",
            "--units-in-header",
            "--out",
            "-",
        ],
    );
    assert!(o.status.success(), "{}", both(&o));
    assert_eq!(stdout(&o), u);
    assert!(stderr(&o).contains("traces on stdout"), "{}", stderr(&o));
    // JSON: the columns by name, their order and units.
    let o = anacomp_in(
        d,
        &[
            "run",
            fig16,
            "--signals",
            "BM",
            "--format",
            "json",
            "--no-png",
            "--out",
            "j",
        ],
    );
    assert!(o.status.success(), "{}", both(&o));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("j/traces.json")).unwrap()).unwrap();
    assert_eq!(j["order"], serde_json::json!(["t", "BM"]));
    assert_eq!(j["units"]["BM"], "N*m");
    assert_eq!(j["columns"]["BM"].as_array().unwrap().len(), rows - 1);
    // A name that is neither is an error with a hint.
    let o = anacomp_in(d, &["run", fig16, "--signals", "BX", "--out", "x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("did you mean `BM`?"), "{}", stderr(&o));
    assert!(
        !d.join("x").exists(),
        "nothing written for a refused command line"
    );

    // npz: numpy reads it, with the same numbers as the CSV.
    let o = anacomp_in(
        d,
        &[
            "run",
            fig16,
            "--signals",
            "Yd,BM,A1",
            "--format",
            "npz",
            "--no-png",
            "--out",
            "out",
        ],
    );
    assert!(o.status.success(), "{}", both(&o));
    let has_numpy = Command::new("python3")
        .args(["-c", "import numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_numpy {
        println!(
            "SKIPPED the numpy.load check: python3 with numpy is not installed (pip install numpy)"
        );
        return;
    }
    let check = format!(
        "import numpy\nd = numpy.load('out/traces.npz')\nassert sorted(d.keys()) == ['A1', 'BM', 'Yd', 't'], d.keys()\n\
         c = numpy.loadtxt('c/traces.csv', delimiter=',', skiprows=1)\n\
         assert d['t'].shape == ({},), d['t'].shape\n\
         assert (d['t'] == c[:, 0]).all() and (d['Yd'] == c[:, 1]).all() and (d['BM'] == c[:, 2]).all() and (d['A1'] == c[:, 3]).all()\n\
         print('numpy.load: ok', d['BM'].dtype, d['BM'].shape)",
        rows - 1
    );
    let o = Command::new("python3")
        .args(["-c", &check])
        .current_dir(d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", both(&o));
    println!("{}", stdout(&o).trim());
}

#[test]
fn json_callers_get_errors_as_json() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["run", "nowhere.yaml", "--json"][..],
        &["run", "--bogus", "--json"],
        &[
            "stats",
            &fig16(),
            "--input",
            "Q",
            "--observe",
            "BM",
            "--json",
        ],
    ] {
        let o = anacomp_in(dir.path(), args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let j: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{args:?}: stdout is not JSON ({e}): {}", stdout(&o)));
        assert_eq!(j["error"]["exit_status"], 2, "{j}");
        let m = j["error"]["message"].as_str().unwrap();
        assert!(
            !m.is_empty() && stderr(&o).contains(m.lines().next().unwrap()),
            "{j}"
        );
    }
    // Without --json, stdout stays empty.
    let o = anacomp_in(dir.path(), &["run", "nowhere.yaml"]);
    assert!(o.stdout.is_empty());
}

#[test]
fn a_dash_is_stdin_for_the_patch_and_stdout_for_one_file() {
    let dir = scratch_root();
    let d = dir.path();
    // The adjoint patch straight into a run, its traces straight out.
    let o = shell(
        d,
        "anacomp adjoint patchboards/er1193-fig1.yaml --input Vw_n --observe BM --t2 10 -o - \
         | anacomp run - --out - --no-png > w.csv",
    )
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", both(&o));
    let csv = std::fs::read_to_string(d.join("w.csv")).unwrap();
    assert!(csv.starts_with("t,"), "{csv}");
    assert!(csv.lines().count() > 100, "{csv}");
    // What adjoint would have printed went to stderr.
    assert!(
        stderr(&o).contains("wrote - — the modified adjoint"),
        "{}",
        stderr(&o)
    );
    // scale time -o - likewise: the patch on stdout, loadable as is.
    let o = shell(
        d,
        "anacomp scale time patchboards/damped-oscillator.yaml --factor 10 -o - | anacomp check -",
    )
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", both(&o));
    assert!(stdout(&o).starts_with("-: ok"), "{}", both(&o));
    assert_eq!(
        std::fs::read_dir(d).unwrap().count(),
        2,
        "only patchboards/ and w.csv"
    );
}
