//! The poses file as a contract: `cargo xtask track` runs on a short synthetic recording (hands,
//! then a frame without one), and every line it writes is checked against the schema table of
//! docs/formats.md ("The poses file"): each documented field present with its documented type,
//! no field undocumented, and the units (uvd is the projection of the mm joints with the
//! recording's intrinsics, the joints lie at the rendered hand's depth, rotations are unit
//! quaternions, the stage times add up, frame indices and timestamps are the recording's).

use handpose::depth::{DepthFrame, Intrinsics, Recorder};
use handpose::forest::ForestParams;
use handpose::synth::dataset::SynthParams;
use handpose_experiment::{icvl_like_poses, synthetic_sequences, train_synthetic_forest};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// The line format's version that docs/formats.md documents.
const VERSION: u64 = 1;

/// A documented field's type, as the table's "type" column writes it.
#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Integer,
    Number,
    String,
    Object,
    /// `array of N objects`, `array of N numbers`, `array of N × M numbers`: the sizes, then
    /// whether the elements are objects.
    Array(Vec<usize>, bool),
}

/// One row of the schema table: `bones[].position`, `timings_ms.fit`, …
#[derive(Clone, Debug)]
struct Field {
    path: String,
    kind: Kind,
    unit: String,
    meaning: String,
}

fn parse_kind(text: &str) -> Result<Kind, String> {
    Ok(match text {
        "integer" => Kind::Integer,
        "number" => Kind::Number,
        "string" => Kind::String,
        "object" => Kind::Object,
        _ => {
            let rest = text
                .strip_prefix("array of ")
                .ok_or_else(|| format!("unknown type {text:?}"))?;
            let (sizes, element) = rest
                .rsplit_once(' ')
                .ok_or_else(|| format!("type {text:?}: expected `array of N numbers`"))?;
            let objects = match element {
                "objects" => true,
                "numbers" => false,
                _ => {
                    return Err(format!(
                        "type {text:?}: elements must be objects or numbers"
                    ));
                }
            };
            let sizes = sizes
                .split('×')
                .map(|n| {
                    n.trim()
                        .parse::<usize>()
                        .map_err(|_| format!("type {text:?}"))
                })
                .collect::<Result<_, _>>()?;
            Kind::Array(sizes, objects)
        }
    })
}

/// The schema table of docs/formats.md's poses-file section.
fn documented_schema() -> Vec<Field> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/formats.md");
    let text = std::fs::read_to_string(path).expect("docs/formats.md");
    let section = text
        .split("\n## ")
        .find(|s| s.starts_with("The poses file"))
        .expect("docs/formats.md has a section `## The poses file`");
    let fields: Vec<Field> = section
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            assert_eq!(cells.len(), 4, "schema row {l:?}: expected 4 cells");
            Field {
                path: cells[0].trim_matches('`').to_owned(),
                kind: parse_kind(cells[1]).unwrap_or_else(|e| panic!("schema row {l:?}: {e}")),
                unit: cells[2].to_owned(),
                meaning: cells[3].to_owned(),
            }
        })
        .collect();
    assert!(
        fields.len() > 10,
        "the schema table has {} rows",
        fields.len()
    );
    fields
}

/// The values at `path` (`a.b`, `a[].b`) of `line`; `None` where a step is missing.
fn values_at<'a>(line: &'a Value, path: &str) -> Vec<Option<&'a Value>> {
    let mut current = vec![Some(line)];
    for step in path.split('.') {
        let (key, each) = match step.strip_suffix("[]") {
            Some(k) => (k, true),
            None => (step, false),
        };
        current = current
            .into_iter()
            .flat_map(|v| {
                let child = v.and_then(|v| v.get(key));
                match (each, child.and_then(Value::as_array)) {
                    (true, Some(items)) => items.iter().map(Some).collect(),
                    _ => vec![child],
                }
            })
            .collect();
    }
    current
}

/// Every field path that `value` holds (`a`, `a.b`, `a[].b`), for the undocumented-field check.
fn paths_of(value: &Value, prefix: &str, out: &mut BTreeSet<String>) {
    if let Value::Object(map) = value {
        for (k, v) in map {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            out.insert(path.clone());
            match v {
                Value::Array(items) => {
                    for item in items {
                        paths_of(item, &format!("{path}[]"), out);
                    }
                }
                other => paths_of(other, &path, out),
            }
        }
    }
}

fn check_kind(v: &Value, kind: &Kind, found: bool) -> Result<(), String> {
    let ok = match kind {
        Kind::Integer => v.as_u64().is_some(),
        Kind::Number => v.as_f64().is_some_and(f64::is_finite),
        Kind::String => v.is_string(),
        Kind::Object => v.is_object(),
        Kind::Array(sizes, objects) => {
            return check_array(v, sizes, *objects, found);
        }
    };
    if ok {
        Ok(())
    } else {
        Err(format!("{v} is not of type {kind:?}"))
    }
}

/// An array of the documented sizes; the top-level arrays are empty when there is no hand.
fn check_array(v: &Value, sizes: &[usize], objects: bool, found: bool) -> Result<(), String> {
    let items = v.as_array().ok_or_else(|| format!("{v} is not an array"))?;
    if !found {
        return if items.is_empty() {
            Ok(())
        } else {
            Err("a no_hand line must have empty arrays".into())
        };
    }
    if items.len() != sizes[0] {
        return Err(format!("{} elements, documented {}", items.len(), sizes[0]));
    }
    for item in items {
        match (&sizes[1..], objects) {
            ([], true) if item.is_object() => {}
            ([], false) if item.as_f64().is_some_and(f64::is_finite) => {}
            ([_, ..], _) => check_array(item, &sizes[1..], objects, true)?,
            _ => return Err(format!("element {item} is not of the documented kind")),
        }
    }
    Ok(())
}

fn triples(line: &Value, key: &str) -> Vec<[f64; 3]> {
    line[key]
        .as_array()
        .into_iter()
        .flatten()
        .map(|p| {
            let c = |i: usize| p[i].as_f64().unwrap_or(f64::NAN);
            [c(0), c(1), c(2)]
        })
        .collect()
}

/// Checks one line against the schema and the documented units; the depth band is where the
/// rendered hands are, mm.
fn check_line(
    line: &Value,
    schema: &[Field],
    k: &Intrinsics,
    depth_mm: (f64, f64),
) -> Result<(), String> {
    let status_row = schema
        .iter()
        .find(|f| f.path == "status")
        .ok_or("no `status` row")?;
    let status = line["status"].as_str().ok_or("no status")?;
    // The documented statuses are the meaning cell's backticked words.
    let statuses: Vec<&str> = status_row.meaning.split('`').skip(1).step_by(2).collect();
    if !statuses.contains(&status) {
        return Err(format!("status {status:?} is not one of {statuses:?}"));
    }
    let found = status != "no_hand";
    for field in schema {
        for v in values_at(line, &field.path) {
            let v = v.ok_or_else(|| format!("`{}` is missing", field.path))?;
            check_kind(v, &field.kind, found).map_err(|e| format!("`{}`: {e}", field.path))?;
        }
    }
    let mut present = BTreeSet::new();
    paths_of(line, "", &mut present);
    let documented: BTreeSet<String> = schema.iter().map(|f| f.path.clone()).collect();
    if let Some(extra) = present.difference(&documented).next() {
        return Err(format!("`{extra}` is not documented in docs/formats.md"));
    }
    if line["version"].as_u64() != Some(VERSION) {
        return Err(format!("version {}, documented {VERSION}", line["version"]));
    }

    // Units. Millimetres: the joints lie where the hand was rendered, and pixels are their
    // projection with the recording's camera.
    let mm = triples(line, "icvl_joints_mm");
    let uvd = triples(line, "icvl_joints_uvd");
    for (p, q) in mm.iter().zip(&uvd) {
        if !(depth_mm.0..depth_mm.1).contains(&p[2]) {
            return Err(format!("joint depth {} mm outside {depth_mm:?}", p[2]));
        }
        let u = f64::from(k.fx) * p[0] / p[2] + f64::from(k.cx);
        let v = f64::from(k.fy) * p[1] / p[2] + f64::from(k.cy);
        if (u - q[0]).abs() > 0.01 || (v - q[1]).abs() > 0.01 || (p[2] - q[2]).abs() > 0.01 {
            return Err(format!("uvd {q:?} is not the projection of {p:?} mm"));
        }
    }
    for r in values_at(line, "bones[].rotation").into_iter().flatten() {
        let norm: f64 = r
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(Value::as_f64)
            .map(|c| c * c)
            .sum();
        if (norm.sqrt() - 1.0).abs() > 1e-3 {
            return Err(format!("rotation {r} is not a unit quaternion"));
        }
    }
    let t = |name: &str| line["timings_ms"][name].as_f64().unwrap_or(f64::NAN);
    let sum = t("segmentation") + t("forest") + t("fit");
    if ["segmentation", "forest", "fit"].iter().any(|s| t(s) < 0.0)
        || (t("total") - sum).abs() > 1e-6 * sum.max(1.0)
    {
        return Err(format!("stage times {} do not add up", line["timings_ms"]));
    }
    // Below 1 ms would mean seconds, above 10 s microseconds.
    if !(1e-3..1e4).contains(&t("total")) {
        return Err(format!(
            "total time {} ms is not in milliseconds",
            t("total")
        ));
    }
    let voxels = line["voxels"].as_u64().unwrap_or(0);
    if found != (voxels > 0) {
        return Err(format!("{voxels} voxels on a {status} line"));
    }
    if line["fit_error_mm"].as_f64().is_some_and(|e| e < 0.0)
        || line["scale"].as_f64().is_some_and(|s| s <= 0.0)
    {
        return Err("negative fit error or non-positive scale".into());
    }
    Ok(())
}

/// Index and timestamp of recorded frame `i`: not the replay's defaults, so that the test sees
/// the recording's own being passed through.
fn recorded_time(i: usize) -> (u64, u64) {
    (100 + i as u64, 5_000_000 + 40_000 * i as u64)
}

/// Writes a recording of `hands` synthetic frames and one empty frame into `dir`, and a small
/// forest beside it; returns the recording's intrinsics.
fn write_inputs(dir: &Path, hands: usize) -> Intrinsics {
    let mut params = SynthParams::icvl(20_000, 1, hands);
    params.pose = icvl_like_poses();
    let test = params.check().unwrap();
    let k = test.params().intrinsics;
    let frames = &synthetic_sequences(&test).unwrap()[0];
    let mut recorder = Recorder::create(dir.join("rec"), k).unwrap();
    let (w, h) = (frames[0].depth.width(), frames[0].depth.height());
    let empty = DepthFrame::empty(w, h, k);
    for (i, frame) in frames.iter().map(|f| &f.depth).chain([&empty]).enumerate() {
        let (index, ts) = recorded_time(i);
        recorder.write(&frame.clone().with_time(index, ts)).unwrap();
    }
    recorder.finish().unwrap();

    // A small forest: the schema does not depend on how well it labels.
    let mut train = SynthParams::icvl(11, 4, 10);
    train.pose = icvl_like_poses();
    let forest = train_synthetic_forest(
        &ForestParams::ci().with_seed(1).check().unwrap(),
        &train.check().unwrap(),
        &|_| {},
    )
    .unwrap();
    forest.save(dir.join("small.forest")).unwrap();
    k
}

#[test]
fn every_line_of_a_track_run_follows_the_documented_schema() {
    let schema = documented_schema();
    let dir = tempfile::tempdir().unwrap();
    let hands = 6;
    let k = write_inputs(dir.path(), hands);
    let out = dir.path().join("poses.jsonl");
    let run = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("track")
        .arg(format!("--source=dir:{}", dir.path().join("rec").display()))
        .arg("--forest")
        .arg(dir.path().join("small.forest"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "xtask track failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<Value> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l).unwrap_or_else(|e| panic!("line {}: {e}: {l}", i + 1))
        })
        .collect();
    assert_eq!(lines.len(), hands + 1, "one line per recorded frame");
    for (i, line) in lines.iter().enumerate() {
        // The synthetic palms are 250–450 mm away; fingers and the fit's reach add a little.
        check_line(line, &schema, &k, (150.0, 600.0))
            .unwrap_or_else(|e| panic!("poses.jsonl line {}: {e}\n{line}", i + 1));
        let (index, ts) = recorded_time(i);
        assert_eq!(line["frame"].as_u64(), Some(index), "line {}", i + 1);
        assert_eq!(line["timestamp_us"].as_u64(), Some(ts), "line {}", i + 1);
    }
    assert_eq!(lines[0]["status"], "initialised");
    assert!(lines[..hands].iter().all(|l| l["status"] != "no_hand"));
    assert_eq!(lines[hands]["status"], "no_hand");
    // The schema's units column says what the unit checks above assume.
    let unit = |p: &str| schema.iter().find(|f| f.path == p).map(|f| f.unit.as_str());
    assert_eq!(unit("icvl_joints_mm"), Some("mm"));
    assert_eq!(unit("icvl_joints_uvd"), Some("px, px, mm"));
    assert_eq!(unit("timings_ms.total"), Some("ms"));
    assert_eq!(unit("timestamp_us"), Some("µs"));
}

/// The checks catch what they are for: a line that breaks the contract in each way fails.
/// A change that makes a good line break the contract.
type Breakage = dyn Fn(&mut Value);

#[test]
fn lines_that_break_the_schema_are_caught() {
    let schema = documented_schema();
    let k = Intrinsics::ICVL;
    let joint = |x: f64, y: f64, z: f64| {
        let u = f64::from(k.fx) * x / z + f64::from(k.cx);
        let v = f64::from(k.fy) * y / z + f64::from(k.cy);
        (serde_json::json!([x, y, z]), serde_json::json!([u, v, z]))
    };
    let (mm, uvd): (Vec<_>, Vec<_>) = (0..16).map(|i| joint(i as f64, -5.0, 300.0)).unzip();
    let bone = serde_json::json!({
        "position": [0.0, 0.0, 300.0], "rotation": [0.0, 0.0, 0.0, 1.0], "centroid": [0.0, 1.0, 300.0]
    });
    let good = serde_json::json!({
        "version": 1, "frame": 3, "timestamp_us": 100000, "status": "tracked",
        "bones": vec![bone; 17], "icvl_joints_mm": mm, "icvl_joints_uvd": uvd,
        "fit_error_mm": 5.0, "scale": 1.0, "voxels": 900,
        "timings_ms": {"segmentation": 1.0, "forest": 0.5, "fit": 6.0, "total": 7.5}
    });
    let band = (150.0, 600.0);
    check_line(&good, &schema, &k, band).unwrap();
    let broken = |f: &dyn Fn(&mut Value)| {
        let mut line = good.clone();
        f(&mut line);
        check_line(&line, &schema, &k, band)
    };
    let cases: [(&str, &Breakage); 12] = [
        ("missing field", &|l| {
            l.as_object_mut().unwrap().remove("scale");
        }),
        ("undocumented field", &|l| l["extra"] = 1.into()),
        ("undocumented nested field", &|l| {
            l["timings_ms"]["io"] = 1.0.into()
        }),
        ("wrong type", &|l| l["voxels"] = "900".into()),
        ("unknown status", &|l| l["status"] = "lost".into()),
        ("wrong version", &|l| l["version"] = 2.into()),
        ("16 bones", &|l| {
            l["bones"].as_array_mut().unwrap().pop();
        }),
        ("joints in metres", &|l| {
            for p in l["icvl_joints_mm"].as_array_mut().unwrap() {
                for c in p.as_array_mut().unwrap() {
                    *c = (c.as_f64().unwrap() / 1000.0).into();
                }
            }
        }),
        ("uvd not the projection", &|l| {
            l["icvl_joints_uvd"][4][0] = 0.0.into()
        }),
        ("not a unit quaternion", &|l| {
            l["bones"][2]["rotation"] = serde_json::json!([0.0, 0.0, 0.0, 2.0])
        }),
        ("times not adding up", &|l| {
            l["timings_ms"]["total"] = 9.0.into()
        }),
        ("no_hand with joints", &|l| l["status"] = "no_hand".into()),
    ];
    for (what, f) in cases {
        assert!(broken(f).is_err(), "{what} was not caught");
    }
}
