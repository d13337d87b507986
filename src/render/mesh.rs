//! Triangle meshes (`shaders/mesh.wgsl`): per-vertex colour or per-triangle class /
//! instance colour, flat or headlight-lit, by vertex pulling from storage buffers.

use glam::DVec3;

use super::pipeline_util::{
    Pass3d, bind_group, buffer_init, frame_shader, layout, pipeline_3d, storage_entry,
    uniform_entry,
};
use crate::model::Mesh;

/// The uploaded mesh.
struct Uploaded {
    triangles: u32,
    bind_group: wgpu::BindGroup,
}

/// The mesh renderer.
pub struct MeshRenderer {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    uploaded: Option<Uploaded>,
}

impl MeshRenderer {
    /// Builds the pipeline.
    pub fn new(device: &wgpu::Device) -> Self {
        let layout = layout(
            device,
            "mesh",
            &[
                uniform_entry(0),
                storage_entry(1),
                storage_entry(2),
                storage_entry(3),
                storage_entry(4),
                storage_entry(5),
            ],
        );
        let module = frame_shader(device, "mesh", include_str!("../../shaders/mesh.wgsl"));
        let pipeline = pipeline_3d(device, "mesh", &module, &layout, &Pass3d::OPAQUE);
        Self {
            layout,
            pipeline,
            uploaded: None,
        }
    }

    /// Uploads `mesh` with positions shifted to `origin`. A mesh that fails
    /// [`Mesh::validate`] (indices out of range) is not drawn.
    pub fn upload(
        &mut self,
        device: &wgpu::Device,
        mesh: Option<&Mesh>,
        origin: DVec3,
        frame: &wgpu::Buffer,
        palette: &wgpu::Buffer,
    ) {
        self.uploaded = None;
        let Some(mesh) = mesh.filter(|m| !m.triangles.is_empty() && m.validate().is_ok()) else {
            return;
        };
        let shift = (DVec3::new(mesh.origin.x, mesh.origin.y, mesh.origin.z) - origin).as_vec3();
        let positions: Vec<[f32; 3]> = mesh
            .positions
            .iter()
            .map(|p| (glam::Vec3::from_array(*p) + shift).to_array())
            .collect();
        let storage = wgpu::BufferUsages::STORAGE;
        let positions = buffer_init(
            device,
            "mesh positions",
            bytemuck::cast_slice(&positions),
            storage,
        );
        let indices = buffer_init(
            device,
            "mesh indices",
            bytemuck::cast_slice(&mesh.triangles),
            storage,
        );
        let colors: Vec<u32> = mesh.vertex_colors.as_ref().map_or_else(
            || vec![u32::from_le_bytes([180, 180, 180, 255]); mesh.positions.len()],
            |c| {
                c.iter()
                    .map(|&[r, g, b]| u32::from_le_bytes([r, g, b, 255]))
                    .collect()
            },
        );
        let colors = buffer_init(
            device,
            "mesh colours",
            bytemuck::cast_slice(&colors),
            storage,
        );
        let labels: Vec<[u32; 2]> = (0..mesh.triangles.len())
            .map(|t| {
                [
                    u32::from(mesh.triangle_class.get(t).copied().unwrap_or(0)),
                    mesh.triangle_instance.get(t).copied().unwrap_or(0),
                ]
            })
            .collect();
        let labels = buffer_init(
            device,
            "triangle labels",
            bytemuck::cast_slice(&labels),
            storage,
        );
        let bind_group = bind_group(
            device,
            "mesh",
            &self.layout,
            &[
                frame.as_entire_binding(),
                positions.as_entire_binding(),
                indices.as_entire_binding(),
                colors.as_entire_binding(),
                labels.as_entire_binding(),
                palette.as_entire_binding(),
            ],
        );
        self.uploaded = Some(Uploaded {
            triangles: mesh.triangles.len() as u32,
            bind_group,
        });
    }

    /// Draws the mesh.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let Some(up) = &self.uploaded else {
            return;
        };
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &up.bind_group, &[]);
        pass.draw(0..3 * up.triangles, 0..1);
    }
}
