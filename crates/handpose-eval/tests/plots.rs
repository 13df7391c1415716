//! The figures are written as PNG and SVG, show every method, and draw something.

use handpose_depth::Dataset;
use handpose_eval::{PredictionSpec, ScoreRequest, plot, score_files};

#[test]
fn figures_of_two_published_methods_are_written_in_both_formats() {
    let data = handpose_testdata::require_data!("icvl");
    let r = data.join("results");
    let request = ScoreRequest {
        frames: "0..702".parse().unwrap(),
        ..ScoreRequest::new(
            Dataset::Icvl,
            data.join("groundtruth/test_seq_1.txt"),
            vec![
                format!(
                    "V2V-PoseNet={}",
                    r.join("CVPR18_ICVL_V2V_PoseNet.txt").display()
                )
                .parse::<PredictionSpec>()
                .unwrap(),
                format!("LRF={}", r.join("CVPR14_LRF_Results.txt").display())
                    .parse()
                    .unwrap(),
            ],
        )
    };
    let scored = score_files(&request).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files = plot::write_figures(dir.path(), "eval-", Dataset::Icvl, &scored).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for stem in ["eval-success", "eval-joints", "eval-frames"] {
        for ext in ["png", "svg"] {
            assert!(
                names.contains(&format!("{stem}.{ext}")),
                "{stem}.{ext} in {names:?}"
            );
        }
        let svg = std::fs::read_to_string(dir.path().join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.contains("V2V-PoseNet") && svg.contains("LRF"),
            "{stem}.svg legend"
        );
        let png = image::open(dir.path().join(format!("{stem}.png")))
            .unwrap()
            .to_rgb8();
        assert_eq!(png.dimensions(), (1100, 720));
        // Both methods' colours appear: count pixels that are neither white, black nor grey.
        let coloured = png.pixels().filter(|p| {
            let [r, g, b] = p.0;
            r.max(g).max(b) - r.min(g).min(b) > 60
        });
        assert!(coloured.count() > 2000, "{stem}.png draws its series");
        // The title is the only thing in the top 45 rows: its text is inked with the bundled font.
        let title_ink = png
            .enumerate_pixels()
            .filter(|&(_, y, p)| y < 45 && p.0.iter().all(|&c| c < 100))
            .count();
        assert!(title_ink > 300, "{stem}.png title: {title_ink} dark pixels");
    }
    let svg = std::fs::read_to_string(dir.path().join("eval-joints.svg")).unwrap();
    assert!(
        svg.contains("Pinky.T") && svg.contains("Mean"),
        "joint names label the bars"
    );
}

#[test]
fn mismatched_series_are_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let short = [0.5; 10];
    let e = plot::success_curves(
        &dir.path().join("x"),
        "t",
        "y",
        &[plot::Series {
            name: "m",
            values: &short,
        }],
    )
    .unwrap_err();
    assert!(e.to_string().contains("expected 81"), "{e}");
    assert!(plot::frame_errors(&dir.path().join("y"), "t", 0, &[]).is_err());
}
