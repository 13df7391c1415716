//! Rigid alignment (weighted Kabsch) of the model's bone centroids to the labels' centroids.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

/// The rigid transform `T` minimising `Σ wᵢ |T·aᵢ − bᵢ|²` (weighted Kabsch, no scale), or
/// `None` with fewer than three weighted pairs or all of them on a line.
pub fn kabsch(a: &[Point3<f32>], b: &[Point3<f32>], w: &[f32]) -> Option<Isometry3<f32>> {
    let n = a.len().min(b.len()).min(w.len());
    let used = (0..n).filter(|&i| w[i] > 0.0).count();
    let wsum: f64 = (0..n).map(|i| w[i].max(0.0) as f64).sum();
    if used < 3 || wsum <= 0.0 {
        return None;
    }
    let mean = |p: &[Point3<f32>]| {
        (0..n).fold(Vector3::<f64>::zeros(), |acc, i| {
            acc + p[i].coords.cast::<f64>() * w[i].max(0.0) as f64
        }) / wsum
    };
    let (ca, cb) = (mean(a), mean(b));
    let mut h = Matrix3::<f64>::zeros();
    for i in 0..n {
        let wi = w[i].max(0.0) as f64;
        let da = a[i].coords.cast::<f64>() - ca;
        let db = b[i].coords.cast::<f64>() - cb;
        h += da * db.transpose() * wi;
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    // Degenerate (collinear) input leaves two singular values near zero.
    let s = svd.singular_values;
    if s[1] <= 1e-9 * s[0].max(1e-30) {
        return None;
    }
    let mut d = Matrix3::<f64>::identity();
    if (vt.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = vt.transpose() * d * u.transpose();
    let rot = UnitQuaternion::from_matrix(&r.cast::<f32>());
    let t = cb.cast::<f32>() - rot * ca.cast::<f32>();
    Some(Isometry3::from_parts(Translation3::from(t), rot))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_known_transform_and_rejects_a_line() {
        let t = Isometry3::new(
            Vector3::new(10.0, -5.0, 300.0),
            Vector3::new(0.4, -1.0, 0.3),
        );
        let a: Vec<Point3<f32>> = [
            [0.0, 0.0, 0.0],
            [50.0, 0.0, 0.0],
            [0.0, 80.0, 5.0],
            [10.0, 20.0, 30.0],
        ]
        .iter()
        .map(|c| Point3::new(c[0], c[1], c[2]))
        .collect();
        let b: Vec<Point3<f32>> = a.iter().map(|p| t * p).collect();
        let got = kabsch(&a, &b, &[1.0, 2.0, 1.0, 0.5]).unwrap();
        for p in &a {
            assert!((got * p - t * p).norm() < 1e-3);
        }
        let line: Vec<Point3<f32>> = (0..4).map(|i| Point3::new(i as f32, 0.0, 0.0)).collect();
        assert!(kabsch(&line, &line, &[1.0; 4]).is_none());
        assert!(kabsch(&a[..2], &b[..2], &[1.0; 2]).is_none());
    }
}
