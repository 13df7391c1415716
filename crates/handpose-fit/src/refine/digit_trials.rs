//! The digits' flexion trials, measured on what changes.
//!
//! [`Refiner::try_digits`](super::Refiner) compares twenty poses, each differing from the
//! tracked one in one digit's flexions alone, by their energies. A full linearisation of each
//! searches every point's correspondence again, though a point's match can only change if
//! the moved digit's bones were or become a candidate for it: its label, its runner-up label,
//! the bone it was last matched to, the bone it is matched to, or a moved bone whose bounding
//! sphere now lies nearer than the match. So the energy of the tracked pose is recorded term
//! by term, and a trial searches only those points again and the moved bones' samples, and
//! sums every term in the recorded order: the same energy to the bit as the full
//! linearisation (test `a_digit_trials_energy_is_the_full_linearisations`).

use super::placement::ProbabilityWeight;
use super::surface::Frame;
use super::{Observation, Refiner, data_weight, energy_term, sample_residuals};
use handpose_model::Bone;

/// A data point's share of the recorded energy.
#[derive(Clone, Copy, Debug)]
pub(super) struct TrialPoint {
    /// The point's index in the observation.
    pub index: u32,
    pub label: u8,
    /// The bone it was matched to.
    pub bone: u8,
    /// Its distance from that bone (mm, shrunk space): a bone farther than this cannot take
    /// it.
    pub reach: f32,
    pub term: f64,
}

/// The recorded linearisation.
#[derive(Clone, Debug)]
pub(super) struct Trials {
    /// Each matched data point's share, in the order summed.
    pub points: Vec<TrialPoint>,
    /// Each bone's model-to-data residuals' shares, in the order summed: bone `b`'s are
    /// `sample_terms[sample_ranges[b].0..sample_ranges[b].1]`.
    pub sample_terms: Vec<f64>,
    pub sample_ranges: [(usize, usize); Bone::COUNT],
    /// The bones' frames it was recorded at.
    pub frames: [Frame; Bone::COUNT],
}

impl Default for Trials {
    fn default() -> Trials {
        Trials {
            points: Vec::new(),
            sample_terms: Vec::new(),
            sample_ranges: [(0, 0); Bone::COUNT],
            frames: [Frame::identity(); Bone::COUNT],
        }
    }
}

impl Trials {
    /// Forgets the last recording, for one at `frames`.
    pub fn start(&mut self, frames: &[Frame; Bone::COUNT]) {
        self.points.clear();
        self.sample_terms.clear();
        self.sample_ranges = [(0, 0); Bone::COUNT];
        self.frames = *frames;
    }
}

impl Refiner {
    /// The data and model-to-data energy (`fit_energy`) of the current pose, which differs
    /// from the last [`Purpose::Record`](super::Purpose) linearisation's only in some bones'
    /// poses, with every correspondence those bones could change searched again. Also returns
    /// how many points were searched.
    pub(super) fn trial_energy(
        &mut self,
        obs: &Observation<'_>,
        use_silhouette: bool,
    ) -> (f64, usize) {
        let p = &self.params.clone();
        self.kin.update(&self.model, &self.layout, &self.current);
        let moved = (0..Bone::COUNT)
            .filter(|&b| self.kin.frames[b] != self.trials.frames[b])
            .fold(0u32, |m, b| m | 1 << b);
        let spheres = self.planes.spheres(&self.kin.frames);
        let shrink = 1.0 / self.current.scale();
        let in_moved = |b: u8| (b as usize) < Bone::COUNT && moved & (1 << b) != 0;
        let (mut data, mut searched) = (0.0f64, 0usize);
        let weighting = ProbabilityWeight::new(p.probability_power);
        for k in 0..self.trials.points.len() {
            let t = self.trials.points[k];
            let i = t.index as usize;
            let x = obs.points[i] * shrink;
            let alternative = obs.alternatives.get(i).copied().unwrap_or(u8::MAX);
            let mut near = false;
            let mut rest = moved;
            while rest != 0 && !near {
                let c = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                near = !spheres.beyond(c, &x, t.reach);
            }
            let candidate = [t.label, alternative, self.held[i].bone, t.bone]
                .into_iter()
                .any(in_moved);
            if !(near || candidate) {
                data += t.term;
                continue;
            }
            searched += 1;
            let label = t.label as usize;
            // A recorded point had a match; its label's bone did not move when its match is
            // on an ignored face (the forearm's cut end), so it has one again.
            if let Some((b, m)) = self.search_point(obs, &spheres, i, &x, label, p.reassign_mm) {
                let e = -m.distance;
                let w = weighting.of(obs.weights[i]);
                data += energy_term(e as f64, data_weight(p, e, w, b));
            }
        }
        // The normal equations start from nothing and take the data's sum first.
        let mut energy = 0.0 + data;
        if let Some(silhouette) = obs.silhouette.filter(|_| use_silhouette) {
            let scale = self.current.scale();
            for (b, samples) in self.samples.iter().enumerate() {
                if moved & (1 << b) == 0 {
                    let (from, to) = self.trials.sample_ranges[b];
                    for &t in &self.trials.sample_terms[from..to] {
                        energy += t;
                    }
                    continue;
                }
                for s in samples {
                    let q = self.kin.poses[b] * s;
                    let r = sample_residuals(silhouette, &q, scale, shrink, p);
                    for k in 0..r.n {
                        energy += energy_term(r.e[k] as f64, r.w[k]);
                    }
                }
            }
        }
        (energy, searched)
    }
}
