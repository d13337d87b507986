//! Small builders shared by the per-primitive renderers: bind-group layout entries,
//! shader modules and the common pipeline state of the 3-D pass.

use wgpu::util::DeviceExt;

use super::targets::{COLOR_FORMAT, DEPTH_FORMAT, ID_FORMAT};

/// A read-only storage buffer visible to the vertex (and fragment) stage.
pub fn storage_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A uniform buffer visible to both stages.
pub fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A sampled texture in the fragment stage.
pub fn texture_entry(
    binding: u32,
    sample_type: wgpu::TextureSampleType,
    view_dimension: wgpu::TextureViewDimension,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension,
            multisampled: false,
        },
        count: None,
    }
}

/// A bind-group layout from its entries.
pub fn layout(
    device: &wgpu::Device,
    label: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries,
    })
}

/// A bind group binding whole buffers (and other resources) at consecutive slots from 0.
pub fn bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    resources: &[wgpu::BindingResource<'_>],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry<'_>> = resources
        .iter()
        .enumerate()
        .map(|(i, r)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: r.clone(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// A WGSL module from source text (`include_str!` of a `shaders/` file).
pub fn shader(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

/// `shaders/frame.wgsl`: the frame uniform and codes the 3D primitives share.
pub const FRAME_WGSL: &str = include_str!("../../shaders/frame.wgsl");

/// `shaders/fullscreen.wgsl`: the vertex stage the full-screen passes share.
pub const FULLSCREEN_WGSL: &str = include_str!("../../shaders/fullscreen.wgsl");

/// `source` with a shared `prelude` file prepended (WGSL has no include).
pub fn with_prelude(prelude: &str, source: &str) -> String {
    format!("{prelude}\n{source}")
}

/// A WGSL module of a 3D primitive (`frame.wgsl` prepended).
pub fn frame_shader(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    shader(device, label, &with_prelude(FRAME_WGSL, source))
}

/// A pass into `output_format` with no depth and no vertex buffers, with the vertex and
/// fragment entry points `entries` of `module`: the composite and the photo layer, drawn
/// in the caller's pass (egui's callback pass has no depth attachment).
pub fn pipeline_2d(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    module: &wgpu::ShaderModule,
    (vs, fs): (&str, &str),
    output_format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fs),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: output_format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A buffer initialized with `contents`; an empty slice becomes one zero word, since
/// storage bindings cannot be empty.
pub fn buffer_init(
    device: &wgpu::Device,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let fallback = [0u8; 16];
    let contents = if contents.is_empty() {
        &fallback[..]
    } else {
        contents
    };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage,
    })
}

/// How a 3-D primitive writes the offscreen targets.
pub struct Pass3d {
    /// Whether it is depth-tested and writes depth.
    pub depth: bool,
    /// Alpha blending on the colour (markers).
    pub blend: bool,
    /// Whether it writes the id buffer.
    pub writes_id: bool,
    /// Vertex entry point.
    pub vertex_entry: &'static str,
    /// Primitive topology.
    pub topology: wgpu::PrimitiveTopology,
}

impl Pass3d {
    /// Triangles from `vs_main`, depth-tested, writing colour and ids.
    pub const OPAQUE: Self = Self {
        depth: true,
        blend: false,
        writes_id: true,
        vertex_entry: "vs_main",
        topology: wgpu::PrimitiveTopology::TriangleList,
    };
}

/// A pipeline drawing into the offscreen colour + id + depth targets, with vertex pulling
/// (no vertex buffers) and fragment entry point `fs_main`.
pub fn pipeline_3d(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    bind_group_layout: &wgpu::BindGroupLayout,
    pass: &Pass3d,
) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(bind_group_layout)],
        immediate_size: 0,
    });
    let color = wgpu::ColorTargetState {
        format: COLOR_FORMAT,
        blend: pass.blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
        write_mask: wgpu::ColorWrites::ALL,
    };
    let id = wgpu::ColorTargetState {
        format: ID_FORMAT,
        blend: None,
        write_mask: if pass.writes_id {
            wgpu::ColorWrites::ALL
        } else {
            wgpu::ColorWrites::empty()
        },
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(pass.vertex_entry),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState {
            topology: pass.topology,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(pass.depth),
            depth_compare: Some(if pass.depth {
                wgpu::CompareFunction::Less
            } else {
                wgpu::CompareFunction::Always
            }),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(color), Some(id)],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A single-layer 2-D texture without mipmaps (render targets and readback surfaces).
pub fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}
