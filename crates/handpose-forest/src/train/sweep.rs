//! Scoring a node's splits: the weighted Shannon entropy of the two children, updated bin by
//! bin as a sweep moves the threshold up, and the per-tree constants it needs.

use crate::params::{ClassBalance, ValidForestParams};

/// Entries of the `n ln n` table.
const NLNN_TABLE: usize = 1 << 14;

/// Per-tree constants shared by all nodes.
pub(super) struct Ctx {
    pub classes: usize,
    pub thresholds: usize,
    pub shift: u32,
    /// Class weights and their logarithms.
    pub w: Vec<f64>,
    pub lnw: Vec<f64>,
    pub nlnn: Vec<f64>,
}

impl Ctx {
    /// The constants of a tree whose samples have label counts `counts` (over all workers):
    /// with [`ClassBalance::Weighting`] each class present weighs the inverse of its
    /// frequency, otherwise every class weighs 1.
    pub fn new(p: &ValidForestParams, counts: &[u64]) -> Self {
        let classes = p.num_classes();
        let total: u64 = counts.iter().sum();
        let present = counts.iter().filter(|&&c| c > 0).count().max(1);
        let w: Vec<f64> = counts
            .iter()
            .map(|&c| match p.balance {
                ClassBalance::Weighting if c > 0 => total as f64 / (present as f64 * c as f64),
                _ => 1.0,
            })
            .collect();
        Ctx {
            classes,
            thresholds: p.thresholds,
            shift: p.threshold_shift(),
            lnw: w.iter().map(|w| w.ln()).collect(),
            w,
            nlnn: (0..NLNN_TABLE).map(|n| xlnx(n as f64)).collect(),
        }
    }

    /// `c ln c` of the weighted count `c = w_l n`.
    #[inline(always)]
    pub fn term(&self, l: usize, n: u32) -> f64 {
        if n == 0 {
            return 0.0;
        }
        let nf = n as f64;
        let nl = match self.nlnn.get(n as usize) {
            Some(&v) => v,
            None => nf * nf.ln(),
        };
        self.w[l] * (nl + nf * self.lnw[l])
    }

    /// Bins of a candidate's feature values: one more than its thresholds.
    pub fn bins(&self) -> usize {
        self.thresholds + 1
    }
}

/// Scores the splits of one node: weighted Shannon entropy, updated bin by bin.
pub(super) struct Sweep<'a> {
    ctx: &'a Ctx,
    total: &'a [u32],
    wtot: f64,
    s_total: f64,
    left: Vec<u32>,
    sl: f64,
    sr: f64,
    wl: f64,
    wr: f64,
    cur: Option<usize>,
    best_cost: f64,
    best_k: usize,
}

impl<'a> Sweep<'a> {
    /// A sweep over a node whose label counts are `total`.
    pub fn new(ctx: &'a Ctx, total: &'a [u32]) -> Self {
        let wtot: f64 = total
            .iter()
            .enumerate()
            .map(|(l, &n)| ctx.w[l] * n as f64)
            .sum();
        let s_total: f64 = total.iter().enumerate().map(|(l, &n)| ctx.term(l, n)).sum();
        Sweep {
            ctx,
            total,
            wtot,
            s_total,
            left: vec![0; total.len()],
            sl: 0.0,
            sr: s_total,
            wl: 0.0,
            wr: wtot,
            cur: None,
            best_cost: f64::INFINITY,
            best_k: 0,
        }
    }

    /// Entropy of the node itself (nats).
    fn parent_entropy(&self) -> f64 {
        (xlnx(self.wtot) - self.s_total) / self.wtot
    }

    /// Starts over for the next candidate.
    pub fn reset(&mut self) {
        self.left.fill(0);
        self.sl = 0.0;
        self.sr = self.s_total;
        self.wl = 0.0;
        self.wr = self.wtot;
        self.cur = None;
        self.best_cost = f64::INFINITY;
        self.best_k = 0;
    }

    /// Adds `count` samples of `label` in bin `b`; bins must come in ascending order.
    #[inline]
    pub fn add(&mut self, b: usize, label: usize, count: u32) {
        if self.cur != Some(b) {
            if let Some(prev) = self.cur {
                self.close(prev, b);
            }
            self.cur = Some(b);
        }
        let ctx = self.ctx;
        let before = self.left[label];
        let after = before + count;
        let rb = self.total[label] - before;
        let ra = rb - count;
        self.sl += ctx.term(label, after) - ctx.term(label, before);
        self.sr += ctx.term(label, ra) - ctx.term(label, rb);
        let w = ctx.w[label] * count as f64;
        self.wl += w;
        self.wr -= w;
        self.left[label] = after;
    }

    /// Evaluates the split "bins <= prev go left"; `next` is the next non-empty bin, so every
    /// threshold index in `prev..next` gives this split and the middle one is kept.
    #[inline]
    fn close(&mut self, prev: usize, next: usize) {
        if self.wl > 0.0 && self.wr > 1e-9 * self.wtot {
            let cost = xlnx(self.wl) - self.sl + xlnx(self.wr) - self.sr;
            if cost < self.best_cost {
                self.best_cost = cost;
                self.best_k = (prev + next - 1) / 2;
            }
        }
    }

    /// The best threshold index and its information gain, if any split separates samples.
    pub fn result(&self) -> Option<(usize, f64)> {
        self.best_cost.is_finite().then(|| {
            (
                self.best_k,
                self.parent_entropy() - self.best_cost / self.wtot,
            )
        })
    }
}

#[inline]
fn xlnx(x: f64) -> f64 {
    if x > 0.0 { x * x.ln() } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_finds_the_separating_threshold() {
        let ctx = Ctx {
            classes: 2,
            thresholds: 8,
            shift: 0,
            w: vec![1.0; 2],
            lnw: vec![0.0; 2],
            nlnn: (0..16).map(|n| xlnx(n as f64)).collect(),
        };
        let total = [5u32, 5];
        let mut s = Sweep::new(&ctx, &total);
        // Label 0 in bins 1, 2; label 1 in bins 6, 7: any threshold index 2..=5 separates.
        s.add(1, 0, 2);
        s.add(2, 0, 3);
        s.add(6, 1, 4);
        s.add(7, 1, 1);
        let (k, gain) = s.result().unwrap();
        assert_eq!(k, 3, "the middle of 2..=5");
        assert!((gain - std::f64::consts::LN_2).abs() < 1e-12, "{gain}");
    }
}
