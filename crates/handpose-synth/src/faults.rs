//! Synthetic sequences with one fault in them, for testing the tracker: the hand leaves the view
//! and comes back, a second hand appears nearer the camera, the hand turns suddenly, frames are
//! dropped, or depth holes cover part of the hand.
//!
//! Each faulty sequence has a *twin* without the fault, the same frames as a tracker that never
//! met the fault would see them, so that the error after the fault can be set against the
//! twin's on the same frames ([`FaultySequence::source`] maps a faulty frame to the twin's).

use crate::dataset::{FrameMaker, SequencePlan, SynthFrame, ValidSynthParams, plan_sequence};
use crate::{BACKGROUND, Error, NO_DEPTH, Result};
use handpose_model::HandPose;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// What goes wrong, from frame `at` of a [`FaultSpec`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// The hand (and arm) is out of the view for `frames` frames, then back where it would
    /// have been.
    Leaves {
        /// Frames out of view.
        frames: usize,
    },
    /// A second hand (another sequence's hand and motion) from `at` on, its palm `nearer_mm`
    /// nearer the camera than the tracked one's and `side_mm` to its side (+x); it is not the
    /// tracked hand, so its pixels are labelled background.
    NearerHand {
        /// How much nearer (mm).
        nearer_mm: f32,
        /// How far to the side (mm).
        side_mm: f32,
    },
    /// From `at` on, the hand is turned by `degrees` about the camera's optical axis through
    /// its palm: between two frames.
    Turn {
        /// The turn (degrees).
        degrees: f32,
    },
    /// `frames` frames are lost after frame `at - 1`: the next frame is `frames` later in the
    /// motion, and its index and timestamp jump.
    Dropped {
        /// Frames lost.
        frames: usize,
    },
    /// For `frames` frames, discs of no depth over the hand until `fraction` of its pixels
    /// have none.
    Holes {
        /// Frames with holes.
        frames: usize,
        /// Fraction of the hand's pixels lost (0..1).
        fraction: f32,
    },
}

impl Fault {
    /// A short name for tables.
    pub fn name(&self) -> &'static str {
        match self {
            Fault::Leaves { .. } => "leaves the view",
            Fault::NearerHand { .. } => "second hand nearer",
            Fault::Turn { .. } => "sudden turn",
            Fault::Dropped { .. } => "frames dropped",
            Fault::Holes { .. } => "depth holes",
        }
    }
}

/// A fault, when it starts, and the sequence's length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultSpec {
    /// The fault.
    pub fault: Fault,
    /// The first faulty frame (0-based).
    pub at: usize,
    /// Frames of the faulty sequence.
    pub frames: usize,
}

impl FaultSpec {
    /// The first frame at which the tracker is asked to be back on the hand: the first after
    /// the fault for those that last ([`Fault::Leaves`], [`Fault::Holes`]), else the first
    /// faulty frame.
    pub fn recovery_start(&self) -> usize {
        match self.fault {
            Fault::Leaves { frames } | Fault::Holes { frames, .. } => self.at + frames,
            _ => self.at,
        }
    }

    /// Frames of the motion the sequence is cut from (dropped frames included).
    pub fn source_frames(&self) -> usize {
        match self.fault {
            Fault::Dropped { frames } => self.frames + frames,
            _ => self.frames,
        }
    }

    /// Checks the spec against a motion of `available` frames: `0 < at < frames`, the motion
    /// long enough, a lasting fault over before the last frame, distances and angles finite,
    /// the holes' fraction within 0..=1.
    pub fn check(&self, available: usize) -> Result<()> {
        let bad = |why: String| Err(Error::param("faults.spec", format!("{self:?}: {why}")));
        if self.at == 0 || self.at >= self.frames {
            return bad("needs 0 < at < frames".into());
        }
        if self.recovery_start() >= self.frames {
            return bad("the fault must end before the sequence does".into());
        }
        if available < self.source_frames() {
            return bad(format!(
                "needs a motion of {} frames, the configuration has {available}",
                self.source_frames()
            ));
        }
        match self.fault {
            Fault::NearerHand { nearer_mm, side_mm }
                if !(nearer_mm.is_finite() && side_mm.is_finite()) =>
            {
                bad("nearer_mm and side_mm must be finite".into())
            }
            Fault::Turn { degrees } if !degrees.is_finite() => bad("degrees must be finite".into()),
            Fault::Holes { fraction, .. } if !(0.0..=1.0).contains(&fraction) => {
                bad("fraction must be within 0..=1".into())
            }
            _ => Ok(()),
        }
    }
}

/// Renders a faulty sequence and its twin (see the [module docs](self)).
pub struct FaultySequence {
    spec: FaultSpec,
    index: usize,
    seed: u64,
    faulty: SequencePlan,
    twin: SequencePlan,
    maker: FrameMaker,
    second: Option<(SequencePlan, FrameMaker)>,
}

/// One frame of a faulty sequence.
#[derive(Clone, Debug)]
pub struct FaultFrame {
    /// The frame, with the tracked hand's truth.
    pub frame: SynthFrame,
    /// Whether the tracked hand is in view.
    pub hand_in_view: bool,
}

/// Out of view: far to the side of any camera's frustum at hand distances.
const AWAY_MM: f32 = 5000.0;

impl FaultySequence {
    /// Sequence `index` of `config` (its hand, motion and background) with `spec`'s fault;
    /// a spec that [`FaultSpec::check`] refuses against `config`'s frames is an
    /// [`Error::Param`].
    pub fn new(config: &ValidSynthParams, index: usize, spec: FaultSpec) -> Result<Self> {
        let p = config.params();
        spec.check(p.frames)?;
        let plan = plan_sequence(config, index)?;
        let mut faulty = plan.clone();
        let mut twin = plan;
        let mut second = None;
        match spec.fault {
            Fault::Leaves { frames } => {
                let away = Translation3::new(AWAY_MM, 0.0, 0.0);
                for pose in &mut faulty.poses[spec.at..(spec.at + frames).min(spec.frames)] {
                    pose.root = away * pose.root;
                }
            }
            Fault::Turn { degrees } => {
                let turn =
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), degrees.to_radians());
                for (s, pose) in faulty.poses.iter_mut().enumerate().skip(spec.at) {
                    *pose = turned(pose, &turn);
                    twin.poses[s] = pose.clone();
                }
                for pose in &mut twin.poses[..spec.at] {
                    *pose = turned(pose, &turn);
                }
            }
            Fault::NearerHand { nearer_mm, side_mm } => {
                let mut other = plan_sequence(config, index + 1_000)?;
                other.background = None;
                for (mine, theirs) in faulty.poses.iter().zip(&mut other.poses) {
                    let target =
                        mine.root.translation.vector + Vector3::new(side_mm, 0.0, -nearer_mm);
                    let shift = target - theirs.root.translation.vector;
                    theirs.root = Translation3::from(shift) * theirs.root;
                }
                let maker = FrameMaker::new(config, &other.model)?;
                second = Some((other, maker));
            }
            Fault::Dropped { .. } | Fault::Holes { .. } => {}
        }
        let maker = FrameMaker::new(config, &faulty.model)?;
        Ok(FaultySequence {
            spec,
            index,
            seed: p.seed,
            faulty,
            twin,
            maker,
            second,
        })
    }

    /// The spec.
    pub fn spec(&self) -> &FaultSpec {
        &self.spec
    }

    /// The twin's frame that faulty frame `i` shows (they differ only with dropped frames).
    pub fn source(&self, i: usize) -> usize {
        match self.spec.fault {
            Fault::Dropped { frames } if i >= self.spec.at => i + frames,
            _ => i,
        }
    }

    /// Frames of the twin ([`FaultSpec::source_frames`]).
    pub fn twin_frames(&self) -> usize {
        self.spec.source_frames()
    }

    /// Frame `i` of the twin: the motion without the fault (turned throughout for
    /// [`Fault::Turn`]).
    pub fn twin(&mut self, i: usize) -> SynthFrame {
        self.maker.make(&self.twin, self.index, i)
    }

    /// Frame `i` of the faulty sequence.
    pub fn frame(&mut self, i: usize) -> FaultFrame {
        let (at, fault) = (self.spec.at, self.spec.fault);
        let s = self.source(i);
        // A dropped frame's successor keeps its own index and timestamp, as a camera's would.
        let mut frame = self.maker.make(&self.faulty, self.index, s);
        let mut hand_in_view = true;
        match fault {
            Fault::Leaves { frames } if (at..at + frames).contains(&i) => hand_in_view = false,
            Fault::NearerHand { .. } if i >= at => {
                let (plan, maker) = self.second.as_mut().expect("made with the fault");
                let other = maker.make(plan, self.index + 1_000, s);
                nearer_wins(&mut frame, &other);
            }
            Fault::Holes { frames, fraction } if (at..at + frames).contains(&i) => {
                let mut rng = Pcg64Mcg::seed_from_u64(handpose_depth::seed::mix(&[
                    self.seed,
                    self.index as u64,
                    i as u64,
                    0x401e,
                ]));
                holes(&mut frame, fraction, &mut rng);
            }
            _ => {}
        }
        FaultFrame {
            frame,
            hand_in_view,
        }
    }
}

/// `pose` turned by `r` about its palm's origin.
fn turned(pose: &HandPose, r: &UnitQuaternion<f32>) -> HandPose {
    let c = pose.root.translation.vector;
    let g: Isometry3<f32> = Translation3::from(c) * r * Translation3::from(-c);
    HandPose {
        root: g * pose.root,
        joints: pose.joints,
    }
}

/// Puts `other` into `frame` wherever it is nearer, as background.
fn nearer_wins(frame: &mut SynthFrame, other: &SynthFrame) {
    let (od, ol) = (other.depth.depth(), other.labels.labels());
    let depth = frame.depth.depth_mut();
    let labels = frame.labels.labels_mut();
    for (i, (&d, &l)) in od.iter().zip(ol).enumerate() {
        if d > 0 && l != NO_DEPTH && (depth[i] == 0 || d < depth[i]) {
            depth[i] = d;
            labels[i] = BACKGROUND;
        }
    }
}

/// Radius of one hole (pixels): a few millimetres of hand at arm's length.
const HOLE_RADIUS_PX: i32 = 5;

/// Zeroes discs of the hand (labels below [`BACKGROUND`]) until `fraction` of its pixels have
/// no depth.
fn holes(frame: &mut SynthFrame, fraction: f32, rng: &mut Pcg64Mcg) {
    let w = frame.depth.width() as i32;
    let h = frame.depth.height() as i32;
    let hand: Vec<usize> = frame
        .labels
        .labels()
        .iter()
        .enumerate()
        .filter(|&(_, &l)| l < BACKGROUND)
        .map(|(i, _)| i)
        .collect();
    let goal = (hand.len() as f32 * fraction).ceil() as usize;
    let mut lost = 0;
    while lost < goal {
        let c = hand[rng.random_range(0..hand.len())] as i32;
        let (cx, cy) = (c % w, c / w);
        for y in (cy - HOLE_RADIUS_PX).max(0)..(cy + HOLE_RADIUS_PX + 1).min(h) {
            for x in (cx - HOLE_RADIUS_PX).max(0)..(cx + HOLE_RADIUS_PX + 1).min(w) {
                let (dx, dy) = (x - cx, y - cy);
                if dx * dx + dy * dy > HOLE_RADIUS_PX * HOLE_RADIUS_PX {
                    continue;
                }
                let i = (y * w + x) as usize;
                if frame.labels.labels()[i] < BACKGROUND {
                    frame.depth.depth_mut()[i] = 0;
                    frame.labels.labels_mut()[i] = NO_DEPTH;
                    lost += 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{SceneParams, SynthParams};

    fn config(frames: usize) -> ValidSynthParams {
        let mut p = SynthParams::icvl(7, 1, frames);
        p.scene = SceneParams::empty();
        p.check().unwrap()
    }

    fn spec(fault: Fault) -> FaultSpec {
        FaultSpec {
            fault,
            at: 3,
            frames: 8,
        }
    }

    fn hand_pixels(f: &SynthFrame) -> usize {
        f.labels
            .labels()
            .iter()
            .filter(|&&l| l < BACKGROUND)
            .count()
    }

    #[test]
    fn bad_specs_are_parameter_errors() {
        let c = config(8);
        for (fault, at, frames) in [
            (Fault::Leaves { frames: 2 }, 0, 8),
            (Fault::Leaves { frames: 2 }, 8, 8),
            (Fault::Dropped { frames: 5 }, 3, 8),
            (Fault::Leaves { frames: 5 }, 3, 8),
            (Fault::Turn { degrees: f32::NAN }, 3, 8),
            (
                Fault::NearerHand {
                    nearer_mm: f32::INFINITY,
                    side_mm: 0.0,
                },
                3,
                8,
            ),
            (
                Fault::Holes {
                    frames: 2,
                    fraction: 1.5,
                },
                3,
                8,
            ),
        ] {
            let s = FaultSpec { fault, at, frames };
            let e = FaultySequence::new(&c, 0, s).err();
            assert!(matches!(e, Some(Error::Param { .. })), "{s:?}: {e:?}");
        }
    }

    #[test]
    fn the_hand_is_gone_while_away_and_frames_repeat_exactly() {
        let c = config(8);
        let mut seq = FaultySequence::new(&c, 0, spec(Fault::Leaves { frames: 2 })).unwrap();
        for i in 0..8 {
            let f = seq.frame(i);
            let away = (3..5).contains(&i);
            assert_eq!(f.hand_in_view, !away);
            assert_eq!(hand_pixels(&f.frame) == 0, away, "frame {i}");
            // Outside the fault the frame is the twin's.
            if !away {
                assert_eq!(f.frame.depth.depth(), seq.twin(i).depth.depth());
            }
        }
        let a = seq.frame(5).frame;
        assert_eq!(a.depth.depth(), seq.frame(5).frame.depth.depth());
    }

    #[test]
    fn holes_take_the_fraction_of_the_hand() {
        let c = config(8);
        let fault = Fault::Holes {
            frames: 2,
            fraction: 0.5,
        };
        let mut seq = FaultySequence::new(&c, 0, spec(fault)).unwrap();
        let (holed, whole) = (seq.frame(3).frame, seq.twin(3));
        let (h, w) = (hand_pixels(&holed), hand_pixels(&whole));
        assert!(w > 0 && h <= w / 2, "{h} of {w} hand pixels left");
        // Only hand pixels are taken: what is not hand is untouched.
        for ((&l, &d), (&l0, &d0)) in holed
            .labels
            .labels()
            .iter()
            .zip(holed.depth.depth())
            .zip(whole.labels.labels().iter().zip(whole.depth.depth()))
        {
            if l0 >= BACKGROUND {
                assert_eq!((l, d), (l0, d0));
            }
        }
        // After the holes' two frames the frame is whole again.
        assert_eq!(seq.frame(5).frame.depth.depth(), seq.twin(5).depth.depth());
    }

    #[test]
    fn the_second_hand_is_nearer_and_background() {
        let c = config(8);
        let fault = Fault::NearerHand {
            nearer_mm: 150.0,
            side_mm: 120.0,
        };
        let mut seq = FaultySequence::new(&c, 0, spec(fault)).unwrap();
        let (f, twin) = (seq.frame(4).frame, seq.twin(4));
        let changed: Vec<usize> = (0..f.depth.depth().len())
            .filter(|&i| f.depth.depth()[i] != twin.depth.depth()[i])
            .collect();
        assert!(!changed.is_empty());
        for i in changed {
            assert_eq!(f.labels.labels()[i], BACKGROUND);
            let d0 = twin.depth.depth()[i];
            assert!(d0 == 0 || f.depth.depth()[i] < d0);
        }
        assert_eq!(f.joints_uvd, twin.joints_uvd);
    }

    #[test]
    fn dropped_frames_skip_the_motion_and_the_clock() {
        let c = config(13);
        let mut seq = FaultySequence::new(&c, 0, spec(Fault::Dropped { frames: 5 })).unwrap();
        assert_eq!((seq.source(2), seq.source(3)), (2, 8));
        let (before, after) = (seq.frame(2).frame, seq.frame(3).frame);
        assert_eq!(
            after.depth.timestamp_us - before.depth.timestamp_us,
            6 * 1_000_000 / 30
        );
        assert_eq!(after.depth.depth(), seq.twin(8).depth.depth());
    }

    #[test]
    fn the_turn_is_about_the_optical_axis_through_the_palm() {
        let c = config(8);
        let mut seq = FaultySequence::new(&c, 0, spec(Fault::Turn { degrees: 90.0 })).unwrap();
        // The twin is turned throughout, so from the turn on the two are the same frames ...
        assert_eq!(seq.frame(5).frame.depth.depth(), seq.twin(5).depth.depth());
        // ... and before it the faulty one is the untouched motion, a quarter turn away about
        // the palm's origin.
        let (f, t) = (seq.frame(1).frame, seq.twin(1));
        let k = c.params().intrinsics;
        let centre = f.bone_poses[handpose_model::Bone::Palm.index()]
            .translation
            .vector;
        let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 90f32.to_radians());
        for (a, b) in f.joints_uvd.iter().zip(&t.joints_uvd) {
            let (a, b) = (k.uvd_to_xyz(a).coords, k.uvd_to_xyz(b).coords);
            let off = (r * (a - centre) + centre - b).norm();
            assert!(off < 0.5, "{off} mm");
        }
    }
}
