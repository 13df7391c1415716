//! Joint names of the benchmarks, in their files' order, for tables and plots.

use handpose_depth::Dataset;

/// ICVL's 16 joints (the dataset's label description).
pub const ICVL_JOINTS: [&str; 16] = [
    "Palm", "Thumb.R", "Thumb.M", "Thumb.T", "Index.R", "Index.M", "Index.T", "Mid.R", "Mid.M",
    "Mid.T", "Ring.R", "Ring.M", "Ring.T", "Pinky.R", "Pinky.M", "Pinky.T",
];

/// NYU's 14 evaluation joints in file order (ids 0 3 6 9 12 15 18 21 24 25 27 30 31 32 of the
/// 36: F1 is the little finger, F4 the index), named as awesome-hand-pose-estimation's
/// `compute_error.py` names them after reversing the order.
pub const NYU_JOINTS: [&str; 14] = [
    "Pinky.T", "Pinky.R", "Ring.T", "Ring.R", "Mid.T", "Mid.R", "Index.T", "Index.R", "Thumb.T",
    "Thumb.R2", "Thumb.R1", "Wrist2", "Wrist1", "Palm",
];

/// MSRA 2015's 21 joints (the dataset readme's order).
pub const MSRA_JOINTS: [&str; 21] = [
    "Wrist", "Index.M", "Index.P", "Index.D", "Index.T", "Mid.M", "Mid.P", "Mid.D", "Mid.T",
    "Ring.M", "Ring.P", "Ring.D", "Ring.T", "Pinky.M", "Pinky.P", "Pinky.D", "Pinky.T", "Thumb.M",
    "Thumb.P", "Thumb.D", "Thumb.T",
];

/// The joint names of `dataset`, as many as [`Dataset::joint_count`].
pub fn joint_names(dataset: Dataset) -> &'static [&'static str] {
    match dataset {
        Dataset::Icvl => &ICVL_JOINTS,
        Dataset::Nyu => &NYU_JOINTS,
        Dataset::Msra => &MSRA_JOINTS,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_name_per_joint() {
        for d in [Dataset::Icvl, Dataset::Nyu, Dataset::Msra] {
            assert_eq!(joint_names(d).len(), d.joint_count(), "{d}");
        }
    }
}
