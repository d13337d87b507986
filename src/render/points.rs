//! Point clouds as screen-space splats (`shaders/points.wgsl`).
//!
//! How it works: the cloud is uploaded once into storage buffers — positions as `f32`
//! triples relative to the scene origin (12 B/point), appearance as (RGBA8 colour, snorm8
//! normal) (8 B), labels as (class | source << 16 | confidence << 24, instance) (8 B) and the
//! LOD draw order (4 B) — and each frame draws `6 · min(points, budget)` vertices in one
//! flat draw (a quad per point; one draw batches much better on lavapipe than 6-vertex
//! instances); the vertex shader fetches point `order[vertex / 6]`. Label edits rewrite
//! only their range of the label buffer.

use std::ops::Range;

use glam::DVec3;

use super::lod::draw_order;
use super::pipeline_util::{
    Pass3d, bind_group, buffer_init, frame_shader, layout, pipeline_3d, storage_entry,
    uniform_entry,
};
use crate::model::{PointCloud, PointLabels};

/// Bytes per point of the largest per-point buffer (positions), for the size limit.
const POSITION_BYTES: u64 = 12;

/// The uploaded cloud.
struct Uploaded {
    labels: wgpu::Buffer,
    count: usize,
    bind_group: wgpu::BindGroup,
}

/// The point renderer: its pipeline and the uploaded cloud.
pub struct PointsRenderer {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    /// One vertex per point, for 1-pixel points.
    pixel_pipeline: wgpu::RenderPipeline,
    uploaded: Option<Uploaded>,
}

/// Packs one point's labels as `points.wgsl` reads them.
fn pack_label(labels: &PointLabels, i: usize) -> [u32; 2] {
    let class = u32::from(labels.class.get(i).copied().unwrap_or(0));
    let source = labels.source.get(i).map_or(0, |s| *s as u32);
    let confidence = labels.confidence.get(i).copied().unwrap_or(0.0);
    let confidence = (confidence.clamp(0.0, 1.0) * 255.0).round() as u32;
    let instance = labels.instance.get(i).copied().unwrap_or(0);
    [class | (source << 16) | (confidence << 24), instance]
}

/// Packs a unit normal as `unpack4x8snorm` reads it.
fn pack_normal(n: [f32; 3]) -> u32 {
    let q = |v: f32| ((v.clamp(-1.0, 1.0) * 127.0).round() as i8) as u8;
    u32::from_le_bytes([q(n[0]), q(n[1]), q(n[2]), 0])
}

impl PointsRenderer {
    /// Builds the pipeline.
    pub fn new(device: &wgpu::Device) -> Self {
        let layout = layout(
            device,
            "points",
            &[
                uniform_entry(0),
                storage_entry(1),
                storage_entry(2),
                storage_entry(3),
                storage_entry(4),
                storage_entry(5),
            ],
        );
        let module = frame_shader(device, "points", include_str!("../../shaders/points.wgsl"));
        let pipeline = pipeline_3d(device, "points", &module, &layout, &Pass3d::OPAQUE);
        let pixels = Pass3d {
            vertex_entry: "vs_pixel",
            topology: wgpu::PrimitiveTopology::PointList,
            ..Pass3d::OPAQUE
        };
        let pixel_pipeline = pipeline_3d(device, "points as pixels", &module, &layout, &pixels);
        Self {
            layout,
            pipeline,
            pixel_pipeline,
            uploaded: None,
        }
    }

    /// Uploads `cloud` (positions shifted from the cloud's origin to `origin`). Clouds
    /// larger than the device's storage-buffer limit are cut to the points that fit;
    /// returns how many points were uploaded.
    pub fn upload(
        &mut self,
        device: &wgpu::Device,
        cloud: Option<&PointCloud>,
        origin: DVec3,
        frame: &wgpu::Buffer,
        palette: &wgpu::Buffer,
    ) -> usize {
        let Some(cloud) = cloud.filter(|c| !c.is_empty()) else {
            self.uploaded = None;
            return 0;
        };
        let limit = device.limits().max_storage_buffer_binding_size / POSITION_BYTES;
        let count = cloud
            .len()
            .min(usize::try_from(limit).unwrap_or(usize::MAX));
        let shift = (DVec3::new(cloud.origin.x, cloud.origin.y, cloud.origin.z) - origin).as_vec3();
        let storage = wgpu::BufferUsages::STORAGE;
        let positions = &cloud.positions[..count];
        let positions = if shift == glam::Vec3::ZERO {
            buffer_init(
                device,
                "point positions",
                bytemuck::cast_slice(positions),
                storage,
            )
        } else {
            let shifted: Vec<[f32; 3]> = positions
                .iter()
                .map(|p| (glam::Vec3::from_array(*p) + shift).to_array())
                .collect();
            buffer_init(
                device,
                "point positions",
                bytemuck::cast_slice(&shifted),
                storage,
            )
        };
        let appearance: Vec<[u32; 2]> = (0..count)
            .map(|i| {
                let [r, g, b] = cloud.colors.as_ref().map_or([235; 3], |c| c[i]);
                let n = cloud.normals.as_ref().map_or([0.0, 0.0, 1.0], |n| n[i]);
                [u32::from_le_bytes([r, g, b, 255]), pack_normal(n)]
            })
            .collect();
        let appearance = buffer_init(
            device,
            "point appearance",
            bytemuck::cast_slice(&appearance),
            storage,
        );
        let labels: Vec<[u32; 2]> = (0..count).map(|i| pack_label(&cloud.labels, i)).collect();
        let labels = buffer_init(
            device,
            "point labels",
            bytemuck::cast_slice(&labels),
            storage | wgpu::BufferUsages::COPY_DST,
        );
        let order = buffer_init(
            device,
            "point draw order",
            bytemuck::cast_slice(&draw_order(count)),
            storage,
        );
        let bind_group = bind_group(
            device,
            "points",
            &self.layout,
            &[
                frame.as_entire_binding(),
                positions.as_entire_binding(),
                appearance.as_entire_binding(),
                labels.as_entire_binding(),
                order.as_entire_binding(),
                palette.as_entire_binding(),
            ],
        );
        self.uploaded = Some(Uploaded {
            labels,
            count,
            bind_group,
        });
        count
    }

    /// Rewrites the labels of the points in `range` only (clamped to the uploaded points).
    pub fn update_labels(&self, queue: &wgpu::Queue, labels: &PointLabels, range: Range<usize>) {
        let Some(up) = &self.uploaded else {
            return;
        };
        let end = range.end.min(up.count);
        if range.start >= end {
            return;
        }
        let packed: Vec<[u32; 2]> = (range.start..end).map(|i| pack_label(labels, i)).collect();
        let offset = (range.start * size_of::<[u32; 2]>()) as u64;
        queue.write_buffer(&up.labels, offset, bytemuck::cast_slice(&packed));
    }

    /// Number of uploaded points.
    pub fn count(&self) -> usize {
        self.uploaded.as_ref().map_or(0, |u| u.count)
    }

    /// Draws at most `budget` points (a prefix of the draw order); `single_pixel` draws
    /// each as one pixel of a point list (no splat quad, no highlight enlargement).
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, budget: usize, single_pixel: bool) {
        let Some(up) = &self.uploaded else {
            return;
        };
        if single_pixel {
            let n = up.count.min(budget).min(u32::MAX as usize) as u32;
            pass.set_pipeline(&self.pixel_pipeline);
            pass.set_bind_group(0, &up.bind_group, &[]);
            pass.draw(0..n, 0..1);
            return;
        }
        // 6 vertices per point must fit the u32 vertex index.
        let n = up.count.min(budget).min(u32::MAX as usize / 6) as u32;
        if n == 0 {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &up.bind_group, &[]);
        pass.draw(0..6 * n, 0..1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::LabelSource;

    #[test]
    fn labels_pack_into_the_bit_fields_the_shader_reads() {
        let labels = PointLabels {
            class: vec![7],
            instance: vec![123_456],
            source: vec![LabelSource::Grown],
            confidence: vec![0.5],
        };
        let [a, b] = pack_label(&labels, 0);
        assert_eq!(a & 0xFFFF, 7);
        assert_eq!((a >> 16) & 0xFF, 2);
        assert_eq!(a >> 24, 128);
        assert_eq!(b, 123_456);
        assert_eq!(
            pack_normal([0.0, -1.0, 1.0]),
            u32::from_le_bytes([0, 0x81, 0x7F, 0])
        );
    }
}
