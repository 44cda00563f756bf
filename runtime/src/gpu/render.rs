//! Drawing the sky with wgpu: [`SkyRenderer`] uploads a [`Luts`] as textures and draws the sky
//! radiance, the limb-darkened sun disk and the lit ground into an HDR target the caller owns;
//! [`render_to_image`] does the same headless and reads the image back; [`render_cpu`] is its
//! CPU twin (the same per-pixel function through the CPU API [`Sky`]), used by the tests.
//!
//! The shaders: `runtime/shaders/sky.wgsl` is the WGSL library of the CPU API (read its header for the
//! bind group layout; [`SKY_WGSL`] is it with its dependencies, ready to prepend to your own
//! shader; [`SkyUniforms`] is its binding 0), `runtime/shaders/render_sky.wgsl` the render pass.
//!
//! **Filtering.** Every table lookup is filtered manually with `textureLoad` (linear in μ and
//! quadratic over three r rows in the optical-depth table, trilinear per ν slice then linear
//! between two ν slices, exactly like
//! `Luts`), so no sampler and no `FLOAT32_FILTERABLE` feature are needed and GPU results match
//! the CPU to f32 rounding. There is no hardware-filtered path: skylut always filters manually.
//!
//! **Shader paths.** The runtime builds only the shader paths the baked set supports: the
//! inscatter parameterization (`SKYLUT_LINEAR_MAPPING` of `runtime/shaders/mapping.wgsl`) and whether
//! there is a Mie table (`SKYLUT_HAS_MIE` of `runtime/shaders/sky.wgsl`) are WGSL pipeline-overridable
//! constants fixed when [`SkyRenderer::new`] (and [`crate::AerialRenderer::new`]) build their
//! pipelines from [`Luts::wgsl_constants`] — never per-pixel branches on a uniform. A set baked
//! with Mie disabled has no Mie texture: a 1-texel dummy is bound at binding 3 and the shader
//! never reads it. Pipelines of your own that prepend [`SKY_WGSL`] must pass the same
//! constants (the WGSL defaults suit the default tables). The inscatter table's max view
//! height is a uniform ([`SkyUniforms::max_view_height`]).
//!
//! **Per-frame cost.** The view (orientation quaternion, sun, exposure, projection) is a
//! 64-byte uniform written once per [`SkyRenderer::render`] call, and every pixel computes its
//! own view direction, so the seed paper's trick of re-rotating a dome mesh only when the camera
//! has turned past a threshold buys nothing here. The paper's tessellated dome mesh is
//! provided too ([`SkyDome`], [`SkyRenderer::render_dome`], perspective views): it gives the
//! same image as the fullscreen triangle, for users who want the sky as geometry.
//!
//! **Per pixel** (W m⁻² sr⁻¹ nm⁻¹, times `exposure`): the single-scattered sky radiance
//! ([`Sky::sky_radiance`]); below the horizon the ground, albedo/π · E_sun · T_sun(ground
//! point) · max(μs there, 0) · T(viewer → ground) + the inscatter of the ray to the ground; plus,
//! where the view is within the sun's angular radius and the ray misses the ground,
//! [`Sky::sun_radiance`] times a linear limb-darkening law (u = 0.6) of mean 1 over the disk. A
//! viewer above the atmosphere sees it from outside; rays that miss it are black, the sun disk
//! unattenuated. Alpha is 1, except 0 outside the fisheye circle (whose rgb is 0).

use crate::lut::Luts;
use std::sync::{mpsc, Arc};
use wgpu::util::DeviceExt;
pub use crate::gpu_luts::GpuLuts;

/// glam, re-exported so that users (and the tests) name the same `Quat`/`Vec3` types.
pub use glam;
use glam::Vec3;
/// The CPU parts of a frame (camera, pixel directions, the CPU twin), re-exported here so that
/// `skylut::render::*` names the whole sky pass.
pub use crate::render_cpu::{limb_darkening, render_cpu, view_radiance, LIMB_DARKENING_U};
pub use crate::view::{pixel_direction, Projection, RenderError, SkyView};

/// `sky.wgsl` with its dependencies ([`crate::shaders::compose`]): the WGSL library to prepend
/// to a shader that samples the sky (bind group 0, bindings 0–3; see `runtime/shaders/sky.wgsl`).
pub static SKY_WGSL: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| crate::shaders::compose(&["sky.wgsl"]));

/// The sky render pass: `render_sky.wgsl` (camera of `view.wgsl`) with its dependencies.
pub static RENDER_WGSL: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| crate::shaders::compose(&["render_sky.wgsl"]));

/// Binding 0 of `runtime/shaders/sky.wgsl` (`SkyUniforms`), 112 bytes in WGSL uniform layout.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SkyUniforms {
    pub bottom_radius: f32,
    pub top_radius: f32,
    pub mu_s_min: f32,
    /// The inscatter table's max view height (m): `Luts::planet().max_view_height`.
    pub max_view_height: f32,
    /// optical_depth_mu, optical_depth_r, 0, 0
    pub optical_depth_sizes: [u32; 4],
    /// inscatter_nu, inscatter_mu_s, inscatter_mu, inscatter_r
    pub inscatter_sizes: [u32; 4],
    pub rayleigh_scattering: [f32; 3],
    pub reference_column: f32,
    pub solar_irradiance: [f32; 3],
    pub sun_angular_radius: f32,
    pub ground_albedo: [f32; 3],
    pub mie_g: f32,
    /// 0 Henyey–Greenstein, 1 Cornette–Shanks.
    pub mie_phase_model: u32,
    /// 1 when the tables attenuate sunlight before the scattering point.
    pub sun_attenuation: u32,
    pub _pad: [u32; 2],
    /// The multiple-scattering table's nu, mu_s, mu, r (zeros without one).
    pub multiple_sizes: [u32; 4],
    /// The sky-irradiance table's mu_s, r, 0, 0 (zeros without one).
    pub irradiance_sizes: [u32; 4],
    /// Mie extinction (m⁻¹; zeros without Mie) and, in w, the vertical Mie column c_M (m):
    /// the normalization model's Mie terms (`NormalizationModel::mie_extinction`, `mie_column`).
    pub mie_extinction: [f32; 4],
}

impl SkyUniforms {
    /// The uniforms of a table set (its textures must be uploaded unscaled, as [`Luts`] holds
    /// them).
    pub fn new(luts: &Luts) -> SkyUniforms {
        let a = &luts.atmosphere;
        let s = &luts.sizes;
        let f3 = |v: [f64; 3]| v.map(|x| x as f32);
        SkyUniforms {
            bottom_radius: a.bottom_radius as f32,
            top_radius: a.top_radius as f32,
            mu_s_min: a.mu_s_min() as f32,
            max_view_height: luts.planet().max_view_height as f32,
            optical_depth_sizes: [s.optical_depth_mu, s.optical_depth_r, 0, 0],
            inscatter_sizes: [s.inscatter_nu, s.inscatter_mu_s, s.inscatter_mu, s.inscatter_r],
            rayleigh_scattering: f3(a.rayleigh_scattering),
            reference_column: luts.reference_column() as f32,
            solar_irradiance: f3(a.solar_irradiance),
            sun_angular_radius: a.sun_angular_radius as f32,
            ground_albedo: f3(a.ground_albedo),
            mie_g: a.mie_g as f32,
            mie_phase_model: crate::enums::mie_phase_code(a.mie_phase),
            sun_attenuation: a.sun_attenuation as u32,
            _pad: [0; 2],
            multiple_sizes: luts.multiple.as_ref().map_or([0; 4], |m| [m.sizes.nu, m.sizes.mu_s, m.sizes.mu, m.sizes.r]),
            irradiance_sizes: luts.multiple.as_ref().map_or([0; 4], |m| [m.irradiance_sizes.mu_s, m.irradiance_sizes.r, 0, 0]),
            mie_extinction: {
                let model = luts.normalization_model();
                let e = model.mie_extinction.map(|x| x as f32);
                [e[0], e[1], e[2], model.mie_column as f32]
            },
        }
    }
}

/// Binding 4 of `runtime/shaders/render_sky.wgsl` (`RenderView`), 64 bytes: the camera, sun and image
/// of a [`SkyView`] as the WGSL `pixel_direction` expects them (public for other passes that
/// draw the same views, e.g. the baker's ray march).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct RenderViewUniforms {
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

impl RenderViewUniforms {
    /// The uniform block of `view`.
    pub fn new(view: &SkyView) -> RenderViewUniforms {
        let projection = crate::enums::projection_code(&view.projection);
        let tan_half_fov = match view.projection {
            Projection::Perspective { vertical_fov_rad } => (0.5 * vertical_fov_rad).tan(),
            Projection::Fisheye | Projection::Panorama => 0.0,
        };
        RenderViewUniforms {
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

/// The sky render pipeline and the tables as textures.
pub struct SkyRenderer {
    pipeline: wgpu::RenderPipeline,
    dome_pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    tables: LutTextures,
    target_format: wgpu::TextureFormat,
}

/// Bytes per rgba32float texel.
pub(crate) const TEXEL_BYTES: u32 = 16;

/// Bindings 0–4 of `runtime/shaders/sky.wgsl` and `runtime/shaders/render_sky.wgsl` as [`SkyRenderer`] and
/// [`crate::AerialRenderer`] use them: the shared tables of a [`GpuLuts`] (0–3) and the
/// renderer's own per-frame `RenderView` buffer (4).
pub(crate) struct LutTextures {
    luts: GpuLuts,
    view_buffer: wgpu::Buffer,
}

impl LutTextures {
    /// The tables of `luts` (shared, not copied) and a new view buffer.
    pub(crate) fn with_luts(device: &wgpu::Device, luts: &GpuLuts, label: &str) -> LutTextures {
        let view_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(&format!("{label} view uniforms")),
            size: std::mem::size_of::<RenderViewUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        LutTextures { luts: luts.clone(), view_buffer }
    }

    /// The shared tables.
    pub(crate) fn luts(&self) -> &GpuLuts {
        &self.luts
    }

    /// The layout entries of the tables' bindings and binding 4.
    pub(crate) fn layout_entries() -> [wgpu::BindGroupLayoutEntry; 7] {
        let [a, b, c, d, m, i] = GpuLuts::layout_entries(wgpu::ShaderStages::FRAGMENT);
        [a, b, c, d, m, i, uniform_entry(4, wgpu::ShaderStages::VERTEX_FRAGMENT)]
    }

    /// The bind group entries of the tables' bindings and binding 4.
    pub(crate) fn bind_group_entries(&self) -> [wgpu::BindGroupEntry<'_>; 7] {
        let [a, b, c, d, m, i] = self.luts.bind_group_entries();
        [a, b, c, d, m, i, wgpu::BindGroupEntry { binding: 4, resource: self.view_buffer.as_entire_binding() }]
    }

    /// Writes `view`'s `RenderView` uniform (64 bytes) into binding 4.
    pub(crate) fn write_view(&self, queue: &wgpu::Queue, view: &SkyView) {
        queue.write_buffer(&self.view_buffer, 0, bytemuck::bytes_of(&RenderViewUniforms::new(view)));
    }
}

/// A render pass `label` over `target` alone, cleared to transparent black first.
pub(crate) fn begin_clear_pass<'e>(encoder: &'e mut wgpu::CommandEncoder, label: &str, target: &wgpu::TextureView) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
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
    })
}

/// A fragment-stage, unfilterable float texture binding.
pub(crate) fn texture_entry(binding: u32, view_dimension: wgpu::TextureViewDimension) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture { sample_type: wgpu::TextureSampleType::Float { filterable: false }, view_dimension, multisampled: false },
        count: None,
    }
}

/// A uniform-buffer binding.
pub(crate) fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}

impl SkyRenderer {
    /// Uploads `luts` (rgba32float textures: optical depth RGB + Rayleigh column, Rayleigh and
    /// Mie inscatter unscaled) and builds the pipeline for colour targets of `target_format`
    /// (a renderable float format such as rgba16float or rgba32float). Validation errors come
    /// back as [`RenderError::Pipeline`], never as panics.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        luts: &Luts,
        target_format: wgpu::TextureFormat,
    ) -> Result<SkyRenderer, RenderError> {
        SkyRenderer::with_luts(device, &GpuLuts::new(device, queue, luts)?, target_format)
    }

    /// [`SkyRenderer::new`] over tables already on the GPU (shared, not copied).
    pub fn with_luts(device: &wgpu::Device, luts: &GpuLuts, target_format: wgpu::TextureFormat) -> Result<SkyRenderer, RenderError> {
        let (built, error) = capture_errors(device, || -> Result<_, RenderError> {
            let tables = LutTextures::with_luts(device, luts, "skylut");
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("skylut sky bind group layout"),
                entries: &LutTextures::layout_entries(),
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("skylut sky bind group"),
                layout: &layout,
                entries: &tables.bind_group_entries(),
            });
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("skylut render_sky.wgsl"),
                source: wgpu::ShaderSource::Wgsl(RENDER_WGSL.as_str().into()),
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("skylut sky pipeline layout"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let dome_attributes = [wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 }];
            let dome_buffers = [Some(wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &dome_attributes,
            })];
            // Only the shader paths this set supports (module docs, "Shader paths").
            let constants = luts.wgsl_constants();
            let make_pipeline = |label: &str, vs: &str, fs: &str, buffers: &[Option<wgpu::VertexBufferLayout>]| {
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(label),
                    layout: Some(&pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some(vs),
                        compilation_options: wgpu::PipelineCompilationOptions::default(),
                        buffers,
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: None,
                    multisample: wgpu::MultisampleState::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some(fs),
                        compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                        targets: &[Some(wgpu::ColorTargetState {
                            format: target_format,
                            blend: None,
                            write_mask: wgpu::ColorWrites::ALL,
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            };
            let pipeline = make_pipeline("skylut sky pipeline", "vs_fullscreen", "fs_sky", &[]);
            let dome_pipeline = make_pipeline("skylut dome pipeline", "vs_dome", "fs_dome", &dome_buffers);
            Ok((pipeline, dome_pipeline, bind_group, tables))
        });
        if let Some(e) = error {
            return Err(RenderError::Pipeline(e.to_string()));
        }
        let (pipeline, dome_pipeline, bind_group, tables) = built?;
        Ok(SkyRenderer { pipeline, dome_pipeline, bind_group, tables, target_format })
    }

    /// The colour format the pipeline was built for.
    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.target_format
    }

    /// The tables it samples (clone it to share them with other passes).
    pub fn gpu_luts(&self) -> &GpuLuts {
        self.tables.luts()
    }

    /// Draws `view` into `target` (a `view.width × view.height` view of a texture of
    /// [`SkyRenderer::target_format`] with `RENDER_ATTACHMENT` usage), overwriting it. One
    /// 64-byte uniform write, one render pass with one fullscreen triangle, one submit. Errors
    /// caught in error scopes (e.g. a target of another format) are returned.
    pub fn render(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        view: &SkyView,
    ) -> Result<(), RenderError> {
        self.draw(device, queue, target, view, None)
    }

    /// [`SkyRenderer::render`] with the seed paper's dome mesh instead of the fullscreen
    /// triangle (perspective views only; the image is the same, see [`SkyDome`]). Useful to
    /// draw the sky as geometry, e.g. behind scenery in a pass of your own.
    pub fn render_dome(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        view: &SkyView,
        dome: &SkyDome,
    ) -> Result<(), RenderError> {
        if !matches!(view.projection, Projection::Perspective { .. }) {
            return Err(RenderError::BadView("the dome mesh draws perspective views only".into()));
        }
        self.draw(device, queue, target, view, Some(dome))
    }

    fn draw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        view: &SkyView,
        dome: Option<&SkyDome>,
    ) -> Result<(), RenderError> {
        view.validate()?;
        let ((), error) = capture_errors(device, || {
            self.tables.write_view(queue, view);
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("skylut sky") });
            {
                let mut pass = begin_clear_pass(&mut encoder, "skylut sky pass", target);
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_viewport(0.0, 0.0, view.width as f32, view.height as f32, 0.0, 1.0);
                match dome {
                    None => {
                        pass.set_pipeline(&self.pipeline);
                        pass.draw(0..3, 0..1);
                    }
                    Some(dome) => {
                        pass.set_pipeline(&self.dome_pipeline);
                        pass.set_vertex_buffer(0, dome.vertices.slice(..));
                        pass.set_index_buffer(dome.indices.slice(..), wgpu::IndexFormat::Uint32);
                        pass.draw_indexed(0..dome.index_count, 0, 0..1);
                    }
                }
            }
            queue.submit([encoder.finish()]);
        });
        match error {
            Some(e) => Err(RenderError::Render(e.to_string())),
            None => Ok(()),
        }
    }
}

/// The seed paper's sky dome: a UV sphere of unit ENU directions (`rings` zenith bands ×
/// `segments` azimuth slices, both poles included, the ground half too), drawn around a
/// rotation-only perspective camera. The view direction is interpolated perspective-correctly
/// over each planar triangle, so its normalized value at a pixel is exactly that pixel's ray
/// direction: the tessellation does not change the image (any rings ≥ 2, segments ≥ 3), and the
/// paper's re-rotation of the dome past a threshold is not needed either — the camera rotation
/// is the per-frame uniform.
pub struct SkyDome {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

impl SkyDome {
    /// Builds the mesh buffers (rings clamped to ≥ 2, segments to ≥ 3).
    pub fn new(device: &wgpu::Device, rings: u32, segments: u32) -> SkyDome {
        let (vertices, indices) = dome_mesh(rings, segments);
        SkyDome {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("skylut dome vertices"),
                contents: bytemuck::cast_slice(&vertices),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("skylut dome indices"),
                contents: bytemuck::cast_slice(&indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            index_count: indices.len() as u32,
        }
    }
}

/// The dome's vertices (unit ENU directions) and triangle indices.
pub fn dome_mesh(rings: u32, segments: u32) -> (Vec<[f32; 3]>, Vec<u32>) {
    let (rings, segments) = (rings.max(2), segments.max(3));
    let mut vertices = Vec::with_capacity(((rings + 1) * (segments + 1)) as usize);
    for i in 0..=rings {
        let zenith = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..=segments {
            let azimuth = 2.0 * std::f64::consts::PI * j as f64 / segments as f64;
            vertices.push([
                (zenith.sin() * azimuth.sin()) as f32,
                (zenith.sin() * azimuth.cos()) as f32,
                zenith.cos() as f32,
            ]);
        }
    }
    let mut indices = Vec::with_capacity((rings * segments * 6) as usize);
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (i * row + j, i * row + j + 1, (i + 1) * row + j, (i + 1) * row + j + 1);
            indices.extend_from_slice(&[a, c, b, b, c, d]);
        }
    }
    (vertices, indices)
}

/// A headless device: a real GPU if wgpu finds one, else a software adapter (lavapipe,
/// "llvmpipe"); the adapter's full limits, no optional features; errors that escape an error
/// scope are printed to stderr instead of panicking. The baker's `Gpu::new` opens its device
/// through it.
pub struct HeadlessGpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
}

impl HeadlessGpu {
    /// Opens the device (blocking). `WGPU_BACKEND` narrows the backends.
    pub fn new() -> Result<HeadlessGpu, RenderError> {
        HeadlessGpu::with_label("skylut render")
    }

    /// [`HeadlessGpu::new`] with the device labelled `label`.
    pub fn with_label(label: &str) -> Result<HeadlessGpu, RenderError> {
        let mut instance_desc = wgpu::InstanceDescriptor::new_without_display_handle();
        instance_desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
        let instance = wgpu::Instance::new(instance_desc);
        let mut attempts = Vec::new();
        let mut adapter = None;
        for force_fallback_adapter in [false, true] {
            let options = wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter,
                compatible_surface: None,
                apply_limit_buckets: false,
            };
            match pollster::block_on(instance.request_adapter(&options)) {
                Ok(found) => {
                    adapter = Some(found);
                    break;
                }
                Err(e) => attempts.push(format!("force_fallback_adapter={force_fallback_adapter}: {e}")),
            }
        }
        let adapter = adapter.ok_or_else(|| RenderError::NoAdapter(attempts.join("; ")))?;
        let adapter_info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some(label),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| RenderError::Device { adapter: adapter_info.name.clone(), reason: e.to_string() })?;
        device.on_uncaptured_error(Arc::new(|e: wgpu::Error| eprintln!("wgpu: uncaptured error: {e}")));
        Ok(HeadlessGpu { device, queue, adapter_info })
    }

    /// e.g. `"llvmpipe (LLVM 15.0.6, 256 bits) [Vulkan, Cpu]"`.
    pub fn describe(&self) -> String {
        let info = &self.adapter_info;
        format!("{} [{:?}, {:?}]", info.name, info.backend, info.device_type)
    }

    /// Renders `view` into an rgba32float texture and reads it back: `width × height` pixels,
    /// row by row from the top, radiance × exposure in rgb, alpha 1 (0 outside a fisheye).
    pub fn render_to_image(&self, renderer: &SkyRenderer, view: &SkyView) -> Result<Vec<[f32; 4]>, RenderError> {
        self.read_back(renderer, view, None)
    }

    /// [`HeadlessGpu::render_to_image`] drawn with the dome mesh (perspective views only).
    pub fn render_dome_to_image(&self, renderer: &SkyRenderer, view: &SkyView, dome: &SkyDome) -> Result<Vec<[f32; 4]>, RenderError> {
        self.read_back(renderer, view, Some(dome))
    }

    fn read_back(&self, renderer: &SkyRenderer, view: &SkyView, dome: Option<&SkyDome>) -> Result<Vec<[f32; 4]>, RenderError> {
        view.validate()?;
        if renderer.target_format() != wgpu::TextureFormat::Rgba32Float {
            return Err(RenderError::Render("render_to_image needs a renderer built for rgba32float".into()));
        }
        let device = &self.device;
        let (width, height) = (view.width, view.height);
        Readback::check_size(device, width, height)?;
        let ((texture, readback), error) = capture_errors(device, || {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("skylut render target"),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba32Float,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            (texture, Readback::new(device, width, height, "skylut render"))
        });
        if let Some(e) = error {
            return Err(RenderError::Render(e.to_string()));
        }
        let target = texture.create_view(&wgpu::TextureViewDescriptor::default());
        match dome {
            None => renderer.render(device, &self.queue, &target, view)?,
            Some(dome) => renderer.render_dome(device, &self.queue, &target, view, dome)?,
        }
        readback.read(device, &self.queue, &texture)
    }
}

/// Reading an rgba32float `width × height` texture back through a staging buffer with rows
/// padded to `COPY_BYTES_PER_ROW_ALIGNMENT`.
pub struct Readback {
    staging: wgpu::Buffer,
    width: u32,
    height: u32,
    label: &'static str,
}

impl Readback {
    /// An image of `width × height` must fit the device's 2D texture limit.
    pub fn check_size(device: &wgpu::Device, width: u32, height: u32) -> Result<(), RenderError> {
        let limit = device.limits().max_texture_dimension_2d;
        if width > limit || height > limit {
            return Err(RenderError::TooLarge { what: "image", size: [width, height, 1], limit });
        }
        Ok(())
    }

    fn row_bytes(&self) -> (u32, u32) {
        let row_bytes = self.width * TEXEL_BYTES;
        (row_bytes, row_bytes.next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT))
    }

    /// Creates the staging buffer (`"{label} readback"`). Opens no error scope: call it inside
    /// the caller's [`capture_errors`].
    pub fn new(device: &wgpu::Device, width: u32, height: u32, label: &'static str) -> Readback {
        let padded_row_bytes = (width * TEXEL_BYTES).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(&format!("{label} readback")),
            size: padded_row_bytes as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Readback { staging, width, height, label }
    }

    /// Copies `texture` (rgba32float, `COPY_SRC`, the readback's size) into the staging
    /// buffer, waits and returns its pixels row by row from the top; every failure is
    /// [`RenderError::Readback`].
    pub fn read(&self, device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture) -> Result<Vec<[f32; 4]>, RenderError> {
        let (width, height, staging) = (self.width, self.height, &self.staging);
        let (row_bytes, padded_row_bytes) = self.row_bytes();
        let ((), error) = capture_errors(device, || {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(&format!("{} copy", self.label)) });
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
                wgpu::TexelCopyBufferInfo {
                    buffer: staging,
                    layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded_row_bytes), rows_per_image: Some(height) },
                },
                wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            );
            queue.submit([encoder.finish()]);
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
        let mut pixels = vec![[0.0f32; 4]; width as usize * height as usize];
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

/// Renders `view` headless (creating a device, uploading `luts`, drawing into an rgba32float
/// texture and reading it back): `width × height` pixels, row by row from the top. For more
/// than one image, keep a [`HeadlessGpu`] and a [`SkyRenderer`] and call
/// [`HeadlessGpu::render_to_image`].
pub fn render_to_image(luts: &Luts, view: &SkyView) -> Result<Vec<[f32; 4]>, RenderError> {
    let gpu = HeadlessGpu::new()?;
    let renderer = SkyRenderer::new(&gpu.device, &gpu.queue, luts, wgpu::TextureFormat::Rgba32Float)?;
    gpu.render_to_image(&renderer, view)
}

/// Runs `f` inside validation, internal and out-of-memory error scopes; returns its value and
/// the first error caught. Scopes are thread-local and popped in reverse order of pushing;
/// popping gives a future that is ready at once on native backends. (The baker uses it too.)
pub fn capture_errors<T>(device: &wgpu::Device, f: impl FnOnce() -> T) -> (T, Option<wgpu::Error>) {
    let out_of_memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let internal = device.push_error_scope(wgpu::ErrorFilter::Internal);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let value = f();
    let validation = pollster::block_on(validation.pop());
    let internal = pollster::block_on(internal.pop());
    let out_of_memory = pollster::block_on(out_of_memory.pop());
    (value, validation.or(internal).or(out_of_memory))
}


#[cfg(test)]
mod layout_tests {
    use super::*;
    use crate::shaders::assert_layout;
    use std::mem::{offset_of, size_of};

    #[test]
    fn sky_uniforms_match_sky_wgsl() {
        type S = SkyUniforms;
        let pad = offset_of!(S, _pad);
        assert_layout(
            "sky.wgsl",
            "SkyUniforms",
            size_of::<S>(),
            &[
                ("planet", offset_of!(S, bottom_radius)),
                ("sizes", offset_of!(S, optical_depth_sizes)),
                ("rayleigh_scattering", offset_of!(S, rayleigh_scattering)),
                ("reference_column", offset_of!(S, reference_column)),
                ("solar_irradiance", offset_of!(S, solar_irradiance)),
                ("sun_angular_radius", offset_of!(S, sun_angular_radius)),
                ("ground_albedo", offset_of!(S, ground_albedo)),
                ("mie_g", offset_of!(S, mie_g)),
                ("mie_phase_model", offset_of!(S, mie_phase_model)),
                ("sun_attenuation", offset_of!(S, sun_attenuation)),
                ("_pad0", pad),
                ("_pad1", pad + 4),
                ("multiple_sizes", offset_of!(S, multiple_sizes)),
                ("irradiance_sizes", offset_of!(S, irradiance_sizes)),
                ("mie_extinction", offset_of!(S, mie_extinction)),
            ],
        );
    }

    #[test]
    fn render_view_uniforms_match_view_wgsl() {
        type V = RenderViewUniforms;
        let pad = offset_of!(V, _pad);
        assert_layout(
            "render_sky.wgsl",
            "RenderView",
            size_of::<V>(),
            &[
                ("orientation", offset_of!(V, orientation)),
                ("sun_direction", offset_of!(V, sun_direction)),
                ("exposure", offset_of!(V, exposure)),
                ("height_m", offset_of!(V, height_m)),
                ("tan_half_fov", offset_of!(V, tan_half_fov)),
                ("width", offset_of!(V, width)),
                ("height", offset_of!(V, height)),
                ("projection", offset_of!(V, projection)),
                ("_pad0", pad),
                ("_pad1", pad + 4),
                ("_pad2", pad + 8),
            ],
        );
    }
}
