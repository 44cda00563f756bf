//! A short chain of compute passes whose textures stay on the GPU, in the style of wgpu's
//! `hello_compute` example: declare the textures, encode every pass into one command buffer,
//! submit once, then read back only the tables the bake keeps.
//!
//! Each pass names, per bind group, its bindings: a uniform block (bytes), a texture it reads
//! (`texture_2d<f32>` / `texture_3d<f32>`, `textureLoad`; or, for a filterable format such as
//! rgba16float, sampled with a linear sampler, `textureSampleLevel`), a texture it writes
//! (`texture_storage_*<rgba32float, write>`), or a storage buffer of `vec4<f32>` texels it
//! reads (`var<storage, read>`) or reads and writes (`var<storage, read_write>`, e.g. to
//! accumulate a sum over passes). A texture or buffer written by one pass and read by a later
//! one never leaves the GPU.

use super::gpu::{Gpu, GpuError, MAX_STAGING_BYTES};
use skylut::render::capture_errors;
use std::collections::hash_map::DefaultHasher;
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use wgpu::util::DeviceExt;

/// Format of every texture of a chain.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// One binding of a pass.
#[derive(Clone, Copy, Debug)]
pub enum Binding<'a> {
    /// A uniform block (padded to 16 bytes).
    Uniform(&'a [u8]),
    /// A chain texture the pass reads with `textureLoad`.
    Read(&'a str),
    /// A chain texture the pass writes as a storage texture.
    Write(&'a str),
    /// A chain buffer the pass reads (`var<storage, read>`).
    Storage(&'a str),
    /// A chain buffer the pass reads and writes (`var<storage, read_write>`).
    StorageWrite(&'a str),
    /// A chain texture of a filterable format (e.g. rgba16float) the pass samples
    /// (`textureSampleLevel`), with a sampler from [`Binding::LinearSampler`].
    Filtered(&'a str),
    /// A sampler with linear filtering and clamp-to-edge addressing.
    LinearSampler,
}

/// One compute dispatch of a chain.
pub struct Pass<'a> {
    pub label: &'a str,
    /// The whole WGSL module.
    pub wgsl: &'a str,
    pub entry: &'a str,
    /// Pipeline-overridable constants.
    pub constants: &'a [(&'a str, f64)],
    /// Bind groups by index: (binding number, what is bound). An empty group is allowed.
    pub groups: Vec<Vec<(u32, Binding<'a>)>>,
    /// Invocations in x, y, z (dispatched in 8×8×1 workgroups).
    pub invocations: [u32; 3],
}

/// Textures and buffers of a chain by name.
pub struct Chain<'g> {
    gpu: &'g Gpu,
    textures: HashMap<String, wgpu::Texture>,
    buffers: HashMap<String, wgpu::Buffer>,
}

impl<'g> Chain<'g> {
    pub fn new(gpu: &'g Gpu) -> Chain<'g> {
        Chain { gpu, textures: HashMap::new(), buffers: HashMap::new() }
    }

    /// Declares a storage buffer of `texels` `vec4<f32>`s, zero-filled (wgpu zero-initializes
    /// buffers). Checked against the adapter's storage-binding limit before any GPU work.
    pub fn buffer(&mut self, name: &str, texels: usize) -> Result<(), GpuError> {
        let bytes = (texels.max(1) * 16) as u64;
        self.check_buffer(name, bytes)?;
        let buffer = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(name),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.buffers.insert(name.to_string(), buffer);
        Ok(())
    }

    /// Declares a storage buffer holding `bytes` (padded to 16 bytes), e.g. a table computed
    /// on the CPU that every pass reads.
    pub fn buffer_init(&mut self, name: &str, bytes: &[u8]) -> Result<(), GpuError> {
        let mut padded = bytes.to_vec();
        padded.resize(bytes.len().div_ceil(16).max(1) * 16, 0);
        self.check_buffer(name, padded.len() as u64)?;
        let buffer = self.gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(name),
            contents: &padded,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        });
        self.buffers.insert(name.to_string(), buffer);
        Ok(())
    }

    fn check_buffer(&self, name: &str, bytes: u64) -> Result<(), GpuError> {
        let limits = self.gpu.device.limits();
        let limit = (limits.max_storage_buffer_binding_size as u64).min(limits.max_buffer_size);
        if bytes > limit {
            return Err(GpuError::Pipeline(format!("buffer {name:?} of {bytes} bytes exceeds the adapter's storage-binding limit of {limit} bytes")));
        }
        Ok(())
    }

    fn get_buffer(&self, name: &str) -> Result<&wgpu::Buffer, GpuError> {
        self.buffers.get(name).ok_or_else(|| GpuError::Pipeline(format!("pass uses undeclared buffer {name:?}")))
    }

    /// Declares a texture: `size[2]` = 0 makes it 2D, else 3D. Checked against the adapter's
    /// limits before any GPU work.
    pub fn texture(&mut self, name: &str, size: [u32; 3]) -> Result<(), GpuError> {
        self.texture_with_format(name, size, FORMAT)
    }

    /// [`Chain::texture`] in another format (a storage-capable one if a pass writes it, e.g.
    /// rgba16float, which passes can also sample through [`Binding::Filtered`]).
    pub fn texture_with_format(&mut self, name: &str, size: [u32; 3], format: wgpu::TextureFormat) -> Result<(), GpuError> {
        let limits = self.gpu.device.limits();
        let (dimension, limit) = if size[2] == 0 {
            (wgpu::TextureDimension::D2, limits.max_texture_dimension_2d)
        } else {
            (wgpu::TextureDimension::D3, limits.max_texture_dimension_3d)
        };
        let depth = size[2].max(1);
        if size[0] > limit || size[1] > limit || depth > limit {
            return Err(GpuError::TooLarge { width: size[0], height: size[1], depth, limit });
        }
        let texture = self.gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(name),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: depth },
            mip_level_count: 1,
            sample_count: 1,
            dimension,
            format,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        self.textures.insert(name.to_string(), texture);
        Ok(())
    }

    /// Declares a 2D texture of `size` holding `texels` (x fastest), e.g. a table computed on
    /// the CPU that passes read with `textureLoad` (on a CPU driver such as lavapipe a texel
    /// fetch is a vector gather, a storage-buffer read a loop over the lanes).
    pub fn texture_init(&mut self, name: &str, size: [u32; 2], texels: &[[f32; 4]]) -> Result<(), GpuError> {
        assert_eq!(texels.len(), (size[0] * size[1]) as usize, "texture {name:?}: texel count");
        self.texture(name, [size[0], size[1], 0])?;
        let texture = self.get(name)?;
        self.gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            bytemuck::cast_slice(texels),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(16 * size[0]), rows_per_image: Some(size[1]) },
            wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
        );
        Ok(())
    }

    fn get(&self, name: &str) -> Result<&wgpu::Texture, GpuError> {
        self.textures.get(name).ok_or_else(|| GpuError::Pipeline(format!("pass uses undeclared texture {name:?}")))
    }

    /// Encodes `passes` in order into one command buffer and submits it, then waits for the
    /// GPU. Validation errors (shader, layout) come back as [`GpuError::Pipeline`].
    pub fn run(&self, passes: &[Pass]) -> Result<(), GpuError> {
        let device = &self.gpu.device;
        for pass in passes {
            for group in &pass.groups {
                for (_, binding) in group {
                    match binding {
                        Binding::Read(name) | Binding::Write(name) | Binding::Filtered(name) => {
                            self.get(name)?;
                        }
                        Binding::Storage(name) | Binding::StorageWrite(name) => {
                            self.get_buffer(name)?;
                        }
                        Binding::Uniform(_) | Binding::LinearSampler => {}
                    }
                }
            }
        }
        let (result, errors) = capture_errors(device, || -> Result<(), GpuError> {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("skylut bake chain") });
            for pass in passes {
                let mut layouts = Vec::new();
                let mut groups = Vec::new();
                for group in &pass.groups {
                    let (layout, bind_group) = self.bind_group(pass.label, group)?;
                    layouts.push(layout);
                    groups.push(bind_group);
                }
                let key = pipeline_key(pass);
                // The device's cache (`Gpu::pipelines`): bind group layouts with equal entries
                // are compatible, so a pipeline built for an earlier pass serves this one.
                let mut pipelines = self.gpu.pipelines.lock().unwrap_or_else(|e| e.into_inner());
                let pipeline = pipelines.entry(key).or_insert_with(|| {
                    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some(pass.label),
                        source: wgpu::ShaderSource::Wgsl(pass.wgsl.into()),
                    });
                    let layout_refs: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(Some).collect();
                    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some(pass.label),
                        bind_group_layouts: &layout_refs,
                        immediate_size: 0,
                    });
                    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some(pass.label),
                        layout: Some(&pipeline_layout),
                        module: &module,
                        entry_point: Some(pass.entry),
                        compilation_options: wgpu::PipelineCompilationOptions { constants: pass.constants, ..Default::default() },
                        cache: None,
                    })
                });
                let mut compute = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(pass.label), timestamp_writes: None });
                compute.set_pipeline(pipeline);
                for (i, group) in groups.iter().enumerate() {
                    compute.set_bind_group(i as u32, group, &[]);
                }
                let [x, y, z] = pass.invocations;
                compute.dispatch_workgroups(x.div_ceil(8), y.div_ceil(8), z.max(1));
            }
            self.gpu.queue.submit([encoder.finish()]);
            Ok(())
        });
        if let Some(e) = errors {
            return Err(GpuError::Pipeline(e.to_string()));
        }
        result?;
        self.gpu.wait().map_err(|e| GpuError::Pipeline(format!("waiting for the bake chain: {e}")))
    }

    fn bind_group(&self, label: &str, group: &[(u32, Binding)]) -> Result<(wgpu::BindGroupLayout, wgpu::BindGroup), GpuError> {
        let device = &self.gpu.device;
        let mut layout_entries = Vec::new();
        let mut buffers = Vec::new();
        let mut views = Vec::new();
        let mut storage = Vec::new();
        let mut samplers = Vec::new();
        for &(binding, what) in group {
            let ty = match what {
                Binding::Uniform(bytes) => {
                    let mut padded = bytes.to_vec();
                    padded.resize(bytes.len().div_ceil(16).max(1) * 16, 0);
                    buffers.push((binding, device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(label),
                        contents: &padded,
                        usage: wgpu::BufferUsages::UNIFORM,
                    })));
                    wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None }
                }
                Binding::Storage(name) | Binding::StorageWrite(name) => {
                    storage.push((binding, self.get_buffer(name)?));
                    let read_only = matches!(what, Binding::Storage(_));
                    wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only }, has_dynamic_offset: false, min_binding_size: None }
                }
                Binding::LinearSampler => {
                    samplers.push((binding, device.create_sampler(&wgpu::SamplerDescriptor {
                        label: Some(label),
                        mag_filter: wgpu::FilterMode::Linear,
                        min_filter: wgpu::FilterMode::Linear,
                        ..Default::default()
                    })));
                    wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering)
                }
                Binding::Read(name) | Binding::Write(name) | Binding::Filtered(name) => {
                    let texture = self.get(name)?;
                    let view_dimension = match texture.dimension() {
                        wgpu::TextureDimension::D3 => wgpu::TextureViewDimension::D3,
                        _ => wgpu::TextureViewDimension::D2,
                    };
                    views.push((binding, texture.create_view(&wgpu::TextureViewDescriptor::default())));
                    match what {
                        Binding::Read(_) | Binding::Filtered(_) => wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Float { filterable: matches!(what, Binding::Filtered(_)) },
                            view_dimension,
                            multisampled: false,
                        },
                        _ => wgpu::BindingType::StorageTexture { access: wgpu::StorageTextureAccess::WriteOnly, format: texture.format(), view_dimension },
                    }
                }
            };
            layout_entries.push(wgpu::BindGroupLayoutEntry { binding, visibility: wgpu::ShaderStages::COMPUTE, ty, count: None });
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &layout_entries });
        let mut entries = Vec::new();
        for (binding, buffer) in &buffers {
            entries.push(wgpu::BindGroupEntry { binding: *binding, resource: buffer.as_entire_binding() });
        }
        for (binding, buffer) in &storage {
            entries.push(wgpu::BindGroupEntry { binding: *binding, resource: buffer.as_entire_binding() });
        }
        for (binding, view) in &views {
            entries.push(wgpu::BindGroupEntry { binding: *binding, resource: wgpu::BindingResource::TextureView(view) });
        }
        for (binding, sampler) in &samplers {
            entries.push(wgpu::BindGroupEntry { binding: *binding, resource: wgpu::BindingResource::Sampler(sampler) });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout: &layout, entries: &entries });
        Ok((layout, bind_group))
    }

    /// Reads a chain texture back: RGBA texels, x fastest, then y, then z.
    pub fn read(&self, name: &str) -> Result<Vec<[f32; 4]>, GpuError> {
        self.gpu.read_texture(self.get(name)?, MAX_STAGING_BYTES)
    }

    /// Reads a chain buffer back as `vec4<f32>` texels.
    pub fn read_buffer(&self, name: &str) -> Result<Vec<[f32; 4]>, GpuError> {
        self.gpu.read_buffer(self.get_buffer(name)?)
    }
}

/// The cache key of a pass's pipeline: its module (hashed), entry point, constants and the
/// kind of each binding (which fixes the layout).
fn pipeline_key(pass: &Pass) -> String {
    let mut hasher = DefaultHasher::new();
    pass.wgsl.hash(&mut hasher);
    let kinds: Vec<Vec<(u32, &str)>> = pass
        .groups
        .iter()
        .map(|group| {
            group
                .iter()
                .map(|(binding, what)| {
                    let kind = match what {
                        Binding::Uniform(_) => "uniform",
                        Binding::Read(_) => "read",
                        Binding::Write(_) => "write",
                        Binding::Storage(_) => "storage",
                        Binding::StorageWrite(_) => "storage_write",
                        Binding::Filtered(_) => "filtered",
                        Binding::LinearSampler => "sampler",
                    };
                    (*binding, kind)
                })
                .collect()
        })
        .collect();
    format!("{:016x} {} {:?} {:?}", hasher.finish(), pass.entry, pass.constants, kinds)
}
