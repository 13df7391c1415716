//! The digits' lengths, found once the hand's size is.
//!
//! Hands of one length differ in their digits: a digit's length relative to the hand's
//! varies by several per cent across adults (Buchholz et al. 1992 give the means, the spread
//! is of the same order as the hand's own). A digit fitted at the wrong length makes up for
//! it by bending, or leaves its tip points unexplained and its hull outside the silhouette.
//! As for the size ([`size_search`](super::size_search)), one frame says little and a track
//! pays frame after frame; and a digit's energy (its points', and its samples' against the
//! silhouette and the observed surface) depends on its own length far more than on the other
//! digits'. So three refiners track side by side, every digit shorter in one, as found so far
//! in another, longer in the third, and after a round of frames each digit keeps the length
//! whose refiner explained that digit best; a second round does the same with half the step.

use super::{Observation, RefineReport, Refiner};
use crate::Result;
use handpose_model::{Finger, HandModel};

const DIGITS: usize = Finger::ALL.len();

/// One candidate: its refiner and each digit's summed energy.
#[derive(Clone, Debug)]
struct Candidate {
    refiner: Refiner,
    energy: [f64; DIGITS],
}

impl Candidate {
    fn new(refiner: Refiner) -> Candidate {
        Candidate {
            refiner,
            energy: [0.0; DIGITS],
        }
    }

    fn track(&mut self, obs: &Observation<'_>) -> RefineReport {
        let report = self.refiner.track(obs);
        for (s, e) in self.energy.iter_mut().zip(report.digit_energy) {
            *s += e;
        }
        report
    }
}

/// The side-by-side search of the digits' lengths; see the module.
#[derive(Clone, Debug)]
pub struct DigitSearch {
    /// The model every digit factor applies to (the refiner's when the search began).
    base: HandModel,
    /// Each digit's length factor found so far (thumb first).
    lengths: [f32; DIGITS],
    /// Relative step of each round (the first round's first).
    steps: Vec<f32>,
    round: usize,
    /// The candidate at `lengths`, which speaks for the tracker.
    middle: Candidate,
    /// The candidates at `lengths` times one minus and one plus the round's step.
    sides: Vec<Candidate>,
    frames: usize,
    round_frames: usize,
    /// A side candidate wins a digit only with an energy this fraction below the middle's.
    margin: f64,
}

impl DigitSearch {
    /// A search carrying on from `refiner`'s track, `round_frames` frames a round, one round
    /// per entry of `steps` (relative length changes, e.g. `[0.06, 0.03]`, each in (0, 0.5)),
    /// a digit changing its length only when a side candidate's energy for it is `margin`
    /// (a fraction) below the middle one's: with a weak forest's labels the energies of
    /// nearby lengths differ by their noise. `refiner`'s model is the base the factors apply
    /// to.
    pub fn new(
        refiner: &Refiner,
        steps: &[f32],
        round_frames: usize,
        margin: f32,
    ) -> Result<DigitSearch> {
        let mut search = DigitSearch {
            base: refiner.model().clone(),
            lengths: [1.0; DIGITS],
            steps: steps.to_vec(),
            round: 0,
            middle: Candidate::new(refiner.clone()),
            sides: Vec::new(),
            frames: 0,
            round_frames: round_frames.max(1),
            margin: margin as f64,
        };
        search.start_round()?;
        Ok(search)
    }

    /// The side candidates of the current round, from the middle one's track.
    fn start_round(&mut self) -> Result<()> {
        self.sides.clear();
        self.frames = 0;
        self.middle.energy = [0.0; DIGITS];
        self.middle.refiner.set_recovering(true);
        if let Some(&d) = self.steps.get(self.round) {
            for f in [1.0 - d, 1.0 + d] {
                let mut refiner = self.middle.refiner.clone();
                refiner.set_model(self.base.with_finger_lengths(self.lengths.map(|l| l * f))?)?;
                // Only the middle one may try a fresh start on a poor frame, as in the size
                // search: the others would try on most frames.
                refiner.set_recovering(false);
                self.sides.push(Candidate::new(refiner));
            }
        }
        Ok(())
    }

    /// Every candidate tracks `obs`; returns the middle one's report, which speaks for the
    /// tracker while the search runs. A fresh start of the middle one (a recovery that won)
    /// restarts the round from it, so that no candidate tracks a hand the middle one left.
    pub fn track(&mut self, obs: &Observation<'_>) -> Result<RefineReport> {
        let report = self.middle.track(obs);
        if report.initialised {
            return self.start_round().map(|()| report);
        }
        for c in &mut self.sides {
            c.track(obs);
        }
        self.frames += 1;
        if self.frames >= self.round_frames && !self.is_done() {
            self.end_round()?;
        }
        Ok(report)
    }

    /// Each digit takes the length of the candidate that explained it best; the next round
    /// starts from the middle candidate at the new lengths.
    fn end_round(&mut self) -> Result<()> {
        let d = self.steps[self.round];
        for f in 0..DIGITS {
            let mut best = (self.middle.energy[f] * (1.0 - self.margin), 1.0);
            for (c, factor) in self.sides.iter().zip([1.0 - d, 1.0 + d]) {
                if c.energy[f] < best.0 {
                    best = (c.energy[f], factor);
                }
            }
            self.lengths[f] *= best.1;
        }
        self.middle
            .refiner
            .set_model(self.base.with_finger_lengths(self.lengths)?)?;
        self.round += 1;
        self.start_round()
    }

    /// Whether every round is over.
    pub fn is_done(&self) -> bool {
        self.round >= self.steps.len()
    }

    /// Each digit's length factor found so far (thumb first).
    pub fn lengths(&self) -> [f32; DIGITS] {
        self.lengths
    }

    /// The candidate that speaks for the tracker: the one at the lengths found so far.
    pub fn leader(&self) -> &Refiner {
        &self.middle.refiner
    }

    /// The refiner at the lengths found, to carry on alone.
    pub fn finish(self) -> Refiner {
        self.middle.refiner
    }
}
