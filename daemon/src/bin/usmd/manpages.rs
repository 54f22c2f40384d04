//! Keeps dist/man/usmd*.1 equal to what clap_mangen makes of usmd's command
//! line (the .deb ships those pages). After a CLI change:
//! `USM_UPDATE_GENERATED=1 cargo test -p usmd --bin usmd manpages`.

use std::path::Path;

use clap::CommandFactory;

#[test]
fn man_pages_are_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../dist/man");
    let out = std::env::temp_dir().join(format!("usmd-man-{}", std::process::id()));
    std::fs::create_dir_all(&out).expect("temp dir");
    clap_mangen::generate_to(crate::cli::Cli::command(), &out).expect("render man pages");
    let mut wanted = Vec::new();
    for entry in std::fs::read_dir(&out).expect("rendered pages") {
        let path = entry.expect("entry").path();
        let name = path
            .file_name()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        wanted.push((name, std::fs::read(&path).expect("page")));
    }
    std::fs::remove_dir_all(&out).expect("remove temp dir");

    let ours = |name: &str| name == "usmd.1" || name.starts_with("usmd-");
    let present: Vec<String> = std::fs::read_dir(&dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter(|name| ours(name))
                .collect()
        })
        .unwrap_or_default();
    if std::env::var_os("USM_UPDATE_GENERATED").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(&dir).expect("dist/man");
        for stale in present
            .iter()
            .filter(|p| !wanted.iter().any(|(n, _)| n == *p))
        {
            std::fs::remove_file(dir.join(stale)).expect("remove stale page");
        }
        for (name, bytes) in &wanted {
            std::fs::write(dir.join(name), bytes).expect("write page");
        }
        return;
    }
    let hint =
        "run `USM_UPDATE_GENERATED=1 cargo test -p usmd --bin usmd manpages` and commit dist/man";
    for (name, bytes) in &wanted {
        let committed = std::fs::read(dir.join(name)).unwrap_or_default();
        assert!(
            committed == *bytes,
            "dist/man/{name} is out of date: {hint}"
        );
    }
    for name in &present {
        assert!(
            wanted.iter().any(|(n, _)| n == name),
            "dist/man/{name} is no longer generated: {hint}"
        );
    }
}
