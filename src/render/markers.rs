//! World-space markers drawn over the scene (`shaders/markers.wgsl`): prompt points,
//! picks, selections, ghost markers for missing objects. Rewritten every frame (they are
//! few); the buffer only grows.

use super::gpu_types::{MarkerGpu, pack_rgba};
use super::pipeline_util::{
    Pass3d, bind_group, frame_shader, layout, pipeline_3d, storage_entry, uniform_entry,
};
use super::view::Marker;

/// The marker renderer.
pub struct MarkersRenderer {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    buffer: Option<(wgpu::Buffer, usize, wgpu::BindGroup)>,
    count: u32,
}

impl MarkersRenderer {
    /// Builds the pipeline (alpha-blended, no depth test, does not write ids).
    pub fn new(device: &wgpu::Device) -> Self {
        let layout = layout(device, "markers", &[uniform_entry(0), storage_entry(1)]);
        let module = frame_shader(
            device,
            "markers",
            include_str!("../../shaders/markers.wgsl"),
        );
        let pass = Pass3d {
            depth: false,
            blend: true,
            writes_id: false,
            ..Pass3d::OPAQUE
        };
        let pipeline = pipeline_3d(device, "markers", &module, &layout, &pass);
        Self {
            layout,
            pipeline,
            buffer: None,
            count: 0,
        }
    }

    /// Writes this frame's markers.
    pub fn update(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        markers: &[Marker],
        frame: &wgpu::Buffer,
    ) {
        self.count = markers.len() as u32;
        if markers.is_empty() {
            return;
        }
        let gpu: Vec<MarkerGpu> = markers
            .iter()
            .map(|m| MarkerGpu {
                position: m.position.to_array(),
                size_px: m.size_px,
                color: pack_rgba(m.color),
                shape: m.shape.code(),
                pad: [0; 2],
            })
            .collect();
        let fits = self
            .buffer
            .as_ref()
            .is_some_and(|(_, cap, _)| *cap >= gpu.len());
        if !fits {
            let capacity = gpu.len().next_power_of_two().max(16);
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("markers"),
                size: (capacity * size_of::<MarkerGpu>()) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let group = bind_group(
                device,
                "markers",
                &self.layout,
                &[frame.as_entire_binding(), buffer.as_entire_binding()],
            );
            self.buffer = Some((buffer, capacity, group));
        }
        if let Some((buffer, _, _)) = &self.buffer {
            queue.write_buffer(buffer, 0, bytemuck::cast_slice(&gpu));
        }
    }

    /// Draws this frame's markers.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let Some((_, _, group)) = &self.buffer else {
            return;
        };
        if self.count == 0 {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.draw(0..6, 0..self.count);
    }
}
