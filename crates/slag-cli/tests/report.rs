//! What `slag` writes for people to look at: the MCAP log of a trial (read
//! back with the mcap crate, also after being cut off), the trial figure,
//! the experiment's Figure 3 and the commented configuration.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use slag_sim::report::read_messages_lenient;

fn slag(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_slag"))
        .args(args)
        .output()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slag-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A configuration whose trials stop after 60 filter updates (a debug
/// build runs one in about a second).
fn short_config(dir: &Path) -> PathBuf {
    let path = dir.join("short.toml");
    std::fs::write(&path, "[planner.controller]\nmax_updates = 60\n").unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The messages of an MCAP file read linearly with mcap's own reader, up to
/// the first error: `(topic, log_time, data)`, and whether it ended in one.
fn read_lenient(bytes: &[u8]) -> (Vec<(String, u64, Vec<u8>)>, bool) {
    let options = mcap::read::Options::IgnoreEndMagic.into();
    let Ok(stream) = mcap::MessageStream::new_with_options(bytes, options) else {
        return (Vec::new(), true);
    };
    let mut out = Vec::new();
    for m in stream {
        match m {
            Ok(m) => out.push((m.channel.topic.clone(), m.log_time, m.data.into_owned())),
            Err(_) => return (out, true),
        }
    }
    (out, false)
}

#[test]
fn a_logged_trial_reads_back_with_its_channels_and_counts() {
    let dir = scratch("log");
    let config = short_config(&dir);
    let (json, log, figure) = (
        dir.join("trial.json"),
        dir.join("trial.mcap"),
        dir.join("trial.svg"),
    );
    // `slag trial --contingency hard --seed 1 --config … OUTPUTS`.
    let trial = |outputs: &[&str]| {
        let mut args = vec![
            "trial",
            "--contingency",
            "hard",
            "--seed",
            "1",
            "--config",
            s(&config),
        ];
        args.extend(outputs);
        slag(&args)
    };
    let out = trial(&["--json", s(&json), "--log", s(&log), "--figure", s(&figure)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let result: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // Each plan's line and the summary on standard output, as the plans
    // ended; with `--json -` the JSON alone there, and the lines on
    // standard error.
    let stdout = String::from_utf8_lossy(&out.stdout);
    let plan_lines = stdout.lines().filter(|l| l.starts_with("plan ")).count();
    assert_eq!(
        plan_lines,
        result["plans"].as_array().unwrap().len(),
        "{stdout}"
    );
    let piped = trial(&["--json", "-"]);
    assert!(piped.status.success());
    let streamed: Value = serde_json::from_slice(&piped.stdout).unwrap();
    assert_eq!(streamed["trace"], result["trace"]);
    let stderr = String::from_utf8_lossy(&piped.stderr);
    assert!(stderr.contains("hard seed 1: final error"), "{stderr}");
    assert!(!Path::new("-").exists(), "a file named -");
    let trace = result["trace"].as_array().unwrap();
    let plans = result["plans"].as_array().unwrap();
    let (n, p) = (trace.len(), plans.len());
    assert!(n > 1 && p >= 1);

    // The whole file, strictly: every channel, JSON everywhere.
    let bytes = std::fs::read(&log).unwrap();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut schemas: BTreeMap<String, String> = BTreeMap::new();
    let mut scan_times = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        serde_json::from_slice::<Value>(&schema.data).unwrap();
        schemas.insert(topic.clone(), schema.name.clone());
        let data: Value = serde_json::from_slice(&m.data).unwrap();
        if topic == "/scan" {
            assert_eq!(data["ranges"].as_array().unwrap().len(), 60);
            scan_times.push(m.log_time);
        }
        *counts.entry(topic).or_default() += 1;
    }
    let expected: BTreeMap<String, usize> = [
        ("/tf", 2 * n), // world → paddle, paddle → laser
        ("/scan", n),
        ("/truth", n),
        ("/estimate", n),
        ("/belief", n),
        ("/plan", p),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    assert_eq!(counts, expected);
    assert_eq!(schemas["/tf"], "foxglove.FrameTransform");
    assert_eq!(schemas["/scan"], "foxglove.LaserScan");
    for t in ["/truth", "/estimate", "/plan"] {
        assert_eq!(schemas[t], "foxglove.SceneUpdate");
    }
    // Stamped in simulated time: one control step (0.1 s) per update.
    let want: Vec<u64> = (0..n as u64).map(|k| k * 100_000_000).collect();
    assert_eq!(scan_times, want);
    // A finished log is indexed: its summary counts the same messages.
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let stats = summary.stats.unwrap();
    assert_eq!(stats.message_count as usize, 6 * n + p);

    // Cut off anywhere, it still yields its messages up to the cut, in
    // order, and more the later the cut.
    let (all, damaged) = read_lenient(&bytes);
    assert!(!damaged && all.len() == 6 * n + p);
    let mut before = 0;
    for k in 1..=20 {
        let cut = bytes.len() * k / 21;
        let (got, _) = read_lenient(&bytes[..cut]);
        assert!(got.len() >= before, "fewer messages from a later cut");
        assert_eq!(got[..], all[..got.len()], "not a prefix of the log");
        before = got.len();
    }
    assert!(
        before > (6 * n + p) * 3 / 4,
        "the last cut kept only {before}"
    );
    // Cutting just the footer off loses no message.
    let (got, _) = read_lenient(&bytes[..bytes.len() - 1]);
    assert_eq!(got.len(), 6 * n + p);

    // The figure: well-formed SVG with one paddle path, a planned path per
    // plan, two hypothesis boxes per plan and a marker per push.
    let text = std::fs::read_to_string(&figure).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let count = |tag: &str, class: &str| {
        doc.descendants()
            .filter(|e| e.has_tag_name(tag) && e.attribute("class") == Some(class))
            .count()
    };
    let pushes = result["summary"]["pushes"].as_u64().unwrap() as usize;
    assert_eq!(count("polyline", "paddle-path"), 1);
    assert_eq!(count("polyline", "plan-path"), p);
    assert_eq!(count("polygon", "hypothesis-box"), 2 * p);
    assert_eq!(count("polygon", "true-box"), 2);
    assert_eq!(count("circle", "push"), pushes);
    assert!(count("line", "ray") > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A child process killed (and reaped) when dropped, also when a test fails.
struct Reaped(Child);
impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn a_trial_killed_mid_run_leaves_a_log_of_its_first_messages() {
    let dir = scratch("killed");
    // 150 filter updates: about 3 s in a debug build.
    let config = dir.join("mid.toml");
    std::fs::write(&config, "[planner.controller]\nmax_updates = 150\n").unwrap();
    let (cut, full) = (dir.join("cut.mcap"), dir.join("full.mcap"));
    let args = |log: &Path| {
        [
            "trial",
            "--contingency",
            "hard",
            "--seed",
            "1",
            "--config",
            s(&config),
            "--log",
        ]
        .into_iter()
        .map(String::from)
        .chain([s(log).to_string()])
        .collect::<Vec<_>>()
    };
    let mut child = Reaped(
        Command::new(env!("CARGO_BIN_EXE_slag"))
            .args(args(&cut))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    // Wait for the first few updates (6 messages each) to be on disk.
    let started = Instant::now();
    let mut size = 0;
    let seen = loop {
        assert!(
            child.0.try_wait().unwrap().is_none(),
            "the trial ended before it could be killed"
        );
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no log written"
        );
        let now = std::fs::metadata(&cut).map_or(0, |m| m.len());
        if now > size {
            size = now;
            let read = read_messages_lenient(&std::fs::read(&cut).unwrap());
            if read.messages.len() >= 6 * 4 {
                break read.messages.len();
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    child.0.kill().unwrap();
    let status = child.0.wait().unwrap();
    assert!(!status.success(), "killed, yet {status}");
    drop(child);

    let out = Command::new(env!("CARGO_BIN_EXE_slag"))
        .args(args(&full))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let whole = read_messages_lenient(&std::fs::read(&full).unwrap());
    assert_eq!(whole.error, None);
    let killed = read_messages_lenient(&std::fs::read(&cut).unwrap());
    let n = killed.messages.len();
    assert!(
        n >= seen,
        "{n} messages read back, {seen} seen before the kill"
    );
    assert!(
        n < whole.messages.len(),
        "the killed log is complete: {n} messages"
    );
    assert!(
        killed.messages[..] == whole.messages[..n],
        "not a prefix of the complete run's log"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_experiment_draws_figure_3_and_keeps_its_lines_apart() {
    let dir = scratch("experiment");
    let config = short_config(&dir);
    let out_dir = dir.join("out");
    // `slag experiment --trials N --contingency C --config … --out …`.
    let experiment = |trials: &str, contingency: &str| {
        slag(&[
            "experiment",
            "--trials",
            trials,
            "--contingency",
            contingency,
            "--jobs",
            "2",
            "--config",
            s(&config),
            "--out",
            s(&out_dir),
        ])
    };
    let out = experiment("2", "both");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // One whole line per trial on stderr, nothing between them.
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 4, "{stderr}");
    assert!(lines.iter().all(
        |l| (l.starts_with("easy seed ") || l.starts_with("hard seed "))
            && l.contains("final error")
    ));

    let svg = std::fs::read_to_string(out_dir.join("figure3.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let count = |tag: &str, class: &str| {
        doc.descendants()
            .filter(|e| e.has_tag_name(tag) && e.attribute("class") == Some(class))
            .count()
    };
    assert_eq!(count("polyline", "trial"), 4);
    assert_eq!(count("path", "termination"), 4);
    assert_eq!(count("rect", "frame"), 2, "easy and hard side by side");
    let png = std::fs::read(out_dir.join("figure3.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // IHDR: twice the SVG's 980 × 420 px.
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    assert_eq!((be(&png[16..20]), be(&png[20..24])), (1960, 840));

    // The paper's claims, checked against these trials, printed and kept.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    let claims = summary["paper_claims"].as_array().unwrap();
    assert_eq!(claims.len(), 5, "{claims:?}");
    let all_easy_succeed = summary["contingencies"]["easy"]["trials"]
        .as_array()
        .unwrap()
        .iter()
        .all(|t| t["success"] == true);
    assert_eq!(claims[0]["holds"], all_easy_succeed);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("the paper's claims:"), "{stdout}");
    assert!(
        stdout.contains("every hard trial ends within 2 cm"),
        "{stdout}"
    );
    // Run again, it finds every trial finished, and says so.
    let again = experiment("2", "both");
    let stdout = String::from_utf8_lossy(&again.stdout);
    assert!(
        stdout.contains("4 trials (4 finished earlier, 0 run now)"),
        "{stdout}"
    );
    // A run of fewer seeds summarises those, and says the others are there.
    let fewer = experiment("1", "easy");
    let stdout = String::from_utf8_lossy(&fewer.stdout);
    assert!(
        stdout.contains("also holds 3 finished trials of other seeds or contingencies"),
        "{stdout}"
    );
    // Its config.toml re-runs one of its trials: the same summary.
    let json = dir.join("hard-1.json");
    let rerun = slag(&[
        "trial",
        "--contingency",
        "hard",
        "--seed",
        "1",
        "--config",
        s(&out_dir.join("config.toml")),
        "--json",
        s(&json),
    ]);
    assert!(
        rerun.status.success(),
        "{}",
        String::from_utf8_lossy(&rerun.stderr)
    );
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let kept: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("trials").join("hard-1.json")).unwrap(),
    )
    .unwrap();
    let without_wall = |v: &serde_json::Value| {
        let mut v = v.clone();
        v.as_object_mut().map(|o| o.remove("wall"));
        v
    };
    assert_eq!(without_wall(&again["summary"]), without_wall(&kept));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_printed_configuration_comments_every_key() {
    let out = slag(&["config"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    let mut keys = 0;
    for (i, line) in lines.iter().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        keys += 1;
        assert!(
            i > 0 && lines[i - 1].trim_start().starts_with('#'),
            "no comment above `{line}`"
        );
    }
    assert!(keys > 100, "only {keys} keys and tables");
    assert!(text.contains("(paper)") && text.contains("(choice)"));
}
