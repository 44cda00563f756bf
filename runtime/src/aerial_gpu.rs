//! Aerial perspective as a GPU pass over a colour + distance texture: the GPU twin of
//! [`crate::aerial`]. [`AerialRenderer::apply`] reads, per pixel, the scene colour L₀ and the
//! distance S to the scene point and writes `T·L₀ + L_in·exposure`, where T and L_in are those
//! of [`aerial_perspective`] for the pixel's view ray in the chosen [`AerialMode`], the view
//! direction of each pixel being the sky renderer's ([`crate::render::pixel_direction`], the
//! same `pixel_direction` of `shaders/render_sky.wgsl`) for the same [`SkyView`].
//! [`apply_to_image`] does the same headless; [`apply_cpu`] is its CPU twin (f64, through
//! [`aerial_perspective`]), used by the tests.
//!
//! **Inputs.**
//! - colour: `rgba32float` or `rgba16float`, scene radiance × `view.exposure` in rgb (the
//!   units [`crate::SkyRenderer`] writes); alpha is passed through.
//! - distance: `r32float`, the distance in metres from the viewer to the scene point **along
//!   the pixel's view ray** — not NDC depth and not view-space z (for a perspective camera,
//!   `distance = view_z / cos(angle off the optical axis)`; linearize and convert your depth
//!   buffer first). Sky pixels: +∞ or any value ≥ 10³⁰; they, and pixels with a distance ≤ 0
//!   or NaN, are passed through unchanged (so distance 0 gives the colour exactly).
//! - target: a view of a texture of the renderer's format, `RENDER_ATTACHMENT`; all three
//!   `view.width × view.height` (mip level 0).
//!
//! A viewer above the atmosphere is moved to where the pixel's ray enters it (`sky_enter`)
//! and the distance travelled is subtracted from the pixel's distance; rays that never enter
//! it, and points before the entry, keep their colour.
//!
//! **Shaders.** `shaders/aerial.wgsl` is the WGSL library (the three modes,
//! `aerial_perspective(mode, …)`; [`AERIAL_WGSL`] with its dependencies; bind group 0
//! bindings 0–3 of `sky.wgsl` plus binding 5, [`AerialUniforms`]); `shaders/aerial_pass.wgsl`
//! the pass (bindings 0–4 of the sky renderer's group 0 + 5; group 1: colour, distance). The
//! mode is a pipeline-override constant, so each renderer compiles one mode only.
//!
//! [`aerial_perspective`]: crate::aerial::aerial_perspective

use crate::aerial::{aerial_perspective, AerialMode, AerialPerspective};
use crate::atmosphere::DensityProfile;
use crate::lut::Luts;
use crate::render::{pixel_direction, HeadlessGpu, Projection, RenderError, SkyUniforms, SkyView};
use glam::{DVec3, Vec3};
use std::sync::mpsc;
use wgpu::util::DeviceExt;

/// `geometry.wgsl`, `mapping.wgsl`, `atmosphere.wgsl`, `sky.wgsl` and `aerial.wgsl` joined:
/// the WGSL library to prepend to a shader that computes aerial perspective (group 0,
/// bindings 0–3 and 5).
pub const AERIAL_WGSL: &str = concat!(
    include_str!("../../shaders/geometry.wgsl"),
    "\n",
    include_str!("../../shaders/mapping.wgsl"),
    "\n",
    include_str!("../../shaders/atmosphere.wgsl"),
    "\n",
    include_str!("../../shaders/sky.wgsl"),
    "\n",
    include_str!("../../shaders/aerial.wgsl"),
    "\n"
);

/// [`AERIAL_WGSL`] followed by `render_sky.wgsl` (for `RenderView`, `vs_fullscreen` and
/// `pixel_direction`) and the pass (`aerial_pass.wgsl`).
pub const AERIAL_PASS_WGSL: &str = concat!(
    include_str!("../../shaders/geometry.wgsl"),
    "\n",
    include_str!("../../shaders/mapping.wgsl"),
    "\n",
    include_str!("../../shaders/atmosphere.wgsl"),
    "\n",
    include_str!("../../shaders/sky.wgsl"),
    "\n",
    include_str!("../../shaders/aerial.wgsl"),
    "\n",
    include_str!("../../shaders/render_sky.wgsl"),
    "\n",
    include_str!("../../shaders/aerial_pass.wgsl"),
    "\n"
);

/// Distances at or above this (m) are sky: the colour passes through.
pub const SKY_DISTANCE: f32 = 1e30;

/// The index of a mode in `aerial.wgsl` (`AERIAL_PAPER` 0, `AERIAL_EXPONENTIAL` 1, `AERIAL_LUT` 2).
pub fn wgsl_mode(mode: AerialMode) -> u32 {
    match mode {
        AerialMode::Paper => 0,
        AerialMode::Exponential => 1,
        AerialMode::Lut => 2,
    }
}

/// Binding 5 of `shaders/aerial.wgsl` (`AerialParams`), 320 bytes in WGSL uniform layout.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct AerialUniforms {
    // `Atmosphere` of atmosphere.wgsl.
    pub bottom_radius: f32,
    pub top_radius: f32,
    pub mu_s_min: f32,
    pub sun_angular_radius: f32,
    pub rayleigh_scattering: [f32; 4],
    /// Zero when Mie is disabled.
    pub mie_scattering: [f32; 4],
    pub mie_extinction: [f32; 4],
    /// Zero when ozone is disabled.
    pub absorption_extinction: [f32; 4],
    pub solar_irradiance: [f32; 4],
    /// Rayleigh, Mie, ozone: lower layer, upper layer (exp_term, exp_scale, linear, constant),
    /// (width of the lower, 0, 0, 0).
    pub densities: [[[f32; 4]; 3]; 3],
    /// Rayleigh, Mie, ozone: 0 exponential, 1 tent, 2 layers, 3 off; w unused.
    pub profile_kinds: [u32; 4],
    /// Per profile: exponential (H, 0, 0, 0), tent (bottom, peak, top, 0), else 0.
    pub profiles: [[f32; 4]; 3],
    /// x: the vertical Rayleigh column c₀ (m), y: the smallest scale height (m); see
    /// `aerial.rs` `blend_weights`.
    pub columns: [f32; 4],
}

impl AerialUniforms {
    pub fn new(luts: &Luts) -> AerialUniforms {
        let a = &luts.atmosphere;
        let rgb4 = |v: [f64; 3], on: bool| if on { [v[0] as f32, v[1] as f32, v[2] as f32, 0.0] } else { [0.0; 4] };
        let layers = |p: &DensityProfile| {
            let [lower, upper] = p.layers();
            let pack = |l: crate::DensityLayer| [l.exp_term as f32, l.exp_scale as f32, l.linear_term as f32, l.constant_term as f32];
            [pack(lower), pack(upper), [lower.width as f32, 0.0, 0.0, 0.0]]
        };
        let kind = |p: &DensityProfile, on: bool| match (on, p) {
            (false, _) => (3, [0.0; 4]),
            (true, DensityProfile::Exponential { scale_height }) => (0, [*scale_height as f32, 0.0, 0.0, 0.0]),
            (true, DensityProfile::Tent { bottom, peak, top }) => (1, [*bottom as f32, *peak as f32, *top as f32, 0.0]),
            (true, DensityProfile::Layers { .. }) => (2, [0.0; 4]),
        };
        let kinds = [kind(&a.rayleigh_density, true), kind(&a.mie_density, a.mie_enabled), kind(&a.absorption_density, a.ozone_enabled)];
        AerialUniforms {
            bottom_radius: a.bottom_radius as f32,
            top_radius: a.top_radius as f32,
            mu_s_min: a.mu_s_min() as f32,
            sun_angular_radius: a.sun_angular_radius as f32,
            rayleigh_scattering: rgb4(a.rayleigh_scattering, true),
            mie_scattering: rgb4(a.mie_scattering, a.mie_enabled),
            mie_extinction: rgb4(a.mie_extinction, a.mie_enabled),
            absorption_extinction: rgb4(a.absorption_extinction, a.ozone_enabled),
            solar_irradiance: rgb4(a.solar_irradiance, true),
            densities: [layers(&a.rayleigh_density), layers(&a.mie_density), layers(&a.absorption_density)],
            profile_kinds: [kinds[0].0, kinds[1].0, kinds[2].0, 0],
            profiles: [kinds[0].1, kinds[1].1, kinds[2].1],
            columns: [vertical_column(luts) as f32, smallest_scale_height(luts) as f32, 0.0, 0.0],
        }
    }
}

/// Twin of aerial.rs `vertical_column`.
fn vertical_column(luts: &Luts) -> f64 {
    let c0 = luts.reference_column();
    if c0.is_finite() && c0 > 0.0 { c0 } else { luts.atmosphere.top_radius - luts.atmosphere.bottom_radius }
}

/// Twin of aerial.rs `smallest_scale_height`.
fn smallest_scale_height(luts: &Luts) -> f64 {
    let a = &luts.atmosphere;
    let of = |p: &DensityProfile| match *p {
        DensityProfile::Exponential { scale_height } => Some(scale_height),
        DensityProfile::Layers { .. } => {
            let layer = p.layers()[1];
            (layer.exp_term > 0.0 && layer.exp_scale < 0.0).then(|| -1.0 / layer.exp_scale)
        }
        DensityProfile::Tent { .. } => None,
    };
    let mie = if a.mie_enabled { of(&a.mie_density) } else { None };
    [of(&a.rayleigh_density), mie].into_iter().flatten().reduce(f64::min).unwrap_or_else(|| vertical_column(luts))
}

/// `RenderView` of render_sky.wgsl (binding 4), 64 bytes: the same packing as render.rs's
/// private `RenderViewUniforms`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct ViewUniforms {
    orientation: [f32; 4],
    sun_direction: [f32; 3],
    exposure: f32,
    height_m: f32,
    tan_half_fov: f32,
    width: f32,
    height: f32,
    projection: u32,
    _pad: [u32; 3],
}

impl ViewUniforms {
    fn new(view: &SkyView) -> ViewUniforms {
        let (projection, tan_half_fov) = match view.projection {
            Projection::Perspective { vertical_fov_rad } => (0, (0.5 * vertical_fov_rad).tan()),
            Projection::Fisheye => (1, 0.0),
            Projection::Panorama => (2, 0.0),
        };
        ViewUniforms {
            orientation: view.orientation.normalize().to_array(),
            sun_direction: view.sun_direction.normalize_or(Vec3::Z).to_array(),
            exposure: view.exposure,
            height_m: view.height_m,
            tan_half_fov,
            width: view.width as f32,
            height: view.height as f32,
            projection,
            _pad: [0; 3],
        }
    }
}

/// The checks of render.rs's private `SkyView::validate`.
fn validate(view: &SkyView) -> Result<(), RenderError> {
    if view.width == 0 || view.height == 0 {
        return Err(RenderError::BadView(format!("image size {}x{} has a zero side", view.width, view.height)));
    }
    if let Projection::Perspective { vertical_fov_rad } = view.projection {
        if !(vertical_fov_rad > 0.0 && vertical_fov_rad < std::f32::consts::PI) {
            return Err(RenderError::BadView(format!("vertical_fov_rad = {vertical_fov_rad}: must be in (0, π)")));
        }
    }
    let finite = view.height_m.is_finite() && view.exposure.is_finite() && view.sun_direction.is_finite() && view.orientation.is_finite();
    if !finite {
        return Err(RenderError::BadView("height, exposure, sun direction and orientation must be finite".into()));
    }
    Ok(())
}

/// Runs `f` inside validation, internal and out-of-memory error scopes (render.rs's private
/// `capture_errors`).
fn capture_errors<T>(device: &wgpu::Device, f: impl FnOnce() -> T) -> (T, Option<wgpu::Error>) {
    let out_of_memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let internal = device.push_error_scope(wgpu::ErrorFilter::Internal);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let value = f();
    let validation = pollster::block_on(validation.pop());
    let internal = pollster::block_on(internal.pop());
    let out_of_memory = pollster::block_on(out_of_memory.pop());
    (value, validation.or(internal).or(out_of_memory))
}

const TEXEL_BYTES: u32 = 16;

/// The aerial-perspective pipeline and the tables as textures.
pub struct AerialRenderer {
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    inputs_layout: wgpu::BindGroupLayout,
    view_buffer: wgpu::Buffer,
    mode: AerialMode,
    target_format: wgpu::TextureFormat,
    // Kept alive for the bind group.
    _textures: [wgpu::Texture; 3],
    _buffers: [wgpu::Buffer; 2],
}

impl AerialRenderer {
    /// Uploads `luts` (like [`crate::SkyRenderer::new`]) and builds the pass for `mode` and
    /// colour targets of `target_format` (a renderable float format such as rgba16float or
    /// rgba32float). Validation errors come back as [`RenderError::Pipeline`].
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        luts: &Luts,
        mode: AerialMode,
        target_format: wgpu::TextureFormat,
    ) -> Result<AerialRenderer, RenderError> {
        let s = &luts.sizes;
        let od_size = [s.optical_depth_mu, s.optical_depth_r, 1];
        let in_size = s.inscatter_extent();
        let limits = device.limits();
        if od_size[0] > limits.max_texture_dimension_2d || od_size[1] > limits.max_texture_dimension_2d {
            return Err(RenderError::TooLarge { what: "optical-depth table", size: od_size, limit: limits.max_texture_dimension_2d });
        }
        if in_size.iter().any(|&n| n > limits.max_texture_dimension_3d) {
            return Err(RenderError::TooLarge { what: "inscatter table", size: in_size, limit: limits.max_texture_dimension_3d });
        }
        let od_texels: Vec<[f32; 4]> =
            luts.optical_depth.iter().zip(&luts.rayleigh_column).map(|(t, &c)| [t[0], t[1], t[2], c]).collect();
        let rgb0 = |v: &[[f32; 3]]| -> Vec<[f32; 4]> { v.iter().map(|t| [t[0], t[1], t[2], 0.0]).collect() };
        let (rayleigh, mie) = (rgb0(&luts.rayleigh), rgb0(&luts.mie));
        let expected = (in_size[0] * in_size[1] * in_size[2]) as usize;
        if od_texels.len() != (od_size[0] * od_size[1]) as usize || rayleigh.len() != expected || mie.len() != expected {
            return Err(RenderError::Pipeline("the tables' lengths disagree with their sizes".into()));
        }

        let (built, error) = capture_errors(device, || {
            let upload = |label: &str, size: [u32; 3], dimension: wgpu::TextureDimension, texels: &[[f32; 4]]| {
                let extent = wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] };
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension,
                    format: wgpu::TextureFormat::Rgba32Float,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                queue.write_texture(
                    wgpu::TexelCopyTextureInfo { texture: &texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
                    bytemuck::cast_slice(texels),
                    wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(size[0] * TEXEL_BYTES), rows_per_image: Some(size[1]) },
                    extent,
                );
                texture
            };
            let od = upload("skylut aerial optical depth", od_size, wgpu::TextureDimension::D2, &od_texels);
            let ray = upload("skylut aerial rayleigh inscatter", in_size, wgpu::TextureDimension::D3, &rayleigh);
            let mie = upload("skylut aerial mie inscatter", in_size, wgpu::TextureDimension::D3, &mie);
            let sky_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("skylut aerial sky uniforms"),
                contents: bytemuck::bytes_of(&SkyUniforms::new(luts)),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let aerial_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("skylut aerial uniforms"),
                contents: bytemuck::bytes_of(&AerialUniforms::new(luts)),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let view_buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("skylut aerial view uniforms"),
                size: std::mem::size_of::<ViewUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let texture_entry = |binding, view_dimension| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension,
                    multisampled: false,
                },
                count: None,
            };
            let uniform_entry = |binding, visibility| wgpu::BindGroupLayoutEntry {
                binding,
                visibility,
                ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
                count: None,
            };
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("skylut aerial bind group layout"),
                entries: &[
                    uniform_entry(0, wgpu::ShaderStages::FRAGMENT),
                    texture_entry(1, wgpu::TextureViewDimension::D2),
                    texture_entry(2, wgpu::TextureViewDimension::D3),
                    texture_entry(3, wgpu::TextureViewDimension::D3),
                    uniform_entry(4, wgpu::ShaderStages::VERTEX_FRAGMENT),
                    uniform_entry(5, wgpu::ShaderStages::FRAGMENT),
                ],
            });
            let inputs_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("skylut aerial inputs layout"),
                entries: &[texture_entry(0, wgpu::TextureViewDimension::D2), texture_entry(1, wgpu::TextureViewDimension::D2)],
            });
            let views = [&od, &ray, &mie].map(|t| t.create_view(&wgpu::TextureViewDescriptor::default()));
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("skylut aerial bind group"),
                layout: &layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: sky_buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&views[0]) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&views[1]) },
                    wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&views[2]) },
                    wgpu::BindGroupEntry { binding: 4, resource: view_buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 5, resource: aerial_buffer.as_entire_binding() },
                ],
            });
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("skylut aerial_pass.wgsl"),
                source: wgpu::ShaderSource::Wgsl(AERIAL_PASS_WGSL.into()),
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("skylut aerial pipeline layout"),
                bind_group_layouts: &[Some(&layout), Some(&inputs_layout)],
                immediate_size: 0,
            });
            let constants = [("AERIAL_MODE", wgsl_mode(mode) as f64)];
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("skylut aerial pipeline"),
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
                    entry_point: Some("fs_aerial"),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                    targets: &[Some(wgpu::ColorTargetState { format: target_format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
                }),
                multiview_mask: None,
                cache: None,
            });
            (pipeline, bind_group, inputs_layout, view_buffer, [od, ray, mie], [sky_buffer, aerial_buffer])
        });
        if let Some(e) = error {
            return Err(RenderError::Pipeline(e.to_string()));
        }
        let (pipeline, bind_group, inputs_layout, view_buffer, textures, buffers) = built;
        Ok(AerialRenderer { pipeline, bind_group, inputs_layout, view_buffer, mode, target_format, _textures: textures, _buffers: buffers })
    }

    /// The mode the pipeline was built for.
    pub fn mode(&self) -> AerialMode {
        self.mode
    }

    /// The colour format the pipeline was built for.
    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.target_format
    }

    /// Writes `T·colour + L_in·view.exposure` per pixel into `target` (see the module docs for
    /// the three views: colour rgba32float/rgba16float, `distance` r32float in metres along
    /// the view ray — not NDC depth —, target of [`AerialRenderer::target_format`]; all
    /// `view.width × view.height`). `target` must not be `colour`. One 64-byte uniform write,
    /// one bind group, one fullscreen triangle, one submit. Mismatched sizes or formats are
    /// [`RenderError::BadView`]; errors caught in error scopes [`RenderError::Render`].
    pub fn apply(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        colour: &wgpu::TextureView,
        distance: &wgpu::TextureView,
        target: &wgpu::TextureView,
        view: &SkyView,
    ) -> Result<(), RenderError> {
        validate(view)?;
        let check = |what: &str, t: &wgpu::TextureView, formats: &[wgpu::TextureFormat]| {
            let texture = t.texture();
            let size = texture.size();
            if size.width != view.width || size.height != view.height {
                return Err(RenderError::BadView(format!(
                    "{what} texture is {}x{}, the view {}x{}",
                    size.width, size.height, view.width, view.height
                )));
            }
            if !formats.contains(&texture.format()) {
                return Err(RenderError::BadView(format!("{what} texture format {:?}: expected one of {formats:?}", texture.format())));
            }
            Ok(())
        };
        check("colour", colour, &[wgpu::TextureFormat::Rgba32Float, wgpu::TextureFormat::Rgba16Float])?;
        check("distance", distance, &[wgpu::TextureFormat::R32Float])?;
        check("target", target, &[self.target_format])?;
        let ((), error) = capture_errors(device, || {
            queue.write_buffer(&self.view_buffer, 0, bytemuck::bytes_of(&ViewUniforms::new(view)));
            let inputs = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("skylut aerial inputs"),
                layout: &self.inputs_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(colour) },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(distance) },
                ],
            });
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("skylut aerial") });
            {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("skylut aerial pass"),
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
                pass.set_bind_group(1, &inputs, &[]);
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

    /// Headless: uploads `colour` (rgba32float) and `distance` (`view.width × view.height`
    /// each, row by row from the top), applies the pass into an rgba32float texture and reads
    /// it back. The renderer must be built for rgba32float.
    pub fn apply_to_image(
        &self,
        gpu: &HeadlessGpu,
        view: &SkyView,
        colour: &[[f32; 4]],
        distance: &[f32],
    ) -> Result<Vec<[f32; 4]>, RenderError> {
        validate(view)?;
        if self.target_format != wgpu::TextureFormat::Rgba32Float {
            return Err(RenderError::Render("apply_to_image needs a renderer built for rgba32float".into()));
        }
        let (width, height) = (view.width, view.height);
        let n = width as usize * height as usize;
        if colour.len() != n || distance.len() != n {
            return Err(RenderError::BadView(format!(
                "{} colour and {} distance pixels for a {width}x{height} view",
                colour.len(),
                distance.len()
            )));
        }
        let device = &gpu.device;
        let limit = device.limits().max_texture_dimension_2d;
        if width > limit || height > limit {
            return Err(RenderError::TooLarge { what: "image", size: [width, height, 1], limit });
        }
        let row_bytes = width * TEXEL_BYTES;
        let padded_row_bytes = row_bytes.next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let extent = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        let ((colour_tex, distance_tex, target_tex, staging), error) = capture_errors(device, || {
            let make = |label: &str, format, usage| {
                device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
            };
            let input = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
            let colour_tex = make("skylut aerial colour", wgpu::TextureFormat::Rgba32Float, input);
            let distance_tex = make("skylut aerial distance", wgpu::TextureFormat::R32Float, input);
            let target_tex = make(
                "skylut aerial target",
                wgpu::TextureFormat::Rgba32Float,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            );
            let write = |texture: &wgpu::Texture, bytes: &[u8], texel: u32| {
                gpu.queue.write_texture(
                    wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
                    bytes,
                    wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(width * texel), rows_per_image: Some(height) },
                    extent,
                );
            };
            write(&colour_tex, bytemuck::cast_slice(colour), TEXEL_BYTES);
            write(&distance_tex, bytemuck::cast_slice(distance), 4);
            let staging = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("skylut aerial readback"),
                size: padded_row_bytes as u64 * height as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            (colour_tex, distance_tex, target_tex, staging)
        });
        if let Some(e) = error {
            return Err(RenderError::Render(e.to_string()));
        }
        let default = wgpu::TextureViewDescriptor::default();
        self.apply(
            device,
            &gpu.queue,
            &colour_tex.create_view(&default),
            &distance_tex.create_view(&default),
            &target_tex.create_view(&default),
            view,
        )?;
        let ((), error) = capture_errors(device, || {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("skylut aerial copy") });
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo { texture: &target_tex, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
                wgpu::TexelCopyBufferInfo {
                    buffer: &staging,
                    layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded_row_bytes), rows_per_image: Some(height) },
                },
                extent,
            );
            gpu.queue.submit([encoder.finish()]);
        });
        if let Some(e) = error {
            return Err(RenderError::Readback(e.to_string()));
        }
        let (sender, receiver) = mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |result| {
            let _ = sender.send(result);
        });
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RenderError::Readback(e.to_string()))?;
        match receiver.try_recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(RenderError::Readback(format!("mapping the staging buffer: {e}"))),
            Err(_) => return Err(RenderError::Readback("staging buffer was not mapped after waiting".into())),
        }
        let mut pixels = vec![[0.0f32; 4]; n];
        {
            let mapped = staging.get_mapped_range(..).map_err(|e| RenderError::Readback(e.to_string()))?;
            let out: &mut [u8] = bytemuck::cast_slice_mut(&mut pixels);
            for (out_row, padded) in out.chunks_exact_mut(row_bytes as usize).zip(mapped.chunks_exact(padded_row_bytes as usize)) {
                out_row.copy_from_slice(&padded[..row_bytes as usize]);
            }
        }
        staging.unmap();
        Ok(pixels)
    }
}

/// Applies aerial perspective headless (creating a device, uploading `luts`, `colour` and
/// `distance`, reading the result back): `view.width × view.height` pixels, row by row from
/// the top; `distance` in metres along each pixel's view ray (≥ 10³⁰ or +∞: sky). For more
/// than one image keep a [`HeadlessGpu`] and an [`AerialRenderer`] and call
/// [`AerialRenderer::apply_to_image`].
pub fn apply_to_image(
    luts: &Luts,
    mode: AerialMode,
    view: &SkyView,
    colour: &[[f32; 4]],
    distance: &[f32],
) -> Result<Vec<[f32; 4]>, RenderError> {
    let gpu = HeadlessGpu::new()?;
    let renderer = AerialRenderer::new(&gpu.device, &gpu.queue, luts, mode, wgpu::TextureFormat::Rgba32Float)?;
    renderer.apply_to_image(&gpu, view, colour, distance)
}

/// The aerial perspective of one pixel's ray, as the pass computes it but in f64 through
/// [`aerial_perspective`]: the viewer entered into the atmosphere like `sky_enter`, the
/// distance reduced by the distance travelled. `None` where the pass passes the colour
/// through (sky, distance ≤ 0 or NaN, outside the fisheye circle, ray missing the
/// atmosphere, point before the entry).
pub fn pixel_aerial_perspective(luts: &Luts, mode: AerialMode, view: &SkyView, x: u32, y: u32, distance: f32) -> Option<AerialPerspective> {
    if !(distance < SKY_DISTANCE && distance > 0.0) {
        return None;
    }
    let dir = pixel_direction(view, x, y)?;
    let a = &luts.atmosphere;
    let v = dir.as_dvec3().normalize();
    let s = view.sun_direction.normalize_or(Vec3::Z).as_dvec3().normalize_or(DVec3::Z);
    let nu = v.dot(s).clamp(-1.0, 1.0);
    let (bottom, top) = (a.bottom_radius, a.top_radius);
    let mut height = (view.height_m as f64).max(0.0);
    let (mut mu, mut mu_s, mut advanced) = (v.z, s.z, 0.0);
    if height > top - bottom {
        let r = bottom + height;
        let disc = (r * mu) * (r * mu) - (r - top) * (r + top);
        if mu >= 0.0 || disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        let t = (-r * mu - root).max(0.0);
        mu_s = ((r * mu_s + t * nu) / top).clamp(-1.0, 1.0);
        mu = (-root / top).clamp(-1.0, 1.0);
        height = top - bottom;
        advanced = t;
    }
    let d = distance as f64 - advanced;
    if !(d > 0.0) {
        return None;
    }
    aerial_perspective(luts, mode, height, mu, mu_s, nu, d).ok()
}

/// The CPU twin of [`apply_to_image`] (f64 inside, through [`aerial_perspective`]).
pub fn apply_cpu(luts: &Luts, mode: AerialMode, view: &SkyView, colour: &[[f32; 4]], distance: &[f32]) -> Vec<[f32; 4]> {
    let mut out = Vec::with_capacity(colour.len());
    for y in 0..view.height {
        for x in 0..view.width {
            let i = (y * view.width + x) as usize;
            let c = colour[i];
            out.push(match pixel_aerial_perspective(luts, mode, view, x, y, distance[i]) {
                None => c,
                Some(ap) => {
                    let e = view.exposure as f64;
                    let rgb: [f64; 3] = std::array::from_fn(|k| ap.transmittance[k] * c[k] as f64 + ap.inscatter[k] * e);
                    [rgb[0] as f32, rgb[1] as f32, rgb[2] as f32, c[3]]
                }
            });
        }
    }
    out
}
