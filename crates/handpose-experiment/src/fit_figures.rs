//! Figures of the fit alone: joint errors split by whether the camera sees the joint's bone,
//! quantiles of per-frame times, and how many frames a perturbed track takes to come back
//! (counted here; [`crate::perturb`] runs the perturbed tracks).

use handpose_depth::LabelImage;
use handpose_eval::JointErrors;
use handpose_model::{Bone, HandModel, ICVL_LANDMARKS};

/// Pixels of a bone in a frame's label image from which the bone counts as seen. A fully
/// visible fingertip (the smallest bone) covers about 100–150 pixels of a 320×240 frame at
/// 30–45 cm; under 20 it is a sliver along a silhouette or a few pixels between fingers,
/// which the 1 cm voxels sample with one or two points and the fit cannot place a bone on.
pub const SEEN_MIN_PIXELS: usize = 20;

/// The bone each ICVL joint rides on (the model's landmark bone: a joint centre belongs to
/// its child bone, a tip to the distal bone, the palm point to the palm), by bone index.
pub fn icvl_joint_bones(model: &HandModel) -> [usize; 16] {
    ICVL_LANDMARKS.map(|l| model.landmark_local(l).0.index())
}

/// Which of the 17 bones cover at least `min_pixels` pixels of `labels` (labels above 16,
/// background and none, count for no bone).
pub fn bones_seen(labels: &LabelImage, min_pixels: usize) -> [bool; Bone::COUNT] {
    let mut counts = [0usize; Bone::COUNT];
    for &l in labels.labels() {
        if let Some(c) = counts.get_mut(l as usize) {
            *c += 1;
        }
    }
    counts.map(|c| c >= min_pixels)
}

/// Which of the 16 ICVL joints lie on a seen bone, for joints mapped to bones by `bones`
/// ([`icvl_joint_bones`]).
pub fn joints_seen(labels: &LabelImage, bones: &[usize; 16], min_pixels: usize) -> [bool; 16] {
    let seen = bones_seen(labels, min_pixels);
    bones.map(|b| seen[b])
}

/// Mean joint error over the joints on seen bones and over the others.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeenSplit {
    /// Mean error of the joints on seen bones (mm); `None` when there are none.
    pub mean_seen_mm: Option<f64>,
    /// Mean error of the joints on hidden bones (mm); `None` when there are none.
    pub mean_hidden_mm: Option<f64>,
    /// Joints on seen bones, over all the split's frames.
    pub joints_seen: usize,
    /// Joints on hidden bones.
    pub joints_hidden: usize,
    /// Frames with a label image (the frames the split is over).
    pub frames: usize,
}

/// Splits `errors` (frames × joints) by `seen` (one entry per frame, `None` for a frame
/// without a label image, which is left out). `None` when no frame has a label image or the
/// masks do not match the errors, rather than a split made up from part of them.
pub fn seen_split(errors: &JointErrors, seen: &[Option<[bool; 16]>]) -> Option<SeenSplit> {
    if seen.len() != errors.frames() || errors.joints() != 16 {
        return None;
    }
    let (mut sum, mut n) = ([0.0f64; 2], [0usize; 2]);
    let mut frames = 0;
    for (f, mask) in seen.iter().enumerate() {
        let Some(mask) = mask else { continue };
        frames += 1;
        for (&e, &s) in errors.frame(f).iter().zip(mask) {
            let i = usize::from(!s);
            sum[i] += e;
            n[i] += 1;
        }
    }
    if frames == 0 {
        return None;
    }
    let mean = |i: usize| (n[i] > 0).then(|| sum[i] / n[i] as f64);
    Some(SeenSplit {
        mean_seen_mm: mean(0),
        mean_hidden_mm: mean(1),
        joints_seen: n[0],
        joints_hidden: n[1],
        frames,
    })
}

/// The value at quantile `q` (0.5 the median) of `values`, nearest rank; `None` when empty.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    (n > 0).then(|| v[((n - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize])
}

/// When a perturbed track counts as back: its error within this factor of the unperturbed
/// track's on the same frame ...
pub const CONVERGED_RATIO: f64 = 1.2;

/// ... plus this slack (mm), because on frames where the unperturbed error is a few mm (the
/// oracle's best) 20 % of it is below what two tracks of the same pose differ by for a few
/// frames after one was moved (the temporal prior still carries the move).
pub const CONVERGED_SLACK_MM: f64 = 0.5;

/// The first frame after a perturbation (1 for the frame right after it) whose mean error
/// `perturbed[i]` is within `ratio × reference[i] + slack_mm`; `None` if none of them is.
pub fn frames_to_converge(
    perturbed: &[f64],
    reference: &[f64],
    ratio: f64,
    slack_mm: f64,
) -> Option<usize> {
    perturbed
        .iter()
        .zip(reference)
        .position(|(&p, &r)| p <= ratio * r + slack_mm)
        .map(|i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_follows_the_masks_and_leaves_out_unlabelled_frames() {
        // Frame 0: joints 0..8 seen (error 1), 8..16 hidden (error 3); frame 1 has no labels
        // (error 100, which must not count); frame 2: all seen (error 2).
        let mut e = vec![1.0; 8];
        e.extend([3.0; 8]);
        e.extend([100.0; 16]);
        e.extend([2.0; 16]);
        let errors = JointErrors::from_errors(16, e).unwrap();
        let mut m0 = [true; 16];
        m0[8..].fill(false);
        let s = seen_split(&errors, &[Some(m0), None, Some([true; 16])]).unwrap();
        assert_eq!((s.joints_seen, s.joints_hidden, s.frames), (24, 8, 2));
        assert!((s.mean_seen_mm.unwrap() - (8.0 + 32.0) / 24.0).abs() < 1e-12);
        assert_eq!(s.mean_hidden_mm, Some(3.0));
        assert_eq!(seen_split(&errors, &[None, None, None]), None);
        assert_eq!(seen_split(&errors, &[None]), None, "masks for other frames");
        let all = seen_split(&errors, &[Some([true; 16]); 3]).unwrap();
        assert_eq!(all.mean_hidden_mm, None);
    }

    #[test]
    fn bones_need_enough_pixels_to_be_seen() {
        let mut px = vec![17u8; 100];
        px[..20].fill(Bone::Palm.index() as u8);
        px[20..39].fill(Bone::IndexDistal.index() as u8);
        px[39] = LabelImage::NONE;
        let img = LabelImage::new(10, 10, px).unwrap();
        let seen = bones_seen(&img, SEEN_MIN_PIXELS);
        assert!(seen[Bone::Palm.index()]);
        assert!(!seen[Bone::IndexDistal.index()], "19 pixels are not enough");
        assert_eq!(seen.iter().filter(|&&s| s).count(), 1);
        let bones = icvl_joint_bones(&HandModel::mean());
        assert_eq!(bones[0], Bone::Palm.index());
        // Index root, mid and tip are ICVL's PIP, DIP and tip: middle, distal, distal.
        assert_eq!(
            bones[4..7],
            [
                Bone::IndexMiddle.index(),
                Bone::IndexDistal.index(),
                Bone::IndexDistal.index()
            ]
        );
        let joints = joints_seen(&img, &bones, SEEN_MIN_PIXELS);
        assert_eq!(
            joints.iter().filter(|&&s| s).count(),
            1,
            "the palm point only"
        );
    }

    #[test]
    fn convergence_is_the_first_frame_back_within_the_bound() {
        let reference = [10.0, 10.0, 10.0, 10.0];
        // 12.5 is the bound (10 × 1.2 + 0.5): the third frame is back, the second is not.
        assert_eq!(
            frames_to_converge(&[30.0, 12.6, 12.5, 11.0], &reference, 1.2, 0.5),
            Some(3)
        );
        assert_eq!(frames_to_converge(&[9.0], &reference, 1.2, 0.5), Some(1));
        assert_eq!(frames_to_converge(&[20.0; 4], &reference, 1.2, 0.5), None);
        assert_eq!(frames_to_converge(&[], &reference, 1.2, 0.5), None);
    }

    #[test]
    fn quantiles_take_the_nearest_rank() {
        let v: Vec<f64> = (1..=20).rev().map(f64::from).collect();
        assert_eq!(quantile(&v, 0.5), Some(11.0));
        assert_eq!(quantile(&v, 0.95), Some(19.0));
        assert_eq!(quantile(&v, 1.0), Some(20.0));
        assert_eq!(quantile(&[], 0.5), None);
    }
}
