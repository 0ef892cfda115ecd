//! Relief's CPU side: mesh data and processing, materials, lights, cameras, and the CPU mirrors of the
//! shading equations the WGSL shaders evaluate. Nothing here touches the GPU, so all of it is tested
//! without an adapter.
//!
//! Conventions (written once, here and in `relief-render`'s `shader/types.wgsl`):
//! - World space is right-handed, +Y up; view space looks down −Z; clip depth is 0..1 (WebGPU).
//! - UV (0, 0) is the top-left texel of an image (glTF). Tangent-space +Y (a normal map's green) points
//!   *up* the image, towards decreasing v, as OpenGL-convention and glTF normal maps expect.
//! - Tangents are `Vec4`: xyz along +u, w = ±1 handedness, bitangent = cross(n, t.xyz) · w.
//! - Matrices are named `dst_from_src`; vectors carry their space as a suffix where two spaces meet.
//! - Angles in radians; colours linear RGB.

#![warn(missing_docs)]

pub mod camera;
pub mod clusters;
pub mod colour;
pub mod demo;
pub mod displacement;
pub mod heightmap;
pub mod light;
pub mod material;
pub mod mesh;
pub mod normals;
pub mod parallel;
pub mod primitives;
pub mod property;
pub mod scene;
pub mod shading;
pub mod tangents;
// The test suites' shared rules (skips, the corpus); not part of what a user of the library calls.
#[doc(hidden)]
pub mod test_support;
pub mod texture;
pub mod world;

pub use camera::{Camera, Projection};
pub use light::{Attenuation, Light, LightKind, LightType};
pub use material::{AlphaMode, Material, NormalMapMode, ShadingModel, SurfaceDetail};
pub use mesh::{Mesh, MeshError, OptionalAttributes};
pub use tangents::TangentMethod;
