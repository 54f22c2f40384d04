//! The files in `systemd/` as the unit tests read them: a unit's directives
//! section by section, in order, comments dropped, and a throw-away root
//! directory for `systemd-analyze --root=` that holds the units.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository's `systemd/` directory.
pub fn systemd_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests crate sits in the workspace")
        .join("systemd")
}

/// The text of `systemd/<name>`.
pub fn read(name: &str) -> String {
    let path = systemd_dir().join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The `key=value` lines of one section, in file order (no line
/// continuations: the units use none).
pub fn directives(text: &str, section: &str) -> Vec<(String, String)> {
    let header = format!("[{section}]");
    let mut inside = false;
    let mut found = Vec::new();
    for line in text.lines().map(str::trim) {
        if line.starts_with('[') {
            inside = line == header;
        } else if inside
            && !line.starts_with(['#', ';'])
            && let Some((key, value)) = line.split_once('=')
        {
            found.push((key.trim().to_string(), value.trim().to_string()));
        }
    }
    found
}

/// The last value of `key` in `section` (systemd's rule for single values).
pub fn value(text: &str, section: &str, key: &str) -> Option<String> {
    directives(text, section)
        .into_iter()
        .rev()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v)
}

/// The program `ExecStart=` runs, without systemd's `-@:+!` prefixes.
pub fn exec_start_program(text: &str) -> String {
    let line = value(text, "Service", "ExecStart").expect("ExecStart=");
    let program = line.split_whitespace().next().expect("a program");
    program
        .trim_start_matches(['-', '@', ':', '+', '!'])
        .to_string()
}

/// Whether `systemd-analyze` can be run here; says why not otherwise.
pub fn have_systemd_analyze() -> bool {
    let ok = Command::new("systemd-analyze")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("skipped: systemd-analyze not found (the systemd package has it)");
    }
    ok
}

/// A directory laid out like a host with the package installed, as far as
/// `systemd-analyze --root=` looks: the units, a stub for each unit's
/// program, and the targets every service depends on. Nothing is read from
/// the machine's own /etc or unit directories. Removed on drop.
pub struct UnitRoot {
    pub dir: PathBuf,
}

/// Units that a service's default dependencies pull in (only sysinit.target
/// must exist for verify; the others make the tree a plausible host).
const STUB_UNITS: [&str; 7] = [
    "sysinit.target",
    "basic.target",
    "shutdown.target",
    "multi-user.target",
    "local-fs.target",
    "-.slice",
    "system.slice",
];

impl UnitRoot {
    pub fn new(units: &[&str]) -> UnitRoot {
        let dir = std::env::temp_dir().join(crate::unique_instance("unitroot"));
        let unit_dir = dir.join("usr/lib/systemd/system");
        std::fs::create_dir_all(&unit_dir).expect("unit directory");
        for stub in STUB_UNITS {
            std::fs::write(unit_dir.join(stub), "[Unit]\nDescription=stub\n").expect("stub unit");
        }
        for unit in units {
            let text = read(unit);
            std::fs::write(unit_dir.join(unit), &text).expect("copy unit");
            // verify checks that the program exists and is executable; the
            // real one is what the package installs there.
            let program = exec_start_program(&text);
            let stub = dir.join(program.trim_start_matches('/'));
            std::fs::create_dir_all(stub.parent().expect("a directory")).expect("bin directory");
            std::fs::write(&stub, "#!/bin/sh\nexit 0\n").expect("program stub");
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&stub, std::fs::Permissions::from_mode(0o755))
                .expect("chmod stub");
        }
        UnitRoot { dir }
    }

    /// `systemd-analyze --root=<dir> <args…>`, bounded in time.
    pub fn analyze(&self, args: &[&str]) -> Output {
        let mut command = Command::new("systemd-analyze");
        command
            .arg(format!("--root={}", self.dir.display()))
            .args(args)
            // No pager, no colours, no terminal-width truncation.
            .env("SYSTEMD_PAGER", "")
            .env("SYSTEMD_COLORS", "0")
            .env("COLUMNS", "200");
        crate::run_bounded(command)
    }
}

impl Drop for UnitRoot {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
