//! One cloud per class (seed 002 exports each anomaly class as its own cloud).

use std::path::{Path, PathBuf};

use crate::io::{FormatError, extension, write_dir_atomically, write_point_cloud};
use crate::model::{LabelSet, PointCloud};

/// Writes one cloud per class that has points into the folder `dir`, named
/// `NN_<class name>.<cloud_extension>` (`ply`, `las` or `laz`), each with the points of that
/// class in input order and all their columns. The folder is built and swapped in
/// atomically; an existing folder is replaced only if it is empty or holds nothing but
/// point cloud files (so a user's folder is never wiped). Returns the files written.
pub fn write_split_classes(
    dir: &Path,
    cloud: &PointCloud,
    labels: &LabelSet,
    cloud_extension: &str,
) -> Result<Vec<PathBuf>, FormatError> {
    if dir.exists() && !only_clouds(dir) {
        return Err(FormatError::file(
            dir,
            "exists and holds files other than point clouds; refusing to replace it",
        ));
    }
    let mut written = Vec::new();
    write_dir_atomically(dir, |temp| {
        for class in labels.classes.iter().filter(|c| c.id != 0) {
            let members: Vec<usize> = (0..cloud.len())
                .filter(|&i| cloud.labels.class[i] == class.id)
                .collect();
            if members.is_empty() {
                continue;
            }
            let name = format!(
                "{:02}_{}.{cloud_extension}",
                class.id,
                file_name(&class.name)
            );
            write_point_cloud(&temp.join(&name), &cloud.select(&members), labels)?;
            written.push(dir.join(name));
        }
        Ok(())
    })?;
    Ok(written)
}

/// A class name as a file name: lower-case ASCII letters and digits, `_` elsewhere.
fn file_name(class: &str) -> String {
    class
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect()
}

/// Whether every entry of `dir` is a point cloud file.
fn only_clouds(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.filter_map(Result::ok).all(|e| {
            let path = e.path();
            path.is_file() && matches!(extension(&path).as_str(), "ply" | "las" | "laz")
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::labels::class_id;

    #[test]
    fn one_file_per_class_with_its_points_in_order() {
        let dir = std::env::temp_dir().join(format!("ashlar-split-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let world: Vec<[f64; 3]> = (0..6).map(|i| [f64::from(i), 0.0, 0.0]).collect();
        let mut cloud = PointCloud::from_world_positions(&world);
        cloud.labels.class = vec![1, 2, 1, 0, 2, 2];
        let labels = LabelSet::heritage_default();
        let out = dir.join("classes");
        let files = write_split_classes(&out, &cloud, &labels, "ply").unwrap();
        let names: Vec<_> = files
            .iter()
            .map(|p| p.file_name().unwrap().to_owned())
            .collect();
        assert_eq!(names, ["01_stone.ply", "02_lichen.ply"]);
        let lichen = crate::io::ply::read_point_cloud(&files[1]).unwrap();
        assert_eq!(lichen.labels.class, vec![class_id::LICHEN; 3]);
        let xs: Vec<f64> = (0..3).map(|i| lichen.world_position(i).x).collect();
        assert_eq!(xs, [1.0, 4.0, 5.0]);
        // A folder with other files is left alone.
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        assert!(write_split_classes(&out, &cloud, &labels, "ply").is_err());
        assert!(out.join("notes.txt").is_file());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
