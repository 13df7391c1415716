//! The forest trained on timely workers is byte-identical to the single-machine forest, for
//! any number of workers (each holding every W-th frame), and a stopped run says so.

use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_forest::{Forest, ForestParams, TrainingSet, ValidForestParams};
use handpose_forest_timely::{Cluster, Config, Job, WorkerInfo, train};
use std::sync::Arc;

/// Frame `i`: a few labelled blocks at depths and places that vary with `i`.
fn frame(i: usize) -> (DepthFrame, LabelImage) {
    let (w, h) = (48u32, 36u32);
    let mut depth = vec![0u16; (w * h) as usize];
    let mut labels = vec![LabelImage::NONE; (w * h) as usize];
    for b in 0..5usize {
        let x0 = (3 + b * 8 + i % 5) as u32;
        let y0 = (4 + (b * 7 + i * 3) % 20) as u32;
        for y in y0..(y0 + 9).min(h) {
            for x in x0..(x0 + 7).min(w) {
                let k = (y * w + x) as usize;
                depth[k] = (350 + 20 * b + (i * 7) % 40 + ((x + y) % 3) as usize) as u16;
                labels[k] = ((b * 3 + i % 2) % 17) as u8;
            }
        }
    }
    (
        DepthFrame::new(w, h, depth, Intrinsics::ICVL).unwrap(),
        LabelImage::new(w, h, labels).unwrap(),
    )
}

fn params() -> ValidForestParams {
    ForestParams {
        trees: 2,
        max_depth: 7,
        candidate_offsets: 24,
        pixels_per_image: 60,
        rotations: 1,
        ..ForestParams::ci()
    }
    .check()
    .unwrap()
}

const FRAMES: usize = 30;

fn load(p: ValidForestParams) -> Arc<handpose_forest_timely::Load> {
    Arc::new(move |w: WorkerInfo| {
        let mut set = TrainingSet::new(&p);
        for f in (0..FRAMES).filter(|&f| w.holds(f)) {
            let (d, l) = frame(f);
            set.push_frame(f, &d, &l)?;
        }
        set.describe("blocks");
        Ok(set)
    })
}

#[test]
fn timely_workers_train_the_single_machine_forest() {
    let p = params();
    let mut set = TrainingSet::new(&p);
    for f in 0..FRAMES {
        let (d, l) = frame(f);
        set.push(&d, &l).unwrap();
    }
    set.describe("blocks");
    let (single, _) = Forest::train_set(&set, &|_| {}).unwrap();
    assert!(single.num_nodes() > 20, "a forest that splits");
    let want = single.to_bytes().unwrap();
    for workers in [1, 2, 3] {
        let out = train(
            &Config::new(Cluster::Threads(workers)),
            load(p.clone()),
            Job::default(),
        )
        .unwrap();
        assert!(out.leader);
        let (forest, stats) = out.trained.unwrap();
        assert_eq!(stats.nodes.len(), 2);
        assert!(
            forest.to_bytes().unwrap() == want,
            "{workers} workers differ"
        );
    }
}

#[test]
fn a_run_stopped_by_its_hook_returns_no_forest() {
    let job = Job {
        after_level: Some(Arc::new(|c: &handpose_forest::Checkpoint, _| {
            Ok(c.current.as_ref().is_none_or(|s| s.level < 2))
        })),
        ..Job::default()
    };
    let out = train(&Config::new(Cluster::Threads(2)), load(params()), job).unwrap();
    assert!(out.trained.is_none());
}

#[test]
fn a_peer_that_never_connects_is_a_connect_error_after_the_timeout() {
    // Process 1 of 2 alone: process 0 never comes up at this port.
    let port = 23000 + (std::process::id() % 1000) as u16 * 2;
    let mut config = Config::new(Cluster::Processes {
        process: 1,
        hosts: vec![
            format!("127.0.0.1:{port}"),
            format!("127.0.0.1:{}", port + 1),
        ],
        threads: 1,
    });
    config.connect_timeout = std::time::Duration::from_secs(2);
    let start = std::time::Instant::now();
    let e = train(&config, load(params()), Job::default()).unwrap_err();
    assert!(
        matches!(e, handpose_forest_timely::Error::Connect { .. }),
        "{e}"
    );
    assert!(e.to_string().contains(&format!("127.0.0.1:{port}")), "{e}");
    assert!(start.elapsed() < std::time::Duration::from_secs(10));
}
