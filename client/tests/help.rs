//! The binary's own help lists every subcommand an operator needs.

#[test]
fn help_lists_the_subcommands() {
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_usmctl"))
        .arg("--help")
        .output()
        .expect("run usmctl");
    assert!(output.status.success());
    let text = String::from_utf8_lossy(&output.stdout);
    for subcommand in ["setpoint", "status", "watch", "enable", "disable"] {
        assert!(
            text.contains(subcommand),
            "{subcommand} missing from:\n{text}"
        );
    }
}
