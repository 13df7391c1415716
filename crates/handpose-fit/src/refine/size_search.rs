//! The hand's size, found over the first frames of a new hand.
//!
//! One frame's energy says little about the size: the pose adapts to whichever size it is
//! given, and a few steps from the last pose favour the size it was fitted at. A whole track
//! at the wrong size, though, pays for it frame after frame: on held-out sequences the mean
//! per-frame energy of tracks run at fixed sizes 0.85–1.15 had its minimum within 0.05 of the
//! true size in every sequence tried, where the joint error had its minimum too. So refiners
//! at several sizes track side by side for a few frames, and the one with the lowest summed
//! energy (in mm², so that sizes compare: the refinement works in the space shrunk by the
//! size) carries on alone.

use super::{Observation, RefineReport, Refiner};

/// One size's refiner, its summed energy and what it did on the last frame.
#[derive(Clone, Debug)]
struct Candidate {
    refiner: Refiner,
    energy: f64,
    last: RefineReport,
}

/// Refiners at several sizes tracking the same frames, and their summed energies; after
/// the first round's frames, a second round tries the leader's size and one `fine` step
/// either side of it, each carried on from the leader's pose.
#[derive(Clone, Debug)]
pub struct SizeSearch {
    candidates: Vec<Candidate>,
    frames: usize,
    round_frames: usize,
    fine: f32,
    narrowed: bool,
    /// Frames of a round before a candidate may be dropped, and how far its summed energy
    /// must then lie above the leader's (a ratio; infinite: never).
    prune_after: usize,
    prune_ratio: f64,
    /// Frames of the current round.
    round: usize,
}

impl SizeSearch {
    /// Candidates at `base`'s scale times each of `factors` (at least one), each starting
    /// afresh (the scales clamped into `base`'s range), narrowed after `round_frames` frames
    /// to the leader and the leader times `1 ± fine` (`fine` 0: no second round).
    pub fn new(base: &Refiner, factors: &[f32], round_frames: usize, fine: f32) -> SizeSearch {
        let s = base.scale();
        let candidates = factors
            .iter()
            .map(|f| {
                let mut refiner = base.clone();
                refiner.reset(s * f);
                Candidate {
                    refiner,
                    energy: 0.0,
                    last: RefineReport::default(),
                }
            })
            .collect();
        SizeSearch {
            candidates,
            frames: 0,
            round_frames,
            fine,
            narrowed: fine <= 0.0,
            prune_after: usize::MAX,
            prune_ratio: f64::INFINITY,
            round: 0,
        }
    }

    /// Drops a candidate once its round has run `after` frames and its summed energy is more
    /// than `ratio` times the leader's: each candidate costs a whole fit a frame, and a size
    /// that far behind did not come back to win on any of 240 rounds of the held-out panels
    /// at 8 frames and twice the energy (docs/results.md, session 18).
    pub fn with_pruning(mut self, after: usize, ratio: f64) -> SizeSearch {
        self.prune_after = after;
        self.prune_ratio = ratio;
        self
    }

    /// Every candidate tracks `obs` (or initialises on it, with `fresh`: a first frame or a
    /// hand found again); returns the report of the one in the lead. `None` when no
    /// candidate could initialise (no labels).
    pub fn track(&mut self, obs: &Observation<'_>, fresh: bool) -> Option<RefineReport> {
        let mut any = false;
        // Only the leader may try a fresh start on a poor frame: the others, being the wrong
        // size, would try on most frames, at 30 steps from three shapes each (the search's
        // frames took 50 ms at p95 on bench's sequence). Over 20 held-out sequences this
        // costs 7.63 against 7.22 mm and halves the search's time.
        let leader = self.leader_index();
        for (i, c) in self.candidates.iter_mut().enumerate() {
            c.refiner.set_recovering(i == leader);
            let report = if fresh {
                c.refiner.initialise(obs)
            } else {
                Some(c.refiner.track(obs))
            };
            if let Some(report) = report {
                let s = c.refiner.scale() as f64;
                c.energy += report.fit_energy * s * s;
                c.last = report;
                any = true;
            }
        }
        if !any {
            return None;
        }
        self.frames += 1;
        self.round += 1;
        let report = self.candidates[self.leader_index()].last;
        if self.round >= self.prune_after {
            let lead = self.candidates[self.leader_index()].energy;
            let ratio = self.prune_ratio;
            self.candidates.retain(|c| c.energy <= lead * ratio);
        }
        if !self.narrowed && self.frames >= self.round_frames {
            self.narrow();
        }
        Some(report)
    }

    /// Whether both rounds are over after `round_frames` frames each.
    pub fn is_done(&self) -> bool {
        self.narrowed && self.frames >= self.round_frames * if self.fine > 0.0 { 2 } else { 1 }
    }

    /// The second round: the leader, and copies of it one fine step smaller and larger,
    /// all from the leader's pose and with their sums started again.
    fn narrow(&mut self) {
        let leader = self.candidates.swap_remove(self.leader_index());
        let s = leader.refiner.scale();
        self.candidates.clear();
        for f in [1.0 - self.fine, 1.0 + self.fine] {
            let mut refiner = leader.refiner.clone();
            refiner.rescale(s * f);
            self.candidates.push(Candidate {
                refiner,
                energy: 0.0,
                last: leader.last,
            });
        }
        self.candidates.push(Candidate {
            energy: 0.0,
            ..leader
        });
        self.narrowed = true;
        self.round = 0;
    }

    /// Sizes still tracked.
    pub fn sizes(&self) -> usize {
        self.candidates.len()
    }

    /// Frames tracked so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The candidate with the lowest summed energy so far.
    pub fn leader(&self) -> &Refiner {
        &self.candidates[self.leader_index()].refiner
    }

    /// Every candidate's refiner, to change them alike (an experiment's perturbation).
    pub fn refiners_mut(&mut self) -> impl Iterator<Item = &mut Refiner> {
        self.candidates.iter_mut().map(|c| &mut c.refiner)
    }

    /// The leader, to carry on alone.
    pub fn finish(mut self) -> Refiner {
        let i = self.leader_index();
        let mut r = self.candidates.swap_remove(i).refiner;
        r.set_recovering(true);
        r
    }

    fn leader_index(&self) -> usize {
        self.candidates
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.energy.total_cmp(&b.1.energy))
            .map_or(0, |(i, _)| i)
    }
}
