//! What a distributed run can meet: bad cluster files, peers that never connect or are lost,
//! and the trainer's own errors.

use std::path::PathBuf;

/// Everything that can go wrong in a distributed training run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The trainer's error (bad data, parameters, checkpoints).
    #[error(transparent)]
    Forest(#[from] handpose_forest::Error),
    /// Reading the hosts file failed.
    #[error("{path}")]
    HostsIo {
        /// The hosts file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A line of the hosts file is not `host:port`.
    #[error("{path}:{line}: {message}")]
    Hosts {
        /// The hosts file.
        path: PathBuf,
        /// Its line (1-based).
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// timely could not set up the workers (e.g. the port is taken).
    #[error("starting the timely workers: {0}")]
    Start(String),
    /// The peers did not all connect in time.
    #[error(
        "the cluster's processes did not all connect within {secs:.0} s (hosts: {hosts}): \
         is every process started, with the same hosts file?"
    )]
    Connect {
        /// The hosts, space-separated.
        hosts: String,
        /// The timeout.
        secs: f64,
    },
    /// The connection to a peer broke: it died or its host went away.
    #[error("lost a peer of the cluster ({0}); training stops, resume it from a checkpoint")]
    PeerLost(String),
    /// A round saw no progress within the timeout: a peer stalled or is gone.
    #[error(
        "round {round}: no progress from the cluster's peers within {secs:.0} s; \
         training stops, resume it from a checkpoint"
    )]
    RoundTimeout {
        /// The round (epoch) waited for.
        round: u64,
        /// The timeout.
        secs: f64,
    },
    /// A round's messages do not add up (a bug or mismatched processes).
    #[error("round {round}: {message}")]
    Protocol {
        /// The round.
        round: u64,
        /// What was wrong.
        message: String,
    },
    /// A worker could not load its share of the data.
    #[error("worker {worker}: loading its training data")]
    Load {
        /// The worker.
        worker: usize,
        /// Why.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// This crate's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;
