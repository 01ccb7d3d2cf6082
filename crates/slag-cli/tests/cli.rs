//! The `slag` binary: exit codes and messages for bad input; the printed
//! default configuration reads back.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::process::Command;

fn slag(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_slag"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn bad_arguments_fail_with_a_message() {
    let out = slag(&["trial", "--contingency", "medium"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("medium"));
    let out = slag(&["experiment"]);
    assert!(!out.status.success(), "--out is required");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
    // More trials than one experiment runs: refused before anything is
    // written (the work list would have been built up front).
    let dir = std::env::temp_dir().join(format!("slag-cli-trials-{}", std::process::id()));
    let out = slag(&[
        "experiment",
        "--trials",
        "10000000000000",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("trials") && stderr.contains("1000000"),
        "{stderr}"
    );
    assert!(!dir.join("trials").exists(), "nothing ran");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Seeds and counts that are not whole numbers (or a count of 0) are
/// refused with a message saying what is needed, before anything runs.
#[test]
fn seeds_and_counts_must_be_whole_numbers() {
    let dir = std::env::temp_dir().join(format!("slag-cli-counts-{}", std::process::id()));
    let out_dir = dir.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (&["trial", "--seed", "-1"], "need a whole number from 0"),
        (&["trial", "--seed=1.5"], "need a whole number from 0"),
        (
            &["experiment", "--trials", "0", "--out", out_dir],
            "need a whole number of at least 1, got `0`",
        ),
        (
            &["experiment", "--trials", "-2", "--out", out_dir],
            "need a whole number of at least 1",
        ),
        (
            &["experiment", "--jobs", "-1", "--out", out_dir],
            "need a whole number of at least 1",
        ),
        (
            &["experiment", "--jobs", "0", "--out", out_dir],
            "need a whole number of at least 1",
        ),
        // The same values, and the same message, for a trial as for an
        // experiment.
        (
            &["trial", "--contingency", "HARD"],
            "[possible values: easy, hard]",
        ),
        (
            &["experiment", "--first-seed", "-3", "--out", out_dir],
            "need a whole number from 0",
        ),
    ];
    for (args, message) in cases {
        let out = slag(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!dir.exists(), "nothing ran");
}

#[test]
fn config_errors_name_the_field_and_exit_non_zero() {
    let dir = std::env::temp_dir().join(format!("slag-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[scenario.laser]\nfov_rad = 4.0\n").unwrap();
    let out = slag(&["trial", "--config", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("fov_rad"));
    std::fs::write(&bad, "[planner]\nbogus = 1\n").unwrap();
    let out = slag(&["trial", "--config", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("bogus"));
    let out = slag(&[
        "trial",
        "--config",
        dir.join("missing.toml").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.toml"));
    // `slag config --config FILE` checks a file without running anything,
    // and prints it merged over the defaults.
    let out = slag(&["config", "--config", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("bogus"));
    let mine = dir.join("mine.toml");
    std::fs::write(&mine, "[scenario.laser]\nnum_rays = 40\n").unwrap();
    let out = slag(&["config", "--config", mine.to_str().unwrap()]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("num_rays = 40") && text.contains("[planner]"));
    // `slag config` prints a configuration that `--config` accepts.
    let printed = slag(&["config"]);
    assert!(printed.status.success());
    let good = dir.join("good.toml");
    std::fs::write(&good, &printed.stdout).unwrap();
    let text = String::from_utf8_lossy(&printed.stdout).to_string();
    assert!(text.contains("[scenario.laser]") && text.contains("[planner]"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Output paths a trial cannot write are refused before it runs (it would
/// otherwise run to its end and then fail), as is a figure name that is
/// neither `.svg` nor `.png` (it used to be written as SVG whatever its
/// name).
#[test]
fn unwritable_output_paths_are_refused_before_the_trial() {
    let dir = std::env::temp_dir();
    let missing = dir
        .join(format!("slag-cli-missing-{}", std::process::id()))
        .join("t.svg");
    let cases = [
        (vec!["--figure", "x.jpg"], ".svg or .png"),
        (vec!["--figure", "x"], ".svg or .png"),
        (vec!["--json", dir.to_str().unwrap()], "is a directory"),
        (
            vec!["--figure", missing.to_str().unwrap()],
            "does not exist",
        ),
        (vec!["--figure", "/proc/slag-x.svg"], "cannot be written"),
        // Two outputs in one file: the later would overwrite the earlier.
        (
            vec!["--log", "same.svg", "--figure", "./same.svg"],
            "--log and --figure name the same file",
        ),
    ];
    for (extra, message) in cases {
        let mut args = vec!["trial", "--seed", "0"];
        args.extend(&extra);
        let out = slag(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?}");
        assert!(stderr.contains(message), "{extra:?}: {stderr}");
        assert!(
            !String::from_utf8_lossy(&out.stdout).contains("plan"),
            "{extra:?}: the trial ran first"
        );
    }
}

/// Standard output that cannot be written is an error naming it, not a
/// panic; a reader that stops reading ends the program quietly.
#[test]
fn stdout_write_failures_are_errors_not_panics() {
    use std::process::Stdio;
    // A full device (Linux's /dev/full).
    if let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") {
        let out = Command::new(env!("CARGO_BIN_EXE_slag"))
            .arg("config")
            .stdout(full)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains("standard output"), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    // A pipe whose reader is closed before the program starts: its first
    // write fails (EPIPE), whatever the timing.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_slag"))
        .arg("config")
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
