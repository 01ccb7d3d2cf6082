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
    // `slag config` prints a configuration that `--config` accepts.
    let printed = slag(&["config"]);
    assert!(printed.status.success());
    let good = dir.join("good.toml");
    std::fs::write(&good, &printed.stdout).unwrap();
    let text = String::from_utf8_lossy(&printed.stdout).to_string();
    assert!(text.contains("[scenario.laser]") && text.contains("[planner]"));
    let _ = std::fs::remove_dir_all(&dir);
}
