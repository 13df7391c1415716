//! What getting a cached forest reports while it runs ([`Event`]), and a reporter that shows it
//! on stderr ([`StderrReport`]): notices always, progress bars only on a terminal.

use handpose_forest::TrainProgress;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::RwLock;

/// One report of [`ForestCache::get`](crate::ForestCache::get).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Event {
    /// Another process holds the entry's lock (it is training the same recipe); this one
    /// waits for it, then loads what it wrote.
    Waiting {
        /// The lock file.
        lock: PathBuf,
    },
    /// The cached entry is damaged and is trained again.
    Damaged {
        /// The forest file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// Training starts (it was not cached, or damaged, or asked for).
    Training {
        /// The recipe's name.
        recipe: String,
        /// What it trains on ([`Recipe::summary`](crate::Recipe::summary)).
        summary: String,
        /// How long it took when measured on a 2-core machine, seconds.
        measured_seconds: Option<f64>,
        /// Trees to train.
        trees: usize,
        /// Their largest depth.
        max_depth: usize,
        /// Where the forest will be.
        path: PathBuf,
    },
    /// `done` of `sequences` training sequences are rendered.
    Rendering {
        /// Sequences rendered.
        done: usize,
        /// Sequences in all.
        sequences: usize,
    },
    /// The trainer's progress (from its threads: handle it quickly).
    Level(TrainProgress),
    /// Training finished and the forest is cached.
    Trained {
        /// The forest file.
        path: PathBuf,
        /// Wall time of rendering and training, seconds.
        seconds: f64,
    },
    /// The forest was cached and is loaded.
    Loaded {
        /// The forest file.
        path: PathBuf,
    },
}

/// A duration as people say it: `42 s`, `7 min 5 s`, `1 h 3 min`.
pub fn human_duration(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, s % 3600 / 60),
    }
}

/// Shows [`Event`]s on stderr: a one-line notice when training starts (what, how long it took
/// when measured, where it goes), when it ends (how long it took), when waiting for another
/// process and when a damaged entry is trained again; while rendering and training, progress
/// bars if stderr is a terminal (nothing else, so that logs stay short).
pub struct StderrReport {
    terminal: bool,
    // Trees and depth of the training under way, for the bars' "tree 2/3 level 9/18".
    shape: std::sync::Mutex<(usize, usize)>,
    // Replaced at each stage's start; the training threads only read it to count.
    bar: RwLock<ProgressBar>,
}

impl Default for StderrReport {
    fn default() -> Self {
        StderrReport {
            terminal: std::io::stderr().is_terminal(),
            shape: std::sync::Mutex::new((0, 0)),
            bar: RwLock::new(ProgressBar::hidden()),
        }
    }
}

impl StderrReport {
    /// Clears the current bar before `make` builds the next: a new bar draws as soon as it is
    /// styled, and drawn under the old one it would leave the old one's line on the screen.
    fn replace_bar(&self, make: impl FnOnce() -> ProgressBar) {
        let mut slot = self.bar.write().unwrap_or_else(|e| e.into_inner());
        slot.finish_and_clear();
        *slot = make();
    }

    fn bar(&self) -> std::sync::RwLockReadGuard<'_, ProgressBar> {
        self.bar.read().unwrap_or_else(|e| e.into_inner())
    }

    fn styled(&self, len: u64, template: &str) -> ProgressBar {
        if !self.terminal {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(len);
        bar.set_style(
            ProgressStyle::with_template(template)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar
    }

    /// Shows one event; pass `&|e| reporter.report(e)` to [`ForestCache::get`](crate::ForestCache::get).
    pub fn report(&self, event: &Event) {
        match event {
            Event::Waiting { lock } => eprintln!(
                "handpose: another process is training this forest; waiting for it ({})",
                lock.display()
            ),
            Event::Damaged { path, reason } => eprintln!(
                "handpose: the cached forest {} is damaged ({reason}); training it again",
                path.display()
            ),
            Event::Training {
                recipe,
                summary,
                measured_seconds,
                trees,
                max_depth,
                path,
            } => {
                *self.shape.lock().unwrap_or_else(|e| e.into_inner()) = (*trees, *max_depth);
                let took = measured_seconds.map_or(String::new(), |s| {
                    format!(
                        "{} on a busy 2-core machine when measured, ",
                        human_duration(s)
                    )
                });
                eprintln!(
                    "handpose: training the {recipe} forest on {summary} ({took}{} threads here), \
                     to be cached as {}",
                    rayon::current_num_threads(),
                    path.display()
                );
            }
            Event::Rendering { done, sequences } => {
                if *done == 1 {
                    self.replace_bar(|| {
                        self.styled(
                            *sequences as u64,
                            "rendering the training frames [{bar:40}] {pos}/{len} sequences, \
                             eta {eta}",
                        )
                    });
                }
                let bar = self.bar();
                bar.set_position(*done as u64);
                if done == sequences {
                    bar.finish_and_clear();
                }
            }
            Event::Level(TrainProgress::LevelStarted(l)) => self.replace_bar(|| {
                let (trees, depth) = *self.shape.lock().unwrap_or_else(|e| e.into_inner());
                let bar = self.styled(
                    l.evaluations,
                    "{prefix} [{bar:40}] {percent:>3}% {human_pos}/{human_len} evaluations, \
                     eta {eta}",
                );
                bar.set_prefix(format!(
                    "training tree {}/{trees} level {:>2}/{depth} ({} nodes)",
                    l.tree + 1,
                    l.level + 1,
                    l.scored_nodes
                ));
                bar
            }),
            Event::Level(TrainProgress::Evaluated(n)) => self.bar().inc(*n),
            Event::Level(_) => {}
            Event::Trained { path, seconds } => {
                self.replace_bar(ProgressBar::hidden);
                eprintln!(
                    "handpose: trained in {}; cached as {}",
                    human_duration(*seconds),
                    path.display()
                );
            }
            Event::Loaded { .. } => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_read_as_people_say_them() {
        assert_eq!(human_duration(42.4), "42 s");
        assert_eq!(human_duration(425.0), "7 min 5 s");
        assert_eq!(human_duration(3780.0), "1 h 3 min");
    }
}
