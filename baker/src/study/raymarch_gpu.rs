//! The ray-marching baseline on the GPU: [`RaymarchRenderer`] draws `runtime/shaders/raymarch.wgsl` as a
//! fullscreen pass into an HDR target, with the projections and view of
//! [`skylut::SkyRenderer`] (a [`SkyView`]), so the same frame can be rendered from the tables
//! and by ray marching and compared pixel for pixel, or timed
//! (`baker/benches/gpu_render.rs`). [`render_to_image`] renders headless and reads back.
//!
//! The `RenderView` uniform packing, the view checks and the readback are `skylut::render`'s.

use crate::raymarch::{RaymarchAtmosphere, RaymarchSteps};
use skylut::atmosphere::AtmosphereUniforms;
use skylut::render::{capture_errors, HeadlessGpu, Readback, RenderViewUniforms};
use skylut::{Atmosphere, RenderError, SkyView};
use wgpu::util::DeviceExt;

/// `runtime/shaders/raymarch.wgsl` composed from its declared dependencies
/// (`skylut::shaders`: atmosphere, geometry, view, sun disk).
pub static RAYMARCH_WGSL: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| skylut::shaders::compose(&["raymarch.wgsl"]));

/// Binding 0 of `runtime/shaders/raymarch.wgsl` (`Raymarch`), 272 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct RaymarchUniforms {
    atmosphere: AtmosphereUniforms,
    ground_albedo: [f32; 3],
    mie_g: f32,
    view_steps: u32,
    sun_steps: u32,
    mie_phase_model: u32,
    sun_attenuation: u32,
}

impl RaymarchUniforms {
    fn new(a: &RaymarchAtmosphere, steps: RaymarchSteps) -> RaymarchUniforms {
        RaymarchUniforms {
            atmosphere: a.uniforms,
            ground_albedo: a.ground_albedo,
            mie_g: a.mie_g,
            view_steps: steps.view,
            sun_steps: steps.sun,
            mie_phase_model: skylut::enums::mie_phase_code(a.mie_phase),
            sun_attenuation: a.sun_attenuation as u32,
        }
    }
}

/// The ray-march pipeline for one atmosphere.
pub struct RaymarchRenderer {
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    params_buffer: wgpu::Buffer,
    view_buffer: wgpu::Buffer,
    atmosphere: RaymarchAtmosphere,
    target_format: wgpu::TextureFormat,
}

impl RaymarchRenderer {
    /// Builds the pipeline for colour targets of `target_format` (a renderable float format).
    pub fn new(device: &wgpu::Device, atmosphere: &Atmosphere, target_format: wgpu::TextureFormat) -> Result<RaymarchRenderer, RenderError> {
        let atmosphere = RaymarchAtmosphere::new(atmosphere);
        let (built, error) = capture_errors(device, || {
            let params_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("skylut raymarch uniforms"),
                contents: bytemuck::bytes_of(&RaymarchUniforms::new(&atmosphere, RaymarchSteps::new(1, 1))),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
            let view_buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("skylut raymarch view"),
                size: std::mem::size_of::<RenderViewUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let uniform = |binding| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
                count: None,
            };
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("skylut raymarch layout"),
                entries: &[uniform(0), uniform(1)],
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("skylut raymarch bind group"),
                layout: &layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: params_buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: view_buffer.as_entire_binding() },
                ],
            });
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("skylut raymarch.wgsl"),
                source: wgpu::ShaderSource::Wgsl(RAYMARCH_WGSL.as_str().into()),
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("skylut raymarch pipeline layout"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("skylut raymarch pipeline"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_raymarch"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    targets: &[Some(wgpu::ColorTargetState { format: target_format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
                }),
                multiview_mask: None,
                cache: None,
            });
            (pipeline, bind_group, params_buffer, view_buffer)
        });
        if let Some(e) = error {
            return Err(RenderError::Pipeline(e.to_string()));
        }
        let (pipeline, bind_group, params_buffer, view_buffer) = built;
        Ok(RaymarchRenderer { pipeline, bind_group, params_buffer, view_buffer, atmosphere, target_format })
    }

    /// The colour format the pipeline was built for.
    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.target_format
    }

    /// Draws `view` ray-marched with `steps` into `target` (a `width × height` view of a
    /// texture of [`RaymarchRenderer::target_format`]), overwriting it: two uniform writes, one
    /// fullscreen triangle, one submit. Bad steps or views are errors naming the value.
    pub fn render(&self, device: &wgpu::Device, queue: &wgpu::Queue, target: &wgpu::TextureView, view: &SkyView, steps: RaymarchSteps) -> Result<(), RenderError> {
        view.validate()?;
        steps.validate().map_err(RenderError::BadView)?;
        let ((), error) = capture_errors(device, || {
            queue.write_buffer(&self.params_buffer, 0, bytemuck::bytes_of(&RaymarchUniforms::new(&self.atmosphere, steps)));
            queue.write_buffer(&self.view_buffer, 0, bytemuck::bytes_of(&RenderViewUniforms::new(view)));
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("skylut raymarch") });
            {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("skylut raymarch pass"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: target,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Store },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_viewport(0.0, 0.0, view.width as f32, view.height as f32, 0.0, 1.0);
                pass.draw(0..3, 0..1);
            }
            queue.submit([encoder.finish()]);
        });
        match error {
            Some(e) => Err(RenderError::Render(e.to_string())),
            None => Ok(()),
        }
    }
}

/// An rgba32float render target of `width × height` usable as a copy source.
pub fn render_target(device: &wgpu::Device, width: u32, height: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("skylut raymarch target"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Renders `view` ray-marched with `steps` on `gpu` (a renderer built for rgba32float) and
/// reads it back: `width × height` pixels, row by row from the top, radiance × exposure in rgb.
pub fn render_to_image(gpu: &HeadlessGpu, renderer: &RaymarchRenderer, view: &SkyView, steps: RaymarchSteps) -> Result<Vec<[f32; 4]>, RenderError> {
    view.validate()?;
    if renderer.target_format() != wgpu::TextureFormat::Rgba32Float {
        return Err(RenderError::Render("render_to_image needs a renderer built for rgba32float".into()));
    }
    let device = &gpu.device;
    let (width, height) = (view.width, view.height);
    Readback::check_size(device, width, height)?;
    let ((texture, readback), error) =
        capture_errors(device, || (render_target(device, width, height), Readback::new(device, width, height, "skylut raymarch")));
    if let Some(e) = error {
        return Err(RenderError::Render(e.to_string()));
    }
    let target = texture.create_view(&wgpu::TextureViewDescriptor::default());
    renderer.render(device, &gpu.queue, &target, view, steps)?;
    readback.read(device, &gpu.queue, &texture)
}

/// The CPU twin of [`render_to_image`]: every pixel through
/// [`RaymarchAtmosphere::view_radiance`] (f32, same formulas).
pub fn render_cpu(atmosphere: &Atmosphere, view: &SkyView, steps: RaymarchSteps) -> Vec<[f32; 4]> {
    let marcher = RaymarchAtmosphere::new(atmosphere);
    let mut out = Vec::with_capacity((view.width * view.height) as usize);
    for y in 0..view.height {
        for x in 0..view.width {
            out.push(match skylut::render::pixel_direction(view, x, y) {
                None => [0.0; 4],
                Some(dir) => {
                    let l = marcher.view_radiance(view.height_m, dir, view.sun_direction, steps);
                    [l[0] * view.exposure, l[1] * view.exposure, l[2] * view.exposure, 1.0]
                }
            });
        }
    }
    out
}
