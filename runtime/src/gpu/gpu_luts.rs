//! The baked tables on the GPU, uploaded once: [`GpuLuts`] holds the optical-depth and
//! inscatter textures and the [`SkyUniforms`] buffer (bindings 0–3 of `runtime/shaders/sky.wgsl`)
//! and is shared by every pass that samples them — [`crate::SkyPass`], [`crate::SkyRenderer`],
//! [`crate::AerialRenderer`] and the sky-view LUT pass — instead of each uploading its own copy
//! (rgba32float, about 19 MB for the default set). Cloning a `GpuLuts` shares the textures.

use crate::atmosphere::AtmosphereUniforms;
use crate::lut::Luts;
use crate::render::{capture_errors, RenderError, SkyUniforms, TEXEL_BYTES};
use wgpu::util::DeviceExt;

/// Binding of the multiple-scattering radiance table in group 0 of `sky.wgsl` (after the
/// bindings 4–9 that the sky, aerial and sky-view passes use for their own data).
pub const MULTIPLE_BINDING: u32 = 10;
/// Binding of the sky-irradiance table in group 0 of `sky.wgsl`.
pub const IRRADIANCE_BINDING: u32 = 11;

/// The tables as textures and their uniform block (bindings 0–3 of `sky.wgsl`).
#[derive(Clone, Debug)]
pub struct GpuLuts {
    // Kept alive for the bind groups.
    _textures: [wgpu::Texture; 5],
    views: [wgpu::TextureView; 5],
    sky_buffer: wgpu::Buffer,
    atmosphere_buffer: wgpu::Buffer,
    constants: [(&'static str, f64); 6],
}

impl GpuLuts {
    /// Uploads `luts` (rgba32float textures: optical depth RGB + Rayleigh column, Rayleigh and
    /// Mie inscatter unscaled). Tables larger than the device's limits are
    /// [`RenderError::TooLarge`]; validation errors [`RenderError::Pipeline`]. Blocks only
    /// here, once, on its error scopes.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, luts: &Luts) -> Result<GpuLuts, RenderError> {
        let (uploaded, error) = capture_errors(device, || GpuLuts::upload(device, queue, luts, "skylut"));
        if let Some(e) = error {
            return Err(RenderError::Pipeline(e.to_string()));
        }
        uploaded
    }

    /// The pipeline-overridable constants of the shader paths this set supports
    /// ([`Luts::wgsl_constants`]): pass them to every pipeline that samples these tables.
    pub fn wgsl_constants(&self) -> [(&'static str, f64); 6] {
        self.constants
    }

    /// The layout entries of the tables' bindings of `sky.wgsl` (0–3, and
    /// [`MULTIPLE_BINDING`], [`IRRADIANCE_BINDING`]), visible to `visibility`.
    pub fn layout_entries(visibility: wgpu::ShaderStages) -> [wgpu::BindGroupLayoutEntry; 6] {
        let texture = |binding, view_dimension| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Texture { sample_type: wgpu::TextureSampleType::Float { filterable: false }, view_dimension, multisampled: false },
            count: None,
        };
        [
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility,
                ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
                count: None,
            },
            texture(1, wgpu::TextureViewDimension::D2),
            texture(2, wgpu::TextureViewDimension::D3),
            texture(3, wgpu::TextureViewDimension::D3),
            texture(MULTIPLE_BINDING, wgpu::TextureViewDimension::D3),
            texture(IRRADIANCE_BINDING, wgpu::TextureViewDimension::D2),
        ]
    }

    /// The bind group entries of the tables' bindings (see [`GpuLuts::layout_entries`]).
    pub fn bind_group_entries(&self) -> [wgpu::BindGroupEntry<'_>; 6] {
        [
            wgpu::BindGroupEntry { binding: 0, resource: self.sky_buffer.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&self.views[0]) },
            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&self.views[1]) },
            wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&self.views[2]) },
            wgpu::BindGroupEntry { binding: MULTIPLE_BINDING, resource: wgpu::BindingResource::TextureView(&self.views[3]) },
            wgpu::BindGroupEntry { binding: IRRADIANCE_BINDING, resource: wgpu::BindingResource::TextureView(&self.views[4]) },
        ]
    }

    /// The atmosphere's uniform block (`Atmosphere` of `atmosphere.wgsl`, from
    /// [`AtmosphereUniforms`]) as binding `binding`: the sky-view march reads it.
    pub fn atmosphere_entry(&self, binding: u32) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry { binding, resource: self.atmosphere_buffer.as_entire_binding() }
    }

    /// Checks `luts` against the device's limits and its own sizes (errors before any GPU
    /// work), then creates and fills the textures and the uniform buffer, labelled `"{label}
    /// optical depth"` etc. Opens no error scope: call it inside the caller's [`capture_errors`].
    pub(crate) fn upload(device: &wgpu::Device, queue: &wgpu::Queue, luts: &Luts, label: &str) -> Result<GpuLuts, RenderError> {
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
        let od_texels: Vec<[f32; 4]> = luts
            .optical_depth
            .iter()
            .zip(&luts.rayleigh_column)
            .map(|(t, &c)| [t[0], t[1], t[2], c])
            .collect();
        let rgb0 = |v: &[[f32; 3]]| -> Vec<[f32; 4]> { v.iter().map(|t| [t[0], t[1], t[2], 0.0]).collect() };
        let (rayleigh, mie) = (rgb0(&luts.rayleigh), rgb0(&luts.mie));
        let expected = (in_size[0] * in_size[1] * in_size[2]) as usize;
        let mie_ok = mie.len() == expected || !luts.has_mie();
        if od_texels.len() != (od_size[0] * od_size[1]) as usize || rayleigh.len() != expected || !mie_ok {
            return Err(RenderError::Pipeline("the tables' lengths disagree with their sizes".into()));
        }

        let upload = |what: &str, size: [u32; 3], dimension: wgpu::TextureDimension, texels: &[[f32; 4]]| {
            let extent = wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] };
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(&format!("{label} {what}")),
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
        let od = upload("optical depth", od_size, wgpu::TextureDimension::D2, &od_texels);
        let ray = upload("rayleigh inscatter", in_size, wgpu::TextureDimension::D3, &rayleigh);
        // Without a Mie table the shaders are built with SKYLUT_HAS_MIE = false and never read
        // binding 3: a 1-texel dummy fills it.
        let mie = if luts.has_mie() {
            upload("mie inscatter", in_size, wgpu::TextureDimension::D3, &mie)
        } else {
            upload("mie inscatter (dummy, no Mie table)", [1, 1, 1], wgpu::TextureDimension::D3, &[[0.0; 4]])
        };
        // Without multiple scattering the shaders are built with SKYLUT_HAS_MULTIPLE = false and
        // never read the multiple-scattering bindings: 1-texel dummies fill them.
        let (multiple, irradiance) = match &luts.multiple {
            Some(m) => {
                let size = m.sizes.extent();
                if size.iter().any(|&n| n > limits.max_texture_dimension_3d) {
                    return Err(RenderError::TooLarge { what: "multiple-scattering table", size, limit: limits.max_texture_dimension_3d });
                }
                if m.radiance.len() != m.sizes.texel_count() || m.irradiance.len() != m.irradiance_sizes.texel_count() {
                    return Err(RenderError::Pipeline("the multiple-scattering tables' lengths disagree with their sizes".into()));
                }
                let i = m.irradiance_sizes;
                (
                    upload("multiple scattering", size, wgpu::TextureDimension::D3, &rgb0(&m.radiance)),
                    upload("sky irradiance", [i.mu_s, i.r, 1], wgpu::TextureDimension::D2, &rgb0(&m.irradiance)),
                )
            }
            None => (
                upload("multiple scattering (dummy, none baked)", [1, 1, 1], wgpu::TextureDimension::D3, &[[0.0; 4]]),
                upload("sky irradiance (dummy, none baked)", [1, 1, 1], wgpu::TextureDimension::D2, &[[0.0; 4]]),
            ),
        };
        let views = [&od, &ray, &mie, &multiple, &irradiance].map(|t| t.create_view(&wgpu::TextureViewDescriptor::default()));
        let sky_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(&format!("{label} sky uniforms")),
            contents: bytemuck::bytes_of(&SkyUniforms::new(luts)),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let atmosphere_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(&format!("{label} atmosphere uniforms")),
            contents: bytemuck::bytes_of(&AtmosphereUniforms::new(&luts.atmosphere)),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        Ok(GpuLuts { _textures: [od, ray, mie, multiple, irradiance], views, sky_buffer, atmosphere_buffer, constants: luts.wgsl_constants() })
    }
}
