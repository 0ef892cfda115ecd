// The draw passes (forward, forward+ and the deferred G-buffer): one draw per object. The vertex
// layout and the world-space frame at a vertex, shared by both normal-mapping paths. Composed by
// forward/mod.rs after the shared library (types, colour, normals, lighting, light list, debug view).

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
};

struct Basis {
    position_world: vec3<f32>,
    frame: TangentFrame,
};

fn vertex_basis(v: VertexIn) -> Basis {
    var b: Basis;
    b.position_world = (object.world_from_local * vec4<f32>(v.position, 1.0)).xyz;
    let n_world = normalize(object.normal_from_local * v.normal);
    // Tangents follow the surface, so they take the upper 3x3 of world_from_local, not the
    // inverse transpose that normals take.
    let linear = mat3x3<f32>(
        object.world_from_local[0].xyz,
        object.world_from_local[1].xyz,
        object.world_from_local[2].xyz,
    );
    let handedness = select(1.0, -1.0, v.tangent.w < 0.0) * object.mirror_sign;
    b.frame = tangent_frame(n_world, linear * v.tangent.xyz, handedness);
    return b;
}
