//! `ashlar evaluate PREDICTION --truth TRUTH [--json F] [--report F.html]` (SPEC §9): the
//! seeds' metrics on the user's own results, the comparison chosen by the inputs — two
//! annotated clouds, two masks folders or two damage tables ([`crate::algo::evaluation`]).
//! The terminal gets the table an expert reads first ([`tables`]), `--json` the contract of
//! `docs/evaluate-json.md`, `--report` one self-contained HTML page.

mod tables;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Serialize;

use crate::algo::evaluation::Evaluation;
use crate::algo::evaluation::clouds::evaluate_clouds;
use crate::algo::evaluation::damage::evaluate_damage;
use crate::algo::evaluation::glass::evaluate_glass;
use crate::algo::evaluation::masks::{MaskComparison, MaskEvaluation};
use crate::export::evaluation_report::write_evaluation_report;
use crate::io::damage_table::{is_damage_header, read_damage_csv};
use crate::io::glass_table::{is_glass_header, read_glass_csv};
use crate::io::masks::{KeyedMasks, read_masks_by_key};
use crate::io::scene::read_label_set;
use crate::io::{FormatError, extension, read_point_cloud, write_atomically};
use crate::model::LabelSet;

/// Arguments of `ashlar evaluate`.
#[derive(Debug, clap::Args)]
pub struct EvaluateArgs {
    /// The result to measure: an annotated cloud (.ply, .las, .laz), a masks folder or a
    /// damage table (.csv, SPEC §8 columns).
    #[arg(value_name = "PREDICTION")]
    pub prediction: PathBuf,
    /// The ground truth, of the same kind (a damage table may carry more columns after
    /// SPEC §8's, as the demo's gt/objects.csv does).
    #[arg(long, value_name = "TRUTH")]
    pub truth: PathBuf,
    /// Also write the numbers as JSON (docs/evaluate-json.md).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also write a self-contained HTML report with the confusion matrix and per-class bars.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Class list (names in the table); default: the heritage palette.
    #[arg(long, value_name = "JSON")]
    pub classes: Option<PathBuf>,
    /// How far apart (scene units) two points may be and still be the same point, when
    /// the clouds' orders differ.
    #[arg(long, value_name = "D", default_value_t = 0.001)]
    pub tolerance: f64,
    /// How far apart (scene units) two damage- or glass-table centroids may be and still
    /// be the same object; default: half the median spacing of the true objects.
    #[arg(long, value_name = "D")]
    pub match_distance: Option<f64>,
}

/// What an input path holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Input {
    Cloud,
    Masks,
    DamageTable,
    GlassTable,
}

impl Input {
    fn name(self) -> &'static str {
        match self {
            Self::Cloud => "an annotated cloud",
            Self::Masks => "a masks folder",
            Self::DamageTable => "a damage table",
            Self::GlassTable => "a glass table",
        }
    }
}

const KINDS: &str = "two annotated clouds (.ply, .las, .laz), two masks folders, two damage \
                     tables (.csv with the SPEC §8 columns) or two glass tables (.csv with \
                     the SPEC §6 columns)";

/// What `path` holds, from its kind and (for a CSV) its header: damage and glass tables
/// are told apart by their columns.
fn classify(path: &Path) -> anyhow::Result<Input> {
    if path.is_dir() {
        return Ok(Input::Masks);
    }
    if !path.is_file() {
        bail!("{}: no such file or folder", path.display());
    }
    match extension(path).as_str() {
        "ply" | "las" | "laz" => Ok(Input::Cloud),
        "csv" => {
            let mut header = String::new();
            std::io::BufRead::read_line(
                &mut std::io::BufReader::new(
                    std::fs::File::open(path)
                        .with_context(|| format!("{}: could not read", path.display()))?,
                ),
                &mut header,
            )
            .with_context(|| format!("{}: could not read", path.display()))?;
            if is_damage_header(header.trim_end()) {
                Ok(Input::DamageTable)
            } else if is_glass_header(header.trim_end()) {
                Ok(Input::GlassTable)
            } else {
                // The reader names the column that differs.
                read_damage_csv(path)?;
                bail!("{}: not a damage table", path.display())
            }
        }
        _ => bail!("{}: ashlar evaluate compares {KINDS}", path.display()),
    }
}

/// Runs `ashlar evaluate`.
pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let labels = match &args.classes {
        Some(path) => read_label_set(path)?,
        None => LabelSet::heritage_default(),
    };
    let kind = classify(&args.prediction)?;
    let truth_kind = classify(&args.truth)?;
    if kind != truth_kind {
        bail!(
            "{} is {} but the truth {} is {}: ashlar evaluate compares {KINDS}",
            args.prediction.display(),
            kind.name(),
            args.truth.display(),
            truth_kind.name()
        );
    }
    let evaluation = match kind {
        Input::Cloud => {
            if !(args.tolerance > 0.0 && args.tolerance.is_finite()) {
                bail!("--tolerance must be a positive distance");
            }
            let prediction = read_point_cloud(&args.prediction, &labels)?;
            let truth = read_point_cloud(&args.truth, &labels)?;
            Evaluation::Clouds(
                evaluate_clouds(&prediction, &truth, &labels, args.tolerance).with_context(
                    || {
                        format!(
                            "{} against {}",
                            args.prediction.display(),
                            args.truth.display()
                        )
                    },
                )?,
            )
        }
        Input::Masks => Evaluation::Masks(evaluate_masks(&args.prediction, &args.truth, &labels)?),
        Input::DamageTable => {
            check_match_distance(args.match_distance)?;
            let prediction = read_damage_csv(&args.prediction)?;
            let truth = read_damage_csv(&args.truth)?;
            Evaluation::Damage(Box::new(evaluate_damage(
                &prediction,
                &truth,
                args.match_distance,
            )))
        }
        Input::GlassTable => {
            check_match_distance(args.match_distance)?;
            let prediction = read_glass_csv(&args.prediction)?;
            let truth = read_glass_csv(&args.truth)?;
            Evaluation::Glass(evaluate_glass(&prediction, &truth, args.match_distance))
        }
    };
    print!("{}", tables::table(&evaluation));
    if let Some(path) = &args.json {
        write_json(path, &evaluation)?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.report {
        let title = format!(
            "{} against {}",
            args.prediction.display(),
            args.truth.display()
        );
        write_evaluation_report(path, &title, &evaluation, &labels)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Refuses a `--match-distance` that is not a positive distance.
fn check_match_distance(distance: Option<f64>) -> anyhow::Result<()> {
    if let Some(d) = distance
        && !(d > 0.0 && d.is_finite())
    {
        bail!("--match-distance must be a positive distance");
    }
    Ok(())
}

/// Compares two masks folders ([`crate::algo::evaluation::masks`]).
pub fn evaluate_masks(
    prediction: &Path,
    truth: &Path,
    labels: &LabelSet,
) -> anyhow::Result<MaskEvaluation> {
    let pred = read_masks_by_key(prediction, labels)?;
    let tru = read_masks_by_key(truth, labels)?;
    let only_in = |m: &BTreeMap<String, KeyedMasks>, other: &BTreeMap<String, KeyedMasks>| {
        m.iter()
            .filter(|(k, v)| {
                v.classes.is_some() && other.get(*k).is_none_or(|o| o.classes.is_none())
            })
            .map(|(k, _)| k.clone())
            .collect::<Vec<String>>()
    };
    let mut comparison = MaskComparison::default();
    for (key, t) in &tru {
        let (Some((truth_file, truth_classes)), Some(p)) = (&t.classes, pred.get(key)) else {
            continue;
        };
        let Some((pred_file, pred_classes)) = &p.classes else {
            continue;
        };
        if (pred_classes.width, pred_classes.height) != (truth_classes.width, truth_classes.height)
        {
            bail!(
                "{}: {}×{}, but the truth {} is {}×{}",
                pred_file.display(),
                pred_classes.width,
                pred_classes.height,
                truth_file.display(),
                truth_classes.width,
                truth_classes.height
            );
        }
        comparison.add_classes(&pred_classes.values, &truth_classes.values);
        if let (Some((_, ti)), Some((_, pi))) = (&t.instances, &p.instances)
            && ti.values.len() == pi.values.len()
        {
            comparison.add_instances(&pi.values, &ti.values);
        }
    }
    if comparison.images() == 0 {
        bail!(
            "{} and {} hold class masks of no photo in common",
            prediction.display(),
            truth.display()
        );
    }
    Ok(comparison.finish(labels, only_in(&tru, &pred), only_in(&pred, &tru)))
}

fn write_json(path: &Path, evaluation: &impl Serialize) -> Result<(), FormatError> {
    let text = serde_json::to_string_pretty(evaluation)
        .map_err(|e| FormatError::file(path, e.to_string()))?;
    write_atomically(path, |w| std::io::Write::write_all(w, text.as_bytes()))
}
