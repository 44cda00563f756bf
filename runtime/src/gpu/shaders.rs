//! The crate's WGSL modules (`runtime/shaders/*.wgsl`) and their declared dependencies:
//! [`compose`] joins a module after everything it needs, each file once, dependencies first —
//! the one place the shader composition is written down (instead of one hand-kept
//! concatenation list per pass). WGSL allows module-scope declarations in any order, so the
//! order only serves reading; the adapter-free test `tests/tests/wgsl_layout.rs` parses every
//! module composed from its declared dependencies with naga, so a missing declaration fails.

/// One WGSL file of `runtime/shaders`: its name, its text, and the files its functions, types
/// and bindings need.
#[derive(Clone, Copy, Debug)]
pub struct Module {
    pub name: &'static str,
    pub source: &'static str,
    pub requires: &'static [&'static str],
}

macro_rules! module {
    ($name:literal, [$($dep:literal),*]) => {
        Module { name: $name, source: include_str!(concat!("../../shaders/", $name)), requires: &[$($dep),*] }
    };
}

/// Every module, with its dependencies.
pub const MODULES: &[Module] = &[
    module!("enums.wgsl", []),
    module!("geometry.wgsl", []),
    module!("atmosphere.wgsl", []),
    module!("mapping.wgsl", ["geometry.wgsl"]),
    module!("normalization.wgsl", ["geometry.wgsl", "mapping.wgsl", "sun_disk.wgsl", "sky.wgsl"]),
    module!("optical_depth_texture.wgsl", []),
    module!("optical_depth_buffer.wgsl", []),
    module!("sky.wgsl", ["enums.wgsl", "geometry.wgsl", "mapping.wgsl", "normalization.wgsl", "sun_disk.wgsl", "optical_depth_texture.wgsl"]),
    module!("sun_disk.wgsl", ["geometry.wgsl"]),
    module!("aerial.wgsl", ["enums.wgsl", "atmosphere.wgsl", "sky.wgsl"]),
    module!("view.wgsl", ["enums.wgsl"]),
    module!("render_sky.wgsl", ["sky.wgsl", "view.wgsl"]),
    module!("aerial_pass.wgsl", ["aerial.wgsl", "render_sky.wgsl"]),
    module!("aerial_froxel.wgsl", ["atmosphere.wgsl", "geometry.wgsl", "sky.wgsl", "aerial.wgsl"]),
    module!("aerial_froxel_pass.wgsl", ["aerial_pass.wgsl", "aerial_froxel.wgsl"]),
    module!("frame.wgsl", []),
    module!("sky_pass.wgsl", ["sky.wgsl", "frame.wgsl"]),
    module!("sky_view.wgsl", ["atmosphere.wgsl", "sky.wgsl", "sun_disk.wgsl"]),
    module!("sky_view_pass.wgsl", ["sky_pass.wgsl", "sky_view.wgsl"]),
    module!("integrate.wgsl", ["atmosphere.wgsl", "geometry.wgsl", "sun_disk.wgsl"]),
    module!("bake_common.wgsl", ["atmosphere.wgsl", "mapping.wgsl", "normalization.wgsl"]),
    module!("bake_optical_depth.wgsl", ["bake_common.wgsl", "integrate.wgsl"]),
    module!("bake_inscatter.wgsl", ["bake_common.wgsl", "integrate.wgsl", "normalization.wgsl", "sky.wgsl"]),
    module!("bake_multiple.wgsl", ["bake_common.wgsl", "integrate.wgsl", "normalization.wgsl", "sky.wgsl"]),
    module!("bake_incoming.wgsl", ["bake_multiple.wgsl"]),
    module!("bake_scattering_density.wgsl", ["bake_multiple.wgsl"]),
    module!("bake_ray_nodes.wgsl", ["bake_multiple.wgsl"]),
    module!("bake_multiple_order.wgsl", ["bake_multiple.wgsl"]),
    module!("bake_irradiance.wgsl", ["bake_multiple.wgsl"]),
    module!("bake_psi_rays.wgsl", ["bake_multiple.wgsl"]),
    module!("bake_psi_ms.wgsl", ["bake_multiple.wgsl"]),
    module!("bake_multiple_lut.wgsl", ["bake_multiple.wgsl"]),
    module!("raymarch.wgsl", ["enums.wgsl", "atmosphere.wgsl", "geometry.wgsl", "view.wgsl", "sun_disk.wgsl"]),
];

/// Modules whose functions read a binding that each pass using them declares itself (at its
/// own binding number): `view.wgsl` reads `render_view`, `frame.wgsl` reads `frame`. They
/// parse only inside such a pass (render_sky.wgsl, raymarch.wgsl; sky_pass.wgsl).
pub const NEEDS_USER_BINDING: &[&str] = &["view.wgsl", "frame.wgsl"];

/// The module called `name` (e.g. `"sky.wgsl"`).
pub fn module(name: &str) -> Option<&'static Module> {
    MODULES.iter().find(|m| m.name == name)
}

/// `names` and everything they need, each file once, dependencies before their users,
/// joined by newlines. Panics on a name that is not in [`MODULES`] (the names are the crate's
/// own constants; the tests compose every module).
pub fn compose(names: &[&str]) -> String {
    compose_with(names, &[])
}

/// [`compose`] with modules replaced: each (`from`, `to`) of `substitutions` composes `to`
/// wherever `from` is named or required. For files that provide the same functions over
/// different bindings (`optical_depth_texture.wgsl`, `optical_depth_buffer.wgsl`).
pub fn compose_with(names: &[&str], substitutions: &[(&str, &str)]) -> String {
    fn visit(name: &str, substitutions: &[(&str, &str)], done: &mut Vec<&'static str>, out: &mut String) {
        let name = substitutions.iter().find(|(from, _)| *from == name).map_or(name, |(_, to)| *to);
        let m = module(name).unwrap_or_else(|| panic!("no WGSL module {name:?} in skylut::shaders::MODULES"));
        if done.contains(&m.name) {
            return;
        }
        done.push(m.name);
        for dep in m.requires {
            visit(dep, substitutions, done, out);
        }
        out.push_str(&format!("// ---- {} ----\n", m.name));
        out.push_str(m.source);
        out.push('\n');
    }
    let (mut done, mut out) = (Vec::new(), String::new());
    for name in names {
        visit(name, substitutions, &mut done, &mut out);
    }
    out
}

/// The substitution of the bake passes: the optical-depth table is the storage buffer that
/// pass 1 writes (`optical_depth_buffer.wgsl`), not the renderers' texture.
pub const BAKE_SUBSTITUTIONS: &[(&str, &str)] = &[("optical_depth_texture.wgsl", "optical_depth_buffer.wgsl")];

/// `names` composed for a bake pass ([`compose_with`] and [`BAKE_SUBSTITUTIONS`]).
pub fn compose_for_bake(names: &[&str]) -> String {
    compose_with(names, BAKE_SUBSTITUTIONS)
}

/// Test helper: the WGSL struct `struct_name` of `module_name` (composed with its
/// dependencies, parsed by naga — no adapter) has `rust_size` bytes and exactly the members
/// `members`, in order, at the given byte offsets of its Rust twin (`std::mem::offset_of!`).
#[cfg(test)]
pub(crate) fn assert_layout(module_name: &str, struct_name: &str, rust_size: usize, members: &[(&str, usize)]) {
    let source = compose(&[module_name]);
    let module = naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| panic!("{module_name}: {}", e.emit_to_string(&source)));
    let (_, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(struct_name))
        .unwrap_or_else(|| panic!("no struct {struct_name} in {module_name}"));
    let naga::TypeInner::Struct { members: wgsl, span } = &ty.inner else { panic!("{struct_name} is not a struct") };
    let names: Vec<&str> = wgsl.iter().map(|m| m.name.as_deref().unwrap_or("?")).collect();
    let expected: Vec<&str> = members.iter().map(|m| m.0).collect();
    assert_eq!(names, expected, "{struct_name}: WGSL members vs the Rust twin's list");
    for (m, (name, offset)) in wgsl.iter().zip(members) {
        assert_eq!(m.offset as usize, *offset, "{struct_name}.{name}: WGSL offset {} vs Rust {offset}", m.offset);
    }
    assert_eq!(*span as usize, rust_size, "{struct_name}: WGSL size {span} vs Rust {rust_size}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    #[test]
    fn every_module_parses_with_its_declared_dependencies() {
        for m in MODULES.iter().filter(|m| !NEEDS_USER_BINDING.contains(&m.name)) {
            let source = compose(&[m.name]);
            if let Err(e) = naga::front::wgsl::parse_str(&source) {
                panic!("{} composed from its declared dependencies does not parse:\n{}", m.name, e.emit_to_string(&source));
            }
        }
    }

    #[test]
    fn the_sun_disk_formulas_live_only_in_sun_disk_wgsl() {
        // One WGSL home (sun_disk.wgsl, twin of sun_disk.rs) for the disk's visible-fraction
        // smoothstep and its limb darkening: no other module may write them again.
        for m in MODULES.iter().filter(|m| m.name != "sun_disk.wgsl") {
            for copy in ["(3.0 - 2.0 * x)", "smoothstep(", "LIMB_U"] {
                assert!(!m.source.contains(copy), "{} repeats the sun disk's formula ({copy}): use sun_disk.wgsl", m.name);
            }
        }
    }

    #[test]
    fn sun_disk_constants_match_their_rust_twins() {
        let wgsl = module("sun_disk.wgsl").unwrap().source;
        let u = crate::sun_disk::LIMB_DARKENING_U;
        assert!(wgsl.contains(&format!("const SUN_DISK_LIMB_U: f32 = {u};")), "sun_disk.wgsl's limb-darkening u is not {u}");
    }

    #[test]
    fn atmosphere_uniforms_match_atmosphere_wgsl() {
        use crate::atmosphere::AtmosphereUniforms as A;
        let d = offset_of!(A, densities);
        assert_layout(
            "atmosphere.wgsl",
            "Atmosphere",
            size_of::<A>(),
            &[
                ("bottom_radius", offset_of!(A, bottom_radius)),
                ("top_radius", offset_of!(A, top_radius)),
                ("mu_s_min", offset_of!(A, mu_s_min)),
                ("sun_angular_radius", offset_of!(A, sun_angular_radius)),
                ("rayleigh_scattering", offset_of!(A, rayleigh_scattering)),
                ("mie_scattering", offset_of!(A, mie_scattering)),
                ("mie_extinction", offset_of!(A, mie_extinction)),
                ("absorption_extinction", offset_of!(A, absorption_extinction)),
                ("solar_irradiance", offset_of!(A, solar_irradiance)),
                ("rayleigh_density", d),
                ("mie_density", d + 48),
                ("absorption_density", d + 96),
            ],
        );
    }

    #[test]
    fn every_file_is_a_module_and_dependencies_come_first() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        for entry in std::fs::read_dir(dir).unwrap() {
            let name = entry.unwrap().file_name().into_string().unwrap();
            if name.ends_with(".wgsl") {
                assert!(module(&name).is_some(), "{name} is not declared in MODULES");
            }
        }
        let text = compose(&["aerial_pass.wgsl"]);
        let at = |n: &str| text.find(&format!("// ---- {n} ----")).unwrap_or_else(|| panic!("{n} missing"));
        assert!(at("geometry.wgsl") < at("mapping.wgsl") && at("mapping.wgsl") < at("sky.wgsl") && at("sky.wgsl") < at("aerial.wgsl"));
        assert_eq!(text.matches("// ---- sky.wgsl ----").count(), 1, "each module once");
    }
}
