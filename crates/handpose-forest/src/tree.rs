//! One decision tree: flat nodes breadth-first, the leaves' distributions, and the one-pixel
//! walk down it.

use crate::feature::{DepthView, Offsets, evaluate};
use serde::{Deserialize, Serialize};

/// Marks a leaf in [`Node::next`].
pub(crate) const LEAF: u32 = 1 << 31;

/// One node of a tree, split or leaf, 24 bytes (C layout: inference gathers its fields).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub struct Node {
    /// The split's offsets (unused in a leaf).
    pub offsets: Offsets,
    /// A sample goes left when its feature is `< threshold` (mm).
    pub threshold: i32,
    /// A split: the index of the left child (the right child follows it). A leaf: `1 << 31`
    /// plus the index of its distribution.
    pub next: u32,
}

impl Node {
    pub(crate) fn placeholder() -> Self {
        Node::leaf(0)
    }

    pub(crate) fn leaf(index: u32) -> Self {
        Node {
            offsets: Offsets {
                u: [0.0; 2],
                v: [0.0; 2],
            },
            threshold: 0,
            next: LEAF | index,
        }
    }

    /// The leaf's distribution index, or `None` for a split.
    #[inline]
    pub fn leaf_index(&self) -> Option<usize> {
        (self.next & LEAF != 0).then_some((self.next & !LEAF) as usize)
    }
}

/// One tree: nodes breadth-first in one vector, the leaves' normalised distributions in another
/// (`classes` values each).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tree {
    /// Nodes; the root is 0.
    pub nodes: Vec<Node>,
    /// Leaf `i`'s distribution is `leaves[i * classes..(i + 1) * classes]`.
    pub leaves: Vec<f32>,
}

impl Tree {
    /// Number of leaves.
    pub fn num_leaves(&self, classes: usize) -> usize {
        self.leaves.len() / classes
    }

    /// The depth of the deepest leaf (root = 0).
    pub fn depth(&self) -> usize {
        let mut depth = vec![0usize; self.nodes.len()];
        let mut max = 0;
        for (i, n) in self.nodes.iter().enumerate() {
            if n.leaf_index().is_none() {
                let c = n.next as usize;
                depth[c] = depth[i] + 1;
                depth[c + 1] = depth[i] + 1;
                max = max.max(depth[i] + 1);
            }
        }
        max
    }

    /// The leaf distribution reached by the pixel.
    #[inline(always)]
    pub(crate) fn leaf<'a>(
        &'a self,
        view: &DepthView,
        x: f32,
        y: f32,
        inv: f32,
        classes: usize,
    ) -> &'a [f32] {
        let mut i = 0usize;
        loop {
            let n = &self.nodes[i];
            if n.next & LEAF != 0 {
                let l = (n.next & !LEAF) as usize * classes;
                return &self.leaves[l..l + classes];
            }
            let f = evaluate(view, x, y, inv, &n.offsets);
            i = n.next as usize + usize::from(f >= n.threshold);
        }
    }

    /// Checks that every index points inside the tree (so inference cannot go out of bounds).
    pub(crate) fn validate(&self, classes: usize) -> std::result::Result<(), String> {
        if self.nodes.is_empty() {
            return Err("a tree has no nodes".into());
        }
        if !self.leaves.len().is_multiple_of(classes) {
            return Err(format!(
                "leaf distributions hold {} values, not a multiple of {classes} classes",
                self.leaves.len()
            ));
        }
        if let Some(i) = self
            .leaves
            .iter()
            .position(|p| !(p.is_finite() && *p >= 0.0))
        {
            return Err(format!(
                "leaf {} holds probability {} for class {} (finite and >= 0 expected)",
                i / classes,
                self.leaves[i],
                i % classes
            ));
        }
        let leaves = self.leaves.len() / classes;
        for (i, n) in self.nodes.iter().enumerate() {
            match n.leaf_index() {
                Some(l) if l >= leaves => {
                    return Err(format!("node {i} names leaf {l} of {leaves}"));
                }
                None if (n.next as usize) <= i || n.next as usize + 1 >= self.nodes.len() => {
                    // Children strictly after their parent also rule out cycles: every walk
                    // moves forward, so it ends within the tree's length.
                    return Err(format!(
                        "node {i} names children {} and {} of {} nodes (expected indices after {i} and below {})",
                        n.next,
                        u64::from(n.next) + 1,
                        self.nodes.len(),
                        self.nodes.len()
                    ));
                }
                None if !n
                    .offsets
                    .u
                    .iter()
                    .chain(&n.offsets.v)
                    .all(|x| x.is_finite()) =>
                {
                    return Err(format!("node {i} has non-finite offsets"));
                }
                _ => {}
            }
        }
        Ok(())
    }
}
