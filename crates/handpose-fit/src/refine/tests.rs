//! The assembled energy against finite differences.
use super::*;
use handpose_depth::Intrinsics;
use nalgebra::{Translation3, UnitQuaternion};

/// A rendered hand as the refinement sees it: the renderer's labels on every `step`th pixel
/// and the silhouette of the masked frame.
struct Rendered {
    points: Vec<Point3<f32>>,
    labels: Vec<u8>,
    weights: Vec<f32>,
    silhouette: Silhouette,
}

impl Rendered {
    fn new(hand: &HandModel, pose: &HandPose, step: usize) -> Rendered {
        let k = Intrinsics::ICVL;
        let (mut depth, labels) = handpose_synth::render(hand, pose, &k, 320, 240).unwrap();
        for (d, &l) in depth.depth_mut().iter_mut().zip(labels.labels()) {
            if l > 16 {
                *d = 0;
            }
        }
        let (mut points, mut lab) = (Vec::new(), Vec::new());
        for v in (0..240).step_by(step) {
            for u in (0..320).step_by(step) {
                let (l, d) = (labels.get(u, v).unwrap(), depth.get(u, v).unwrap());
                if l <= 16 && d > 0 {
                    points.push(k.back_project(u as f32, v as f32, d as f32));
                    lab.push(l);
                }
            }
        }
        let mut silhouette = Silhouette::new();
        silhouette.update(&depth);
        Rendered {
            weights: vec![1.0; points.len()],
            points,
            labels: lab,
            silhouette,
        }
    }

    fn observation(&self) -> Observation<'_> {
        Observation {
            points: &self.points,
            labels: &self.labels,
            weights: &self.weights,
            alternatives: &[],
            silhouette: Some(&self.silhouette),
        }
    }
}

/// The mean distance (mm) of the refiner's ICVL joints from `truth`.
fn mean_joint_error(r: &Refiner, truth: &[Point3<f32>; 16]) -> f32 {
    r.icvl_joints()
        .iter()
        .zip(truth)
        .map(|(p, q)| (p - q).norm())
        .sum::<f32>()
        / 16.0
}

/// A flat hand facing the camera, then the same hand with every finger but the thumb at 0.6
/// of its flexion range (both rendered on every 2nd pixel), and the closed hand's ICVL joints.
fn flat_then_closed(model: &HandModel) -> (Rendered, Rendered, [Point3<f32>; 16]) {
    let flat = HandPose::facing_camera(Point3::new(0.0, 10.0, 400.0));
    let mut closed = flat.clone();
    for finger in [Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky] {
        for j in finger.joints() {
            let l = model.joint(j).limits;
            closed.set_angles(j, 0.6 * l.max[0], 0.0, 0.0);
        }
    }
    (
        Rendered::new(model, &flat, 2),
        Rendered::new(model, &closed, 2),
        model.icvl_joints(&model.bone_poses(&closed)),
    )
}

/// A refiner with `params`, initialised on `frame` and then tracked on it three times (each
/// frame tracked, none re-initialised): a settled track with a typical RMS.
fn settled_on(model: &HandModel, params: RefineParams, frame: &Rendered) -> Refiner {
    let mut r = Refiner::new(model.clone(), params.check().unwrap()).unwrap();
    r.initialise(&frame.observation()).expect("labels");
    for _ in 0..3 {
        assert!(!r.track(&frame.observation()).initialised);
    }
    r
}

/// [`settled_on`], then as though the last frames had fitted at 12 mm RMS: a poor-frame
/// limit of 21.6 mm unless `params` caps it.
fn settled_at_12_mm(model: &HandModel, params: RefineParams, frame: &Rendered) -> Refiner {
    let mut r = settled_on(model, params, frame);
    r.typical_rms = Some(12.0);
    r
}

/// The gradient the normal equations hold agrees with finite differences of the energy,
/// for every parameter including the scale, on a rendered cloud at a pose off the truth.
#[test]
fn gradient_matches_finite_differences_of_the_energy() {
    let model = HandModel::mean();
    let big = model.scaled(1.1, 1.1).unwrap();
    let truth = HandPose::facing_camera(Point3::new(10.0, 40.0, 380.0));
    let rendered = Rendered::new(&big, &truth, 3);
    let obs = rendered.observation();
    let params = RefineParams {
        estimate_scale: true,
        huber_mm: 1e3,
        points_per_bone: 10_000,
        ..RefineParams::default()
    };
    let mut r = Refiner::new(model, params.check().unwrap()).unwrap();
    r.counts = [0; Bone::COUNT];
    for &l in &rendered.labels {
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

/// The size search finds a hand 10 % smaller and one 8 % larger than the model to within
/// one fine step (0.04), from the same coarse grid the tracker uses.
#[test]
fn the_size_search_finds_the_hands_size() {
    let model = HandModel::mean();
    let mut pose = HandPose::facing_camera(Point3::new(5.0, 10.0, 420.0));
    for (i, j) in handpose_model::Joint::ALL.iter().enumerate() {
        pose.set_joint_angles(
            *j,
            handpose_model::JointAngles::new(0.1 + 0.02 * i as f32, 0.0, 0.0),
        );
    }
    for truth in [0.9f32, 1.08] {
        let hand = model.scaled(truth, truth).unwrap();
        let rendered = Rendered::new(&hand, &pose, 2);
        let obs = rendered.observation();
        let base = Refiner::new(model.clone(), RefineParams::default().check().unwrap()).unwrap();
        let mut search = size_search::SizeSearch::new(&base, &[0.88, 1.0, 1.12], 10, 0.04);
        let mut fresh = true;
        while !search.is_done() {
            search.track(&obs, fresh).expect("labels");
            fresh = false;
        }
        let found = search.finish().scale();
        eprintln!("a hand of scale {truth}: found {found}");
        assert!(
            (found - truth).abs() <= 0.045,
            "a hand of scale {truth}: found {found}"
        );
    }
}

/// A size far behind the leader stops being tracked, and the search still ends on the size
/// it finds without pruning.
#[test]
fn a_pruned_size_search_ends_on_the_same_size() {
    let model = HandModel::mean();
    let pose = HandPose::facing_camera(Point3::new(5.0, 10.0, 420.0));
    let hand = model.scaled(0.9, 0.9).unwrap();
    let rendered = Rendered::new(&hand, &pose, 2);
    let obs = rendered.observation();
    let base = Refiner::new(model.clone(), RefineParams::default().check().unwrap()).unwrap();
    let run = |search: size_search::SizeSearch| {
        let mut search = search;
        let (mut fresh, mut fewest) = (true, usize::MAX);
        while !search.is_done() {
            search.track(&obs, fresh).expect("labels");
            fresh = false;
            fewest = fewest.min(search.sizes());
        }
        (search.finish().scale(), fewest)
    };
    let plain = size_search::SizeSearch::new(&base, &[0.7, 1.0, 1.3], 10, 0.04);
    let (found, fewest) = run(plain.clone());
    assert_eq!(fewest, 3);
    let (pruned, fewest_pruned) = run(plain.with_pruning(3, 1.5));
    eprintln!("found {found} without pruning, {pruned} with; fewest sizes {fewest_pruned}");
    assert!(fewest_pruned < 3, "no size was dropped");
    assert_eq!(found, pruned);
}

/// The digit search finds digits 8 % longer and shorter than the model's (and keeps those
/// at the model's length) to within the second round's step, on a slightly bent hand.
#[test]
fn the_digit_search_finds_each_digits_length() {
    let model = HandModel::mean();
    let mut pose = HandPose::facing_camera(Point3::new(5.0, 10.0, 420.0));
    for (i, j) in handpose_model::Joint::ALL.iter().enumerate() {
        pose.set_joint_angles(
            *j,
            handpose_model::JointAngles::new(0.1 + 0.02 * i as f32, 0.0, 0.0),
        );
    }
    let truth = [1.0f32, 1.08, 0.92, 1.0, 1.08];
    let hand = model.with_finger_lengths(truth).unwrap();
    let rendered = Rendered::new(&hand, &pose, 2);
    let obs = rendered.observation();
    let mut refiner =
        Refiner::new(model.clone(), RefineParams::default().check().unwrap()).unwrap();
    refiner.initialise(&obs).expect("labels");
    let mut search = digit_search::DigitSearch::new(&refiner, &[0.06, 0.03], 5, 0.0).unwrap();
    while !search.is_done() {
        search.track(&obs).unwrap();
    }
    let found = search.lengths();
    eprintln!("digit lengths {truth:?}: found {found:?}");
    for (t, f) in truth.iter().zip(found) {
        assert!(
            (t - f).abs() <= 0.035,
            "digit lengths {truth:?}: found {found:?}"
        );
    }
    assert_eq!(
        search.finish().model(),
        &model.with_finger_lengths(found).unwrap()
    );
}

/// Renders each of `poses` and tracks them with `params` (initialised on the first, no
/// fresh starts after it); returns the worst frame's mean ICVL joint error (mm) after the
/// first.
fn worst_tracked_error(model: &HandModel, poses: &[HandPose], params: RefineParams) -> f32 {
    let mut r = Refiner::new(model.clone(), params.check().unwrap()).unwrap();
    r.set_recovering(false);
    let mut worst = 0.0f32;
    for (i, pose) in poses.iter().enumerate() {
        let rendered = Rendered::new(model, pose, 3);
        let obs = rendered.observation();
        if i == 0 {
            r.initialise(&obs).expect("labels");
            continue;
        }
        let report = r.track(&obs);
        assert!(!report.initialised);
        let truth = model.icvl_joints(&model.bone_poses(pose));
        let mean = mean_joint_error(&r, &truth);
        worst = worst.max(mean);
    }
    worst
}

/// A hand moving 25 mm a frame (the held-out sequences' fastest) is followed: with the
/// palm moved by the labels' shift every frame ends near the truth without a fresh start,
/// where from the last frame's pose alone the point-to-plane terms lose it (measured: worst
/// mean joint error 0.2 mm following the labels, 15.1 mm without).
#[test]
fn a_fast_hand_is_followed_by_the_labels_shift() {
    let model = HandModel::mean();
    let start = Point3::new(-40.0, 0.0, 400.0);
    let step = Vector3::new(25.0, 5.0, 0.0);
    let poses: Vec<HandPose> = (0..5)
        .map(|i| HandPose::facing_camera(start + step * i as f32))
        .collect();
    let run = |follow: bool| {
        let params = RefineParams {
            follow_labels: follow,
            ..RefineParams::default()
        };
        worst_tracked_error(&model, &poses, params)
    };
    let (with, without) = (run(true), run(false));
    eprintln!("worst mean joint error: following the labels {with:.1} mm, without {without:.1} mm");
    assert!(with < 2.0, "following the labels: {with} mm");
    assert!(without > 8.0, "without: {without} mm");
}

/// A hand turning 25° a frame in the image plane is followed: with the palm also turned as
/// its labels turned, every frame ends near the truth without a fresh start, where the
/// labels' shift alone leaves the steps too far to turn it back (measured: worst mean joint
/// error 0.2 mm with the turn, 27.8 mm without).
#[test]
fn a_turning_hand_is_followed_by_the_labels_turn() {
    let model = HandModel::mean();
    let poses: Vec<HandPose> = (0..5)
        .map(|i| {
            let mut pose = HandPose::facing_camera(Point3::new(0.0, 0.0, 400.0));
            let roll =
                nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.44 * i as f32);
            pose.root.rotation = roll * pose.root.rotation;
            pose
        })
        .collect();
    let run = |turn: bool| {
        let defaults = RefineParams::default();
        let params = RefineParams {
            follow_turn: if turn { defaults.follow_turn } else { None },
            ..defaults
        };
        worst_tracked_error(&model, &poses, params)
    };
    let (with, without) = (run(true), run(false));
    eprintln!(
        "worst mean joint error: with the labels' turn {with:.1} mm, without {without:.1} mm"
    );
    assert!(with < 2.0, "with the turn: {with} mm");
    assert!(without > 2.0 * with.max(1.0), "without: {without} mm");
}

/// Regression: the labels' turn comes from an SVD in f32, a rotation matrix orthonormal only
/// to about 1e-4, and carried frame after frame its error built up in the palm's quaternion
/// (the Python binding's test found bone rotations of norm 0.99986 after 20 frames).
#[test]
fn a_carried_pose_keeps_a_unit_quaternion() {
    use super::label_motion::LabelMotion;
    use nalgebra::{Matrix3, Rotation3};
    let model = HandModel::mean();
    let pose = HandPose::facing_camera(Point3::new(0.0, 0.0, 400.0));
    let mut p = PoseParams::from_pose(&model, &pose, 1.0);
    let turn = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.1);
    // 2e-4 off orthonormal, as such an SVD's result can be.
    let sloppy = Rotation3::from_matrix_unchecked(turn.matrix() * (Matrix3::identity() * 1.0002));
    let m = LabelMotion {
        rotation: sloppy,
        from: Point3::new(0.0, 0.0, 400.0),
        to: Point3::new(0.0, 0.0, 400.0),
    };
    for _ in 0..50 {
        p = p.carried(&m);
    }
    let norm = p.root.rotation.quaternion().norm();
    assert!((norm - 1.0).abs() < 1e-5, "norm {norm}");
}

/// A fist-like start whose index finger lies curled where the camera sees it straight: the
/// whole hand's starting shapes are all wrong for one digit at a time, and only the digits'
/// own trial puts the finger straight (measured: the index's summed flexion 0.0° with the
/// trial, 282.9° without it, where it started, on the flat hand rendered here).
#[test]
fn a_curled_finger_over_a_straight_one_is_straightened_by_the_digits_trial() {
    let model = HandModel::mean();
    let truth = HandPose::facing_camera(Point3::new(0.0, 10.0, 400.0));
    let rendered = Rendered::new(&model, &truth, 2);
    let obs = rendered.observation();
    let index_flexion = |digit_starts: bool| {
        let params = RefineParams {
            digit_starts,
            ..RefineParams::default()
        };
        let mut r = Refiner::new(model.clone(), params.check().unwrap()).unwrap();
        r.initialise(&obs).expect("labels");
        // Curl the index as a wrong start would have it, then run initialise's last part on
        // that pose: the digits' trial (if on) and the steps after it, which alone must
        // not be able to straighten the finger.
        let mut start = r.pose();
        for j in handpose_model::Finger::Index.joints() {
            let l = model.joint(j).limits;
            start.set_angles(j, 0.9 * l.max[0], 0.0, 0.0);
        }
        r.set_pose(&start);
        if digit_starts {
            r.try_digits(&obs);
        }
        r.solve(&obs, r.params.iterations, None);
        handpose_model::Finger::Index
            .joints()
            .iter()
            .map(|&j| r.current.angles[j.index()][0].to_degrees())
            .sum::<f32>()
    };
    let (with, without) = (index_flexion(true), index_flexion(false));
    eprintln!("index flexion: with the digits' trial {with:.1}°, without {without:.1}°");
    assert!(with < 15.0, "with the trial: {with}°");
    assert!(without > 150.0, "without: {without}°");
}

/// A hand that closes between two frames (flat, then every finger at 0.6 of its flexion
/// range) is beyond a tracking step's reach; the fresh start tried on the poor frame, at
/// `recover_trial_iterations` steps per starting shape, must still find it and replace the
/// track. Measured: mean joint error 0.50 mm after the recovery, both at 10 and at 30 steps
/// per shape; 18.8 mm with recovery off.
#[test]
fn a_hand_closing_between_frames_is_recovered_by_a_short_fresh_start() {
    let model = HandModel::mean();
    let (a, b, truth) = flat_then_closed(&model);
    let run = |trial: usize, recovering: bool| {
        let params = RefineParams {
            recover_trial_iterations: trial,
            ..RefineParams::default()
        };
        let mut r = Refiner::new(model.clone(), params.check().unwrap()).unwrap();
        r.set_recovering(recovering);
        r.initialise(&a.observation()).expect("labels");
        // A few well fitted frames set what a good fit's residual is.
        for _ in 0..3 {
            assert!(!r.track(&a.observation()).initialised);
        }
        let report = r.track(&b.observation());
        let error = mean_joint_error(&r, &truth);
        (report.initialised, error)
    };
    let (short, full, off) = (run(10, true), run(30, true), run(10, false));
    eprintln!("after the hand closed: 10 steps {short:?}, 30 steps {full:?}, no recovery {off:?}");
    assert!(short.0 && full.0, "recovered: {short:?} {full:?}");
    assert!(short.1 < 2.0, "10 steps per shape: {} mm", short.1);
    assert!(!off.0 && off.1 > 10.0, "no recovery: {off:?}");
}

/// Every step count must be at least 1, the recovery's trial too.
#[test]
fn a_recovery_without_trial_steps_is_refused() {
    let params = RefineParams {
        recover_trial_iterations: 0,
        ..RefineParams::default()
    };
    assert!(matches!(
        params.check(),
        Err(Error::Param {
            name: "refine.iterations",
            ..
        })
    ));
}

/// An undone step goes back to the normal equations its starting pose gave, kept from
/// before the step: the same to the bit as linearising there again with a fresh search,
/// after the step's own search moved the correspondences and a limit pinned a parameter,
/// and the correspondences held for the next step are the start's.
#[test]
fn an_undone_step_restores_the_normal_equations_of_its_start() {
    let model = HandModel::mean();
    let truth = HandPose::facing_camera(Point3::new(10.0, 40.0, 380.0));
    let rendered = Rendered::new(&model, &truth, 3);
    let obs = rendered.observation();
    let params = RefineParams::default().check().unwrap();
    let mut start = PoseParams::from_pose(&model, &truth, 1.0);
    start.root.translation.vector += Vector3::new(4.0, -3.0, 6.0);
    let mut next = start.clone();
    next.root.translation.vector += Vector3::new(1.0, 0.5, -1.0);
    let summary = |r: &mut Refiner, rms: f32| {
        let (g, e) = (r.ne.gradient().to_vec(), r.ne.energy());
        let step = r.ne.solve(1e-3, 1e-2).unwrap().to_vec();
        let fit = r.fit_energy;
        // The next step's linearisation, on the correspondences held.
        r.current = next.clone();
        let held = r.linearise(&obs, true, None, false);
        (g, e, step, fit, rms, held)
    };

    let mut undone = Refiner::new(model.clone(), params.clone()).unwrap();
    undone.count_labels(&obs);
    undone.current = start.clone();
    let (_, rms) = undone.linearise(&obs, true, None, true);
    undone.keep(rms);
    // The step away, its correspondences searched there, and a parameter pinned.
    undone.current.root.translation.vector += Vector3::new(-9.0, 7.0, 5.0);
    undone.current.angles[3][0] += 0.3;
    undone.linearise(&obs, true, None, true);
    undone.ne.fix(3);
    undone.current = start.clone();
    let rms = undone.restore_kept(true);
    let restored = summary(&mut undone, rms);

    let mut fresh = Refiner::new(model, params).unwrap();
    fresh.count_labels(&obs);
    fresh.current = start;
    let (_, rms) = fresh.linearise(&obs, true, None, true);
    assert_eq!(restored, summary(&mut fresh, rms));
}

/// A linearisation for comparing poses gives a step's energy, data RMS and per-bone energies
/// to the last bit, with the correspondences searched and held, the silhouette's terms and
/// the priors in: the digits' trials and the solver's last evaluation compare exactly what
/// they compared before they stopped summing the normal equations.
#[test]
fn an_energy_only_linearisation_gives_a_steps_energy() {
    let model = HandModel::mean();
    let truth = HandPose::facing_camera(Point3::new(10.0, 40.0, 380.0));
    let rendered = Rendered::new(&model, &truth, 3);
    let obs = rendered.observation();
    let params = RefineParams::default().check().unwrap();
    let mut r = Refiner::new(model.clone(), params).unwrap();
    r.count_labels(&obs);
    let previous = PoseParams::from_pose(&model, &truth, 1.0);
    let mut start = previous.clone();
    start.root.translation.vector += Vector3::new(4.0, -3.0, 6.0);
    start.angles[3][0] += 0.3;
    for search in [true, false] {
        r.current = start.clone();
        let step = r.linearise(&obs, true, Some(&previous), search);
        let (fit, bones) = (r.fit_energy, r.bone_energy);
        let per_bone = r.params.points_per_bone;
        let energy = r.linearise_sampled(
            &obs,
            true,
            Some(&previous),
            search,
            per_bone,
            Purpose::Energy,
        );
        assert!(step.0 > fit && fit > 0.0, "{step:?}, fit {fit}");
        assert_eq!(energy, step, "search {search}");
        assert_eq!(r.fit_energy, fit);
        assert_eq!(r.bone_energy, bones);
    }
}

/// Whether a poor frame tries a fresh start is decided on the points the track explains best:
/// with one point in 15 pushed 20 mm towards the camera (as a finger's wrong labels leave
/// points no bone explains), the RMS of every point says poor and that of the best nine
/// tenths does not; keeping every point gives every point's RMS. Measured: 4.91 mm against
/// 0.23 mm (bounds 3 and 1 mm).
#[test]
fn a_few_far_points_leave_the_core_rms_low() {
    let model = HandModel::mean();
    let pose = HandPose::facing_camera(Point3::new(0.0, 10.0, 400.0));
    let mut seen = Rendered::new(&model, &pose, 2);
    for p in seen.points.iter_mut().step_by(15) {
        p.z -= 20.0;
    }
    let rms = |keep: f32| {
        let params = RefineParams {
            recover_keep: keep,
            ..RefineParams::default()
        };
        let mut r = Refiner::new(model.clone(), params.check().unwrap()).unwrap();
        r.set_pose(&pose);
        let all = r.evaluate(&seen.observation()).data_rms_mm;
        (all, r.kept_rms(all))
    };
    let (all, core) = rms(0.9);
    eprintln!("every point {all:.2} mm, the best nine tenths {core:.2} mm");
    assert!(all > 3.0 && core < 1.0, "{all} {core}");
    assert_eq!(rms(1.0), (all, all));
}

/// A track whose palm slipped off the hand (moved 30 mm and turned 20°, the perturbed
/// starts' size) while its fingers kept their angles comes back within the frame, and
/// without a fresh start, when the last frame's articulation is placed afresh on the
/// labels' centroids (`recover_replace`); without that step only the fresh start, from the
/// templates, brings it back. Each finger is curled by its own amount, so that no template
/// has its shape. Measured: 0.44 mm mean joint error after the frame, not re-initialised;
/// without the step a fresh start replaced the track (0.44 mm).
#[test]
fn a_slipped_palm_is_placed_back_on_its_own_fingers() {
    let model = HandModel::mean();
    let mut truth_pose = HandPose::facing_camera(Point3::new(0.0, 10.0, 400.0));
    for (finger, curl) in [
        (Finger::Index, 0.2),
        (Finger::Middle, 0.45),
        (Finger::Ring, 0.7),
        (Finger::Pinky, 0.35),
    ] {
        for j in finger.joints() {
            let l = model.joint(j).limits;
            truth_pose.set_angles(j, curl * l.max[0], 0.0, 0.0);
        }
    }
    let frame = Rendered::new(&model, &truth_pose, 2);
    let truth = model.icvl_joints(&model.bone_poses(&truth_pose));
    let run = |replace: bool| {
        let params = RefineParams {
            recover_replace: replace,
            ..RefineParams::default()
        };
        let mut r = settled_on(&model, params, &frame);
        let mut slipped = r.current.to_pose();
        let turn = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 20f32.to_radians());
        slipped.root = Isometry3::from_parts(
            Translation3::from(
                slipped.root.translation.vector * r.current.scale()
                    + Vector3::new(21.0, -21.0, 0.0),
            ),
            turn * slipped.root.rotation,
        );
        r.set_tracked_pose(&slipped);
        let report = r.track(&frame.observation());
        let error = mean_joint_error(&r, &truth);
        (report.initialised, error)
    };
    let (with, without) = (run(true), run(false));
    eprintln!("after the palm slipped: placed again {with:?}, without {without:?}");
    assert!(!with.0 && with.1 < 2.0, "placed again: {with:?}");
    assert!(
        without.0,
        "without the step the track needed a fresh start: {without:?}"
    );
}

/// A track whose typical RMS has grown large (it started on the wrong part of the object,
/// or lay flipped, and made its own poor fit typical) still counts a frame it fits badly as
/// poor once that frame is over `recover_rms_max_mm`, and tries a fresh start; without the
/// cap the limit follows the typical, and a hand that has closed under the track is left to
/// the steps and the digits' trial. The cap here is 5 mm, under the 7.2 mm RMS the track's
/// own steps leave on that frame (the default's 8 mm is for a forest's noisier labels).
/// Measured: with the cap the fresh start replaced the track, 0.50 mm mean joint error after
/// the frame; without it no fresh start, 4.05 mm.
#[test]
fn a_track_that_made_its_poor_fit_typical_still_recovers() {
    let model = HandModel::mean();
    let (a, b, truth) = flat_then_closed(&model);
    let run = |cap: f32| {
        // The energy test would recover either way: the cap alone is measured.
        let params = RefineParams {
            recover_rms_max_mm: cap,
            recover_energy_ratio: f32::MAX,
            ..RefineParams::default()
        };
        let mut r = settled_at_12_mm(&model, params, &a);
        let report = r.track(&b.observation());
        let error = mean_joint_error(&r, &truth);
        (report.initialised, error)
    };
    let (capped, uncapped) = (run(5.0), run(f32::MAX));
    eprintln!("typical 12 mm, the hand closed: capped {capped:?}, uncapped {uncapped:?}");
    assert!(capped.0 && capped.1 < 1.0, "capped: {capped:?}");
    assert!(!uncapped.0 && uncapped.1 > 2.5, "uncapped: {uncapped:?}");
}

/// A frame whose data RMS stays under the poor limit while its energy jumps (the hand closed,
/// the track still flat, the limit high) is poor too, by its energy: its recovery's tries
/// close the hand, which without the energy test the track never tries.
#[test]
fn a_frame_whose_energy_jumped_is_poor_whatever_its_rms() {
    let model = HandModel::mean();
    let (a, b, truth) = flat_then_closed(&model);
    let run = |ratio: f32| {
        let params = RefineParams {
            recover_rms_max_mm: f32::MAX,
            recover_energy_ratio: ratio,
            ..RefineParams::default()
        };
        // The closed hand's RMS from the flat track is below the 21.6 mm limit.
        let mut r = settled_at_12_mm(&model, params, &a);
        r.track(&b.observation());
        mean_joint_error(&r, &truth)
    };
    let (tested, untested) = (run(2.0), run(f32::MAX));
    eprintln!(
        "the hand closed under a high RMS limit: energy test {tested} mm, none {untested} mm"
    );
    assert!(tested < 1.0, "with the energy test: {tested} mm");
    assert!(untested > 2.5, "without: {untested} mm");
}

/// A track poor by its energy alone whose tries all lose (its typical energy set out of
/// reach) tries again only every `recover_energy_every` frames, and every frame at 1.
#[test]
fn a_track_stuck_poor_by_its_energy_tries_again_every_few_frames() {
    let model = HandModel::mean();
    let (a, _, _) = flat_then_closed(&model);
    let waits = |every: usize| {
        let params = RefineParams {
            recover_rms_max_mm: f32::MAX,
            recover_energy_every: every,
            ..RefineParams::default()
        };
        let mut r = settled_at_12_mm(&model, params, &a);
        // An energy per point no pose reaches.
        r.typical_fit = Some(1e-9);
        (0..7)
            .map(|_| {
                r.track(&a.observation());
                r.energy_wait
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(waits(5), [4, 3, 2, 1, 0, 4, 3]);
    assert_eq!(waits(1), [0; 7]);
}

/// A new size keeps the hand where it is: the palm's centre stays put in the camera's space
/// (the pose lives in the space shrunk by the scale, and rescaling used to move the hand
/// along its ray by the scale's change: 16 mm at 400 mm for the size search's 4 % steps),
/// and the rescaled track's first frame fits as well as the track's own.
#[test]
fn a_rescaled_track_keeps_the_palm_where_it_was() {
    let model = HandModel::mean();
    let (flat, _, _) = flat_then_closed(&model);
    let mut r = settled_on(&model, RefineParams::default(), &flat);
    let palm = Bone::Palm.index();
    let centre = |r: &Refiner| r.bone_poses()[palm] * (model.bones[palm].centroid * r.scale());
    let before = centre(&r);
    let kept = r.track(&flat.observation()).data_rms_mm;
    for f in [0.96, 1.04] {
        let mut rescaled = r.clone();
        rescaled.rescale(r.scale() * f);
        let after = centre(&rescaled);
        assert!(
            (after - before).norm() < 1e-3 * before.coords.norm(),
            "scale × {f}: the palm's centre moved from {before} to {after}"
        );
        let rms = rescaled.track(&flat.observation()).data_rms_mm;
        eprintln!("scale × {f}: RMS {rms:.2} mm against {kept:.2}");
        assert!(rms < kept + 1.0, "scale × {f}: RMS {rms} against {kept}");
    }
}

/// A digit's trial measured on what it changes has the full linearisation's energy to the
/// bit, for every digit and flexion the trials try, from a pose off the truth, with wrong
/// labels and runner-up labels (so that points move between bones); and it searches far
/// fewer points.
#[test]
fn a_digit_trials_energy_is_the_full_linearisations() {
    let model = HandModel::mean();
    let mut truth = HandPose::facing_camera(Point3::new(10.0, 20.0, 390.0));
    truth.set_angles(handpose_model::Joint::IndexPip, 0.5, 0.0, 0.0);
    let mut rendered = Rendered::new(&model, &truth, 2);
    // A forest's mistakes: every fifth point labelled a bone five along the list, so that
    // bones other than its label compete for it; every third point's runner-up is its
    // bone's neighbour in the list.
    for l in rendered.labels.iter_mut().step_by(5) {
        *l = (*l + 5) % 17;
    }
    let alternatives: Vec<u8> = (0..rendered.labels.len())
        .map(|i| {
            if i % 3 == 0 {
                (rendered.labels[i] + 1) % 17
            } else {
                u8::MAX
            }
        })
        .collect();
    let obs = Observation {
        alternatives: &alternatives,
        ..rendered.observation()
    };
    let params = RefineParams::default().check().unwrap();
    let per_bone = params.0.points_per_bone;
    let mut r = Refiner::new(model.clone(), params).unwrap();
    r.count_labels(&obs);
    let mut start = PoseParams::from_pose(&model, &truth, 1.0);
    start.root.translation.vector += Vector3::new(3.0, -2.0, 4.0);
    start.angles[5][0] += 0.25;
    r.current = start.clone();
    r.linearise_sampled(&obs, true, None, true, per_bone, Purpose::Record);
    let recorded = r.trials.points.len();
    let (mut trials, mut searched) = (0, 0);
    for finger in Finger::ALL {
        for curl in [-1.0f32, 0.0, 0.5, 0.9] {
            r.current = start.clone();
            for j in finger.joints() {
                let l = &model.joints[j.index()].limits;
                r.current.angles[j.index()][0] = if curl < 0.0 {
                    l.min[0]
                } else {
                    (curl * l.max[0]).clamp(l.min[0], l.max[0])
                };
            }
            let (trial, n) = r.trial_energy(&obs, true);
            r.linearise_sampled(&obs, true, None, true, per_bone, Purpose::Energy);
            assert_eq!(
                trial.to_bits(),
                r.fit_energy.to_bits(),
                "{finger:?} at {curl}: {trial} against {}",
                r.fit_energy
            );
            trials += 1;
            searched += n;
        }
    }
    let share = searched as f64 / (trials * recorded) as f64;
    eprintln!(
        "{recorded} points recorded, {:.1} % searched a trial",
        100.0 * share
    );
    assert!(share < 0.5, "{:.1} % of the points searched", 100.0 * share);
}
