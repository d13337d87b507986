//! Per-class point counts before and after region growing: seed 002 Table 2 ("Single
//! Image" vs "Our method"), as a struct and a CSV file.
//!
//! CSV columns: `class_id,class_name,from_images,after_growing,growth_factor`, one row
//! per class present before or after growing (ascending id, unlabeled omitted);
//! `growth_factor = after_growing / from_images`, empty when nothing came from images.

use std::io::Write;
use std::path::Path;

use crate::io::{FormatError, write_atomically};
use crate::model::LabelSet;

/// One row of the summary.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ClassSummary {
    /// Class id.
    pub class: u16,
    /// Class name from the label set (`class N` when unknown).
    pub name: String,
    /// Points labelled by projecting the images.
    pub from_images: usize,
    /// Points of the class after growing.
    pub after_growing: usize,
}

/// The table.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PropagationSummary {
    /// Rows, ascending class id.
    pub rows: Vec<ClassSummary>,
}

/// Points per class id (`counts[id]`), so the labels after projection need not be kept
/// while growth runs.
pub fn count_classes(classes: &[u16]) -> Vec<usize> {
    let mut counts = vec![0usize; usize::from(u16::MAX) + 1];
    for &c in classes {
        counts[usize::from(c)] += 1;
    }
    counts
}

/// The table from the class counts after projection and after growing (same cloud,
/// [`count_classes`]).
pub fn summarize(before: &[usize], after: &[usize], label_set: &LabelSet) -> PropagationSummary {
    let count = |counts: &[usize], class: u16| counts.get(usize::from(class)).copied().unwrap_or(0);
    let rows = (1..=u16::MAX)
        .filter(|&c| count(before, c) > 0 || count(after, c) > 0)
        .map(|class| ClassSummary {
            class,
            name: label_set
                .get(class)
                .map_or_else(|| format!("class {class}"), |c| c.name.clone()),
            from_images: count(before, class),
            after_growing: count(after, class),
        })
        .collect();
    PropagationSummary { rows }
}

/// Writes the summary as CSV, atomically.
pub fn write_summary_csv(path: &Path, summary: &PropagationSummary) -> Result<(), FormatError> {
    write_atomically(path, |w| {
        writeln!(
            w,
            "class_id,class_name,from_images,after_growing,growth_factor"
        )?;
        for row in &summary.rows {
            let factor = if row.from_images > 0 {
                format!("{:.3}", row.after_growing as f64 / row.from_images as f64)
            } else {
                String::new()
            };
            writeln!(
                w,
                "{},{},{},{},{}",
                row.class,
                csv_field(&row.name),
                row.from_images,
                row.after_growing,
                factor
            )?;
        }
        Ok(())
    })
}

/// Quotes a CSV field when it holds a separator, quote or line break (RFC 4180).
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::labels::class_id::{LICHEN, VEGETATION};

    #[test]
    fn counts_and_csv_match_the_labels() {
        let projected = [0, LICHEN, LICHEN, 0, VEGETATION, 0, 0, 0];
        let grown = [LICHEN, LICHEN, LICHEN, 0, VEGETATION, VEGETATION, 0, 300];
        let summary = summarize(
            &count_classes(&projected),
            &count_classes(&grown),
            &LabelSet::heritage_default(),
        );
        let rows: Vec<(u16, &str, usize, usize)> = summary
            .rows
            .iter()
            .map(|r| (r.class, r.name.as_str(), r.from_images, r.after_growing))
            .collect();
        assert_eq!(
            rows,
            vec![
                (LICHEN, "lichen", 2, 3),
                (VEGETATION, "unwanted vegetation", 1, 2),
                (300, "class 300", 0, 1),
            ]
        );
        let dir = std::env::temp_dir().join(format!("ashlar-summary-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("summary.csv");
        let mut quoted = summary.clone();
        quoted.rows[0].name = "lichen, \"yellow\"".into();
        write_summary_csv(&path, &quoted).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "class_id,class_name,from_images,after_growing,growth_factor\n\
             2,\"lichen, \"\"yellow\"\"\",2,3,1.500\n\
             4,unwanted vegetation,1,2,2.000\n\
             300,class 300,0,1,\n"
        );
        let missing = dir.join("no-such-dir").join("summary.csv");
        assert!(write_summary_csv(&missing, &summary).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
