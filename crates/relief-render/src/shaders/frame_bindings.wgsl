// Group 0, shared by every pass: the frame uniforms, the light list and the cluster lists.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
// Per cluster: (offset into cluster_indices, count).
@group(0) @binding(2) var<storage, read> cluster_headers: array<vec2<u32>>;
@group(0) @binding(3) var<storage, read> cluster_indices: array<u32>;
