//! `ashlar evaluate` on annotated clouds against an independent computation of every
//! metric (numpy, `scripts/evaluate_reference.py`): per-class IoU, precision, recall and
//! support, mIoU, overall accuracy, the objects' precision and recall at IoU 0.5; the same
//! numbers when the prediction's points come in another order; clear errors on clouds of
//! other points and on inputs it cannot compare yet.

use ashlar::model::{LabelSet, LabelSource, PointCloud, labels::class_id};
use ashlar::util::rng::SplitMix64;
use serde_json::Value;

use crate::support::*;

/// A 3 000-point truth wall (stone, lichen, three merlons) and a prediction with a tenth of
/// the classes changed, one merlon split in two and one missed.
fn clouds() -> (PointCloud, PointCloud) {
    let world: Vec<[f64; 3]> = (0..3000)
        .map(|i| [f64::from(i % 60) * 0.05, 0.0, f64::from(i / 60) * 0.05])
        .collect();
    let mut truth = PointCloud::from_world_positions(&world);
    for i in 0..3000 {
        let (col, row) = (i % 60, i / 60);
        let (class, instance) = match (col / 20, row) {
            (m, 35..) => (class_id::MERLON, m as u32 + 1),
            (_, 0..=9) => (class_id::LICHEN, 0),
            _ => (class_id::STONE, 0),
        };
        truth.labels.class[i] = class;
        truth.labels.instance[i] = instance;
        truth.labels.source[i] = LabelSource::Manual;
    }
    let mut prediction = truth.clone();
    let mut rng = SplitMix64::new(27);
    let choices = [0, class_id::STONE, class_id::LICHEN, class_id::MERLON];
    for i in 0..3000 {
        if rng.next_u64().is_multiple_of(10) {
            prediction.labels.class[i] = choices[(rng.next_u64() % 4) as usize];
        }
        prediction.labels.instance[i] = match truth.labels.instance[i] {
            1 if i % 60 < 10 => 11,
            1 => 12,
            3 => 0,
            other => other + 20,
        };
    }
    (prediction, truth)
}

fn write(dir: &Scratch, name: &str, cloud: &PointCloud) -> std::path::PathBuf {
    let path = dir.path(name);
    ashlar::io::write_point_cloud(&path, cloud, &LabelSet::heritage_default()).unwrap();
    path
}

fn evaluate(
    dir: &Scratch,
    prediction: &std::path::Path,
    truth: &std::path::Path,
) -> (std::process::Output, Value) {
    evaluate_with(dir, prediction, truth, &[])
}

/// `ashlar evaluate PREDICTION --truth TRUTH --json … EXTRA…`: the run and its JSON (`Null`
/// when it failed).
fn evaluate_with(
    dir: &Scratch,
    prediction: &std::path::Path,
    truth: &std::path::Path,
    extra: &[&str],
) -> (std::process::Output, Value) {
    let json = dir.path("evaluation.json");
    let _ = std::fs::remove_file(&json);
    let args = [
        "evaluate",
        prediction.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ];
    let run = ashlar(&[&args[..], extra].concat());
    let value = if run.status.success() {
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
    } else {
        Value::Null
    };
    (run, value)
}

/// The numpy computation of the metrics of the labels in `labels_path`.
fn reference(labels_path: &std::path::Path) -> Value {
    let python = std::env::var("ASHLAR_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let run = std::process::Command::new(python)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/evaluate_reference.py"
        ))
        .arg(labels_path)
        .output()
        .expect("python3 must be installed: run scripts/test.sh");
    assert!(run.status.success(), "{}", stderr(&run));
    serde_json::from_str(&stdout(&run)).unwrap()
}

/// Ashlar's per-class figures, mIoU and accuracy equal the reference's.
fn assert_same_class_figures(got: &Value, want: &Value) {
    let classes = got["classes"].as_array().unwrap();
    assert_eq!(classes.len(), want["classes"].as_object().unwrap().len());
    for class in classes {
        let w = &want["classes"][class["id"].to_string()];
        for field in ["iou", "precision", "recall"] {
            assert!(
                close(&class[field], w[field].as_f64().unwrap()),
                "{class} vs {w}"
            );
        }
        assert_eq!(class["support"], w["support"]);
    }
    assert!(close(&got["miou"], want["miou"].as_f64().unwrap()));
    assert!(close(
        &got["overall_accuracy"],
        want["overall_accuracy"].as_f64().unwrap()
    ));
}

fn close(a: &Value, b: f64) -> bool {
    a.as_f64().is_some_and(|a| (a - b).abs() < 1e-12)
}

#[test]
fn cloud_metrics_equal_an_independent_computation() {
    let dir = Scratch::new("evaluate-clouds");
    let (prediction, truth) = clouds();
    let (pred_path, truth_path) = (
        write(&dir, "pred.ply", &prediction),
        write(&dir, "truth.ply", &truth),
    );
    let labels = serde_json::json!({
        "pred_class": prediction.labels.class,
        "truth_class": truth.labels.class,
        "pred_instance": prediction.labels.instance,
        "truth_instance": truth.labels.instance,
    });
    let labels_path = dir.write("labels.json", labels.to_string());
    let want = reference(&labels_path);

    let (run, got) = evaluate(&dir, &pred_path, &truth_path);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(got["paired_by"], "order");
    assert_same_class_figures(&got, &want);
    let objects = &got["objects"];
    assert!(
        close(
            &objects["precision"],
            want["object_precision"].as_f64().unwrap()
        ),
        "{objects}"
    );
    assert!(
        close(&objects["recall"], want["object_recall"].as_f64().unwrap()),
        "{objects}"
    );
    // The confusion matrix holds every point once.
    let total: u64 = got["confusion"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|v| v.as_u64().unwrap()))
        .sum();
    assert_eq!(total, 3000);
    // The table: one aligned line per class and the mean.
    let text = stdout(&run);
    assert!(
        text.contains("merlon") && text.contains("mean") && text.contains("overall accuracy"),
        "{text}"
    );

    // The same points in another order pair by position and give the same numbers.
    let order: Vec<usize> = (0..3000).rev().collect();
    let shuffled = prediction.select(&order);
    let shuffled_path = write(&dir, "shuffled.ply", &shuffled);
    let (run, again) = evaluate(&dir, &shuffled_path, &truth_path);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(again["paired_by"], "position");
    assert_eq!(again["classes"], got["classes"]);
    assert_eq!(again["objects"], got["objects"]);
}

#[test]
fn clouds_of_other_points_and_other_inputs_are_refused_clearly() {
    let dir = Scratch::new("evaluate-errors");
    let (prediction, truth) = clouds();
    let truth_path = write(&dir, "truth.ply", &truth);
    let half: Vec<usize> = (0..1500).collect();
    let mut moved = prediction.select(&half);
    moved.origin.x += 10.0;
    let moved_path = write(&dir, "moved.ply", &moved);
    let (run, _) = evaluate(&dir, &moved_path, &truth_path);
    assert!(!run.status.success());
    assert!(
        stderr(&run).contains("not the same points"),
        "{}",
        stderr(&run)
    );

    let table = dir.write("damage.csv", format!("{DAMAGE_HEADER}\n"));
    let (run, _) = evaluate(&dir, &table, &truth_path);
    assert!(!run.status.success());
    assert!(
        stderr(&run).contains("damage.csv is a damage table")
            && stderr(&run).contains("is an annotated cloud"),
        "{}",
        stderr(&run)
    );
    assert!(!dir.path("evaluation.json").exists(), "nothing written");
}

const DAMAGE_HEADER: &str = "object_id,shape,status,centroid_x,centroid_y,centroid_z,volume_m3,\
                             reference_volume_m3,volume_reduction_pct,grade,paired_with";

/// A hand-worked pair of damage tables, the expected numbers worked out below. True slots
/// 2 m apart (so objects match within 1 m); the prediction, in another row order, with a
/// quoted shape name and no volumes where it did not measure:
/// - slot 1 (12 % none_slight) found 0.3 m off as 10 % none_slight: right, error 2 points;
/// - slot 2 (70 % severe) found 0.4 m off as 45 % moderate: wrong, error 25 points;
/// - slot 3 (missing) found missing 0.5 m off: right;
/// - slot 4 (missing) predicted present, ungraded (its shape had no reference), 0.1 m off:
///   wrong, no reduction to compare;
/// - slot 5 (5 % none_slight) not found; prediction 9 stands 3 m from any slot.
///
/// Grade accuracy 2/5; objects matched 4 of 5 true and 4 of 5 predicted; reduction
/// errors 2 and 25 (mean 13.5, max 25); present localization 0.3 and 0.4 (mean 0.35);
/// missing: 2 true, 1 predicted missing, 1 found at 0.5.
fn damage_tables(dir: &Scratch) -> (std::path::PathBuf, std::path::PathBuf) {
    let truth = dir.write(
        "truth.csv",
        format!(
            "{DAMAGE_HEADER},side\n\
             1,convex,present,0,0,0,0.88,1,12,none_slight,,outer\n\
             2,convex,present,2,0,0,0.3,1,70,severe,,outer\n\
             3,convex,missing,4,0,0,,,,destroyed,,outer\n\
             4,convex,missing,6,0,0,,,,destroyed,,outer\n\
             5,convex,present,8,0,0,0.95,1,5,none_slight,,outer\n"
        ),
    );
    let prediction = dir.write(
        "prediction.csv",
        format!(
            "{DAMAGE_HEADER}\n\
             8,\"long, bar\",present,6,0.1,0,0.7,,,,\n\
             6,convex,present,2,0.4,0,0.55,1,45,moderate,7\n\
             5,convex,present,0,0,0.3,0.9,1,10,none_slight,\n\
             7,convex,missing,4.3,0.4,0,,,,destroyed,6\n\
             9,convex,present,11,0,0,1,1,0,none_slight,\n"
        ),
    );
    (prediction, truth)
}

#[test]
fn damage_metrics_equal_the_hand_worked_numbers() {
    let dir = Scratch::new("evaluate-damage");
    let (prediction, truth) = damage_tables(&dir);
    let (run, got) = evaluate(&dir, &prediction, &truth);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(got["kind"], "damage");
    assert!(
        close(&got["match_distance"], 1.0),
        "{}",
        got["match_distance"]
    );
    let objects = &got["objects"];
    assert_eq!(objects["matched"], 4);
    assert!(close(&objects["precision"], 0.8) && close(&objects["recall"], 0.8));
    assert!(close(&got["grade"]["accuracy"], 0.4));
    let labels: Vec<&str> = got["grade"]["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    let cell = |t: &str, p: &str| {
        let at = |l: &str| labels.iter().position(|&x| x == l).unwrap();
        got["grade"]["confusion"][at(t)][at(p)].as_u64().unwrap()
    };
    assert_eq!(cell("none_slight", "none_slight"), 1);
    assert_eq!(cell("severe", "moderate"), 1);
    assert_eq!(cell("destroyed", "destroyed"), 1);
    assert_eq!(cell("destroyed", "ungraded"), 1);
    assert_eq!(cell("none_slight", "no_object"), 1);
    assert_eq!(cell("no_object", "none_slight"), 1);
    let total: u64 = got["grade"]["confusion"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap())
        .map(|n| n.as_u64().unwrap())
        .sum();
    assert_eq!(total, 6, "5 true objects and 1 unmatched prediction");
    let reduction = &got["volume_reduction_error"];
    assert_eq!(reduction["objects"], 2);
    assert!(close(&reduction["mean"], 13.5) && close(&reduction["max"], 25.0));
    let placed = &got["localization_error"];
    assert!(close(&placed["mean"], 0.35) && close(&placed["max"], 0.4));
    let missing = &got["missing"];
    assert_eq!(
        (
            &missing["true_missing"],
            &missing["predicted_missing"],
            &missing["found"]
        ),
        (&Value::from(2), &Value::from(1), &Value::from(1))
    );
    assert!(close(&missing["localization_error"]["max"], 0.5));
    assert_eq!(got["unmatched_predictions"], serde_json::json!([9]));
    assert_eq!(got["pairs"][4]["predicted_grade"], "no_object");
    // The terminal table: one line per true grade, aligned, with its share right.
    let table = stdout(&run);
    assert!(table.contains("grade accuracy 0.400"), "{table}");
    let severe = table.lines().find(|l| l.starts_with("severe")).unwrap();
    assert!(severe.ends_with("0.000"), "{severe}");

    // A stricter match distance leaves slot 3's missing object (0.5 m off) unmatched.
    let (run, strict) = evaluate_with(&dir, &prediction, &truth, &["--match-distance", "0.45"]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(strict["objects"]["matched"], 3);
    assert_eq!(strict["missing"]["found"], 0);
}

#[test]
fn tables_with_other_columns_or_bad_values_are_refused_with_line_and_column() {
    let dir = Scratch::new("evaluate-damage-errors");
    let (prediction, truth) = damage_tables(&dir);
    let other = dir.write("other.csv", "id,x,y,z,volume\n1,0,0,0,1\n");
    let (run, _) = evaluate(&dir, &other, &truth);
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(
        message.contains("other.csv:1:") && message.contains("column 1 is `id`"),
        "{message}"
    );
    let text = std::fs::read_to_string(&prediction).unwrap();
    let bad = dir.write("bad.csv", text.replace("moderate", "medium"));
    let (run, _) = evaluate(&dir, &bad, &truth);
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(
        message.contains("bad.csv:3:") && message.contains("column grade: `medium`"),
        "{message}"
    );
    let (run, _) = evaluate(&dir, &prediction, &dir.path("nowhere.csv"));
    assert!(!run.status.success());
    assert!(stderr(&run).contains("nowhere.csv"), "{}", stderr(&run));
    assert!(!dir.path("evaluation.json").exists(), "nothing written");
}

/// Pixels of the confusion matrix's fully shaded cells (the darkest blue of the report).
fn dark_blue_pixels(shot: &image::RgbImage) -> usize {
    shot.pixels()
        .filter(|p| {
            let [r, g, b] = p.0;
            r < 60 && g < 100 && b > 130
        })
        .count()
}

#[test]
fn reports_are_self_contained_pages_with_the_matrix_and_the_bars() {
    let dir = Scratch::new("evaluate-reports");
    let (prediction, truth) = clouds();
    let (prediction, truth) = (
        write(&dir, "prediction.ply", &prediction),
        write(&dir, "truth.ply", &truth),
    );
    let page = dir.path("clouds.html");
    let (run, got) = evaluate_with(
        &dir,
        &prediction,
        &truth,
        &["--report", page.to_str().unwrap()],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(stdout(&run).contains("clouds.html"));
    let html = std::fs::read_to_string(&page).unwrap();
    let n = got["confusion_classes"].as_array().unwrap().len();
    assert_eq!(
        html.matches("<rect class=\"cell\"").count(),
        n * n,
        "one cell per pair of classes"
    );
    let classes = got["classes"].as_array().unwrap();
    assert_eq!(
        html.matches("<rect class=\"bar\"").count(),
        3 * classes.len(),
        "IoU, precision, recall per class"
    );
    for class in classes {
        let line = format!("{:.3}", class["iou"].as_f64().unwrap());
        assert!(html.contains(&line), "the page shows IoU {line}");
    }
    let shot = rendered_report(&dir, &page, (1000, 1400));
    assert!(
        dark_blue_pixels(&shot) > 2000,
        "the matrix is drawn ({} px)",
        dark_blue_pixels(&shot)
    );

    let (prediction, truth) = damage_tables(&dir);
    let page = dir.path("damage.html");
    let (run, _) = evaluate_with(
        &dir,
        &prediction,
        &truth,
        &["--report", page.to_str().unwrap()],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    let html = std::fs::read_to_string(&page).unwrap();
    assert_eq!(
        html.matches("<rect class=\"cell\"").count(),
        36,
        "the 6 × 6 grade matrix"
    );
    // Slots 1, 2 and 5 have a reduction on either side: two bars each.
    assert_eq!(html.matches("<rect class=\"bar\"").count(), 6);
    assert!(
        html.contains("<td>0.400</td>"),
        "the grade accuracy is on the page"
    );
    let shot = rendered_report(&dir, &page, (1000, 1400));
    assert!(
        dark_blue_pixels(&shot) > 2000,
        "the matrix is drawn ({} px)",
        dark_blue_pixels(&shot)
    );
}

/// Writes a class mask (and an instance mask) of `key` into the masks folder `dir`.
fn write_masks(
    dir: &std::path::Path,
    key: &str,
    size: (u32, u32),
    classes: &[u16],
    instances: &[u16],
) {
    use ashlar::io::mask_png::write_label_png;
    for (folder, values) in [
        (dir.to_owned(), classes),
        (dir.join("instances"), instances),
    ] {
        let path = folder.join(format!("{key}.png"));
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        write_label_png(&path, size.0, size.1, values).unwrap();
    }
}

#[test]
fn mask_metrics_equal_an_independent_computation() {
    let dir = Scratch::new("evaluate-masks");
    let (truth_dir, pred_dir) = (dir.path("truth"), dir.path("pred"));
    let (w, h) = (80u32, 60u32);
    let mut rng = SplitMix64::new(9);
    let mut all = serde_json::json!({"pred_class": [], "truth_class": [], "pred_instance": [], "truth_instance": []});
    for (k, key) in ["100MEDIA/IMG_1", "101MEDIA/IMG_1"].iter().enumerate() {
        let mut truth_classes = vec![class_id::STONE; (w * h) as usize];
        let mut truth_instances = vec![0u16; truth_classes.len()];
        let mut pred_classes = truth_classes.clone();
        let mut pred_instances = truth_instances.clone();
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if y >= 40 {
                    truth_classes[i] = class_id::MERLON;
                    truth_instances[i] = (2 * k + 1 + usize::from(x >= 40)) as u16;
                    // The prediction: merlons found, the right one of the second photo cut short.
                    let cut = k == 1 && x >= 40 && y < 52;
                    pred_classes[i] = if cut {
                        class_id::STONE
                    } else {
                        class_id::MERLON
                    };
                    pred_instances[i] = if cut { 0 } else { truth_instances[i] + 10 };
                } else if x < 15 {
                    truth_classes[i] = class_id::LICHEN;
                    pred_classes[i] = class_id::LICHEN;
                }
                if rng.next_u64().is_multiple_of(9) {
                    pred_classes[i] =
                        [0, class_id::STONE, class_id::LICHEN][(rng.next_u64() % 3) as usize];
                }
            }
        }
        write_masks(&truth_dir, key, (w, h), &truth_classes, &truth_instances);
        write_masks(&pred_dir, key, (w, h), &pred_classes, &pred_instances);
        for (field, values) in [
            ("pred_class", &pred_classes),
            ("truth_class", &truth_classes),
            ("pred_instance", &pred_instances),
            ("truth_instance", &truth_instances),
        ] {
            all[field]
                .as_array_mut()
                .unwrap()
                .extend(values.iter().map(|&v| Value::from(v)));
        }
    }
    // A photo only the truth has, and one only the prediction has: listed, not counted.
    write_masks(
        &truth_dir,
        "IMG_9",
        (w, h),
        &vec![1; (w * h) as usize],
        &vec![0; (w * h) as usize],
    );
    write_masks(
        &pred_dir,
        "IMG_8",
        (w, h),
        &vec![1; (w * h) as usize],
        &vec![0; (w * h) as usize],
    );
    let labels_path = dir.write("labels.json", all.to_string());
    let want = reference(&labels_path);

    let (run, got) = evaluate(&dir, &pred_dir, &truth_dir);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(got["images"], 2);
    assert_eq!(got["missing_in_prediction"], serde_json::json!(["IMG_9"]));
    assert_eq!(got["missing_in_truth"], serde_json::json!(["IMG_8"]));
    assert_same_class_figures(&got, &want);
    let instances = &got["instances"];
    for (ours, theirs) in [
        ("precision", "object_precision"),
        ("recall", "object_recall"),
        ("ap", "object_ap"),
    ] {
        assert!(
            close(&instances[ours], want[theirs].as_f64().unwrap()),
            "{instances} vs {want}"
        );
    }
    assert!(
        instances["recall"].as_f64().unwrap() < 1.0,
        "the cut merlon is missed: {instances}"
    );
}

#[test]
fn glass_tables_give_seed_001s_errors_worked_by_hand_with_their_report() {
    // Truth: two panes 4 m apart (match distance 2 m). Prediction: the first 0.05 m off
    // (3, −4 cm), its normal turned 3° about z and flipped, 10 % too large; the second
    // not found; a stray pane 15 m away. By hand: localization 0.050 m, angle 3.00°,
    // area error 0.150 m² = 10.0 %.
    let dir = Scratch::new("evaluate-glass");
    let header = "object_id,centroid_x,centroid_y,centroid_z,normal_x,normal_y,normal_z,area_m2,width_m,height_m,points";
    let truth = dir.write(
        "windows.csv",
        format!(
            "{header}\n1,1.0,0.0,1.5,0,1,0,1.5,1.0,1.5,100\n2,5.0,0.0,1.5,0,1,0,2.0,1.0,2.0,100\n"
        ),
    );
    let (s, c) = 3f64.to_radians().sin_cos();
    let prediction = dir.write(
        "glass.csv",
        format!("{header}\n7,1.03,-0.04,1.5,{s},{},0,1.65,1.1,1.5,80\n8,20.0,0.0,1.5,0,1,0,2.0,1.0,2.0,50\n", -c),
    );
    let page = dir.path("glass.html");
    let (run, e) = evaluate_with(
        &dir,
        &prediction,
        &truth,
        &["--report", page.to_str().unwrap()],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(e["kind"], "glass");
    assert_eq!(
        (
            e["true_panes"].as_u64(),
            e["predicted_panes"].as_u64(),
            e["found"].as_u64()
        ),
        (Some(2), Some(2), Some(1))
    );
    let close = |v: &Value, want: f64| (v.as_f64().unwrap() - want).abs() < 1e-6;
    assert!(close(&e["match_distance"], 2.0));
    assert!(close(&e["localization_m"]["max"], 0.05), "{e}");
    assert!(close(&e["angle_deg"]["max"], 3.0), "{e}");
    assert!(close(&e["area_error_m2"]["max"], 0.15), "{e}");
    assert!(close(&e["area_error_pct"]["max"], 10.0), "{e}");
    assert_eq!(
        e["panes"][1]["predicted_id"],
        Value::Null,
        "pane 2 was not found"
    );
    let table = stdout(&run);
    assert!(
        table.contains("2 true panes, 2 predicted, 1 found"),
        "{table}"
    );
    let html = std::fs::read_to_string(&page).unwrap();
    assert_eq!(
        html.matches("<rect class=\"bar\"").count(),
        3,
        "two true areas, one predicted"
    );
    assert!(
        html.contains("mean 0.050, max 0.050"),
        "the localization is on the page"
    );
    rendered_report(&dir, &page, (1000, 900));
    // A glass table against a damage table is refused, naming both kinds.
    let (damage, _) = damage_tables(&dir);
    let (run, _) = evaluate_with(&dir, &prediction, &damage, &[]);
    assert!(!run.status.success());
    assert!(
        stderr(&run).contains("a glass table") && stderr(&run).contains("a damage table"),
        "{}",
        stderr(&run)
    );
}
