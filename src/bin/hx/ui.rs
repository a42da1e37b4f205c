//! What the commands share on the terminal: `-q/--quiet`, progress on stderr when it is a terminal, warnings,
//! and the `--json` summaries on stdout.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::time::Duration;

/// How much a command says on stderr besides its errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verbosity {
    /// Progress (when stderr is a terminal), progress lines and warnings.
    Normal,
    /// Errors only (`-q`).
    Quiet,
}

/// The global options every command sees.
#[derive(Debug, Clone, Copy)]
pub struct Ui {
    pub verbosity: Verbosity,
}

impl Ui {
    /// Whether progress bars and spinners are drawn: not quiet, and stderr is a terminal.
    pub fn draws_progress(&self) -> bool {
        self.verbosity == Verbosity::Normal && std::io::stderr().is_terminal()
    }

    /// A spinner with the elapsed time and `message` on stderr, or `None` when progress is not drawn.
    pub fn spinner(&self, message: impl Into<String>) -> Option<ProgressBar> {
        if !self.draws_progress() {
            return None;
        }
        let bar = ProgressBar::new_spinner();
        if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}") {
            bar.set_style(style);
        }
        bar.set_message(message.into());
        bar.enable_steady_tick(Duration::from_millis(120));
        Some(bar)
    }

    /// A bar of `len` steps with `template` (indicatif syntax), or `None` when progress is not drawn.
    pub fn bar(&self, len: u64, template: &str) -> Option<ProgressBar> {
        if !self.draws_progress() {
            return None;
        }
        let bar = ProgressBar::new(len);
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(style.progress_chars("=> "));
        }
        Some(bar)
    }

    /// A line of progress on stderr (above the spinner when one is drawn); nothing when quiet.
    pub fn progress_line(&self, bar: Option<&ProgressBar>, line: &str) {
        if self.verbosity == Verbosity::Quiet {
            return;
        }
        match bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    /// `hx: warning: ...` on stderr; nothing when quiet.
    pub fn warn(&self, message: impl std::fmt::Display) {
        if self.verbosity == Verbosity::Normal {
            eprintln!("hx: warning: {message}");
        }
    }
}

/// Removes a spinner or bar from the terminal.
pub fn clear(bar: Option<ProgressBar>) {
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}

/// Writes `value` as pretty JSON and a newline on stdout (a closed pipe is not an error).
pub fn print_json(value: &serde_json::Value) -> anyhow::Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// The command line as run, `hx` first (recorded in logs).
pub fn command_line() -> String {
    std::iter::once("hx".to_string())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ")
}
