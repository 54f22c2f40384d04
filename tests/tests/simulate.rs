//! `usmd simulate` and `usmd reproduce` as a user runs them.

use serde_json::Value;
use usm_tests::{stderr, stdout, usmd};

fn json_of(args: &[&str]) -> Value {
    let output = usmd(args);
    assert!(output.status.success(), "{args:?}: {}", stderr(&output));
    serde_json::from_slice(&output.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {}", stdout(&output)))
}

#[test]
fn the_paper_step_ends_on_target_with_kp_3_and_short_with_kp_2() {
    let three = json_of(&[
        "simulate", "--from", "0.72deg", "--to", "36deg", "--kp", "3", "--json",
    ]);
    assert_eq!(three["final_error_counts"], 0, "{three}");
    assert_eq!(three["overshoot_counts"], 0, "{three}");
    for key in ["response_time_s", "rise_time_s", "ticks"] {
        assert!(three[key].is_number(), "{key} missing: {three}");
    }
    // The paper's controller (no dead-zone learning) stalls with Kp = 2;
    // the default, which learns the dead-zone, does not.
    let two = json_of(&[
        "simulate",
        "--from",
        "0.72deg",
        "--to",
        "36deg",
        "--kp",
        "2",
        "--dead-zone-learning",
        "off",
        "--braking",
        "off",
        "--json",
    ]);
    assert_ne!(two["final_error_counts"], 0, "{two}");
    let learning = json_of(&[
        "simulate", "--from", "0.72deg", "--to", "36deg", "--kp", "2", "--json",
    ]);
    assert_eq!(learning["final_error_counts"], 0, "{learning}");
}

#[test]
fn simulate_is_deterministic() {
    let args = [
        "simulate",
        "--to",
        "20deg",
        "--plant-noise",
        "0.5",
        "--seed",
        "3",
        "--n",
        "3",
        "--json",
    ];
    let first = usmd(&args);
    let second = usmd(&args);
    assert!(first.status.success(), "{}", stderr(&first));
    assert_eq!(first.stdout, second.stdout);
}

#[test]
fn simulate_writes_every_tick_to_csv() {
    let path = std::env::temp_dir().join(format!("usm-simulate-{}.csv", std::process::id()));
    let path_text = path.display().to_string();
    let output = usmd(&["simulate", "--duration", "0.5s", "--csv", &path_text]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    let mut lines = text.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("tick,time_s,setpoint_counts,position_counts")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 488, "0.5 s is 488 ticks of 1.024 ms");
    assert!(
        rows.last().unwrap().split(',').nth(3) == Some("1000"),
        "{}",
        rows.last().unwrap()
    );
}

#[test]
fn reproduce_table2_json_has_the_eleven_rows() {
    let table = json_of(&["reproduce", "table2", "--json"]);
    let rows = table["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 11);
    for row in rows {
        for key in ["n", "m", "d", "paper_s", "response_time_s"] {
            assert!(row[key].is_number(), "{key} missing in {row}");
        }
    }
}

#[test]
fn bad_simulate_input_is_a_one_line_error() {
    for (args, expected) in [
        (vec!["simulate", "--to", "36"], "has no unit"),
        (vec!["simulate", "--n", "9"], "n = 9 is not accepted"),
        (
            vec!["simulate", "--plant-dead-zone", "-1"],
            "dead_zone_deg = -1 is not accepted",
        ),
        (vec!["simulate", "--duration", "soon"], "is not a duration"),
        (vec!["simulate", "--kp", "nan"], "kp = NaN is not accepted"),
        (
            vec!["simulate", "--plant-thermal", "maybe"],
            "possible values: on, off",
        ),
        (vec!["reproduce", "table3"], "unrecognized subcommand"),
    ] {
        let output = usmd(&args);
        assert!(!output.status.success(), "{args:?} succeeded");
        let error = stderr(&output);
        assert!(error.contains(expected), "{args:?}: {error}");
        assert_eq!(error.trim().lines().count(), 1, "{args:?}: {error}");
    }
}

#[test]
fn simulate_runs_a_profiled_move_and_a_wave_with_their_figures() {
    let moved = json_of(&[
        "simulate",
        "--move",
        "--from",
        "0deg",
        "--to",
        "36deg",
        "--velocity",
        "50deg/s",
        "--acceleration",
        "500deg/s2",
        "--json",
    ]);
    assert_eq!(moved["final_error_counts"], 0, "{moved}");
    assert_eq!(moved["overshoot_counts"], 0, "{moved}");
    let profile = moved["profile_duration_s"].as_f64().unwrap();
    let move_time = moved["move_time_s"].as_f64().unwrap();
    assert!((move_time / profile - 1.0).abs() <= 0.02, "{moved}");
    assert!(
        moved["peak_speed_deg_per_s"].as_f64().unwrap() <= 51.0,
        "{moved}"
    );
    assert!(
        moved["on_target_after_profile_s"].as_f64().unwrap() <= 0.03,
        "{moved}"
    );

    let tracked = json_of(&[
        "simulate",
        "--track",
        "sine",
        "--amplitude",
        "10deg",
        "--frequency",
        "1hz",
        "--duration",
        "5s",
        "--json",
    ]);
    let rms = tracked["tracking_rms_counts"].as_f64().unwrap();
    assert!(rms > 0.0 && rms <= 2.0, "{tracked}");
    assert!(
        tracked["tracking_max_counts"].as_f64().unwrap() <= 6.0,
        "{tracked}"
    );
    assert_eq!(tracked["wave"]["shape"], "sine", "{tracked}");

    for (args, words) in [
        (
            vec!["simulate", "--move", "--velocity", "500deg/s"],
            "above [motion] max_velocity_deg_per_s",
        ),
        (
            vec!["simulate", "--velocity", "5deg/s"],
            "required arguments were not provided: --move",
        ),
        (
            vec!["simulate", "--track", "sine", "--frequency", "1"],
            "use a number and Hz",
        ),
        (
            vec!["simulate", "--move", "--track", "sine"],
            "cannot be used with",
        ),
    ] {
        let output = usmd(&args);
        assert!(!output.status.success(), "{args:?} was accepted");
        let error = stderr(&output);
        assert!(error.contains(words), "{args:?}: {error}");
        assert_eq!(error.trim().lines().count(), 1, "{args:?}: {error}");
    }
}

#[test]
fn reproduce_tracking_beats_the_pid_baseline_on_the_sine() {
    let report = json_of(&["reproduce", "tracking", "--json"]);
    let rows = report["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 20, "4 amplitudes × 5 frequencies");
    let row = rows
        .iter()
        .find(|r| r["amplitude_deg"] == 10.0 && r["frequency_hz"] == 1.0)
        .expect("10° at 1 Hz is in the grid");
    let ours = row["self_tuning"]["rms_counts"].as_f64().unwrap();
    let pid = row["pid"]["rms_counts"].as_f64().unwrap();
    let paper = row["paper"]["rms_counts"].as_f64().unwrap();
    assert!(ours <= 2.0 && 2.0 * ours <= pid && pid <= paper, "{row}");
}

#[test]
fn reproduce_family_lists_every_motor_and_a_summary() {
    let output = usmd(&["reproduce", "family", "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let report: serde_json::Value = serde_json::from_str(&stdout(&output)).expect("one JSON line");
    let members = report["members"].as_array().expect("members");
    assert!(members.len() >= 30, "{} motors", members.len());
    assert!(members[0]["member"]["motor"]["lag_ms"].is_number());
    for controller in ["default", "pid", "paper"] {
        let tally = &report["summary"][controller];
        assert!(tally["all"].as_u64().is_some(), "{report}");
        let by_load = &tally["overshoot_by_load"];
        let moves = by_load["aided"]["moves"].as_u64().unwrap()
            + by_load["others"]["moves"].as_u64().unwrap();
        assert_eq!(moves, 7 * members.len() as u64, "{by_load}");
    }
    let text = usmd(&["reproduce", "family"]);
    let lines = stdout(&text);
    assert!(
        lines
            .lines()
            .any(|l| l.starts_with("default") && l.contains("all targets")),
        "{lines}"
    );
    assert!(
        lines
            .lines()
            .any(|l| l.starts_with("default") && l.contains("a load helps")),
        "{lines}"
    );
    let bad = usmd(&["reproduce", "family", "--seed", "many"]);
    assert!(!bad.status.success());
    assert!(stderr(&bad).contains("--seed"), "{}", stderr(&bad));
}

#[test]
fn reproduce_family_runs_from_where_inside_the_count_it_is_told_and_from_every_start() {
    let json = |args: &[&str]| -> serde_json::Value {
        let output = usmd(args);
        assert!(output.status.success(), "{args:?}: {}", stderr(&output));
        serde_json::from_str(&stdout(&output)).expect("one JSON line")
    };
    let starts = json(&["reproduce", "family", "--every-start", "--json"]);
    let fractions: Vec<f64> = starts["start_fractions_of_count"]
        .as_array()
        .expect("the starts")
        .iter()
        .map(|f| f.as_f64().unwrap())
        .collect();
    assert_eq!(fractions, [0.1, 0.3, 0.5, 0.7, 0.9]);
    let motors = starts["motors"].as_u64().unwrap();
    let mid = json(&["reproduce", "family", "--json"]);
    let low = json(&["reproduce", "family", "--start-fraction", "0.1", "--json"]);
    assert_eq!(mid["start_fraction_of_count"], 0.5);
    assert_eq!(low["start_fraction_of_count"], 0.1);
    for member in low["members"].as_array().unwrap() {
        assert_eq!(member["member"]["motor"]["initial_fraction_of_count"], 0.1);
    }
    for controller in ["default", "pid", "paper"] {
        let tally = &starts[controller];
        let by_start: Vec<u64> = tally["all_by_start"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_u64().unwrap())
            .collect();
        assert_eq!(by_start.len(), 5, "{tally}");
        // The mid-count start and the one from 0.1 are the single runs'.
        assert_eq!(
            by_start[2], mid["summary"][controller]["all"],
            "{controller}"
        );
        assert_eq!(
            by_start[0], low["summary"][controller]["all"],
            "{controller}"
        );
        // The overshoots apart by load, summed over the five starts: every
        // move of every start counted once, the single runs' among them.
        let summed = &tally["overshoot_by_load"];
        let side = |report: &serde_json::Value, side: &str, what: &str| {
            report[side][what].as_u64().unwrap()
        };
        let moves = side(summed, "aided", "moves") + side(summed, "others", "moves");
        assert_eq!(moves, 5 * 7 * motors, "{summed}");
        for single in [&mid, &low] {
            let by_load = &single["summary"][controller]["overshoot_by_load"];
            for way in ["aided", "others"] {
                assert_eq!(5 * side(by_load, way, "moves"), side(summed, way, "moves"));
                assert!(side(by_load, way, "missed") <= side(summed, way, "missed"));
            }
        }
        let every = tally["all_from_every_start"].as_u64().unwrap();
        let missing = tally["missing"].as_array().unwrap().len() as u64;
        assert_eq!(every + missing, motors, "{tally}");
        assert!(by_start.iter().all(|&n| every <= n), "{tally}");
    }
    let text = stdout(&usmd(&["reproduce", "family", "--every-start"]));
    assert!(
        text.lines()
            .any(|l| l.starts_with("default") && l.contains("from every start")),
        "{text}"
    );
    for (bad, words) in [
        (
            &["--start-fraction", "1"][..],
            "'1' is not a fraction of a count in [0, 1)",
        ),
        (&["--start-fraction", "-0.2"][..], "in [0, 1)"),
        (
            &["--every-start", "--start-fraction", "0.3"][..],
            "cannot be used with",
        ),
    ] {
        let output = usmd(&[&["reproduce", "family"][..], bad].concat());
        assert!(!output.status.success(), "{bad:?}");
        assert!(
            stderr(&output).contains(words),
            "{bad:?}: {}",
            stderr(&output)
        );
        assert_eq!(
            stderr(&output).trim().lines().count(),
            1,
            "{}",
            stderr(&output)
        );
    }
}

/// The text of every `<text>` element of an SVG, in order.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|element| {
            let (_, rest) = element.split_once('>')?;
            let (text, _) = rest.split_once("</text>")?;
            Some(
                text.trim()
                    .replace("&lt;", "<")
                    .replace("&gt;", ">")
                    .replace("&amp;", "&"),
            )
        })
        .collect()
}

#[test]
fn reproduce_family_out_writes_the_json_and_heat_maps_naming_every_motor() {
    let dir = std::env::temp_dir()
        .join(format!("usm-family-out-{}", std::process::id()))
        .join("not-yet-made");
    let dir_text = dir.display().to_string();
    let printed = usmd(&["reproduce", "family", "--json"]);
    assert!(printed.status.success(), "{}", stderr(&printed));
    let written = usmd(&["reproduce", "family", "--json", "--out", &dir_text]);
    assert!(written.status.success(), "{}", stderr(&written));
    assert_eq!(stdout(&written), stdout(&printed), "--out changed stdout");
    let json = std::fs::read_to_string(dir.join("family.json")).unwrap();
    assert_eq!(json, stdout(&printed), "family.json is not --json's output");

    let svg = std::fs::read_to_string(dir.join("family-settle.svg")).unwrap();
    let texts = svg_texts(&svg);
    let members = usmd::reproduce::family::members(usmd::reproduce::family::FAMILY_SEED);
    for member in &members {
        let row = usmd::reproduce::family_figures::row_labels(member);
        assert!(
            texts.windows(row.len()).any(|w| w == row.as_slice()),
            "motor {} ({}) is not a row of the SVG: {row:?}",
            member.index,
            member.label
        );
    }
    for name in [
        "family-settle.png",
        "family-overshoot.svg",
        "family-overshoot.png",
    ] {
        let bytes = std::fs::metadata(dir.join(name)).unwrap().len();
        assert!(bytes > 10_000, "{name} is nearly empty: {bytes} bytes");
    }
    std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
}

#[test]
fn reproduce_family_refuses_an_out_it_cannot_write_in_one_line() {
    let base = std::env::temp_dir().join(format!("usm-family-bad-{}", std::process::id()));
    std::fs::create_dir_all(&base).unwrap();
    let file = base.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    // A directory where family.json should go: refused after the run.
    let taken = base.join("taken");
    std::fs::create_dir_all(taken.join("family.json")).unwrap();
    for (out, words) in [
        (file.join("figures"), "cannot create the directory"),
        (file.clone(), "not a directory"),
        ("/proc/usm-family".into(), "cannot create the directory"),
        (taken, "cannot write"),
    ] {
        let out_text = out.display().to_string();
        let output = usmd(&["reproduce", "family", "--out", &out_text]);
        assert!(!output.status.success(), "--out {out_text} was accepted");
        let error = stderr(&output);
        assert!(
            error.contains("--out") && error.contains(words) && error.contains("give a directory"),
            "--out {out_text}: {error}"
        );
        assert_eq!(error.trim().lines().count(), 1, "--out {out_text}: {error}");
    }
    std::fs::remove_dir_all(&base).unwrap();
}
