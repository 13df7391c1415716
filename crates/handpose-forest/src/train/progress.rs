//! What training reports while it runs, to a callback given to
//! [`Forest::train_set`](crate::Forest::train_set): the caller decides how to show it (a bar,
//! a log line, nothing), so the library draws nothing itself.

use std::fmt;
use std::time::Duration;

/// One level of one tree, as training reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrainLevel {
    /// The tree (0-based).
    pub tree: usize,
    /// The level (the root's is 0).
    pub level: usize,
    /// Nodes open at this level.
    pub open_nodes: usize,
    /// Those of them whose splits are scored (the others become leaves).
    pub scored_nodes: usize,
    /// Feature evaluations (one sample × one candidate) scoring them takes.
    pub evaluations: u64,
}

/// A level that has been scored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LevelDone {
    /// The level.
    pub level: TrainLevel,
    /// Time from the level's start to the end of its scoring.
    pub elapsed: Duration,
}

/// Prints the level as one line of a log, e.g.
/// `tree 0 level  3: 8 open nodes, 8 scored, 0.00 G evals, 0.0 s`.
impl fmt::Display for LevelDone {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = &self.level;
        write!(
            f,
            "tree {} level {:>2}: {} open nodes, {} scored, {:.2} G evals, {:.1} s",
            l.tree,
            l.level,
            l.open_nodes,
            l.scored_nodes,
            l.evaluations as f64 / 1e9,
            self.elapsed.as_secs_f64()
        )
    }
}

/// One progress report. For each level with something to score: one `LevelStarted`, then
/// `Evaluated` reports adding up to its `evaluations`, then one `LevelFinished`. Levels with
/// nothing to score are not reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TrainProgress {
    /// Scoring a level starts.
    LevelStarted(TrainLevel),
    /// This many more of the current level's feature evaluations are done. Reported from the
    /// training threads, so the callback must be cheap and thread-safe.
    Evaluated(u64),
    /// The level is scored.
    LevelFinished(LevelDone),
}
