//! Picking through the id buffer: every primitive writes `kind << 30 | index` into an
//! `R32Uint` target beside the colour; reading one texel tells what is under a pixel.

use super::RenderError;
use super::targets::Targets;

/// Id kind of points (`points.wgsl`'s `ID_POINT`).
pub const ID_POINT: u32 = 0x4000_0000;
/// Id kind of mesh triangles (`mesh.wgsl`'s `ID_TRIANGLE`).
pub const ID_TRIANGLE: u32 = 0x8000_0000;
/// Id kind of cameras (`lines.wgsl`'s `ID_CAMERA`, frusta).
pub const ID_CAMERA: u32 = 0xC000_0000;
/// The index bits.
const INDEX_MASK: u32 = 0x3FFF_FFFF;

/// What is under a pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Picked {
    /// A point of the cloud (its index in the cloud).
    Point(u32),
    /// A mesh triangle (its index).
    Triangle(u32),
    /// A camera frustum (the camera's index in the scene data).
    Camera(usize),
}

impl Picked {
    /// Decodes an id-buffer value; 0 is the background.
    pub fn decode(id: u32) -> Option<Self> {
        let index = id & INDEX_MASK;
        match id & !INDEX_MASK {
            ID_POINT => Some(Self::Point(index)),
            ID_TRIANGLE => Some(Self::Triangle(index)),
            ID_CAMERA => Some(Self::Camera(index as usize)),
            _ => None,
        }
    }
}

/// Reads the id at `pixel` of `targets` (blocking until the GPU is done).
pub fn read_id(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    targets: &Targets,
    pixel: [u32; 2],
) -> Result<u32, RenderError> {
    if pixel[0] >= targets.size[0] || pixel[1] >= targets.size[1] {
        return Ok(0);
    }
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("pick"),
        size: 4,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &targets.id_texture,
            mip_level: 0,
            origin: wgpu::Origin3d {
                x: pixel[0],
                y: pixel[1],
                z: 0,
            },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: None,
                rows_per_image: None,
            },
        },
        wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    let bytes = super::headless::map_and_read(device, &buffer)?;
    Ok(bytes
        .get(..4)
        .map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_through_the_kind_bits() {
        assert_eq!(Picked::decode(0), None);
        assert_eq!(Picked::decode(ID_POINT | 5), Some(Picked::Point(5)));
        assert_eq!(
            Picked::decode(ID_TRIANGLE | INDEX_MASK),
            Some(Picked::Triangle(INDEX_MASK))
        );
        assert_eq!(Picked::decode(ID_CAMERA | 3), Some(Picked::Camera(3)));
    }
}
