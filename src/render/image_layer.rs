//! The 2-D image view (`shaders/image_layer.wgsl`): a photo with its class mask blended
//! over it and projected cloud points on top. Point pixels come from the CPU
//! ([`crate::model::Camera::project`], the exact lens model), so the overlay shows where the
//! model really puts each point in the photo.

use image::RgbaImage;

use super::gpu_types::{LayerUniform, ProjectedPointGpu, pack_rgba};
use super::headless::{begin_output_pass, output_texture, read_texture};
use super::palette::class_palette;
use super::pipeline_util::{
    FULLSCREEN_WGSL, bind_group, buffer_init, layout, pipeline_2d, shader, storage_entry,
    texture_entry, uniform_entry, with_prelude,
};
use super::{GpuContext, RenderError};
use crate::model::{LabelImage, LabelSet};

/// A cloud point at its pixel in the photo.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectedPoint {
    /// Pixel position (top-left corner of the image at (0, 0)).
    pub pixel: [f32; 2],
    /// Display colour (sRGB).
    pub color: [u8; 3],
}

/// What the image layer shows.
pub struct ImageLayerData<'a> {
    /// The photo.
    pub photo: &'a RgbaImage,
    /// A class mask (pixel = class id) to blend over it.
    pub mask: Option<&'a LabelImage>,
    /// Class colours of the mask.
    pub palette: &'a LabelSet,
    /// Mask opacity in [0, 1].
    pub mask_alpha: f32,
    /// Projected points.
    pub points: &'a [ProjectedPoint],
    /// Projected point diameter, photo pixels.
    pub point_size_px: f32,
}

/// The uploaded image layer.
pub struct ImageLayer {
    image_pipeline: wgpu::RenderPipeline,
    points_pipeline: wgpu::RenderPipeline,
    group: wgpu::BindGroup,
    point_count: u32,
}

/// A 2-D texture from raw texels.
fn texture_2d(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    format: wgpu::TextureFormat,
    size: [u32; 2],
    bytes_per_texel: u32,
    data: &[u8],
) -> wgpu::Texture {
    let extent = wgpu::Extent3d {
        width: size[0],
        height: size[1],
        depth_or_array_layers: 1,
    };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("image layer"),
        size: extent,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    queue.write_texture(
        texture.as_image_copy(),
        data,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(bytes_per_texel * size[0]),
            rows_per_image: Some(size[1]),
        },
        extent,
    );
    texture
}

impl ImageLayer {
    /// Uploads `data` and builds the pipelines for a pass of `output_format`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        output_format: wgpu::TextureFormat,
        data: &ImageLayerData,
    ) -> Self {
        let bind_layout = layout(
            device,
            "image layer",
            &[
                uniform_entry(0),
                texture_entry(
                    1,
                    wgpu::TextureSampleType::Float { filterable: false },
                    wgpu::TextureViewDimension::D2,
                ),
                texture_entry(
                    2,
                    wgpu::TextureSampleType::Uint,
                    wgpu::TextureViewDimension::D2,
                ),
                storage_entry(3),
                storage_entry(4),
            ],
        );
        let (w, h) = data.photo.dimensions();
        let photo = texture_2d(
            device,
            queue,
            wgpu::TextureFormat::Rgba8Unorm,
            [w.max(1), h.max(1)],
            4,
            data.photo.as_raw(),
        );
        let empty = LabelImage::empty(1, 1);
        let mask_image = data.mask.unwrap_or(&empty);
        let mask = texture_2d(
            device,
            queue,
            wgpu::TextureFormat::R16Uint,
            [mask_image.width, mask_image.height],
            2,
            bytemuck::cast_slice(&mask_image.values),
        );
        let uniform = LayerUniform {
            image_size: [w as f32, h as f32],
            mask_alpha: data.mask_alpha,
            point_size_px: data.point_size_px,
            has_mask: u32::from(data.mask.is_some()),
            output_srgb: u32::from(output_format.is_srgb()),
            pad: [0; 2],
        };
        let uniform = buffer_init(
            device,
            "image layer",
            bytemuck::bytes_of(&uniform),
            wgpu::BufferUsages::UNIFORM,
        );
        let palette = buffer_init(
            device,
            "image palette",
            bytemuck::cast_slice(&class_palette(data.palette)),
            wgpu::BufferUsages::STORAGE,
        );
        let points: Vec<ProjectedPointGpu> = data
            .points
            .iter()
            .map(|p| ProjectedPointGpu {
                pixel: p.pixel,
                color: pack_rgba([p.color[0], p.color[1], p.color[2], 255]),
                pad: 0,
            })
            .collect();
        let points_buffer = buffer_init(
            device,
            "projected points",
            bytemuck::cast_slice(&points),
            wgpu::BufferUsages::STORAGE,
        );
        let photo_view = photo.create_view(&Default::default());
        let mask_view = mask.create_view(&Default::default());
        let group = bind_group(
            device,
            "image layer",
            &bind_layout,
            &[
                uniform.as_entire_binding(),
                wgpu::BindingResource::TextureView(&photo_view),
                wgpu::BindingResource::TextureView(&mask_view),
                palette.as_entire_binding(),
                points_buffer.as_entire_binding(),
            ],
        );
        let module = shader(
            device,
            "image layer",
            &with_prelude(
                FULLSCREEN_WGSL,
                include_str!("../../shaders/image_layer.wgsl"),
            ),
        );
        let pipeline = |entries| {
            pipeline_2d(
                device,
                "image layer",
                &bind_layout,
                &module,
                entries,
                output_format,
            )
        };
        Self {
            image_pipeline: pipeline(("vs_fullscreen", "fs_image")),
            points_pipeline: pipeline(("vs_points", "fs_points")),
            group,
            point_count: points.len() as u32,
        }
    }

    /// Draws the photo, the mask and the points into a pass of the output format.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(0, &self.group, &[]);
        pass.set_pipeline(&self.image_pipeline);
        pass.draw(0..3, 0..1);
        if self.point_count > 0 {
            pass.set_pipeline(&self.points_pipeline);
            pass.draw(0..6, 0..self.point_count);
        }
    }
}

/// Renders the image view headless at `size_px` (the photo is stretched to fill it).
pub fn render_image_view(
    ctx: &GpuContext,
    data: &ImageLayerData,
    size_px: [u32; 2],
) -> Result<RgbaImage, RenderError> {
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let layer = ImageLayer::new(&ctx.device, &ctx.queue, format, data);
    let texture = output_texture(&ctx.device, format, [size_px[0].max(1), size_px[1].max(1)]);
    let view = texture.create_view(&Default::default());
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = begin_output_pass(&mut encoder, &view);
        layer.paint(&mut pass);
    }
    ctx.queue.submit([encoder.finish()]);
    read_texture(&ctx.device, &ctx.queue, &texture)
}
