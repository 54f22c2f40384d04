//! Error words shared by the command-line tools.

/// Folds a rendered clap error into the one line an operator gets: the
/// error with what is accepted (`[possible values: …]`, tips), without the
/// usage block and the "try --help" footer.
pub fn one_line_error(rendered: &str) -> String {
    let line = rendered
        .lines()
        .map(str::trim)
        .filter(|line| !line.is_empty())
        .take_while(|line| !line.starts_with("Usage:") && !line.starts_with("For more information"))
        .collect::<Vec<_>>()
        .join(" ");
    let line = line.strip_prefix("error: ").unwrap_or(&line).to_string();
    if line.is_empty() {
        "bad command line; see --help".to_string()
    } else {
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_clap_errors() {
        let rendered = "error: invalid value 'fpga' for '--backend <KIND>'\n  [possible values: sim]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line_error(rendered),
            "invalid value 'fpga' for '--backend <KIND>' [possible values: sim]"
        );
        let rendered = "error: unexpected argument '--foo' found\n\n  tip: to pass '--foo' as a value, use '-- --foo'\n\nUsage: usmctl status [OPTIONS]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line_error(rendered),
            "unexpected argument '--foo' found tip: to pass '--foo' as a value, use '-- --foo'"
        );
    }
}
