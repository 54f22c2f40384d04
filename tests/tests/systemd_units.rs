//! The systemd units: `systemd-analyze verify` has nothing to say about them,
//! `systemd-analyze security` rates each at an exposure of 2.0 or less, the
//! two of usmd stay alike, and the .deb installs what they name.

use usm_tests::units::{self, UnitRoot};

/// Each unit file with the unit name it is analysed as (a template needs an
/// instance).
const UNITS: [(&str, &str); 3] = [
    ("usmd.service", "usmd.service"),
    ("usmd@.service", "usmd@x.service"),
    // docs/remote.md; not in the .deb yet.
    ("usm-gateway.service", "usm-gateway.service"),
];

const MAX_EXPOSURE: f64 = 2.0;

fn root() -> UnitRoot {
    UnitRoot::new(&UNITS.map(|(file, _)| file))
}

#[test]
fn verify_is_silent_on_every_unit() {
    if !units::have_systemd_analyze() {
        return;
    }
    let root = root();
    // --man=no: the man pages the units point to come with the package.
    let mut args = vec!["verify", "--man=no"];
    args.extend(UNITS.map(|(_, name)| name));
    let output = root.analyze(&args);
    let said = format!(
        "{}{}",
        usm_tests::stdout(&output),
        usm_tests::stderr(&output)
    );
    // Unknown keys are only warnings (exit 0), so silence is the test.
    assert!(
        output.status.success() && said.trim().is_empty(),
        "systemd-analyze verify: {:?}\n{said}",
        output.status
    );
}

#[test]
fn security_exposure_is_at_most_two() {
    if !units::have_systemd_analyze() {
        return;
    }
    let root = root();
    for (_, name) in UNITS {
        let output = root.analyze(&["security", "--offline=true", name]);
        let table = usm_tests::stdout(&output);
        assert!(
            output.status.success(),
            "{name}: {}",
            usm_tests::stderr(&output)
        );
        let marker = format!("Overall exposure level for {name}: ");
        let exposure: f64 = table
            .lines()
            .find_map(|line| line.split_once(&marker))
            .and_then(|(_, rest)| rest.split_whitespace().next()?.parse().ok())
            .unwrap_or_else(|| panic!("{name}: no overall exposure in\n{table}"));
        eprintln!("{name}: exposure {exposure}");
        assert!(
            exposure <= MAX_EXPOSURE,
            "{name}: exposure {exposure} > {MAX_EXPOSURE}\n{table}"
        );
    }
}

#[test]
fn the_template_runs_like_the_plain_unit() {
    let plain = units::read("usmd.service");
    let template = units::read("usmd@.service");
    let without_exec = |text: &str| -> Vec<(String, String)> {
        units::directives(text, "Service")
            .into_iter()
            .filter(|(key, _)| key != "ExecStart")
            .collect()
    };
    assert_eq!(without_exec(&plain), without_exec(&template));
    // The same command, with the instance and its own config file.
    let exec = |text: &str| units::value(text, "Service", "ExecStart").expect("ExecStart=");
    assert_eq!(
        exec(&plain)
            .replace("--instance default", "--instance %i")
            .replace("/etc/usmd/usmd.toml", "/etc/usmd/%i.toml"),
        exec(&template)
    );
    assert_eq!(
        units::value(&plain, "Install", "WantedBy"),
        units::value(&template, "Install", "WantedBy")
    );
}

#[test]
fn the_package_installs_what_the_units_name() {
    let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../daemon/Cargo.toml");
    let text = std::fs::read_to_string(&manifest).expect("daemon/Cargo.toml");
    let manifest: toml::Table = toml::from_str(&text).expect("daemon/Cargo.toml parses");
    let deb = &manifest["package"]["metadata"]["deb"];
    let installed: Vec<String> = deb["assets"]
        .as_array()
        .expect("assets")
        .iter()
        .map(|asset| {
            let (source, dest) = (asset[0].as_str().unwrap(), asset[1].as_str().unwrap());
            // "usr/bin/" takes the source's file name.
            let name = source.rsplit('/').next().unwrap();
            let dest = if dest.ends_with('/') {
                format!("{dest}{name}")
            } else {
                dest.to_string()
            };
            format!("/{dest}")
        })
        .collect();
    let plain = units::read("usmd.service");
    let template = units::read("usmd@.service");
    for text in [&plain, &template] {
        let program = units::exec_start_program(text);
        assert!(
            installed.contains(&program),
            "{program} not in {installed:?}"
        );
        let user = units::value(text, "Service", "User").expect("User=");
        assert!(
            units::read("usmd.sysusers")
                .lines()
                .any(|l| l.split_whitespace().take(2).eq(["u", user.as_str()])),
            "sysusers does not create {user}"
        );
    }
    assert!(installed.contains(&"/etc/usmd/usmd.toml".to_string()));
    assert!(
        units::value(&plain, "Service", "ExecStart")
            .is_some_and(|exec| exec.contains("--config /etc/usmd/usmd.toml"))
    );
    // The units live in systemd/, which cargo-deb installs as the units.
    assert_eq!(
        deb["systemd-units"]["unit-scripts"].as_str(),
        Some("../systemd/")
    );
}
