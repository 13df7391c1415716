//! Which estimator the tracker runs: the paper's combined method or one of its two baselines.

/// Which estimator the tracker runs; all three share the segmentation and the machinery.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// The paper: forest labels bind voxels to bodies, the rigid-body fit converges on them.
    Combined,
    /// Forest only: each joint from its bones' label centroids, no physics.
    ForestOnly,
    /// Model only (Melax): each voxel bound to its nearest body, no forest after the start.
    ModelOnly,
}

impl Method {
    /// All three, paper first.
    pub const ALL: [Method; 3] = [Method::Combined, Method::ForestOnly, Method::ModelOnly];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Combined => "combined",
            Method::ForestOnly => "forest-only",
            Method::ModelOnly => "model-only",
        }
    }
}
