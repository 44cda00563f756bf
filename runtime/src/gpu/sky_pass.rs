//! The sky drawn inside the application's own render pass: [`SkyPass::prepare`] writes one
//! frame's uniform block (queued, applied at the app's next submit) and [`SkyPass::record`]
//! records one fullscreen triangle into the caller's `wgpu::RenderPass` — no clear, no encoder,
//! no submit, no blocking. The triangle lies at the far depth of the app's depth buffer and the
//! pipeline tests depth without writing it, so the sky appears exactly where nothing has been
//! drawn (draw it after the opaque geometry to save the fragments, or before: the result is the
//! same). The tables are a shared [`GpuLuts`]. The CPU twin is [`crate::frame::render_frame_cpu`].
//!
//! Shaders: `geometry.wgsl`, `mapping.wgsl`, `sky.wgsl`, `frame.wgsl`, `sky_pass.wgsl`
//! ([`SKY_PASS_WGSL`]).

use crate::frame::Frame;
use crate::gpu_luts::GpuLuts;
use crate::render::{capture_errors, uniform_entry, RenderError};

/// The WGSL of the recording sky pass: `sky_pass.wgsl` and its dependencies.
pub static SKY_PASS_WGSL: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| crate::shaders::compose(&["sky_pass.wgsl"]));

/// The WGSL of the sky-view mode: `sky_view_pass.wgsl` and its dependencies.
pub static SKY_VIEW_PASS_WGSL: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| crate::shaders::compose(&["sky_view_pass.wgsl"]));

/// How the sky pass gets each pixel's radiance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkyMode {
    /// Per pixel from the baked 4D inscatter table (two ν slices of trilinear lookups).
    Lut4d,
    /// Per frame a sky-view table of `size` texels (azimuth, zenith) is filled by a compute
    /// pass for the frame's viewer and sun ([`crate::sky_view`], Hillaire 2020); per pixel two
    /// hardware bilinear fetches per part (rgba16float value and residual). [`crate::sky_view::SKY_VIEW_SIZE`] is the
    /// default size.
    SkyView { size: [u32; 2] },
}

/// Which depth value is "far" in the application's depth buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthConvention {
    /// Far is 1 (cleared to 1, `Less` tests): the sky is drawn at 1 with `LessEqual`.
    Standard,
    /// Far is 0 (reversed Z, cleared to 0, `Greater` tests): the sky at 0 with `GreaterEqual`.
    Reversed,
}

impl DepthConvention {
    /// The far depth value.
    pub fn far_depth(self) -> f32 {
        match self {
            DepthConvention::Standard => 1.0,
            DepthConvention::Reversed => 0.0,
        }
    }

    fn compare(self) -> wgpu::CompareFunction {
        match self {
            DepthConvention::Standard => wgpu::CompareFunction::LessEqual,
            DepthConvention::Reversed => wgpu::CompareFunction::GreaterEqual,
        }
    }
}

/// The attachments of the render pass the sky is recorded into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyPassTarget {
    /// A renderable float colour format (rgba16float, rgba32float, …) of attachment 0.
    pub color_format: wgpu::TextureFormat,
    /// The depth attachment's format and convention; `None` for a pass without depth (the sky
    /// then overwrites every pixel).
    pub depth: Option<(wgpu::TextureFormat, DepthConvention)>,
    /// MSAA sample count of the attachments (1 without MSAA).
    pub sample_count: u32,
}

/// Binding 4 of `sky_pass.wgsl` (`Frame` of `frame.wgsl`), 96 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniforms {
    pub clip_to_enu: [[f32; 4]; 4],
    pub sun_direction: [f32; 3],
    pub exposure: f32,
    pub height_m: f32,
    pub far_depth: f32,
    pub _pad: [f32; 2],
}

impl FrameUniforms {
    /// The uniform block of `frame` drawn at `far_depth`.
    pub fn new(frame: &Frame, far_depth: f32) -> FrameUniforms {
        FrameUniforms {
            clip_to_enu: frame.camera.clip_to_enu.to_cols_array_2d(),
            sun_direction: frame.sun_direction.normalize_or(glam::Vec3::Z).to_array(),
            exposure: frame.exposure,
            height_m: frame.camera.height_m,
            far_depth,
            _pad: [0.0; 2],
        }
    }
}

/// The recording sky pass: one pipeline, one bind group (the shared tables + this pass's frame
/// buffer). One `SkyPass` draws one frame per submit; use one per view drawn in the same submit.
pub struct SkyPass {
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    frame_buffer: wgpu::Buffer,
    far_depth: f32,
    sky_view: Option<SkyViewTable>,
}

/// The sky-view table's format: filterable (one hardware bilinear fetch per part and pixel) and
/// writable from a compute pass; the CPU twin rounds its texels the same way.
const SKY_VIEW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The sky-view mode's table and the compute pass that fills it.
struct SkyViewTable {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    size: [u32; 2],
    // Kept alive for the bind groups.
    _texture: wgpu::Texture,
}

/// A fullscreen pipeline of `module` for `target`: depth test (no write) at the far plane when
/// the target has depth. Shared by the 4D-table and sky-view modes.
pub(crate) fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    (vs, fs): (&str, &str),
    constants: &[(&str, f64)],
    target: &SkyPassTarget,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vs),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: target.depth.map(|(format, convention)| wgpu::DepthStencilState {
            format,
            depth_write_enabled: Some(false),
            depth_compare: Some(convention.compare()),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState { count: target.sample_count.max(1), ..Default::default() },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fs),
            compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
            targets: &[Some(wgpu::ColorTargetState { format: target.color_format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

impl SkyPass {
    /// Builds the pipeline(s) for `target` over the shared tables `luts` in `mode`. Validation
    /// errors (e.g. a colour format that is not renderable) are [`RenderError::Pipeline`], a
    /// sky-view size of 0 or beyond the device's limit [`RenderError::BadView`]; this blocks
    /// once on its error scopes, `prepare`, `update` and `record` never do.
    pub fn new(device: &wgpu::Device, luts: &GpuLuts, target: SkyPassTarget, mode: SkyMode) -> Result<SkyPass, RenderError> {
        if let SkyMode::SkyView { size } = mode {
            let limit = device.limits().max_texture_dimension_2d;
            if size[0] < 2 || size[1] < 2 || 4 * size[0] > limit || size[1] > limit {
                return Err(RenderError::BadView(format!("sky-view size {size:?}: each side must be in 2..={}", limit / 4)));
            }
        }
        let (built, error) = capture_errors(device, || {
            let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("skylut sky pass frame"),
                size: std::mem::size_of::<FrameUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            // The sky-view vertex shader computes the per-frame values its fragments share
            // (the sun's radiance through the tables), so it sees the tables too.
            let (wgsl, vs, fs, table_stages) = match mode {
                SkyMode::Lut4d => (SKY_PASS_WGSL.as_str(), "vs_sky_pass", "fs_sky_pass", wgpu::ShaderStages::FRAGMENT),
                SkyMode::SkyView { .. } => (SKY_VIEW_PASS_WGSL.as_str(), "vs_sky_view", "fs_sky_view", wgpu::ShaderStages::VERTEX_FRAGMENT),
            };
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("skylut sky pass"),
                source: wgpu::ShaderSource::Wgsl(wgsl.into()),
            });
            let constants = luts.wgsl_constants();
            let [a, b, c, d, m, i] = GpuLuts::layout_entries(table_stages);
            let [ea, eb, ec, ed, em, ei] = luts.bind_group_entries();
            let frame_entry = wgpu::BindGroupEntry { binding: 4, resource: frame_buffer.as_entire_binding() };
            let mut layout_entries = vec![a, b, c, d, m, i, uniform_entry(4, wgpu::ShaderStages::VERTEX_FRAGMENT)];
            let mut entries = vec![ea, eb, ec, ed, em, ei, frame_entry.clone()];
            let mut sky_view = None;
            let table_view;
            let sampler;
            if let SkyMode::SkyView { size } = mode {
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("skylut sky-view table"),
                    // Each row: size[0] Rayleigh, Mie, Rayleigh-residual and Mie-residual
                    // texels (crate::sky_view::SkyViewLut).
                    size: wgpu::Extent3d { width: 4 * size[0], height: size[1], depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: SKY_VIEW_FORMAT,
                    usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                });
                table_view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                let view = &table_view;
                let [a, b, c, d, m, i] = GpuLuts::layout_entries(wgpu::ShaderStages::COMPUTE);
                let compute_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("skylut sky-view fill layout"),
                    entries: &[
                        a,
                        b,
                        c,
                        d,
                        m,
                        i,
                        uniform_entry(4, wgpu::ShaderStages::COMPUTE),
                        uniform_entry(5, wgpu::ShaderStages::COMPUTE),
                        wgpu::BindGroupLayoutEntry {
                            binding: 6,
                            visibility: wgpu::ShaderStages::COMPUTE,
                            ty: wgpu::BindingType::StorageTexture {
                                access: wgpu::StorageTextureAccess::WriteOnly,
                                format: SKY_VIEW_FORMAT,
                                view_dimension: wgpu::TextureViewDimension::D2,
                            },
                            count: None,
                        },
                    ],
                });
                let [ea, eb, ec, ed, em, ei] = luts.bind_group_entries();
                let compute_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("skylut sky-view fill bind group"),
                    layout: &compute_layout,
                    entries: &[
                        ea,
                        eb,
                        ec,
                        ed,
                        em,
                        ei,
                        frame_entry.clone(),
                        luts.atmosphere_entry(5),
                        wgpu::BindGroupEntry { binding: 6, resource: wgpu::BindingResource::TextureView(view) },
                    ],
                });
                let compute_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("skylut sky-view fill pipeline layout"),
                    bind_group_layouts: &[Some(&compute_layout)],
                    immediate_size: 0,
                });
                let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("skylut sky-view fill"),
                    layout: Some(&compute_pipeline_layout),
                    module: &module,
                    entry_point: Some("fill_sky_view"),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                    cache: None,
                });
                layout_entries.push(wgpu::BindGroupLayoutEntry {
                    binding: 7,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                });
                layout_entries.push(wgpu::BindGroupLayoutEntry {
                    binding: 8,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                });
                sampler = Some(device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("skylut sky-view sampler"),
                    mag_filter: wgpu::FilterMode::Linear,
                    min_filter: wgpu::FilterMode::Linear,
                    ..Default::default()
                }));
                entries.push(wgpu::BindGroupEntry { binding: 7, resource: wgpu::BindingResource::TextureView(view) });
                entries.push(wgpu::BindGroupEntry { binding: 8, resource: wgpu::BindingResource::Sampler(sampler.as_ref().unwrap()) });
                sky_view = Some(SkyViewTable { pipeline, bind_group: compute_group, size, _texture: texture });
            }
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("skylut sky pass layout"),
                entries: &layout_entries,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("skylut sky pass bind group"),
                layout: &layout,
                entries: &entries,
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("skylut sky pass pipeline layout"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipeline =
                fullscreen_pipeline(device, "skylut sky pass", &pipeline_layout, &module, (vs, fs), &constants, &target);
            (pipeline, bind_group, frame_buffer, sky_view)
        });
        if let Some(e) = error {
            return Err(RenderError::Pipeline(e.to_string()));
        }
        let (pipeline, bind_group, frame_buffer, sky_view) = built;
        let far_depth = target.depth.map_or(1.0, |(_, c)| c.far_depth());
        Ok(SkyPass { pipeline, bind_group, frame_buffer, far_depth, sky_view })
    }

    /// The mode it was built for.
    pub fn mode(&self) -> SkyMode {
        match &self.sky_view {
            None => SkyMode::Lut4d,
            Some(t) => SkyMode::SkyView { size: t.size },
        }
    }

    /// Queues `frame`'s 96-byte uniform block (applied at the next `queue.submit`, before the
    /// command buffers it submits). A non-finite frame is [`RenderError::BadView`] and writes
    /// nothing.
    pub fn prepare(&self, queue: &wgpu::Queue, frame: &Frame) -> Result<(), RenderError> {
        frame.validate()?;
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&FrameUniforms::new(frame, self.far_depth)));
        Ok(())
    }

    /// Records the per-frame work that must precede the render pass into `encoder`: in
    /// [`SkyMode::SkyView`] one compute pass filling the sky-view table for the prepared
    /// frame's viewer and sun; nothing in [`SkyMode::Lut4d`]. Call it after
    /// [`SkyPass::prepare`] and before beginning the render pass that [`SkyPass::record`]s.
    pub fn update(&self, encoder: &mut wgpu::CommandEncoder) {
        let Some(table) = &self.sky_view else { return };
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("skylut sky-view fill"), timestamp_writes: None });
        pass.set_pipeline(&table.pipeline);
        pass.set_bind_group(0, &table.bind_group, &[]);
        pass.dispatch_workgroups(table.size[0].div_ceil(8), table.size[1].div_ceil(8), 1);
    }

    /// Records the sky into `pass` (whose attachments match the [`SkyPassTarget`]): sets this
    /// pipeline and bind group 0 and draws 3 vertices over the current viewport. The caller's
    /// later draws must set their own pipeline and bind groups.
    pub fn record(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

#[cfg(test)]
mod layout_tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    #[test]
    fn frame_uniforms_match_frame_wgsl() {
        type F = FrameUniforms;
        let pad = offset_of!(F, _pad);
        crate::shaders::assert_layout(
            "sky_pass.wgsl",
            "Frame",
            size_of::<F>(),
            &[
                ("clip_to_enu", offset_of!(F, clip_to_enu)),
                ("sun_direction", offset_of!(F, sun_direction)),
                ("exposure", offset_of!(F, exposure)),
                ("height_m", offset_of!(F, height_m)),
                ("far_depth", offset_of!(F, far_depth)),
                ("_pad0", pad),
                ("_pad1", pad + 4),
            ],
        );
    }
}
