//! World-space line segments of constant pixel width (`shaders/lines.wgsl`): the camera
//! frustum edges, each carrying its camera's pick id.

use super::gpu_types::SegmentGpu;
use super::pipeline_util::{
    Pass3d, bind_group, buffer_init, frame_shader, layout, pipeline_3d, storage_entry,
    uniform_entry,
};

/// The line renderer and its uploaded segments.
pub struct LinesRenderer {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    uploaded: Option<(u32, wgpu::BindGroup)>,
}

impl LinesRenderer {
    /// Builds the pipeline.
    pub fn new(device: &wgpu::Device) -> Self {
        let layout = layout(device, "lines", &[uniform_entry(0), storage_entry(1)]);
        let module = frame_shader(device, "lines", include_str!("../../shaders/lines.wgsl"));
        let pipeline = pipeline_3d(device, "lines", &module, &layout, &Pass3d::OPAQUE);
        Self {
            layout,
            pipeline,
            uploaded: None,
        }
    }

    /// Uploads the segments (replacing earlier ones).
    pub fn upload(&mut self, device: &wgpu::Device, segments: &[SegmentGpu], frame: &wgpu::Buffer) {
        if segments.is_empty() {
            self.uploaded = None;
            return;
        }
        let buffer = buffer_init(
            device,
            "line segments",
            bytemuck::cast_slice(segments),
            wgpu::BufferUsages::STORAGE,
        );
        let group = bind_group(
            device,
            "lines",
            &self.layout,
            &[frame.as_entire_binding(), buffer.as_entire_binding()],
        );
        self.uploaded = Some((segments.len() as u32, group));
    }

    /// Draws the segments.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let Some((count, group)) = &self.uploaded else {
            return;
        };
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.draw(0..6, 0..*count);
    }
}
