// Quadrature along rays for the optical-depth pass: the f32 twin of baker/src/reference's
// optical_depth and rayleigh_column (read its module doc), and the sun disk's visible fraction.
// A segment [0, d] of the ray (r, μ) is split at its lowest point t*; each piece is
// integrated by composite Simpson in x ∈ [0, 1] with t = t* ± L·x², n intervals per piece.
// Needs atmosphere.wgsl and geometry.wgsl.

struct Node {
    t: f32,
    weight: f32,
}

struct RayNodes {
    t_low: f32,       // distance to the lowest point
    length_after: f32, // length of the piece after it
    n: u32,           // Simpson intervals per piece (even)
    count_before: u32, // nodes of the piece before t* (0 or n + 1)
    count: u32,       // all nodes
}

fn ray_nodes(r: f32, mu: f32, d: f32, n_requested: u32) -> RayNodes {
    var nodes: RayNodes;
    nodes.n = (max(n_requested, 2u) + 1u) & ~1u;
    nodes.t_low = clamp(-r * mu, 0.0, d);
    nodes.length_after = d - nodes.t_low;
    nodes.count_before = 0u;
    if (nodes.t_low > 0.0) {
        nodes.count_before = nodes.n + 1u;
    }
    var count_after = 0u;
    if (nodes.length_after > 0.0) {
        count_after = nodes.n + 1u;
        if (nodes.t_low > 0.0) {
            count_after = nodes.n; // t* is shared, with weight 0 in both pieces
        }
    }
    nodes.count = nodes.count_before + count_after;
    return nodes;
}

fn simpson_coefficient(i: u32, n: u32) -> f32 {
    if (i == 0u || i == n) {
        return 1.0;
    }
    if (i % 2u == 1u) {
        return 4.0;
    }
    return 2.0;
}

// Node k of the ray, in increasing t.
fn ray_node(nodes: RayNodes, k: u32) -> Node {
    let h = 1.0 / f32(nodes.n);
    var node: Node;
    if (k < nodes.count_before) {
        let i = nodes.n - k;
        let x = f32(i) * h;
        node.t = nodes.t_low * (1.0 - x * x);
        node.weight = h / 3.0 * simpson_coefficient(i, nodes.n) * 2.0 * nodes.t_low * x;
    } else {
        var i = k - nodes.count_before;
        if (nodes.t_low > 0.0) {
            i = i + 1u;
        }
        let x = f32(i) * h;
        node.t = nodes.t_low + nodes.length_after * x * x;
        node.weight = h / 3.0 * simpson_coefficient(i, nodes.n) * 2.0 * nodes.length_after * x;
    }
    return node;
}

fn optical_depth(atmosphere: Atmosphere, r: f32, mu: f32, d: f32, n: u32) -> vec3<f32> {
    let nodes = ray_nodes(r, mu, d, n);
    var tau = vec3<f32>(0.0);
    for (var k = 0u; k < nodes.count; k = k + 1u) {
        let node = ray_node(nodes, k);
        tau = tau + node.weight * extinction_at(atmosphere, altitude_along_ray(r, mu, node.t, atmosphere.bottom_radius));
    }
    return tau;
}

// Optical depth (RGB, as optical_depth) and Rayleigh column ∫ρ_R dt (m, A) of the segment
// [0, d] of the ray (r, μ), over the same nodes in one loop (each node's Rayleigh density
// serves both).
fn optical_depth_and_rayleigh_column(atmosphere: Atmosphere, r: f32, mu: f32, d: f32, n: u32) -> vec4<f32> {
    let nodes = ray_nodes(r, mu, d, n);
    var sum = vec4<f32>(0.0);
    for (var k = 0u; k < nodes.count; k = k + 1u) {
        let node = ray_node(nodes, k);
        let h = altitude_along_ray(r, mu, node.t, atmosphere.bottom_radius);
        let rayleigh = profile_density(atmosphere.rayleigh_density, h);
        let extinction = atmosphere.rayleigh_scattering.xyz * rayleigh
            + atmosphere.mie_extinction.xyz * profile_density(atmosphere.mie_density, h)
            + atmosphere.absorption_extinction.xyz * profile_density(atmosphere.absorption_density, h);
        sum = sum + node.weight * vec4<f32>(extinction, rayleigh);
    }
    return sum;
}

fn optical_depth_to_top(atmosphere: Atmosphere, r: f32, mu: f32, n: u32) -> vec3<f32> {
    return optical_depth(atmosphere, r, mu, distance_to_top(r, mu, atmosphere.top_radius), n);
}

// Fraction of the sun disk above the horizon at radius r (sun_disk.wgsl).
// The altitude h = r − bottom is passed separately because f32 cannot hold it inside r.
fn sun_visible_fraction(atmosphere: Atmosphere, r: f32, h: f32, mu_s: f32) -> f32 {
    return sun_disk_visible_fraction(r, h, mu_s, atmosphere.bottom_radius, atmosphere.sun_angular_radius);
}
