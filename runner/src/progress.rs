//! Progress display: a bar on a terminal (indicatif), plain lines otherwise, nothing with `-q`.

use indicatif::{ProgressBar, ProgressStyle};
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::time::Duration;

/// Receives the scheduler's events.
pub trait Progress {
    fn begin(&mut self, to_run: usize);
    fn started(&mut self, instance: &str, threads: usize);
    /// `what`: built, FAILED, fresh (inputs unchanged), ...
    fn finished(&mut self, instance: &str, what: &str, seconds: Option<f64>);
    fn note(&mut self, line: &str);
    fn tick(&mut self) {}
    fn end(&mut self);
}

/// How chatty to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verbosity {
    Quiet,
    Normal,
    Verbose,
}

/// Picks the bar on a terminal (stderr), plain lines otherwise.
pub fn for_stderr(verbosity: Verbosity) -> Box<dyn Progress> {
    if verbosity == Verbosity::Quiet {
        Box::new(Quiet)
    } else if std::io::stderr().is_terminal() {
        Box::new(Bar::new(verbosity))
    } else {
        Box::new(Lines {
            verbosity,
            done: 0,
            total: 0,
        })
    }
}

struct Quiet;

impl Progress for Quiet {
    fn begin(&mut self, _: usize) {}
    fn started(&mut self, _: &str, _: usize) {}
    fn finished(&mut self, instance: &str, what: &str, _: Option<f64>) {
        if what == "FAILED" {
            eprintln!("FAILED {instance}");
        }
    }
    fn note(&mut self, line: &str) {
        if line.starts_with("warning") {
            eprintln!("{line}");
        }
    }
    fn end(&mut self) {}
}

fn seconds(s: Option<f64>) -> String {
    s.map(|s| format!(" in {s:.2} s")).unwrap_or_default()
}

/// One line per event, for logs and CI.
struct Lines {
    verbosity: Verbosity,
    done: usize,
    total: usize,
}

impl Progress for Lines {
    fn begin(&mut self, to_run: usize) {
        self.total = to_run;
    }
    fn started(&mut self, instance: &str, threads: usize) {
        if self.verbosity >= Verbosity::Verbose {
            eprintln!("start {instance} ({threads} thread(s))");
        }
    }
    fn finished(&mut self, instance: &str, what: &str, s: Option<f64>) {
        self.done += 1;
        eprintln!(
            "[{}/{}] {what} {instance}{}",
            self.done,
            self.total,
            seconds(s)
        );
    }
    fn note(&mut self, line: &str) {
        eprintln!("{line}");
    }
    fn end(&mut self) {}
}

/// An indicatif bar with the running instances as its message.
struct Bar {
    bar: ProgressBar,
    running: BTreeMap<String, ()>,
    verbosity: Verbosity,
}

impl Bar {
    fn new(verbosity: Verbosity) -> Self {
        Bar {
            bar: ProgressBar::hidden(),
            running: BTreeMap::new(),
            verbosity,
        }
    }
    fn refresh(&self) {
        let names: Vec<&str> = self.running.keys().map(String::as_str).collect();
        self.bar.set_message(names.join(", "));
    }
}

impl Progress for Bar {
    fn begin(&mut self, to_run: usize) {
        if to_run == 0 {
            return;
        }
        self.bar = ProgressBar::new(to_run as u64);
        self.bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {wide_msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        self.bar.enable_steady_tick(Duration::from_millis(120));
    }
    fn started(&mut self, instance: &str, _threads: usize) {
        self.running.insert(instance.to_string(), ());
        self.refresh();
    }
    fn finished(&mut self, instance: &str, what: &str, s: Option<f64>) {
        self.running.remove(instance);
        self.bar.inc(1);
        if what == "FAILED" || self.verbosity >= Verbosity::Verbose || what.starts_with("rebuilt") {
            self.bar.println(format!("{what} {instance}{}", seconds(s)));
        }
        self.refresh();
    }
    fn note(&mut self, line: &str) {
        self.bar.println(line);
    }
    fn end(&mut self) {
        self.bar.finish_and_clear();
    }
}
