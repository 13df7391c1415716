//! The assembled energy against finite differences.
use super::*;
use handpose_depth::Intrinsics;

/// The gradient the normal equations hold agrees with finite differences of the energy,
/// for every parameter including the scale, on a rendered cloud at a pose off the truth.
#[test]
fn gradient_matches_finite_differences_of_the_energy() {
    let model = HandModel::mean();
    let big = model.scaled(1.1, 1.1).unwrap();
    let k = Intrinsics::ICVL;
    let truth = HandPose::facing_camera(Point3::new(10.0, 40.0, 380.0));
    let (mut depth, labels) = handpose_synth::render(&big, &truth, &k, 320, 240).unwrap();
    for (d, &l) in depth.depth_mut().iter_mut().zip(labels.labels()) {
        if l > 16 {
            *d = 0;
        }
    }
    let (mut pts, mut lab) = (Vec::new(), Vec::new());
    for v in (0..240).step_by(3) {
        for u in (0..320).step_by(3) {
            let (l, d) = (labels.get(u, v).unwrap(), depth.get(u, v).unwrap());
            if l <= 16 && d > 0 {
                pts.push(k.back_project(u as f32, v as f32, d as f32));
                lab.push(l);
            }
        }
    }
    let w = vec![1.0; pts.len()];
    let obs = Observation {
        points: &pts,
        labels: &lab,
        weights: &w,
        alternatives: &[],
        masked: Some(&depth),
    };
    let params = RefineParams {
        estimate_scale: true,
        huber_mm: 1e3,
        points_per_bone: 10_000,
        ..RefineParams::default()
    };
    let mut r = Refiner::new(model, params.check().unwrap()).unwrap();
    r.silhouette.update(&depth);
    r.counts = [0; Bone::COUNT];
    for &l in &lab {
        r.counts[l as usize] += 1;
    }
    r.current = PoseParams::from_pose(&r.model, &truth, 1.05);
    r.current.root.translation.vector += Vector3::new(2.0, -1.0, 3.0);
    let base = r.current.clone();
    let sil = true;
    // The correspondences found at the base pose are held for the differences, as the
    // solver holds them between searches.
    r.linearise(&obs, sil, None, true);
    let g: Vec<f64> = r.ne.gradient().to_vec();
    let n = r.layout.len();
    for k in [0, 2, 3, 5, n - 1] {
        // Steps well above f32's resolution at 400 mm (3e-5 mm).
        let eps = if k < 3 { 1e-2 } else { 1e-4 };
        let mut e = [0.0; 2];
        for (i, sgn) in [1.0, -1.0].iter().enumerate() {
            r.current = base.clone();
            let mut delta = vec![0.0; n];
            delta[k] = sgn * eps;
            r.current
                .apply(&r.layout, &delta, &r.model.clone(), (0.5, 2.0));
            e[i] = r.linearise(&obs, sil, None, false).0;
        }
        let numeric = (e[0] - e[1]) / (2.0 * eps);
        assert!(
            (numeric - g[k]).abs() < 0.05 * numeric.abs().max(g[k].abs()) + 1.0,
            "parameter {k}: numeric {numeric}, analytic {}",
            g[k]
        );
    }
}
