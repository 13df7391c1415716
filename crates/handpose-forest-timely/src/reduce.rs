//! [`TimelyReduce`]: the trainer's level reduction as rounds of a timely dataflow.

use crate::error::Error;
use handpose_forest::{LevelReduce, LevelView, NodeDecision, NodeHistogram};
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};
use timely::dataflow::operators::Input;
use timely::dataflow::operators::vec::Broadcast;
use timely::dataflow::operators::{Exchange, Inspect, Probe};
use timely::dataflow::{InputHandleVec, ProbeHandle};
use timely::worker::Worker;

/// One level as the run did it, reported by worker 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelStats {
    /// The tree.
    pub tree: usize,
    /// The level.
    pub level: usize,
    /// Nodes scored.
    pub nodes: usize,
    /// Feature evaluations over all workers.
    pub evaluations: u64,
    /// Wall time of the level's reduction (histograms, sums, decisions).
    pub seconds: f64,
    /// Bytes of histograms, decisions and counts all workers sent in the level.
    pub bytes: u64,
}

/// A per-level report callback.
pub type OnLevel = dyn Fn(&LevelStats) + Send + Sync;

/// The first "timely communication error" a network thread panicked with in this process.
static LOST_PEER: OnceLock<String> = OnceLock::new();

/// timely's network threads panic when a connection breaks, and the workers would then wait
/// forever: a panic hook records it so that the workers can stop with an error instead.
pub(crate) fn watch_for_lost_peers() {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let message = info
                .payload()
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| info.payload().downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            if message.contains("timely communication error") {
                let _ = LOST_PEER.set(message);
                return;
            }
            previous(info);
        }));
    });
}

/// Messages received, with their epoch: a faster peer's messages of the next round can
/// arrive before this worker has seen the end of the current one.
type Inbox<T> = Rc<RefCell<Vec<(u64, T)>>>;

/// Keeps the messages of `inbox` that arrived with `epoch`, leaving the later ones there.
fn take_epoch<T>(inbox: &Inbox<T>, epoch: u64) -> Vec<T> {
    let mut all = inbox.borrow_mut();
    let (now, later): (Vec<_>, Vec<_>) = all.drain(..).partition(|(t, _)| *t == epoch);
    *all = later;
    now.into_iter().map(|(_, m)| m).collect()
}

/// Copies every record of `stream` into `inbox`, with its epoch.
macro_rules! collect_into {
    ($stream:expr, $inbox:expr, $t:ty) => {{
        let inbox = $inbox;
        $stream.inspect_core(
            move |event: Result<(&timely::progress::Stamp<u64>, &Vec<$t>), &[u64]>| {
                if let Ok((stamp, data)) = event {
                    let t = stamp.elements().first().copied().unwrap_or_default();
                    inbox
                        .borrow_mut()
                        .extend(data.iter().map(|m| (t, m.clone())));
                }
            },
        )
    }};
}

/// A worker's dataflow: histograms exchanged by node, decisions and counts broadcast.
pub(crate) struct Channels {
    hists: InputHandleVec<u64, NodeHistogram>,
    decisions: InputHandleVec<u64, (u32, Option<NodeDecision>)>,
    counts: InputHandleVec<u64, (u32, Vec<u64>)>,
    probe: ProbeHandle<u64>,
    got_hists: Inbox<NodeHistogram>,
    got_decisions: Inbox<(u32, Option<NodeDecision>)>,
    got_counts: Inbox<(u32, Vec<u64>)>,
}

impl Channels {
    /// Builds the dataflow on `worker` (every worker builds the same).
    pub(crate) fn build(worker: &mut Worker) -> Self {
        let mut hists = InputHandleVec::new();
        let mut decisions = InputHandleVec::new();
        let mut counts = InputHandleVec::new();
        let probe = ProbeHandle::new();
        let got_hists: Inbox<NodeHistogram> = Rc::default();
        let got_decisions: Inbox<(u32, Option<NodeDecision>)> = Rc::default();
        let got_counts: Inbox<(u32, Vec<u64>)> = Rc::default();
        let (gh, gd, gc) = (got_hists.clone(), got_decisions.clone(), got_counts.clone());
        worker.dataflow::<u64, _, _>(|scope| {
            let h = scope
                .input_from(&mut hists)
                .exchange(|h: &NodeHistogram| h.node as u64);
            collect_into!(h, gh, NodeHistogram).probe_with(&probe);
            let d = scope.input_from(&mut decisions).broadcast();
            collect_into!(d, gd, (u32, Option<NodeDecision>)).probe_with(&probe);
            let c = scope.input_from(&mut counts).broadcast();
            collect_into!(c, gc, (u32, Vec<u64>)).probe_with(&probe);
        });
        Channels {
            hists,
            decisions,
            counts,
            probe,
            got_hists,
            got_decisions,
            got_counts,
        }
    }
}

/// The level reduction of one timely worker (see the crate's documentation).
pub struct TimelyReduce<'w> {
    worker: &'w mut Worker,
    ch: Channels,
    round: u64,
    round_timeout: Duration,
    failure: Option<Error>,
    /// Bytes this worker has sent since the last level's report.
    sent: u64,
    pub(crate) on_level: Option<Arc<OnLevel>>,
}

impl<'w> TimelyReduce<'w> {
    pub(crate) fn new(worker: &'w mut Worker, ch: Channels, round_timeout: Duration) -> Self {
        TimelyReduce {
            worker,
            ch,
            round: 0,
            round_timeout,
            failure: None,
            sent: 0,
            on_level: None,
        }
    }

    /// The error that stopped the run, if it was this reducer's.
    pub(crate) fn take_failure(&mut self) -> Option<Error> {
        self.failure.take()
    }

    /// Closes the current epoch and steps the worker until every message of it has arrived;
    /// `self.round - 1` is then the epoch to read.
    fn round(&mut self) -> Result<(), Error> {
        self.round += 1;
        let next = self.round;
        self.ch.hists.advance_to(next);
        self.ch.decisions.advance_to(next);
        self.ch.counts.advance_to(next);
        let start = Instant::now();
        while self.ch.probe.less_than(&next) {
            if let Some(m) = LOST_PEER.get() {
                return Err(Error::PeerLost(m.clone()));
            }
            if start.elapsed() > self.round_timeout {
                return Err(Error::RoundTimeout {
                    round: next,
                    secs: self.round_timeout.as_secs_f64(),
                });
            }
            self.worker.step_or_park(Some(Duration::from_millis(50)));
        }
        Ok(())
    }

    /// Records `e` for the caller and turns it into the trainer's error.
    fn fail(&mut self, e: Error) -> handpose_forest::Error {
        let message = e.to_string();
        self.failure = Some(e);
        handpose_forest::Error::Reduce(message)
    }

    fn sum(&mut self, counts: &mut [u64]) -> Result<(), Error> {
        let me = self.worker.index() as u32;
        let peers = self.worker.peers();
        self.ch.counts.send((me, counts.to_vec()));
        self.sent += (counts.len() * 8 * peers) as u64;
        self.round()?;
        let got = take_epoch(&self.ch.got_counts, self.round - 1);
        let mut from = vec![false; peers];
        counts.fill(0);
        for (w, c) in got {
            if c.len() != counts.len() || from.get(w as usize) != Some(&false) {
                return Err(Error::Protocol {
                    round: self.round,
                    message: format!("counts of {} values from worker {w}", c.len()),
                });
            }
            from[w as usize] = true;
            for (a, b) in counts.iter_mut().zip(c) {
                *a += b;
            }
        }
        if from.iter().any(|&f| !f) {
            return Err(Error::Protocol {
                round: self.round,
                message: "counts missing from some workers".into(),
            });
        }
        Ok(())
    }

    fn level(&mut self, view: &LevelView<'_>) -> Result<Vec<Option<NodeDecision>>, Error> {
        let start = Instant::now();
        let n = view.splittable();
        let mut out: Vec<Option<Option<NodeDecision>>> = vec![None; n];
        // Batches of nodes whose histograms fit the budget, the same on every worker (the
        // estimate is from global counts): one round of histograms and one of decisions each.
        let budget = view.histogram_budget_bytes();
        let mut batches: Vec<Vec<usize>> = Vec::new();
        let mut used = usize::MAX;
        for j in 0..n {
            let b = view.histogram_bytes(j);
            if used.saturating_add(b) > budget {
                batches.push(Vec::new());
                used = 0;
            }
            used += b;
            if let Some(last) = batches.last_mut() {
                last.push(j);
            }
        }
        let index: HashMap<u32, usize> = (0..n).map(|j| (view.node(j), j)).collect();
        for js in &batches {
            for h in view.local_histograms(js) {
                if !h.cells.is_empty() {
                    self.sent += h.payload_bytes() as u64;
                    self.ch.hists.send(h);
                }
            }
            self.round()?;
            // This worker owns the nodes whose histograms came here.
            let got = take_epoch(&self.ch.got_hists, self.round - 1);
            let mut sums: HashMap<u32, NodeHistogram> = HashMap::new();
            for h in got {
                match sums.get_mut(&h.node) {
                    Some(s) => s.merge(&h),
                    None => {
                        sums.insert(h.node, h);
                    }
                }
            }
            let mut owned: Vec<(usize, NodeHistogram)> = Vec::with_capacity(sums.len());
            for (node, h) in sums {
                let Some(&j) = index.get(&node) else {
                    return Err(Error::Protocol {
                        round: self.round,
                        message: format!("a histogram of node {node}, not open at this level"),
                    });
                };
                owned.push((j, h));
            }
            let peers = self.worker.peers() as u64;
            for (j, h) in owned {
                let d = view.decide(j, &h);
                self.sent += 24 * peers;
                self.ch.decisions.send((j as u32, d));
            }
            self.round()?;
            for (j, d) in take_epoch(&self.ch.got_decisions, self.round - 1) {
                match out.get_mut(j as usize) {
                    Some(slot @ None) => *slot = Some(d),
                    _ => {
                        return Err(Error::Protocol {
                            round: self.round,
                            message: format!("a second or stray decision for node {j}"),
                        });
                    }
                }
            }
        }
        let missing = out.iter().filter(|d| d.is_none()).count();
        if missing > 0 {
            return Err(Error::Protocol {
                round: self.round,
                message: format!("{missing} of {n} nodes without a decision"),
            });
        }
        // The level's traffic over all workers, for the report.
        let mut bytes = [std::mem::take(&mut self.sent)];
        self.sum(&mut bytes)?;
        if let Some(f) = &self.on_level {
            f(&LevelStats {
                tree: view.tree(),
                level: view.level(),
                nodes: n,
                evaluations: (0..n).map(|j| view.samples(j)).sum::<u64>()
                    * view.candidates() as u64,
                seconds: start.elapsed().as_secs_f64(),
                bytes: bytes[0],
            });
        }
        Ok(out.into_iter().map(|d| d.flatten()).collect())
    }
}

impl LevelReduce for TimelyReduce<'_> {
    fn sum_counts(&mut self, counts: &mut [u64]) -> handpose_forest::Result<()> {
        self.sum(counts).map_err(|e| self.fail(e))
    }

    fn reduce_level(
        &mut self,
        level: &LevelView<'_>,
    ) -> handpose_forest::Result<Vec<Option<NodeDecision>>> {
        self.level(level).map_err(|e| self.fail(e))
    }
}
