//! Headless wgpu compute for the LUT bakes.
//!
//! The whole GPU path is one linear story, in the style of wgpu's
//! `hello_compute` example:
//!
//! 1. [`Gpu::new`] picks an adapter (a real GPU if there is one, otherwise a
//!    software one such as Mesa's lavapipe, "llvmpipe") and opens a device.
//! 2. [`Gpu::run_compute`] compiles a WGSL shader, binds a uniform buffer and
//!    some `rgba32float` 3D storage textures, dispatches one compute pass and
//!    reads the textures back into tightly packed `Vec<[f32; 4]>`s.
//!
//! Every wgpu validation, internal and out-of-memory error raised on the way
//! is caught in an error scope and returned as a [`GpuError`]; nothing here
//! panics on a bad shader.

use skylut::render::capture_errors;
use std::sync::mpsc;

use wgpu::util::DeviceExt;

/// A wgpu device chosen for baking.
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    /// The bake chains' compute pipelines built on this device so far, by module, entry
    /// point, constants and binding kinds ([`super::graph::Chain::run`]): a pass repeated in
    /// one bake (every order of the multiple scattering runs the same four) or in a later bake
    /// on the same device is compiled once.
    pub(crate) pipelines: std::sync::Mutex<std::collections::HashMap<String, wgpu::ComputePipeline>>,
}

/// Everything that can go wrong between asking for an adapter and holding the
/// read-back texels.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found (wgpu tried: {0})")]
    NoAdapter(String),
    #[error("cannot open GPU device on {adapter}: {reason}")]
    Device { adapter: String, reason: String },
    #[error("GPU shader/pipeline error: {0}")]
    Pipeline(String),
    #[error("GPU readback failed: {0}")]
    Readback(String),
    #[error("texture of {width}x{height}x{depth} exceeds the adapter's limit of {limit}")]
    TooLarge {
        width: u32,
        height: u32,
        depth: u32,
        limit: u32,
    },
}

/// Format of every output texture: four `f32`s per texel.
const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
/// Bytes per `rgba32float` texel.
const TEXEL_BYTES: u32 = 16;
/// Workgroup size the shaders declare: `@workgroup_size(8, 8, 1)`.
const WORKGROUP: [u32; 2] = [8, 8];
/// Upper bound for one staging (readback) buffer. Bigger outputs are read back
/// in slabs of whole z-slices, so memory use stays bounded.
pub(crate) const MAX_STAGING_BYTES: u64 = 256 << 20;

impl Gpu {
    /// Opens a device for baking. Blocking.
    ///
    /// Uses all backends wgpu was built with (Vulkan on Linux; the environment
    /// variable `WGPU_BACKEND`, e.g. `vulkan`, narrows that) and prefers a
    /// high-performance adapter. If no ordinary adapter is found it asks again
    /// with `force_fallback_adapter: true`, which accepts a software adapter
    /// (lavapipe / "llvmpipe") when that is all there is.
    ///
    /// The device is opened with the adapter's full limits (big 3D textures and
    /// big readback buffers need them) and no optional features. Errors that
    /// escape an error scope are printed to stderr instead of panicking.
    ///
    /// The device is the runtime's [`skylut::render::HeadlessGpu`] (labelled
    /// `skylut-baker`); its errors map to [`GpuError::NoAdapter`] and
    /// [`GpuError::Device`] with the same messages.
    pub fn new() -> Result<Gpu, GpuError> {
        // The runtime's headless device does exactly this; only the label differs.
        let gpu = skylut::render::HeadlessGpu::with_label("skylut-baker").map_err(|e| match e {
            skylut::RenderError::NoAdapter(attempts) => GpuError::NoAdapter(attempts),
            skylut::RenderError::Device { adapter, reason } => GpuError::Device { adapter, reason },
            other => GpuError::Device { adapter: "(unknown)".into(), reason: other.to_string() },
        })?;
        let skylut::render::HeadlessGpu { device, queue, adapter_info } = gpu;
        Ok(Gpu {
            device,
            queue,
            adapter_info,
            pipelines: Default::default(),
        })
    }

    /// One-line description of the adapter: name, backend and device type,
    /// e.g. `"llvmpipe (LLVM 15.0.6, 256 bits) [Vulkan, Cpu]"`.
    pub fn describe(&self) -> String {
        let info = &self.adapter_info;
        format!("{} [{:?}, {:?}]", info.name, info.backend, info.device_type)
    }

    /// Runs one compute pass and reads back its outputs. Blocking.
    ///
    /// * `wgsl`: the full shader source; `entry`: the entry point's name.
    /// * Bindings of group 0, in this order:
    ///   - `@binding(0)`: a uniform buffer holding `uniforms` (zero-padded here
    ///     to a multiple of 16 bytes, at least 16);
    ///   - `@binding(1)` ..= `@binding(outputs)`:
    ///     `texture_storage_3d<rgba32float, write>` textures of `size`
    ///     (width, height, depth).
    /// * The shader declares `@workgroup_size(8, 8, 1)`; this dispatches
    ///   `ceil(width/8) x ceil(height/8) x depth` workgroups, so the shader must
    ///   skip invocations outside the texture (compare with
    ///   `textureDimensions`).
    ///
    /// Returns, per output texture, `width*height*depth` texels, x fastest,
    /// then y, then z, tightly packed.
    ///
    /// Errors: [`GpuError::TooLarge`] if a dimension exceeds
    /// `max_texture_dimension_3d`; [`GpuError::Pipeline`] for WGSL errors,
    /// layout mismatches and any other error while building or dispatching;
    /// [`GpuError::Readback`] if copying or mapping the results fails.
    pub fn run_compute(
        &self,
        wgsl: &str,
        entry: &str,
        uniforms: &[u8],
        size: [u32; 3],
        outputs: usize,
    ) -> Result<Vec<Vec<[f32; 4]>>, GpuError> {
        self.run_compute_staged(wgsl, entry, uniforms, size, outputs, &[], MAX_STAGING_BYTES)
    }

    /// [`Gpu::run_compute`] with values for the shader's pipeline-overridable constants
    /// (`override` declarations, e.g. `SKYLUT_LINEAR_MAPPING` of `runtime/shaders/mapping.wgsl`),
    /// as wgpu takes them (name, value; booleans 0.0 or 1.0).
    pub fn run_compute_with_constants(
        &self,
        wgsl: &str,
        entry: &str,
        uniforms: &[u8],
        size: [u32; 3],
        outputs: usize,
        constants: &[(&str, f64)],
    ) -> Result<Vec<Vec<[f32; 4]>>, GpuError> {
        self.run_compute_staged(wgsl, entry, uniforms, size, outputs, constants, MAX_STAGING_BYTES)
    }

    /// [`Gpu::run_compute`] with a chosen cap on the staging buffer size (the
    /// tests use a small one to exercise multi-slab readback).
    fn run_compute_staged(
        &self,
        wgsl: &str,
        entry: &str,
        uniforms: &[u8],
        size: [u32; 3],
        outputs: usize,
        constants: &[(&str, f64)],
        max_staging_bytes: u64,
    ) -> Result<Vec<Vec<[f32; 4]>>, GpuError> {
        let device = &self.device;
        let [width, height, depth] = size;

        // 1. Check the request against the device before creating anything.
        let limit = device.limits().max_texture_dimension_3d;
        if width > limit || height > limit || depth > limit {
            return Err(GpuError::TooLarge {
                width,
                height,
                depth,
                limit,
            });
        }
        if width == 0 || height == 0 || depth == 0 {
            return Err(GpuError::Pipeline(format!(
                "texture size {width}x{height}x{depth} has a zero dimension"
            )));
        }

        // 2. Build and submit the compute pass. Everything from shader
        //    compilation to submission happens inside error scopes, so a bad
        //    shader or a layout mismatch comes back as an `Err`.
        let (textures, errors) = capture_errors(device, || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("skylut compute shader"),
                source: wgpu::ShaderSource::Wgsl(wgsl.into()),
            });

            // Uniforms: binding 0, padded to 16 bytes as uniform buffers like.
            let mut uniform_bytes = uniforms.to_vec();
            uniform_bytes.resize(uniforms.len().div_ceil(16).max(1) * 16, 0);
            let uniform_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("skylut uniforms"),
                contents: &uniform_bytes,
                usage: wgpu::BufferUsages::UNIFORM,
            });

            // Outputs: bindings 1..=outputs, written by the shader, then copied out.
            let textures: Vec<wgpu::Texture> = (0..outputs)
                .map(|i| {
                    device.create_texture(&wgpu::TextureDescriptor {
                        label: Some(&format!("skylut output {i}")),
                        size: wgpu::Extent3d {
                            width,
                            height,
                            depth_or_array_layers: depth,
                        },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D3,
                        format: OUTPUT_FORMAT,
                        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
                        view_formats: &[],
                    })
                })
                .collect();
            let views: Vec<wgpu::TextureView> = textures
                .iter()
                .map(|t| t.create_view(&wgpu::TextureViewDescriptor::default()))
                .collect();

            // The layout is spelled out (not derived from the shader) so a
            // shader that disagrees with the contract fails validation.
            let mut layout_entries = vec![wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }];
            let mut group_entries = vec![wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform_buffer.as_entire_binding(),
            }];
            for (i, view) in views.iter().enumerate() {
                let binding = i as u32 + 1;
                layout_entries.push(wgpu::BindGroupLayoutEntry {
                    binding,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: OUTPUT_FORMAT,
                        view_dimension: wgpu::TextureViewDimension::D3,
                    },
                    count: None,
                });
                group_entries.push(wgpu::BindGroupEntry {
                    binding,
                    resource: wgpu::BindingResource::TextureView(view),
                });
            }
            let bind_group_layout =
                device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("skylut bind group layout"),
                    entries: &layout_entries,
                });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("skylut bind group"),
                layout: &bind_group_layout,
                entries: &group_entries,
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("skylut pipeline layout"),
                bind_group_layouts: &[Some(&bind_group_layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("skylut compute pipeline"),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
                cache: None,
            });

            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("skylut compute"),
            });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("skylut compute pass"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(
                    width.div_ceil(WORKGROUP[0]),
                    height.div_ceil(WORKGROUP[1]),
                    depth,
                );
            }
            self.queue.submit([encoder.finish()]);
            textures
        });
        if let Some(e) = errors {
            return Err(GpuError::Pipeline(e.to_string()));
        }

        // 3. Wait for the dispatch. On lavapipe a big one takes seconds; this
        //    blocks without a timeout until it is done.
        self.wait()
            .map_err(|e| GpuError::Pipeline(format!("waiting for the dispatch: {e}")))?;

        // 4. Read every texture back, one at a time.
        textures
            .iter()
            .map(|texture| self.read_texture(texture, max_staging_bytes))
            .collect()
    }

    /// Copies one `rgba32float` 3D texture into staging buffers, maps them and
    /// strips the row padding, giving tightly packed texels (x, then y, then z).
    ///
    /// Texture-to-buffer copies need `bytes_per_row` to be a multiple of 256, so
    /// the staging rows are padded. The texture is read in slabs of whole
    /// z-slices so that no staging buffer is bigger than `max_staging_bytes`
    /// (normally [`MAX_STAGING_BYTES`]) or the device's `max_buffer_size`.
    pub(crate) fn read_texture(
        &self,
        texture: &wgpu::Texture,
        max_staging_bytes: u64,
    ) -> Result<Vec<[f32; 4]>, GpuError> {
        let device = &self.device;
        let (width, height, depth) = (
            texture.width(),
            texture.height(),
            texture.depth_or_array_layers(),
        );

        let row_bytes = (width * TEXEL_BYTES) as usize;
        let padded_row_bytes =
            (width * TEXEL_BYTES).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let slice_bytes = padded_row_bytes as u64 * height as u64;
        let max_staging = max_staging_bytes.min(device.limits().max_buffer_size);
        if slice_bytes > max_staging {
            return Err(GpuError::Readback(format!(
                "one {width}x{height} slice needs {slice_bytes} bytes of staging, more than {max_staging}"
            )));
        }
        let slices_per_slab = (max_staging / slice_bytes).min(depth as u64) as u32;

        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("skylut readback"),
            size: slice_bytes * slices_per_slab as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });

        let texels_per_slice = width as usize * height as usize;
        let mut texels = vec![[0.0f32; 4]; texels_per_slice * depth as usize];
        let mut z0 = 0;
        while z0 < depth {
            let slices = slices_per_slab.min(depth - z0);

            // Copy slices z0..z0+slices into the staging buffer.
            let ((), errors) = capture_errors(device, || {
                let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("skylut readback copy"),
                });
                encoder.copy_texture_to_buffer(
                    wgpu::TexelCopyTextureInfo {
                        texture,
                        mip_level: 0,
                        origin: wgpu::Origin3d { x: 0, y: 0, z: z0 },
                        aspect: wgpu::TextureAspect::All,
                    },
                    wgpu::TexelCopyBufferInfo {
                        buffer: &staging,
                        layout: wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(padded_row_bytes),
                            rows_per_image: Some(height),
                        },
                    },
                    wgpu::Extent3d {
                        width,
                        height,
                        depth_or_array_layers: slices,
                    },
                );
                self.queue.submit([encoder.finish()]);
            });
            if let Some(e) = errors {
                return Err(GpuError::Readback(e.to_string()));
            }

            // Map it; the callback runs inside `poll`, which waits for the copy.
            let used = slice_bytes * slices as u64;
            let (sender, receiver) = mpsc::channel();
            staging.map_async(wgpu::MapMode::Read, ..used, move |result| {
                let _ = sender.send(result);
            });
            self.wait().map_err(|e| GpuError::Readback(e.to_string()))?;
            match receiver.try_recv() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => {
                    return Err(GpuError::Readback(format!(
                        "mapping the staging buffer: {e}"
                    )))
                }
                Err(_) => {
                    return Err(GpuError::Readback(
                        "staging buffer was not mapped after waiting".into(),
                    ))
                }
            }

            // Strip the row padding while copying into the output.
            {
                let mapped = staging
                    .get_mapped_range(..used)
                    .map_err(|e| GpuError::Readback(e.to_string()))?;
                let slab_start = z0 as usize * texels_per_slice;
                let slab_end = slab_start + slices as usize * texels_per_slice;
                let out_bytes: &mut [u8] =
                    bytemuck::cast_slice_mut(&mut texels[slab_start..slab_end]);
                for (out_row, padded_row) in out_bytes
                    .chunks_exact_mut(row_bytes)
                    .zip(mapped.chunks_exact(padded_row_bytes as usize))
                {
                    out_row.copy_from_slice(&padded_row[..row_bytes]);
                }
            }
            staging.unmap();
            z0 += slices;
        }
        Ok(texels)
    }

    /// Copies a storage buffer of `vec4<f32>` texels into a staging buffer, maps it and
    /// returns the texels. Errors as [`Gpu::read_texture`]'s.
    pub(crate) fn read_buffer(&self, buffer: &wgpu::Buffer) -> Result<Vec<[f32; 4]>, GpuError> {
        let device = &self.device;
        let size = buffer.size();
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("skylut buffer readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let ((), errors) = capture_errors(device, || {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("skylut buffer readback copy") });
            encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
            self.queue.submit([encoder.finish()]);
        });
        if let Some(e) = errors {
            return Err(GpuError::Readback(e.to_string()));
        }
        let (sender, receiver) = mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |result| {
            let _ = sender.send(result);
        });
        self.wait().map_err(|e| GpuError::Readback(e.to_string()))?;
        match receiver.try_recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(GpuError::Readback(format!("mapping the staging buffer: {e}"))),
            Err(_) => return Err(GpuError::Readback("staging buffer was not mapped after waiting".into())),
        }
        let texels = {
            let mapped = staging.get_mapped_range(..).map_err(|e| GpuError::Readback(e.to_string()))?;
            bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(&mapped)
        };
        staging.unmap();
        Ok(texels)
    }

    /// Blocks until all submitted work is done and its callbacks have run.
    pub(crate) fn wait(&self) -> Result<(), wgpu::PollError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
    }
}

/// Adapter policy for tests that need a GPU.
///
/// Returns the device when [`Gpu::new`] succeeds. When it fails: if the
/// environment variable `CI` equals `"true"` this panics with the error (CI
/// must have a GPU or lavapipe); otherwise it prints `skipping: <error>` and
/// returns `None`, and the caller should return early:
///
/// ```ignore
/// let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
/// ```
pub fn gpu_for_tests() -> Option<Gpu> {
    match Gpu::new() {
        Ok(gpu) => Some(gpu),
        Err(e) if std::env::var("CI").as_deref() == Ok("true") => panic!("CI=true but no GPU: {e}"),
        Err(e) => {
            println!("skipping: {e}");
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes texel coordinates plus a uniform into one texture, and a second
    /// pattern into another. 13x9x3 is not a multiple of the 8x8 workgroup, so
    /// this also checks the bounds test in the shader and the padding strip.
    const TWO_OUTPUTS: &str = r#"
struct Uniforms { scale: f32, offset: f32 }
@group(0) @binding(0) var<uniform> u: Uniforms;
@group(0) @binding(1) var out0: texture_storage_3d<rgba32float, write>;
@group(0) @binding(2) var out1: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id >= textureDimensions(out0))) { return; }
    textureStore(out0, id, vec4(f32(id.x), f32(id.y), f32(id.z), u.scale));
    let linear = f32(id.x + 13u * (id.y + 9u * id.z));
    textureStore(out1, id, vec4(linear, -f32(id.z), u.offset, 1.0));
}
"#;

    #[test]
    fn gpu_two_outputs_every_texel() {
        let Some(gpu) = gpu_for_tests() else { return };
        println!("adapter: {}", gpu.describe());
        let (w, h, d) = (13u32, 9u32, 3u32);
        let uniforms = [2.5f32, -7.25f32];

        let out = gpu
            .run_compute(
                TWO_OUTPUTS,
                "main",
                bytemuck::cast_slice(&uniforms),
                [w, h, d],
                2,
            )
            .expect("run_compute");

        assert_eq!(out.len(), 2);
        for texels in &out {
            assert_eq!(texels.len(), (w * h * d) as usize);
        }
        let mut i = 0;
        for z in 0..d {
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(
                        out[0][i],
                        [x as f32, y as f32, z as f32, 2.5],
                        "out0 at ({x},{y},{z})"
                    );
                    assert_eq!(
                        out[1][i],
                        [i as f32, -(z as f32), -7.25, 1.0],
                        "out1 at ({x},{y},{z})"
                    );
                    i += 1;
                }
            }
        }
    }

    #[test]
    fn gpu_readback_in_several_slabs() {
        let Some(gpu) = gpu_for_tests() else { return };
        let (w, h, d) = (13u32, 9u32, 7u32);
        // One padded slice is 256 * 9 bytes; allow 3 per slab -> slabs of 3, 3, 1.
        let staging = 3 * 256 * 9;
        let out = gpu
            .run_compute_staged(
                TWO_OUTPUTS,
                "main",
                bytemuck::cast_slice(&[1.0f32, 2.0]),
                [w, h, d],
                2,
                &[],
                staging,
            )
            .expect("run_compute");
        let mut i = 0;
        for z in 0..d {
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(
                        out[0][i],
                        [x as f32, y as f32, z as f32, 1.0],
                        "out0 at ({x},{y},{z})"
                    );
                    i += 1;
                }
            }
        }
    }

    #[test]
    fn gpu_wgsl_syntax_error_is_pipeline_error() {
        let Some(gpu) = gpu_for_tests() else { return };
        let broken = "@compute @workgroup_size(8, 8, 1) fn main( { let x = ; }";
        match gpu.run_compute(broken, "main", &[], [8, 8, 1], 1) {
            Err(GpuError::Pipeline(msg)) => println!("got expected error: {msg}"),
            Err(other) => panic!("expected GpuError::Pipeline, got {other:?}"),
            Ok(_) => panic!("a broken shader ran"),
        }
    }

    #[test]
    fn gpu_binding_mismatch_is_pipeline_error() {
        let Some(gpu) = gpu_for_tests() else { return };
        // The shader wants two outputs, only one is bound.
        match gpu.run_compute(TWO_OUTPUTS, "main", &[0; 8], [8, 8, 1], 1) {
            Err(GpuError::Pipeline(msg)) => println!("got expected error: {msg}"),
            Err(other) => panic!("expected GpuError::Pipeline, got {other:?}"),
            Ok(_) => panic!("a mismatched shader ran"),
        }
    }

    #[test]
    fn gpu_too_large_is_rejected_before_work() {
        let Some(gpu) = gpu_for_tests() else { return };
        let limit = gpu.device.limits().max_texture_dimension_3d;
        match gpu.run_compute(TWO_OUTPUTS, "main", &[], [limit + 1, 1, 1], 2) {
            Err(GpuError::TooLarge {
                width, limit: l, ..
            }) => {
                assert_eq!((width, l), (limit + 1, limit));
            }
            other => panic!(
                "expected GpuError::TooLarge, got {:?}",
                other.map(|v| v.len())
            ),
        }
    }
}
