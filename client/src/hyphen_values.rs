//! The command line's values: an option that takes a number takes a
//! leading minus as its value, so that a negative one is refused in the
//! value's words rather than taken for a flag.

use clap::CommandFactory;

/// Every option that takes a number (a count, a rate, a duration, a
/// frequency, a position) takes a leading minus as its value, so that
/// `--timeout -1s` is refused in the value's own words, not as "unexpected
/// argument '-1'". The rest take names, paths and words.
#[test]
fn number_options_take_a_minus_as_a_value() {
    const WORDS: [&str; 14] = [
        "instance",
        "connect",
        "zenoh_config",
        "host",
        "method",
        "shape",
        "points",
        "bind",
        "file",
        "set",
        "output",
        "input",
        "shell",
        "help",
    ];
    fn walk(command: &clap::Command, path: String, found: &mut Vec<String>) {
        for arg in command.get_arguments() {
            let words = WORDS.contains(&arg.get_id().as_str());
            if arg.get_action().takes_values()
                && !words
                && !arg.is_allow_hyphen_values_set()
                && !arg.is_allow_negative_numbers_set()
            {
                found.push(format!("{path} {}", arg.get_id()));
            }
        }
        for sub in command.get_subcommands() {
            walk(sub, format!("{path} {}", sub.get_name()), found);
        }
    }
    let mut command = crate::Cli::command();
    command.build();
    let mut found = Vec::new();
    walk(&command, "usmctl".into(), &mut found);
    assert!(found.is_empty(), "take '-1' for a flag: {found:?}");
}
