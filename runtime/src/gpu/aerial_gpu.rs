//! Aerial perspective as a GPU pass over a colour + distance texture: the GPU twin of
//! [`crate::aerial`]. [`AerialRenderer::apply`] reads, per pixel, the scene colour L₀ and the
//! distance S to the scene point and writes `T·L₀ + L_in·exposure`, where T and L_in are those
//! of [`aerial_perspective`] for the pixel's view ray in the chosen [`AerialMode`], the view
//! direction of each pixel being the sky renderer's ([`crate::render::pixel_direction`], the
//! same `pixel_direction` of `runtime/shaders/render_sky.wgsl`) for the same [`SkyView`].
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
//! **Shaders.** `runtime/shaders/aerial.wgsl` is the WGSL library (the three modes,
//! `aerial_perspective(mode, …)`; [`AERIAL_WGSL`] with its dependencies; bind group 0
//! bindings 0–3 of `sky.wgsl` plus binding 5, [`AerialUniforms`]); `runtime/shaders/aerial_pass.wgsl`
//! the pass (bindings 0–4 of the sky renderer's group 0 + 5; group 1: colour, distance). The
//! mode is a pipeline-override constant, so each renderer compiles one mode only.
//!
//! [`aerial_perspective`]: crate::aerial::aerial_perspective

use crate::aerial::{aerial_perspective, smallest_scale_height, vertical_column, AerialMode, AerialPerspective};
use crate::aerial_froxel::{FroxelConfig, FROXEL_STEPS_PER_SLICE};
use crate::atmosphere::{AtmosphereUniforms, DensityProfile};
use crate::lut::Luts;
use crate::render::{begin_clear_pass, capture_errors, pixel_direction, uniform_entry, texture_entry, GpuLuts, HeadlessGpu, LutTextures, Readback, RenderError, SkyView, TEXEL_BYTES};
use glam::{DVec3, Vec3};
use wgpu::util::DeviceExt;

/// `aerial.wgsl` with its dependencies ([`crate::shaders::compose`]): the WGSL library to
/// prepend to a shader that computes aerial perspective (group 0, bindings 0–3 and 5).
pub static AERIAL_WGSL: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| crate::shaders::compose(&["aerial.wgsl"]));

/// The pass: `aerial_pass.wgsl` (with `view.wgsl` and `render_sky.wgsl` for the camera and the
/// `render_view` binding) and its dependencies.
pub static AERIAL_PASS_WGSL: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| crate::shaders::compose(&["aerial_pass.wgsl"]));

/// The froxel method's pass: `aerial_froxel_pass.wgsl` and its dependencies.
pub static AERIAL_FROXEL_PASS_WGSL: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| crate::shaders::compose(&["aerial_froxel_pass.wgsl"]));

pub use crate::aerial::SKY_DISTANCE;

/// The code of a mode in `aerial.wgsl` (`AERIAL_PAPER`, `AERIAL_EXPONENTIAL`, `AERIAL_LUT` of
/// the generated `enums.wgsl`).
pub fn wgsl_mode(mode: AerialMode) -> u32 {
    crate::enums::aerial_mode_code(mode)
}

/// Binding 5 of `runtime/shaders/aerial.wgsl` (`AerialParams`), 320 bytes in WGSL uniform layout.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct AerialUniforms {
    /// `Atmosphere` of atmosphere.wgsl.
    pub atmosphere: AtmosphereUniforms,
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
        let kind = |p: &DensityProfile, on: bool| {
            let parameters = match (on, p) {
                (true, DensityProfile::Exponential { scale_height }) => [*scale_height as f32, 0.0, 0.0, 0.0],
                (true, DensityProfile::Tent { bottom, peak, top }) => [*bottom as f32, *peak as f32, *top as f32, 0.0],
                _ => [0.0; 4],
            };
            (crate::enums::density_code(on.then_some(p)), parameters)
        };
        let kinds = [kind(&a.rayleigh_density, true), kind(&a.mie_density, a.mie_enabled), kind(&a.absorption_density, a.ozone_enabled)];
        AerialUniforms {
            atmosphere: AtmosphereUniforms::new(a),
            profile_kinds: [kinds[0].0, kinds[1].0, kinds[2].0, 0],
            profiles: [kinds[0].1, kinds[1].1, kinds[2].1],
            columns: [vertical_column(luts) as f32, smallest_scale_height(luts) as f32, 0.0, 0.0],
        }
    }
}

/// Binding 6 of `runtime/shaders/aerial_froxel.wgsl` (`FroxelParams`), 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FroxelUniforms {
    /// Columns x, y, slices z, march segments per slice interval.
    pub size: [u32; 4],
    /// The last slice's distance (m).
    pub max_distance: f32,
    pub _pad: [f32; 3],
}

impl FroxelUniforms {
    pub fn new(config: &FroxelConfig) -> FroxelUniforms {
        let [x, y, z] = config.size;
        FroxelUniforms { size: [x, y, z, FROXEL_STEPS_PER_SLICE], max_distance: config.max_distance_m, _pad: [0.0; 3] }
    }
}

/// How an [`AerialRenderer`] gets each pixel's segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AerialMethod {
    /// Per pixel, one of the [`AerialMode`]s (what [`crate::aerial::aerial_perspective`] computes).
    PerPixel(AerialMode),
    /// Per apply, a froxel volume ([`crate::aerial_froxel`]) filled by a compute pass for the
    /// view; per pixel three trilinear fetches.
    Froxels(FroxelConfig),
}

impl From<AerialMode> for AerialMethod {
    fn from(mode: AerialMode) -> AerialMethod {
        AerialMethod::PerPixel(mode)
    }
}

impl std::fmt::Display for AerialMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AerialMethod::PerPixel(mode) => write!(f, "{mode}"),
            AerialMethod::Froxels(c) => write!(f, "froxels {}x{}x{} to {} m", c.size[0], c.size[1], c.size[2], c.max_distance_m),
        }
    }
}

/// The froxel method's volume and the compute pass that fills it.
struct FroxelPass {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    config: FroxelConfig,
    // Kept alive for the bind groups.
    _texture: wgpu::Texture,
    _buffer: wgpu::Buffer,
}

/// The volume's format: filterable (hardware trilinear) and writable from a compute pass; the
/// CPU twin rounds its texels the same way.
const FROXEL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The aerial-perspective pipeline and the tables as textures.
pub struct AerialRenderer {
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    inputs_layout: wgpu::BindGroupLayout,
    tables: LutTextures,
    method: AerialMethod,
    froxels: Option<FroxelPass>,
    target_format: wgpu::TextureFormat,
    // Kept alive for the bind group.
    _aerial_buffer: wgpu::Buffer,
}

impl AerialRenderer {
    /// Uploads `luts` (like [`crate::SkyRenderer::new`]) and builds the pass for `mode` and
    /// colour targets of `target_format` (a renderable float format such as rgba16float or
    /// rgba32float). Validation errors come back as [`RenderError::Pipeline`].
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        luts: &Luts,
        method: impl Into<AerialMethod>,
        target_format: wgpu::TextureFormat,
    ) -> Result<AerialRenderer, RenderError> {
        AerialRenderer::with_luts(device, &GpuLuts::new(device, queue, luts)?, luts, method, target_format)
    }

    /// [`AerialRenderer::new`] over tables already on the GPU (shared, not copied); `luts` is
    /// the same set on the CPU (for the aerial uniforms: scale heights, column). `method` is an
    /// [`AerialMode`] (per pixel) or [`AerialMethod::Froxels`]; a froxel config that fails
    /// [`FroxelConfig::validate`] at the device's 3D limit is [`RenderError::BadView`].
    pub fn with_luts(
        device: &wgpu::Device,
        gpu_luts: &GpuLuts,
        luts: &Luts,
        method: impl Into<AerialMethod>,
        target_format: wgpu::TextureFormat,
    ) -> Result<AerialRenderer, RenderError> {
        let method = method.into();
        if let AerialMethod::Froxels(config) = method {
            config.validate(device.limits().max_texture_dimension_3d).map_err(RenderError::BadView)?;
        }
        let (built, error) = capture_errors(device, || -> Result<_, RenderError> {
            let tables = LutTextures::with_luts(device, gpu_luts, "skylut aerial");
            let aerial_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("skylut aerial uniforms"),
                contents: bytemuck::bytes_of(&AerialUniforms::new(luts)),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let froxel_parts = match method {
                AerialMethod::Froxels(config) => Some(froxel_parts(device, &tables, &aerial_buffer, &config)),
                AerialMethod::PerPixel(_) => None,
            };
            let mut layout_entries = [LutTextures::layout_entries().as_slice(), &[uniform_entry(5, wgpu::ShaderStages::FRAGMENT)]].concat();
            if froxel_parts.is_some() {
                layout_entries.extend(froxel_fragment_layout());
            }
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("skylut aerial bind group layout"),
                entries: &layout_entries,
            });
            let inputs_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("skylut aerial inputs layout"),
                entries: &[texture_entry(0, wgpu::TextureViewDimension::D2), texture_entry(1, wgpu::TextureViewDimension::D2)],
            });
            let mut entries = [
                tables.bind_group_entries().as_slice(),
                &[wgpu::BindGroupEntry { binding: 5, resource: aerial_buffer.as_entire_binding() }],
            ]
            .concat();
            if let Some(parts) = &froxel_parts {
                entries.extend([
                    wgpu::BindGroupEntry { binding: 6, resource: parts.buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 7, resource: wgpu::BindingResource::TextureView(&parts.view) },
                    wgpu::BindGroupEntry { binding: 8, resource: wgpu::BindingResource::Sampler(&parts.sampler) },
                ]);
            }
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("skylut aerial bind group"),
                layout: &layout,
                entries: &entries,
            });
            let (wgsl, fs) = match method {
                AerialMethod::PerPixel(_) => (AERIAL_PASS_WGSL.as_str(), "fs_aerial"),
                AerialMethod::Froxels(_) => (AERIAL_FROXEL_PASS_WGSL.as_str(), "fs_aerial_froxel"),
            };
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("skylut aerial pass"),
                source: wgpu::ShaderSource::Wgsl(wgsl.into()),
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("skylut aerial pipeline layout"),
                bind_group_layouts: &[Some(&layout), Some(&inputs_layout)],
                immediate_size: 0,
            });
            // The aerial mode and the shader paths the baked set supports (see crate::render).
            let mode = match method {
                AerialMethod::PerPixel(mode) => mode,
                AerialMethod::Froxels(_) => AerialMode::Lut, // unused by fs_aerial_froxel
            };
            let mut constants = vec![("AERIAL_MODE", wgsl_mode(mode) as f64)];
            constants.extend(gpu_luts.wgsl_constants());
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
                    entry_point: Some(fs),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                    targets: &[Some(wgpu::ColorTargetState { format: target_format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
                }),
                multiview_mask: None,
                cache: None,
            });
            let froxels = froxel_parts.map(|parts| {
                let compute_constants = gpu_luts.wgsl_constants();
                let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("skylut aerial froxel fill"),
                    layout: Some(&parts.pipeline_layout),
                    module: &module,
                    entry_point: Some("fill_froxels"),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &compute_constants, ..Default::default() },
                    cache: None,
                });
                FroxelPass { pipeline, bind_group: parts.compute_group, config: parts.config, _texture: parts.texture, _buffer: parts.buffer }
            });
            Ok((pipeline, bind_group, inputs_layout, tables, aerial_buffer, froxels))
        });
        if let Some(e) = error {
            return Err(RenderError::Pipeline(e.to_string()));
        }
        let (pipeline, bind_group, inputs_layout, tables, aerial_buffer, froxels) = built?;
        Ok(AerialRenderer { pipeline, bind_group, inputs_layout, tables, method, froxels, target_format, _aerial_buffer: aerial_buffer })
    }

    /// The method the pipeline was built for.
    pub fn mode(&self) -> AerialMethod {
        self.method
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
        view.validate()?;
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
            self.tables.write_view(queue, view);
            let inputs = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("skylut aerial inputs"),
                layout: &self.inputs_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(colour) },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(distance) },
                ],
            });
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("skylut aerial") });
            if let Some(f) = &self.froxels {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("skylut aerial froxel fill"), timestamp_writes: None });
                pass.set_pipeline(&f.pipeline);
                pass.set_bind_group(0, &f.bind_group, &[]);
                pass.dispatch_workgroups(f.config.size[0].div_ceil(8), f.config.size[1].div_ceil(8), 1);
            }
            {
                let mut pass = begin_clear_pass(&mut encoder, "skylut aerial pass", target);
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
        view.validate()?;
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
        Readback::check_size(device, width, height)?;
        let extent = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        let ((colour_tex, distance_tex, target_tex, readback), error) = capture_errors(device, || {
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
            (colour_tex, distance_tex, target_tex, Readback::new(device, width, height, "skylut aerial"))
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
        readback.read(device, &gpu.queue, &target_tex)
    }
}

/// The froxel method's resources built before the pipelines.
struct FroxelParts {
    config: FroxelConfig,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    sampler: wgpu::Sampler,
    buffer: wgpu::Buffer,
    compute_group: wgpu::BindGroup,
    pipeline_layout: wgpu::PipelineLayout,
}

/// Bindings 6 (params), 7 (volume), 8 (sampler) of the froxel fragment shader.
fn froxel_fragment_layout() -> [wgpu::BindGroupLayoutEntry; 3] {
    [
        uniform_entry(6, wgpu::ShaderStages::FRAGMENT),
        wgpu::BindGroupLayoutEntry {
            binding: 7,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D3,
                multisampled: false,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: 8,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
    ]
}

/// The volume, its sampler and parameters, and the fill pass's bind group and layout (the
/// tables, the view at binding 4, the aerial uniforms at 5, the params at 6, the volume
/// written at 9; all compute-visible).
fn froxel_parts(device: &wgpu::Device, tables: &LutTextures, aerial_buffer: &wgpu::Buffer, config: &FroxelConfig) -> FroxelParts {
    let [w, h, d] = config.size;
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("skylut aerial froxel volume"),
        // Each row: w Rayleigh froxels, w Mie froxels, w transmittances.
        size: wgpu::Extent3d { width: 3 * w, height: h, depth_or_array_layers: d },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D3,
        format: FROXEL_FORMAT,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("skylut aerial froxel sampler"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("skylut aerial froxel params"),
        contents: bytemuck::bytes_of(&FroxelUniforms::new(config)),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let compute = wgpu::ShaderStages::COMPUTE;
    let mut layout_entries = GpuLuts::layout_entries(compute).to_vec();
    layout_entries.extend([
        uniform_entry(4, compute),
        uniform_entry(5, compute),
        uniform_entry(6, compute),
        wgpu::BindGroupLayoutEntry {
            binding: 9,
            visibility: compute,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format: FROXEL_FORMAT,
                view_dimension: wgpu::TextureViewDimension::D3,
            },
            count: None,
        },
    ]);
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("skylut aerial froxel fill layout"), entries: &layout_entries });
    let mut entries = tables.bind_group_entries().to_vec();
    entries.extend([
        wgpu::BindGroupEntry { binding: 5, resource: aerial_buffer.as_entire_binding() },
        wgpu::BindGroupEntry { binding: 6, resource: buffer.as_entire_binding() },
        wgpu::BindGroupEntry { binding: 9, resource: wgpu::BindingResource::TextureView(&view) },
    ]);
    let compute_group = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("skylut aerial froxel fill bind group"), layout: &layout, entries: &entries });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("skylut aerial froxel fill pipeline layout"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    FroxelParts { config: *config, texture, view, sampler, buffer, compute_group, pipeline_layout }
}

/// Applies aerial perspective headless (creating a device, uploading `luts`, `colour` and
/// `distance`, reading the result back): `view.width × view.height` pixels, row by row from
/// the top; `distance` in metres along each pixel's view ray (≥ 10³⁰ or +∞: sky). For more
/// than one image keep a [`HeadlessGpu`] and an [`AerialRenderer`] and call
/// [`AerialRenderer::apply_to_image`].
pub fn apply_to_image(
    luts: &Luts,
    mode: impl Into<AerialMethod>,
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

#[cfg(test)]
mod layout_tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    #[test]
    fn aerial_uniforms_match_aerial_wgsl() {
        type U = AerialUniforms;
        let p = offset_of!(U, profiles);
        crate::shaders::assert_layout(
            "aerial.wgsl",
            "AerialParams",
            size_of::<U>(),
            &[
                ("atmosphere", offset_of!(U, atmosphere)),
                ("profile_kinds", offset_of!(U, profile_kinds)),
                ("rayleigh_profile", p),
                ("mie_profile", p + 16),
                ("ozone_profile", p + 32),
                ("columns", offset_of!(U, columns)),
            ],
        );
    }

    #[test]
    fn froxel_uniforms_match_aerial_froxel_wgsl() {
        type U = FroxelUniforms;
        let pad = offset_of!(U, _pad);
        crate::shaders::assert_layout(
            "aerial_froxel.wgsl",
            "FroxelParams",
            size_of::<U>(),
            &[
                ("size", offset_of!(U, size)),
                ("max_distance", offset_of!(U, max_distance)),
                ("_pad0", pad),
                ("_pad1", pad + 4),
                ("_pad2", pad + 8),
            ],
        );
    }
}
