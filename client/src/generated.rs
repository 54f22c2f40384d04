//! Keeps dist/man/usmctl*.1 and dist/completions/ equal to what clap makes of
//! usmctl's command line (the .deb ships those files). After a CLI change:
//! `USM_UPDATE_GENERATED=1 cargo test -p usmctl generated`.

use std::path::{Path, PathBuf};

use clap::CommandFactory;

use crate::cmd::completions::{Shell, script};

const UPDATE: &str = "USM_UPDATE_GENERATED";

fn dist(sub: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../dist")
        .join(sub)
}

/// Compares the files of `dir` that `ours` selects with `wanted`, or with
/// USM_UPDATE_GENERATED=1 rewrites them (and removes stale ones).
fn check(dir: &Path, ours: impl Fn(&str) -> bool, wanted: Vec<(String, Vec<u8>)>) {
    let update = std::env::var_os(UPDATE).is_some_and(|v| v == "1");
    let present: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter(|name| ours(name))
                .collect()
        })
        .unwrap_or_default();
    if update {
        std::fs::create_dir_all(dir).expect("dist directory");
        for stale in present
            .iter()
            .filter(|p| !wanted.iter().any(|(n, _)| n == *p))
        {
            std::fs::remove_file(dir.join(stale)).expect("remove stale file");
        }
        for (name, bytes) in &wanted {
            std::fs::write(dir.join(name), bytes).expect("write generated file");
        }
        return;
    }
    let hint = format!("run `{UPDATE}=1 cargo test -p usmctl generated` and commit dist/");
    for (name, bytes) in &wanted {
        let path = dir.join(name);
        let committed = std::fs::read(&path).unwrap_or_default();
        assert!(
            committed == *bytes,
            "{} is out of date: {hint}",
            path.display()
        );
    }
    for name in &present {
        assert!(
            wanted.iter().any(|(n, _)| n == name),
            "{name} in {} is no longer generated: {hint}",
            dir.display()
        );
    }
}

#[test]
fn man_pages_are_current() {
    let out = std::env::temp_dir().join(format!("usmctl-man-{}", std::process::id()));
    std::fs::create_dir_all(&out).expect("temp dir");
    clap_mangen::generate_to(crate::Cli::command(), &out).expect("render man pages");
    let mut pages = Vec::new();
    for entry in std::fs::read_dir(&out).expect("rendered pages") {
        let path = entry.expect("entry").path();
        let name = path
            .file_name()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        pages.push((name, std::fs::read(&path).expect("page")));
    }
    std::fs::remove_dir_all(&out).expect("remove temp dir");
    let ours = |name: &str| name == "usmctl.1" || name.starts_with("usmctl-");
    check(&dist("man"), ours, pages);
}

#[test]
fn completions_are_current() {
    let scripts = vec![
        ("usmctl.bash".to_string(), script(Shell::Bash)),
        ("_usmctl".to_string(), script(Shell::Zsh)),
        ("usmctl.fish".to_string(), script(Shell::Fish)),
    ];
    check(&dist("completions"), |_| true, scripts);
}
