//! A project's masks as a SPEC §8 masks folder (`--masks DIR`): `DIR/<stem>.png` with the
//! class ids, `DIR/instances/<stem>.png` with the instance ids, both 8- or 16-bit
//! greyscale as the values need. `ashlar propagate --masks DIR` and `ashlar damage
//! --masks DIR` read it back.

use std::path::{Path, PathBuf};

use crate::io::mask_png::write_label_png;
use crate::io::project::check_images;
use crate::io::{FormatError, extension, write_dir_atomically};
use crate::model::{Project, Scene};

/// Writes the masks folder `dir` atomically and returns the files written. With a scene,
/// every annotated stem must be one of its images, at the image's size. An existing folder
/// is replaced only if it holds nothing but PNGs (and an `instances/` folder of PNGs).
pub fn write_masks(
    dir: &Path,
    project: &Project,
    scene: Option<&Scene>,
) -> Result<Vec<PathBuf>, FormatError> {
    if dir.exists() && !only_masks(dir) {
        return Err(FormatError::file(
            dir,
            "exists and holds files other than mask PNGs; refusing to replace it",
        ));
    }
    if let Some(scene) = scene {
        check_images(project, scene)?;
    }
    let mut written = Vec::new();
    write_dir_atomically(dir, |temp| {
        let instances_dir = temp.join("instances");
        if project
            .image_annotations
            .values()
            .any(|a| a.instances.is_some())
        {
            std::fs::create_dir_all(&instances_dir)
                .map_err(|e| FormatError::io(&instances_dir, &e))?;
        }
        for (stem, annotation) in &project.image_annotations {
            let name = format!("{stem}.png");
            let classes = &annotation.classes;
            write_label_png(
                &temp.join(&name),
                classes.width,
                classes.height,
                &classes.values,
            )?;
            written.push(dir.join(&name));
            if let Some(instances) = &annotation.instances {
                let target = dir.join("instances").join(&name);
                let narrow = instances.to_label_image().ok_or_else(|| {
                    FormatError::file(
                        &target,
                        format!(
                            "instance id {} does not fit a 16-bit mask PNG",
                            instances.max_id()
                        ),
                    )
                })?;
                write_label_png(
                    &instances_dir.join(&name),
                    narrow.width,
                    narrow.height,
                    &narrow.values,
                )?;
                written.push(target);
            }
        }
        Ok(())
    })?;
    Ok(written)
}

/// Whether `dir` holds only PNG files and an `instances/` folder of PNG files.
fn only_masks(dir: &Path) -> bool {
    let pngs_only = |dir: &Path, allow_instances: bool| {
        std::fs::read_dir(dir).is_ok_and(|entries| {
            entries.filter_map(Result::ok).all(|e| {
                let path = e.path();
                (path.is_file() && extension(&path) == "png")
                    || (allow_instances && path.is_dir() && e.file_name() == "instances")
            })
        })
    };
    pngs_only(dir, true)
        && (!dir.join("instances").is_dir() || pngs_only(&dir.join("instances"), false))
}
