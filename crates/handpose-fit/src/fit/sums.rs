//! Where each body's data asks it to go: the normal equations of one small rigid motion of the
//! body alone (a turn `ω` about its centroid and a shift `v`), solved damped and clamped.
//!
//! The answer is not applied to the body directly: it becomes the target of the body's
//! [`Pull`](crate::world::Pull), an implicit spring solved by rapier together with the joints,
//! their limits and the contacts, so that the articulated hand settles where the data and the
//! constraints agree. Recomputed every simulation step, the targets follow the closest points as
//! they change (an ICP inside the simulation).

use nalgebra::{Isometry3, Matrix6, Point3, Translation3, UnitQuaternion, Vector3, Vector6};

/// `Σ w JᵀJ` and `Σ w Jᵀr` of one body's residuals, with `J = [a × n, n]` the rate of a
/// residual along `n` at lever `a` under the motion `[ω, v]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BodySums {
    h: Matrix6<f32>,
    g: Vector6<f32>,
}

impl BodySums {
    /// No residuals.
    pub const ZERO: BodySums = BodySums {
        h: Matrix6::new(
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0,
        ),
        g: Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// A point-to-plane residual: the body's surface point `s` (unit normal `n`) should move
    /// by `r` along `n`; `c` is the body's centroid.
    #[inline]
    pub fn add_plane(
        &mut self,
        c: &Point3<f32>,
        s: &Point3<f32>,
        n: &Vector3<f32>,
        r: f32,
        w: f32,
    ) {
        let a = (s - c).cross(n);
        let j = Vector6::new(a.x, a.y, a.z, n.x, n.y, n.z);
        self.h.ger(w, &j, &j, 1.0);
        self.g.axpy(w * r, &j, 1.0);
    }

    /// A pull of the centroid by `d` in every direction (no turn).
    #[inline]
    pub fn add_shift(&mut self, d: &Vector3<f32>, w: f32) {
        for k in 0..3 {
            self.h[(3 + k, 3 + k)] += w;
            self.g[3 + k] += w * d[k];
        }
    }

    /// Total weight of the linear rows (`tr` of the shift block).
    pub fn linear_weight(&self) -> f32 {
        self.h[(3, 3)] + self.h[(4, 4)] + self.h[(5, 5)]
    }

    /// Total weight of the angular rows (`tr` of the turn block, mm²).
    pub fn angular_weight(&self) -> f32 {
        self.h[(0, 0)] + self.h[(1, 1)] + self.h[(2, 2)]
    }

    /// The damped least-squares motion `(ω, v)`: Levenberg–Marquardt with `damping` times the
    /// diagonal (directions the data does not constrain stay put), the shift clamped to
    /// `max_shift` mm and the turn to `max_turn` rad. `None` without residuals.
    pub fn solve(
        &self,
        damping: f32,
        max_shift: f32,
        max_turn: f32,
    ) -> Option<(Vector3<f32>, Vector3<f32>)> {
        let lin = self.linear_weight();
        if lin <= 0.0 {
            return None;
        }
        let mut h = self.h;
        // A floor per block keeps a body with its points on a line (or only a centroid pull)
        // solvable; its unconstrained turn stays near zero.
        let floor = [1e-3 * self.angular_weight().max(lin * 25.0), 1e-3 * lin];
        for k in 0..6 {
            h[(k, k)] += damping * h[(k, k)] + floor[k / 3];
        }
        let x = h.cholesky()?.solve(&self.g);
        let mut turn = Vector3::new(x[0], x[1], x[2]);
        let mut shift = Vector3::new(x[3], x[4], x[5]);
        let (t, s) = (turn.norm(), shift.norm());
        if t > max_turn {
            turn *= max_turn / t;
        }
        if s > max_shift {
            shift *= max_shift / s;
        }
        Some((turn, shift))
    }
}

/// `pose` moved by the turn `ω` about `c` and then the shift `v`.
pub(crate) fn moved(
    pose: &Isometry3<f32>,
    c: &Point3<f32>,
    turn: &Vector3<f32>,
    shift: &Vector3<f32>,
) -> Isometry3<f32> {
    Translation3::from(c.coords + shift)
        * UnitQuaternion::from_scaled_axis(*turn)
        * Translation3::from(-c.coords)
        * pose
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_planes_give_the_shift_and_a_plane_alone_slides() {
        let c = Point3::origin();
        let mut s = BodySums::ZERO;
        // Faces of a box about the centroid, each wanting to move 2 mm along x, y, z.
        for (p, n, r) in [
            (Point3::new(10.0, 0.0, 0.0), Vector3::x(), 2.0),
            (Point3::new(-10.0, 0.0, 0.0), -Vector3::x(), -2.0),
            (Point3::new(0.0, 10.0, 0.0), Vector3::y(), 3.0),
            (Point3::new(0.0, -10.0, 0.0), -Vector3::y(), -3.0),
            (Point3::new(0.0, 0.0, 10.0), Vector3::z(), -1.0),
            (Point3::new(0.0, 0.0, -10.0), -Vector3::z(), 1.0),
        ] {
            s.add_plane(&c, &p, &n, r, 1.0);
        }
        let (turn, shift) = s.solve(0.0, 100.0, 1.0).unwrap();
        assert!(turn.norm() < 1e-3, "{turn}");
        assert!(
            (shift - Vector3::new(2.0, 3.0, -1.0)).norm() < 0.05,
            "{shift}"
        );
        // One plane constrains its normal only.
        let mut one = BodySums::ZERO;
        one.add_plane(&c, &Point3::new(0.0, 0.0, 10.0), &Vector3::z(), 4.0, 1.0);
        let (_, shift) = one.solve(0.0, 100.0, 1.0).unwrap();
        assert!(
            (shift.z - 4.0).abs() < 0.1 && shift.xy().norm() < 0.1,
            "{shift}"
        );
        let (_, clamped) = one.solve(0.0, 1.0, 1.0).unwrap();
        assert!((clamped.norm() - 1.0).abs() < 1e-4);
        assert!(BodySums::ZERO.solve(0.1, 1.0, 1.0).is_none());
    }
}
