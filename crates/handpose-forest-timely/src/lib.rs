//! The forest trainer of `handpose-forest` across workers and processes, on timely-dataflow.
//!
//! Every worker holds a share of the training frames (frame `f` on worker `f mod W`, pushed
//! with its global number, see [`TrainingSet::push_frame`](handpose_forest::TrainingSet::push_frame)) and runs
//! [`Forest::train_with`] with a [`TimelyReduce`]. One tree level is one or more epochs:
//! - each worker counts its samples' labels per open node, and the counts are summed on every
//!   worker (a broadcast);
//! - each worker computes the histograms of its samples for the level's splittable nodes; an
//!   `exchange` on the node id sends them to the node's owner, which sums them and picks the
//!   split with the trainer's own sweep ([`LevelView::decide`](handpose_forest::LevelView::decide));
//! - the decisions are `broadcast` to every worker, which routes its samples and goes on.
//!
//! The counts are integers, so the sums, the decisions and the forest are byte-identical to
//! one machine's, for any number of workers and processes.
//!
//! timely is fail-stop: a lost peer ends the computation. A worker that sees it (the network
//! thread's "timely communication error", or no progress within the round timeout) returns
//! [`Error::PeerLost`] or [`Error::RoundTimeout`] instead of waiting forever; the checkpoints
//! of [`TrainRun::after_level`] are what a restarted run resumes from.

mod error;
mod hosts;
mod reduce;

pub use error::{Error, Result};
pub use hosts::read_hosts;
pub use reduce::{LevelStats, OnLevel, TimelyReduce};

use handpose_forest::{Checkpoint, Forest, TrainProgress, TrainRun, TrainStats, TrainingSet};
use reduce::Channels;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use timely::worker::Worker;

/// Where the workers are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Cluster {
    /// This many worker threads in this process.
    Threads(usize),
    /// Process `process` of a cluster of one process per host (`host:port`, in process
    /// order), each with `threads` worker threads.
    Processes {
        /// This process (0-based).
        process: usize,
        /// Every process's `host:port`.
        hosts: Vec<String>,
        /// Worker threads per process.
        threads: usize,
    },
}

/// How a distributed run is set up.
#[derive(Clone, Debug)]
pub struct Config {
    /// The workers.
    pub cluster: Cluster,
    /// Longest wait for one round's messages before the run gives up on its peers.
    pub round_timeout: Duration,
    /// Longest wait for the processes to connect.
    pub connect_timeout: Duration,
}

impl Config {
    /// `cluster` with a 10-minute round timeout and a 60 s connect timeout.
    pub fn new(cluster: Cluster) -> Self {
        Config {
            cluster,
            round_timeout: Duration::from_secs(600),
            connect_timeout: Duration::from_secs(60),
        }
    }

    /// Workers over all processes.
    pub fn workers(&self) -> usize {
        match &self.cluster {
            Cluster::Threads(w) => *w,
            Cluster::Processes { hosts, threads, .. } => hosts.len() * threads,
        }
    }
}

/// A worker's place in the run, for loading its share of the data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WorkerInfo {
    /// The worker's index over all processes.
    pub index: usize,
    /// Workers over all processes.
    pub peers: usize,
}

impl WorkerInfo {
    /// Whether this worker holds frame `f` of the whole set (frames are dealt round-robin).
    pub fn holds(&self, f: usize) -> bool {
        f % self.peers == self.index
    }
}

/// What one process's training gives.
#[derive(Debug)]
pub struct Outcome {
    /// The forest (every worker builds the same one), or `None` if the run was stopped
    /// after a level by [`Job::after_level`].
    pub trained: Option<(Forest, TrainStats)>,
    /// Whether this process holds worker 0, the one that reports and writes files.
    pub leader: bool,
}

/// Called after every level with the run's state and whether this is worker 0; returns
/// whether to go on. Called on every worker alike, so it must decide the same everywhere.
pub type AfterLevel =
    dyn Fn(&Checkpoint, bool) -> handpose_forest::Result<bool> + Send + Sync + 'static;

/// Loads a worker's share of the data.
pub type Load = dyn Fn(WorkerInfo) -> std::result::Result<TrainingSet, Box<dyn std::error::Error + Send + Sync>>
    + Send
    + Sync
    + 'static;

/// What the run trains besides the data: tree selection, resume and checkpoints, reports.
#[derive(Clone, Default)]
pub struct Job {
    /// The trees to train (default: all).
    pub trees: Option<Vec<usize>>,
    /// The state to resume from (the same on every process).
    pub resume: Option<Checkpoint>,
    /// The checkpoint hook.
    pub after_level: Option<Arc<AfterLevel>>,
    /// Per-level reports, on worker 0 only.
    pub on_level: Option<Arc<OnLevel>>,
}

/// Trains a forest on the workers of `config`, each loading its share with `load`. Returns
/// once this process's workers are done, or at the first error of any of them (then worker
/// threads may still be running: the caller should end the process).
pub fn train(config: &Config, load: Arc<Load>, job: Job) -> Result<Outcome> {
    reduce::watch_for_lost_peers();
    let comm = match &config.cluster {
        Cluster::Threads(w) => {
            if *w == 0 {
                return Err(Error::Start("at least one worker is needed".into()));
            }
            timely::CommunicationConfig::Process(*w)
        }
        Cluster::Processes {
            process,
            hosts,
            threads,
        } => {
            if *process >= hosts.len() || *threads == 0 {
                return Err(Error::Start(format!(
                    "process {process} of {} with {threads} threads",
                    hosts.len()
                )));
            }
            timely::CommunicationConfig::Cluster {
                threads: *threads,
                process: *process,
                addresses: hosts.clone(),
                report: false,
                zerocopy: false,
            }
        }
    };
    let timely_config = timely::Config {
        communication: comm,
        worker: timely::WorkerConfig::default(),
    };
    enum Event {
        Connected,
        Done(usize, Box<Result<Option<(Forest, TrainStats)>>>),
    }
    let (tx, rx) = mpsc::channel::<Event>();
    let tx = Mutex::new(tx);
    let round_timeout = config.round_timeout;
    // The cluster connects inside `execute`, which retries unreachable peers forever: it runs
    // on its own thread so that this one can give up after the connect timeout.
    let starter = std::thread::spawn(move || {
        let start_tx = tx.lock().unwrap_or_else(|e| e.into_inner()).clone();
        let guards = timely::execute(timely_config, move |worker: &mut Worker| {
            let tx = tx.lock().unwrap_or_else(|e| e.into_inner()).clone();
            let _ = tx.send(Event::Connected);
            let index = worker.index();
            let r = run_worker(worker, &*load, &job, round_timeout);
            let _ = tx.send(Event::Done(index, Box::new(r)));
        });
        match guards {
            // Joins the workers, then the network threads, which first tell the peers that
            // this process is done: a process that exited without would look lost to them.
            // After an error this thread is left waiting (the workers may be stuck on a lost
            // peer) and ends with the process.
            Ok(g) => drop(g.join()),
            Err(e) => {
                let _ = start_tx.send(Event::Done(usize::MAX, Box::new(Err(Error::Start(e)))));
            }
        }
    });
    let local = match &config.cluster {
        Cluster::Threads(w) => *w,
        Cluster::Processes { threads, .. } => *threads,
    };
    let leader = match &config.cluster {
        Cluster::Threads(_) => true,
        Cluster::Processes { process, .. } => *process == 0,
    };
    let mut connected = false;
    let mut done = 0;
    let mut result: Option<Option<(Forest, TrainStats)>> = None;
    while done < local {
        let event = if connected {
            rx.recv()
                .map_err(|_| Error::Start("the workers ended without a result".into()))?
        } else {
            match rx.recv_timeout(config.connect_timeout) {
                Ok(e) => e,
                Err(_) => {
                    return Err(Error::Connect {
                        hosts: match &config.cluster {
                            Cluster::Processes { hosts, .. } => hosts.join(" "),
                            Cluster::Threads(_) => String::new(),
                        },
                        secs: config.connect_timeout.as_secs_f64(),
                    });
                }
            }
        };
        match event {
            Event::Connected => connected = true,
            Event::Done(i, r) => {
                let r = (*r)?;
                done += 1;
                // Worker 0 of this process (the lowest index) keeps its copy.
                if result.is_none() || i % local == 0 {
                    result = Some(r);
                }
            }
        }
    }
    starter
        .join()
        .map_err(|_| Error::Start("the timely workers panicked".into()))?;
    Ok(Outcome {
        trained: result.flatten(),
        leader,
    })
}

fn run_worker(
    worker: &mut Worker,
    load: &Load,
    job: &Job,
    round_timeout: Duration,
) -> Result<Option<(Forest, TrainStats)>> {
    let info = WorkerInfo {
        index: worker.index(),
        peers: worker.peers(),
    };
    let channels = Channels::build(worker);
    let set = load(info).map_err(|source| Error::Load {
        worker: info.index,
        source,
    })?;
    let leader = info.index == 0;
    let mut reducer = TimelyReduce::new(worker, channels, round_timeout);
    if leader {
        reducer.on_level = job.on_level.clone();
    }
    let mut hook = |c: &Checkpoint| match &job.after_level {
        Some(f) => f(c, leader),
        None => Ok(true),
    };
    let run = TrainRun {
        trees: job.trees.clone(),
        resume: job.resume.clone(),
        after_level: Some(&mut hook),
    };
    let progress = |_: TrainProgress| {};
    let r = Forest::train_with(&set, &mut reducer, run, &progress);
    match r {
        Ok(r) => Ok(r),
        // A lost peer surfaces inside the trainer as its reduce error: report it as such.
        Err(e) => Err(reducer.take_failure().unwrap_or(Error::Forest(e))),
    }
}
