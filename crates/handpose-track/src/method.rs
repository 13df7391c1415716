//! Which estimator the tracker runs: the paper's combined method, one of its two baselines, or
//! the joint-space refinement.

/// Which estimator the tracker runs; all three share the segmentation and the machinery.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// The paper: forest labels bind voxels to bodies, the rigid-body fit converges on them.
    Combined,
    /// Forest only: each joint from its bones' label centroids, no physics.
    ForestOnly,
    /// Model only (Melax): each voxel bound to its nearest body, no forest after the start.
    ModelOnly,
    /// Beyond the paper: the forest's labels guide a joint-space Levenberg–Marquardt fit of
    /// the pose ([`handpose_fit::refine`]) instead of the rigid-body simulation.
    Refined,
}

impl Method {
    /// All four: the paper's, its two halves, and the refinement.
    pub const ALL: [Method; 4] = [
        Method::Combined,
        Method::ForestOnly,
        Method::ModelOnly,
        Method::Refined,
    ];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Combined => "combined",
            Method::ForestOnly => "forest-only",
            Method::ModelOnly => "model-only",
            Method::Refined => "refined",
        }
    }
}
