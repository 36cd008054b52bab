//! The one progress bar of the command line (a run's steps, a campaign's cases): drawn on
//! stderr only when it is a terminal, so that logs and CI output never hold its frames.

use std::io::IsTerminal;

/// A bar over `n` units named `unit` ("steps", "cases"), with the message slot after the
/// count (`{msg}`, empty unless set), or a hidden bar when `enabled` is false or stderr is
/// not a terminal.
pub fn bar(enabled: bool, n: u64, unit: &str) -> indicatif::ProgressBar {
    if !enabled || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(n);
    let template = format!(
        "{{spinner}} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} {unit}{{msg}} (time left {{eta}})"
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
        pb.set_style(style);
    }
    pb
}
