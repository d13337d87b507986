//! The composite pass (`shaders/composite.wgsl`): a full-screen triangle that copies the
//! offscreen colour into the caller's pass, with eye-dome lighting from the depth when on.
//! The caller's pass has only a colour target of the renderer's output format (egui's
//! paint-callback pass), so this pipeline declares no depth attachment.

use super::gpu_types::CompositeUniform;
use super::pipeline_util::{
    FULLSCREEN_WGSL, bind_group, layout, pipeline_2d, shader, texture_entry, uniform_entry,
    with_prelude,
};
use super::targets::Targets;

/// The composite pipeline and its per-target bind group.
pub struct Composite {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    group: Option<wgpu::BindGroup>,
}

impl Composite {
    /// Builds the pipeline for `output_format`.
    pub fn new(device: &wgpu::Device, output_format: wgpu::TextureFormat) -> Self {
        let layout = layout(
            device,
            "composite",
            &[
                uniform_entry(0),
                texture_entry(
                    1,
                    wgpu::TextureSampleType::Float { filterable: false },
                    wgpu::TextureViewDimension::D2,
                ),
                texture_entry(
                    2,
                    wgpu::TextureSampleType::Depth,
                    wgpu::TextureViewDimension::D2,
                ),
            ],
        );
        let module = shader(
            device,
            "composite",
            &with_prelude(
                FULLSCREEN_WGSL,
                include_str!("../../shaders/composite.wgsl"),
            ),
        );
        let entries = ("vs_fullscreen", "fs_main");
        let pipeline = pipeline_2d(
            device,
            "composite",
            &layout,
            &module,
            entries,
            output_format,
        );
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("composite"),
            size: size_of::<CompositeUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            layout,
            pipeline,
            uniform,
            group: None,
        }
    }

    /// Points the pass at new targets (after a resize).
    pub fn bind_targets(&mut self, device: &wgpu::Device, targets: &Targets) {
        self.group = Some(bind_group(
            device,
            "composite",
            &self.layout,
            &[
                self.uniform.as_entire_binding(),
                wgpu::BindingResource::TextureView(&targets.color),
                wgpu::BindingResource::TextureView(&targets.depth),
            ],
        ));
    }

    /// Writes this frame's parameters.
    pub fn update(&self, queue: &wgpu::Queue, params: &CompositeUniform) {
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(params));
    }

    /// Draws the full-screen triangle (nothing before the first `prepare`).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        let Some(group) = &self.group else {
            return;
        };
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.draw(0..3, 0..1);
    }
}
