//! Offscreen rendering to an image: the same `prepare` + `paint` as the app, into a
//! texture of the renderer's output format, copied to a buffer and read back.
//!
//! Texture-to-buffer copies need rows padded to `COPY_BYTES_PER_ROW_ALIGNMENT` (256 bytes);
//! the padding is stripped when the rows are read back.

use image::RgbaImage;

use super::{GpuContext, RenderError, Renderer, ViewCamera, ViewOptions};

/// Renders one frame of `renderer`'s scene at `size_px` and returns it as RGBA.
/// The renderer's output format must be 4 bytes per pixel (RGBA or BGRA, 8 bit).
pub fn render_to_image(
    ctx: &GpuContext,
    renderer: &mut Renderer,
    camera: &ViewCamera,
    options: &ViewOptions,
    size_px: [u32; 2],
) -> Result<RgbaImage, RenderError> {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let size = [size_px[0].max(1), size_px[1].max(1)];
    let texture = output_texture(device, renderer.output_format(), size);
    let view = texture.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    renderer.prepare(device, queue, &mut encoder, camera, options, size);
    {
        let mut pass = begin_output_pass(&mut encoder, &view);
        renderer.paint(&mut pass);
    }
    queue.submit([encoder.finish()]);
    read_texture(device, queue, &texture)
}

/// A texture that can be rendered to and copied from.
pub fn output_texture(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    size: [u32; 2],
) -> wgpu::Texture {
    super::pipeline_util::texture_2d(
        device,
        "ashlar output",
        size,
        format,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    )
}

/// A pass clearing `view` to black, with no depth attachment (as egui's callback pass).
pub fn begin_output_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    view: &'e wgpu::TextureView,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("ashlar output"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Reads a 4-byte-per-pixel texture back as RGBA (BGRA formats are swizzled).
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<RgbaImage, RenderError> {
    let (width, height) = (texture.width(), texture.height());
    let unpadded = 4 * width;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let padded = unpadded.div_ceil(align) * align;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded) * u64::from(height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        texture.size(),
    );
    queue.submit([encoder.finish()]);
    let bytes = map_and_read(device, &buffer)?;
    let mut pixels = Vec::with_capacity((unpadded * height) as usize);
    for row in bytes.chunks_exact(padded as usize) {
        pixels.extend_from_slice(&row[..unpadded as usize]);
    }
    if matches!(
        texture.format(),
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    ) {
        for px in pixels.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    RgbaImage::from_raw(width, height, pixels)
        .ok_or_else(|| RenderError::Readback("buffer size does not match the image".into()))
}

/// Maps a `MAP_READ` buffer, waits for the GPU and copies its contents out.
pub fn map_and_read(device: &wgpu::Device, buffer: &wgpu::Buffer) -> Result<Vec<u8>, RenderError> {
    let (sender, receiver) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |result| {
        let _ = sender.send(result);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    receiver
        .recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let bytes = buffer
        .get_mapped_range(..)
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .to_vec();
    buffer.unmap();
    Ok(bytes)
}
