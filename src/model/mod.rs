//! Plain scene data: cameras, images, point clouds, meshes, labels, projects. No GPU, no UI,
//! no I/O (`io` reads and writes it, `io::photo` decodes the photos it names).

pub mod camera;
pub mod cloud;
pub mod demo_revision;
pub mod label_image;
pub mod labels;
pub mod mask;
pub mod mesh;
pub mod pixel_index;
pub mod project;
pub mod scan;
pub mod scene;

pub use camera::{
    Camera, CameraModel, Fisheye624, FisheyeIntrinsics, FisheyeMapping, MetashapeIntrinsics,
    OpencvIntrinsics, Pose,
};
pub use cloud::{ExtraProperty, PointCloud, PointLabels, ScalarArray};
pub use label_image::LabelImage;
pub use labels::{Instance, LabelClass, LabelSet, LabelSource};
pub use mask::Mask;
pub use mesh::Mesh;
pub use pixel_index::{NO_POINT, PixelIndex, pixel_index_file};
pub use project::{GrowthSettings, ImageAnnotation, InstanceImage, Project, SceneSource};
pub use scan::{ScanGrid, ScanStation};
pub use scene::{PixelGrid, Scene, SceneImage, is_image_key, without_extension};
