//! Integration tests of the recorder's file outputs (the stage after a run,
//! before the CLI): atomic writes, PNG files on disk, concurrent rendering.

use std::path::Path;

use anacomp_recorder::*;

fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

#[test]
fn write_atomic_leaves_only_the_target() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.bin");
    write_atomic(&path, b"first").unwrap();
    write_atomic(&path, b"second, longer").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"second, longer");
    assert!(leftovers(dir.path()).is_empty());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn write_atomic_into_missing_directory_is_io_error_with_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-such-dir").join("out.png");
    match write_atomic(&path, b"x").unwrap_err() {
        RecorderError::Io { path: p, source } => {
            assert_eq!(p, path);
            assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
        }
        e => panic!("unexpected {e:?}"),
    }
    assert!(!path.exists());
    assert!(!dir.path().join("no-such-dir").exists());
}

#[test]
fn write_atomic_failed_rename_removes_temp_file() {
    // Renaming a file over a non-empty directory fails after the temp file
    // was written, exercising the cleanup path.
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("occupied");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), b"x").unwrap();
    let err = write_atomic(&target, b"data").unwrap_err();
    assert!(matches!(err, RecorderError::Io { ref path, .. } if *path == target));
    assert!(leftovers(dir.path()).is_empty());
}

fn sample_chart<'a>(t: &'a [f64], a: &'a [f64], b: &'a [f64]) -> StripChart<'a> {
    StripChart {
        title: "parallel",
        subtitle: None,
        time: t,
        time_label: "time, s",
        channels: vec![
            Channel {
                label: "a",
                units: "deg",
                values: a,
                full_scale: 1.0,
                per_division: None,
            },
            Channel {
                label: "b",
                units: "ft",
                values: b,
                full_scale: 2.0,
                per_division: Some(0.5),
            },
        ],
    }
}

#[test]
fn renders_in_parallel_threads() {
    let t: Vec<f64> = (0..300).map(|i| i as f64 * 0.01).collect();
    let a: Vec<f64> = t.iter().map(|t| (t * 7.0).sin()).collect();
    let b: Vec<f64> = t.iter().map(|t| t - 1.0).collect();
    let results: Vec<Vec<u8>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                s.spawn(|| {
                    let c = sample_chart(&t, &a, &b);
                    let (w, h) = c.default_size();
                    render_strip_chart_rgb(&c, w, h).unwrap()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(results.windows(2).all(|w| w[0] == w[1]));
}

#[test]
fn png_files_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
    let a: Vec<f64> = t.iter().map(|t| t.sin()).collect();
    let b: Vec<f64> = t.iter().map(|t| t.cos() * 3.0).collect();
    let strip = dir.path().join("strip.png");
    write_strip_chart(&strip, &sample_chart(&t, &a, &b)).unwrap();
    let bytes = std::fs::read(&strip).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");

    let pts: Vec<(f64, f64)> = a.iter().copied().zip(b.iter().copied()).collect();
    let xy = dir.path().join("xy.png");
    write_xy_plot(
        &xy,
        &XyPlot {
            title: "xy",
            x_label: "a",
            y_label: "b",
            curves: vec![Curve {
                label: "a vs b",
                points: &pts,
            }],
        },
    )
    .unwrap();
    assert_eq!(&std::fs::read(&xy).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn failed_chart_write_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.png");
    let t = [0.0, 1.0];
    let short = [0.0];
    let chart = sample_chart(&t, &short, &short);
    assert!(matches!(
        write_strip_chart(&path, &chart),
        Err(RecorderError::LengthMismatch { .. })
    ));
    assert!(!path.exists());
}
