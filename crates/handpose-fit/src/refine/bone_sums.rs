//! The data term's normal equations summed per bone first.
//!
//! A residual `n·(p − x)` on a bone has, for every parameter that moves the bone, the
//! derivative `t·φ`: `φ = (p × n, n, rate)` is the point's own 7-vector (its line's Plücker
//! coordinates and the scale's rate) and `t = (a, c × a, 0)` the parameter's twist (axis `a`
//! through centre `c`; a translation is `(0, e, 0)`, the scale `(0, 0, 1)`). So each point
//! adds only to its bone's 7×7 sum of `w·φφᵀ`, and the sums meet the twists once per bone and
//! step: a point costs 35 multiply-adds instead of a row of up to 13 derivatives and its
//! 91-entry outer product.

use super::dofs::{DofLayout, MAX_DOFS};
use super::jacobian::Kinematics;
use super::normal_equations::NormalEquations;
use handpose_model::Bone;
use nalgebra::{Point3, Vector3};

/// Entries of a packed lower triangle of a 7×7 matrix.
const PACKED: usize = 28;

/// Each bone's `Σ w·φφᵀ`, `Σ w·e·φ` and `½·Σ w·e²`.
#[derive(Clone, Debug)]
pub struct BoneSums {
    h: [[f64; PACKED]; Bone::COUNT],
    g: [[f64; 7]; Bone::COUNT],
    energy: f64,
    used: [bool; Bone::COUNT],
}

impl Default for BoneSums {
    fn default() -> Self {
        BoneSums {
            h: [[0.0; PACKED]; Bone::COUNT],
            g: [[0.0; 7]; Bone::COUNT],
            energy: 0.0,
            used: [false; Bone::COUNT],
        }
    }
}

impl BoneSums {
    /// Forgets every residual.
    pub fn clear(&mut self) {
        *self = BoneSums::default();
    }

    /// Adds the residual `e` (weight `w`) of a point whose foot `p` on `bone` has normal `n`
    /// (world frame), its derivative by the log scale being `rate`.
    pub fn add(
        &mut self,
        bone: usize,
        p: &Point3<f32>,
        n: &Vector3<f32>,
        rate: f32,
        e: f64,
        w: f64,
    ) {
        let m = p.coords.cross(n);
        let phi = [
            m.x as f64,
            m.y as f64,
            m.z as f64,
            n.x as f64,
            n.y as f64,
            n.z as f64,
            rate as f64,
        ];
        let h = &mut self.h[bone];
        let mut k = 0;
        for i in 0..7 {
            let wi = w * phi[i];
            for &pj in &phi[..=i] {
                h[k] += wi * pj;
                k += 1;
            }
        }
        for (g, p) in self.g[bone].iter_mut().zip(phi) {
            *g += w * e * p;
        }
        self.energy += 0.5 * w * e * e;
        self.used[bone] = true;
    }

    /// Adds only the energy of a residual (see [`BoneSums::add`]): the energy is the same sum
    /// in the same order, and [`BoneSums::flush`] then adds only it.
    pub fn add_energy(&mut self, e: f64, w: f64) {
        self.energy += 0.5 * w * e * e;
    }

    /// Adds every bone's sums to `ne` through the parameters' twists at `kin`'s pose (only
    /// their energy if `ne` sums only energy).
    pub fn flush(&self, kin: &Kinematics, layout: &DofLayout, ne: &mut NormalEquations) {
        if ne.energy_only() {
            ne.add_energy(self.energy);
            return;
        }
        // Buffers for the largest bone, filled as far as each bone needs: clearing them per
        // bone cost more than the products.
        let mut twists = [[0.0f64; 7]; MAX_DOFS];
        let mut ht = [[0.0f64; 7]; MAX_DOFS];
        let mut grad = [0.0f64; MAX_DOFS];
        for (b, used) in self.used.iter().enumerate() {
            if !used {
                continue;
            }
            let moving = layout.moving(b);
            for (t, &k) in twists.iter_mut().zip(moving) {
                *t = kin.twist(layout, k);
            }
            let twists = &twists[..moving.len()];
            let full = unpack(&self.h[b]);
            // H·t for every twist, then tᵢ·(H·tⱼ).
            for (out, t) in ht.iter_mut().zip(twists) {
                for (r, row) in out.iter_mut().zip(&full) {
                    *r = row.iter().zip(t).map(|(a, b)| a * b).sum();
                }
            }
            for (g, t) in grad.iter_mut().zip(twists) {
                *g = t.iter().zip(&self.g[b]).map(|(a, b)| a * b).sum();
            }
            ne.add_block(
                moving,
                |i, j| dot7(&twists[i], &ht[j]),
                &grad[..moving.len()],
            );
        }
        ne.add_energy(self.energy);
    }
}

fn dot7(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The symmetric 7×7 matrix of a packed lower triangle.
fn unpack(h: &[f64; PACKED]) -> [[f64; 7]; 7] {
    let mut full = [[0.0; 7]; 7];
    for (&v, &(i, j)) in h.iter().zip(&TRIANGLE) {
        full[i][j] = v;
        full[j][i] = v;
    }
    full
}

/// Row and column of each packed entry, row by row.
const TRIANGLE: [(usize, usize); PACKED] = {
    let mut t = [(0, 0); PACKED];
    let (mut i, mut k) = (0, 0);
    while i < 7 {
        let mut j = 0;
        while j <= i {
            t[k] = (i, j);
            j += 1;
            k += 1;
        }
        i += 1;
    }
    t
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::refine::dofs::PoseParams;
    use handpose_model::{HandModel, HandPose, Joint, JointAngles};

    /// The per-bone sums give the same normal equations (gradient, energy and step) as the
    /// rows of derivatives added point by point, at a bent pose with points on every bone.
    #[test]
    fn bone_sums_equal_the_rows_they_replace() {
        let model = HandModel::mean();
        let layout = DofLayout::new(&model);
        let mut pose = HandPose::facing_camera(Point3::new(10.0, -20.0, 400.0));
        for (i, j) in Joint::ALL.iter().enumerate() {
            pose.set_joint_angles(*j, JointAngles::new(0.1 + 0.03 * i as f32, 0.05, 0.0));
        }
        let mut kin = Kinematics::new(&layout);
        kin.update(&model, &layout, &PoseParams::from_pose(&model, &pose, 1.0));
        let (mut rows, mut sums) = (NormalEquations::new(layout.len()), BoneSums::default());
        let mut row = [0.0f64; MAX_DOFS];
        for b in 0..Bone::COUNT {
            for k in 0..5 {
                let f = k as f32;
                let p = kin.poses[b] * Point3::new(3.0 - f, 2.0 * f - 4.0, 6.0 + f);
                let n = Vector3::new(0.2 * f - 0.4, 0.7, 0.5 - 0.1 * f).normalize();
                let (rate, e, w) = (0.3 * f - 1.0, 2.0 - 0.7 * k as f64, 0.5 + 0.1 * k as f64);
                let moving = layout.moving(b);
                let r = &mut row[..moving.len()];
                kin.row(&layout, b, &p, &n, rate, r);
                rows.add(moving, r, e, w);
                sums.add(b, &p, &n, rate, e, w);
            }
        }
        let mut summed = NormalEquations::new(layout.len());
        sums.flush(&kin, &layout, &mut summed);
        // The rows are computed in f32 (a point 400 mm away keeps about 1e-5 of its digits
        // through `p − c`), the sums in f64: they agree to that.
        assert!((rows.energy() - summed.energy()).abs() < 1e-9 * rows.energy());
        for (a, b) in rows.gradient().iter().zip(summed.gradient()) {
            assert!(
                (a - b).abs() < 1e-4 * (1.0 + a.abs()),
                "gradient {a} vs {b}"
            );
        }
        let a = rows.solve(1e-3, 1e-2).expect("solves").to_vec();
        let b = summed.solve(1e-3, 1e-2).expect("solves").to_vec();
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-3 * (1.0 + x.abs()), "step {x} vs {y}");
        }
    }
}
