//! The renderer's offscreen targets: colour, depth (sampled by eye-dome lighting) and the
//! id buffer (sampled by picking). Recreated only when the view size changes.

use super::pipeline_util::texture_2d;

/// Colour target format: the sRGB bytes of the palette and photos are stored as they are.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format (also read by the composite pass).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Id buffer format: kind in the top two bits, index below (see `pick.rs`).
pub const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;

/// One set of offscreen targets of one size.
pub struct Targets {
    /// Width and height in pixels.
    pub size: [u32; 2],
    /// Colour texture view.
    pub color: wgpu::TextureView,
    /// Depth texture view.
    pub depth: wgpu::TextureView,
    /// The id texture (copied from by picking).
    pub id_texture: wgpu::Texture,
    /// Id texture view.
    pub id: wgpu::TextureView,
}

impl Targets {
    /// Creates the three textures at `size` (at least 1 × 1).
    pub fn new(device: &wgpu::Device, size: [u32; 2]) -> Self {
        let size = [size[0].max(1), size[1].max(1)];
        let make = |label: &str, format, usage| texture_2d(device, label, size, format, usage);
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let color = make("ashlar colour", COLOR_FORMAT, attach);
        let depth = make("ashlar depth", DEPTH_FORMAT, attach);
        let id_texture = make(
            "ashlar ids",
            ID_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        Self {
            size,
            color: color.create_view(&Default::default()),
            depth: depth.create_view(&Default::default()),
            id: id_texture.create_view(&Default::default()),
            id_texture,
        }
    }
}
