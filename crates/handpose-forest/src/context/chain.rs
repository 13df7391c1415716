//! Auto-context stages in turn (Tu's iterations): each relabels what the one before gave.

use super::{ContextForest, ContextScratch};
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// Auto-context stages run in order; what a model file holds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContextChain {
    /// The stages, first to last.
    pub stages: Vec<ContextForest>,
}

impl ContextChain {
    /// A chain of one stage.
    pub fn one(stage: ContextForest) -> ContextChain {
        ContextChain {
            stages: vec![stage],
        }
    }

    /// Number of stages.
    pub fn len(&self) -> usize {
        self.stages.len()
    }

    /// No stage.
    pub fn is_empty(&self) -> bool {
        self.stages.is_empty()
    }

    /// Runs every stage in turn on the points' distributions (see [`ContextForest::refine`]).
    pub fn refine(&self, points: &[Point3<f32>], dist: &mut [f32], scratch: &mut ContextScratch) {
        for stage in &self.stages {
            stage.refine(points, dist, scratch);
        }
    }
}
