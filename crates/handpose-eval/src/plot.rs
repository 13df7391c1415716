//! The paper's figures as PNG and SVG (plotters): success-rate curves, per-joint error bars and
//! the per-frame error with its cumulative moving average.
//!
//! Each figure is drawn once per backend by the same generic function, so the PNG and the SVG
//! always show the same thing. Their text is in the bundled font (DejaVu Sans, `assets/`), so
//! drawing needs no system font.

use crate::bitmap_text::BitmapText;
use crate::font::{self, FAMILY};
use crate::metrics::{CURVE_THRESHOLDS_MM, cumulative_moving_average};
use crate::score::Scored;
use crate::{Error, Result, joints::joint_names};
use handpose_depth::Dataset;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// One method's values to plot: a name for the legend and its series.
#[derive(Clone, Copy, Debug)]
pub struct Series<'a> {
    /// The legend entry.
    pub name: &'a str,
    /// The values (their meaning depends on the figure).
    pub values: &'a [f64],
}

const SIZE: (u32, u32) = (1100, 720);

/// A colour per method, spread over hue and alternating in lightness so that neighbours in a
/// long legend stay apart.
fn colour(i: usize, n: usize) -> RGBColor {
    let h = i as f64 / n.max(1) as f64;
    let l = if i.is_multiple_of(2) { 0.42 } else { 0.58 };
    let (r, g, b) = hsl_to_rgb(h, 0.85, l);
    RGBColor(r, g, b)
}

fn hsl_to_rgb(h: f64, s: f64, l: f64) -> (u8, u8, u8) {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = (h * 6.0) % 6.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let to = |v: f64| ((v + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    (to(r), to(g), to(b))
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

/// Writes an RGB buffer of [`SIZE`] as a PNG file. plotters draws into the buffer, and the
/// workspace's `image` encodes it: plotters' own encoder would build a second, older `image`
/// and PNG codec.
fn save_png(path: &Path, pixels: Vec<u8>) -> Result<()> {
    let img = image::RgbImage::from_raw(SIZE.0, SIZE.1, pixels)
        .ok_or_else(|| plot_err(path, "the drawing buffer is not of the plot's size"))?;
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| plot_err(path, e))
}

type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Renders one figure function into `<stem>.png` and `<stem>.svg`.
macro_rules! render_both {
    ($stem:expr, $draw:ident ( $($arg:expr),* )) => {{
        let stem: &Path = $stem;
        let png = suffixed(stem, "png");
        let svg = suffixed(stem, "svg");
        font::register().map_err(|e| plot_err(&png, e))?;
        {
            let mut pixels = vec![0u8; SIZE.0 as usize * SIZE.1 as usize * 3];
            {
                let root =
                    BitmapText(BitMapBackend::with_buffer(&mut pixels, SIZE)).into_drawing_area();
                $draw(&root, $($arg),*).map_err(|e| plot_err(&png, e))?;
                root.present().map_err(|e| plot_err(&png, e))?;
            }
            save_png(&png, pixels)?;
        }
        {
            let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
            $draw(&root, $($arg),*).map_err(|e| plot_err(&svg, e))?;
            root.present().map_err(|e| plot_err(&svg, e))?;
        }
        Ok(vec![png, svg])
    }};
}

fn suffixed(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn check_series(stem: &Path, series: &[Series<'_>], len: Option<usize>) -> Result<()> {
    if series.is_empty() || series.iter().any(|s| s.values.is_empty()) {
        return Err(plot_err(stem, "nothing to plot"));
    }
    if let Some(n) = len
        && let Some(s) = series.iter().find(|s| s.values.len() != n)
    {
        return Err(plot_err(
            stem,
            format!("{} has {} values, expected {n}", s.name, s.values.len()),
        ));
    }
    Ok(())
}

/// Success-rate curves: for each method the fraction of frames whose worst joint is within D,
/// D = 0..80 mm (the values of [`JointErrors::max_frame_curve`](crate::JointErrors::max_frame_curve)),
/// all on one plot. Writes `<stem>.png` and `<stem>.svg`.
pub fn success_curves(
    stem: &Path,
    title: &str,
    y_label: &str,
    series: &[Series<'_>],
) -> Result<Vec<PathBuf>> {
    let n = CURVE_THRESHOLDS_MM.count();
    check_series(stem, series, Some(n))?;
    render_both!(stem, draw_success(title, y_label, series))
}

fn draw_success<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    y_label: &str,
    series: &[Series<'_>],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let max_d = *CURVE_THRESHOLDS_MM.end() as f64;
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 24))
        .margin(18)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..max_d, 0f64..1f64)?;
    chart
        .configure_mesh()
        .x_desc("Maximum allowed distance to GT (mm)")
        .y_desc(y_label)
        .x_labels(17)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_labels(11)
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .draw()?;
    for (i, s) in series.iter().enumerate() {
        let c = colour(i, series.len());
        let points = CURVE_THRESHOLDS_MM
            .zip(s.values)
            .map(|(d, &f)| (d as f64, f));
        chart
            .draw_series(LineSeries::new(points, c.stroke_width(2)))?
            .label(s.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FAMILY, 14))
        .draw()?;
    Ok(())
}

/// Per-joint mean error as grouped bars, one colour per method, with a last group for the mean
/// over joints. `joint_names` label the groups. Writes `<stem>.png` and `<stem>.svg`.
pub fn joint_error_bars(
    stem: &Path,
    title: &str,
    joint_names: &[&str],
    series: &[Series<'_>],
) -> Result<Vec<PathBuf>> {
    check_series(stem, series, Some(joint_names.len()))?;
    render_both!(stem, draw_bars(title, joint_names, series))
}

fn draw_bars<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    joint_names: &[&str],
    series: &[Series<'_>],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let groups = joint_names.len() + 1;
    let with_mean: Vec<Vec<f64>> = series
        .iter()
        .map(|s| {
            let mut v = s.values.to_vec();
            v.push(s.values.iter().sum::<f64>() / s.values.len() as f64);
            v
        })
        .collect();
    // Head room for the hand-drawn legend (up to nine rows per column) above the tallest bar.
    let legend_rows = series.len().min(9) as f64;
    let top = with_mean.iter().flatten().copied().fold(0.0, f64::max) * (1.1 + 0.05 * legend_rows);
    let labels: Vec<String> = joint_names
        .iter()
        .map(|s| s.to_string())
        .chain(std::iter::once("Mean".to_owned()))
        .collect();
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 24))
        .margin(18)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..groups as f64, 0f64..top.max(1.0))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_desc("Mean error (mm)")
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 17))
        .draw()?;
    // Group g spans [g, g + 1); its bars share 85 % of that width.
    let bar_w = 0.85 / series.len() as f64;
    for (i, vals) in with_mean.iter().enumerate() {
        let c = colour(i, series.len());
        chart.draw_series(vals.iter().enumerate().map(|(g, &v)| {
            let left = g as f64 + 0.075 + bar_w * i as f64;
            Rectangle::new([(left, 0.0), (left + bar_w, v)], c.filled())
        }))?;
    }
    // Group names are placed by hand under the axis: a numeric axis has no category labels.
    let font_px = if groups > 18 { 11 } else { 13 };
    for (g, label) in labels.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(g as f64 + 0.5, 0.0));
        let style = TextStyle::from((FAMILY, font_px).into_font())
            .pos(Pos::new(HPos::Center, VPos::Top))
            .color(&BLACK);
        root.draw(&Text::new(label.clone(), (x, y + 8), style))?;
    }
    // The legend is drawn by hand too, since the bars are not chart series.
    let (w, _) = root.dim_in_pixel();
    let cols = series.len().div_ceil(9);
    let entry_w = 190;
    for (i, s) in series.iter().enumerate() {
        let c = colour(i, series.len());
        let col = (i / 9) as i32;
        let row = (i % 9) as i32;
        let x = w as i32 - 30 - entry_w * (cols as i32 - col);
        let y = 70 + row * 20;
        root.draw(&Rectangle::new([(x, y), (x + 14, y + 12)], c.filled()))?;
        root.draw(&Text::new(s.name.to_owned(), (x + 20, y - 1), (FAMILY, 14)))?;
    }
    Ok(())
}

/// Per-frame mean joint error (thin) and its cumulative moving average (thick) against the frame
/// number, as the paper's Fig. 4. With more than three methods only the averages are drawn, or
/// the plot becomes unreadable. `first_frame` numbers the x axis. Writes `<stem>.png` and `.svg`.
pub fn frame_errors(
    stem: &Path,
    title: &str,
    first_frame: usize,
    series: &[Series<'_>],
) -> Result<Vec<PathBuf>> {
    check_series(stem, series, None)?;
    render_both!(stem, draw_frames(title, first_frame, series))
}

fn draw_frames<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    first_frame: usize,
    series: &[Series<'_>],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let raw = series.len() <= 3;
    let cmas: Vec<Vec<f64>> = series
        .iter()
        .map(|s| cumulative_moving_average(s.values))
        .collect();
    let top = if raw {
        series
            .iter()
            .flat_map(|s| s.values)
            .copied()
            .fold(0.0, f64::max)
    } else {
        cmas.iter().flatten().copied().fold(0.0, f64::max)
    } * 1.05;
    let frames = series.iter().map(|s| s.values.len()).max().unwrap_or(1);
    let x_range = first_frame as f64..(first_frame + frames) as f64;
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 24))
        .margin(18)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(x_range, 0f64..top.max(1.0))?;
    chart
        .configure_mesh()
        .x_desc("Frame")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_desc(if raw {
            "Mean joint error (mm); thick: cumulative moving average"
        } else {
            "Cumulative moving average of the mean joint error (mm)"
        })
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .draw()?;
    let x = |i: usize| (first_frame + i) as f64;
    for (i, (s, cma)) in series.iter().zip(&cmas).enumerate() {
        let c = colour(i, series.len());
        if raw {
            chart.draw_series(LineSeries::new(
                s.values.iter().enumerate().map(|(k, &v)| (x(k), v)),
                c.mix(0.45).stroke_width(1),
            ))?;
        }
        chart
            .draw_series(LineSeries::new(
                cma.iter().enumerate().map(|(k, &v)| (x(k), v)),
                c.stroke_width(3),
            ))?
            .label(s.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        // Averages settle above the start's noise, so the lower right is free when only they show.
        .position(if raw {
            SeriesLabelPosition::UpperRight
        } else {
            SeriesLabelPosition::LowerRight
        })
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FAMILY, 14))
        .draw()?;
    Ok(())
}

/// The three figures of a scoring run in `dir`: `<prefix>success`, `<prefix>joints` and
/// `<prefix>frames`, each as PNG and SVG. Returns the files written.
pub fn write_figures(
    dir: &Path,
    prefix: &str,
    dataset: Dataset,
    scored: &[Scored],
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    let names: Vec<&str> = scored.iter().map(|s| s.summary.name.as_str()).collect();
    let upper = dataset.name().to_uppercase();
    let curves: Vec<Series<'_>> = scored
        .iter()
        .zip(&names)
        .map(|(s, n)| Series {
            name: n,
            values: &s.summary.max_frame_curve,
        })
        .collect();
    let frames = scored.first().map_or(0, |s| s.summary.frames);
    let mut out = success_curves(
        &dir.join(format!("{prefix}success")),
        &format!("{upper}: frames whose worst joint is within D ({frames} frames)"),
        "Fraction of frames within distance",
        &curves,
    )?;
    let joints: Vec<Series<'_>> = scored
        .iter()
        .zip(&names)
        .map(|(s, n)| Series {
            name: n,
            values: &s.summary.per_joint_mean_mm,
        })
        .collect();
    out.extend(joint_error_bars(
        &dir.join(format!("{prefix}joints")),
        &format!("{upper}: mean error per joint"),
        joint_names(dataset),
        &joints,
    )?);
    let per_frame: Vec<Vec<f64>> = scored.iter().map(|s| s.errors.per_frame_mean()).collect();
    let frame_series: Vec<Series<'_>> = per_frame
        .iter()
        .zip(&names)
        .map(|(v, n)| Series { name: n, values: v })
        .collect();
    let first = scored.first().map_or(0, |s| s.summary.first_frame);
    out.extend(frame_errors(
        &dir.join(format!("{prefix}frames")),
        &format!("{upper}: per-frame mean joint error"),
        first,
        &frame_series,
    )?);
    Ok(out)
}
