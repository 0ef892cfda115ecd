//! Meshes, materials and textures as scripts see them: handles into the world's asset lists.
//! Materials are edited in place (`m.diffuse = rgb(…)`), so every model using one changes.
//! Texture files are read only from the script's folder and the `--allow-path` folders.

use std::path::{Component, Path, PathBuf};

use glam::Vec3;
use mlua::{Lua, MetaMethod, Table, UserData, UserDataMethods, Value as LuaValue};
use relief_core::property::TextureId;
use relief_core::texture::{ColorSpace, Filter, Texture, Wrap};
use relief_core::{AlphaMode, Material, Mesh, NormalMapMode, ShadingModel, SurfaceDetail, primitives};

use crate::charge;
use crate::convert::type_name;
use crate::entity::push_entity;
use crate::error::where_error;
use crate::handle::{MaterialHandle, MeshHandle, TextureHandle, is_same};
use crate::math::Math;
use crate::outside::{ENTITY_BYTES, MATERIAL_BYTES, mesh_bytes};
use crate::state::shared;

pub(crate) const MATERIAL_FIELDS: &[&str] = &[
    "diffuse",
    "ambient",
    "specular",
    "emissive",
    "shininess",
    "opacity",
    "alpha_mode",
    "alpha_cutoff",
    "diffuse_texture",
    "normal_texture",
    "normal_mode",
    "normal_scale",
    "normal_green_down",
    "normal_two_channel",
    "height_texture",
    "height_scale",
    "displacement_levels",
    "displacement_edge_pixels",
    "surface_detail",
    "parallax_shadows",
    "parallax_depth_offset",
    "shading",
    "shader",
    "metallic",
    "roughness",
    "unlit",
];

fn colour3(value: &LuaValue, field: &str) -> Result<Vec3, String> {
    match Math::of(value) {
        Some(Math::C(c) | Math::V4(c)) => Ok(c.truncate()),
        Some(Math::V3(v)) => Ok(v),
        _ => Err(format!("material `{field}` must be a colour (rgb(r, g, b), linear), not a {}", type_name(value))),
    }
}

fn number(value: &LuaValue, field: &str) -> Result<f32, String> {
    let n = match value {
        LuaValue::Integer(i) => *i as f32,
        LuaValue::Number(n) => *n as f32,
        other => return Err(format!("material `{field}` must be a number, not a {}", type_name(other))),
    };
    if n.is_finite() { Ok(n) } else { Err(format!("material `{field}` must be finite")) }
}

fn word<'a>(value: &LuaValue, field: &str, options: &[&'a str]) -> Result<&'a str, String> {
    let s = match value {
        LuaValue::String(s) => s.to_string_lossy(),
        other => return Err(format!("material `{field}` must be a string, not a {}", type_name(other))),
    };
    options
        .iter()
        .find(|o| **o == s)
        .copied()
        .ok_or_else(|| format!("material `{field}` = \"{s}\" is not one of: {}", options.join(", ")))
}

fn texture(value: &LuaValue, field: &str, texture_count: usize) -> Result<Option<usize>, String> {
    match value {
        LuaValue::Nil | LuaValue::Boolean(false) => Ok(None),
        LuaValue::UserData(ud) if ud.is::<TextureHandle>() => {
            let id = ud.borrow::<TextureHandle>().map_err(|e| e.to_string())?.0.0 as usize;
            if id >= texture_count {
                return Err(format!("material `{field}`: texture#{id} does not exist in this world"));
            }
            Ok(Some(id))
        }
        other => Err(format!(
            "material `{field}` must be a texture (relief.texture.load or relief.texture.brick_*) or nil, not a {}",
            type_name(other)
        )),
    }
}

/// Sets one field of a material from a script value.
pub(crate) fn set_material_field(
    m: &mut Material,
    field: &str,
    value: &LuaValue,
    texture_count: usize,
) -> Result<(), String> {
    match field {
        "diffuse" => m.diffuse = colour3(value, field)?,
        "ambient" => m.ambient = colour3(value, field)?,
        "specular" => m.specular = colour3(value, field)?,
        "emissive" => m.emissive = colour3(value, field)?,
        "shininess" => m.shininess = number(value, field)?.max(0.0),
        "opacity" => m.opacity = number(value, field)?.clamp(0.0, 1.0),
        "alpha_cutoff" => m.alpha_cutoff = number(value, field)?.clamp(0.0, 1.0),
        "normal_scale" => m.normal_scale = number(value, field)?,
        "metallic" => m.metallic = number(value, field)?.clamp(0.0, 1.0),
        "roughness" => m.roughness = number(value, field)?.clamp(0.0, 1.0),
        "alpha_mode" => {
            m.alpha_mode = match word(value, field, &["opaque", "mask", "blend"])? {
                "mask" => AlphaMode::Mask,
                "blend" => AlphaMode::Blend,
                _ => AlphaMode::Opaque,
            }
        }
        "normal_mode" => {
            m.normal_mode = match word(value, field, &["tangent", "object", "none"])? {
                "tangent" => NormalMapMode::TangentSpace,
                "object" => NormalMapMode::ObjectSpace,
                _ => NormalMapMode::None,
            }
        }
        "shading" => {
            let s = word(value, field, &["blinn-phong", "phong", "pbr"])?;
            m.shading = ShadingModel::parse(s).unwrap_or_default();
        }
        "height_scale" => m.height_scale = number(value, field)?,
        "displacement_levels" => {
            let levels = number(value, field)?;
            if !((0.0..=8.0).contains(&levels) && levels.fract() == 0.0) {
                return Err(format!("`displacement_levels` is a whole number from 0 to 8, not {levels}"));
            }
            m.displacement_levels = levels as u32;
        }
        "displacement_edge_pixels" => {
            let pixels = number(value, field)?;
            if pixels < 0.0 {
                return Err(format!(
                    "`displacement_edge_pixels` is a number of pixels, 0 or more (0 refines uniformly), not {pixels}"
                ));
            }
            m.displacement_edge_pixels = pixels;
        }
        "surface_detail" => {
            let names = SurfaceDetail::ALL.map(|(name, _)| name);
            m.surface_detail = SurfaceDetail::parse(word(value, field, &names)?).unwrap_or_default();
        }
        "normal_green_down" | "unlit" | "normal_two_channel" | "parallax_shadows" | "parallax_depth_offset" => {
            match value {
                LuaValue::Boolean(b) if field == "unlit" => m.unlit = *b,
                LuaValue::Boolean(b) if field == "normal_two_channel" => m.normal_two_channel = *b,
                LuaValue::Boolean(b) if field == "parallax_shadows" => m.parallax_shadows = *b,
                LuaValue::Boolean(b) if field == "parallax_depth_offset" => m.parallax_depth_offset = *b,
                LuaValue::Boolean(b) => m.normal_green_down = *b,
                other => return Err(format!("material `{field}` must be true or false, not a {}", type_name(other))),
            }
        }
        "shader" => {
            m.custom_shader = match value {
                LuaValue::Nil => None,
                LuaValue::String(source) => {
                    Some(source.to_str().map_err(|e| format!("material `shader`: {e}"))?.as_ref().into())
                }
                other => {
                    return Err(format!(
                        "material `shader` must be WGSL source defining custom_shade (a string) or nil, not a {}",
                        type_name(other)
                    ));
                }
            }
        }
        "diffuse_texture" => m.diffuse_texture = texture(value, field, texture_count)?,
        "normal_texture" => m.normal_texture = texture(value, field, texture_count)?,
        "height_texture" => m.height_texture = texture(value, field, texture_count)?,
        _ => return Err(format!("materials have no field `{field}`; they have: {}", MATERIAL_FIELDS.join(", "))),
    }
    Ok(())
}

fn get_material_field(lua: &Lua, m: &Material, field: &str) -> mlua::Result<LuaValue> {
    let colour = |v: Vec3| Math::C(v.extend(1.0)).into_lua(lua);
    let tex = |t: Option<usize>| -> mlua::Result<LuaValue> {
        match t {
            Some(t) => Ok(LuaValue::UserData(lua.create_userdata(TextureHandle(TextureId(t as u32)))?)),
            None => Ok(LuaValue::Nil),
        }
    };
    let s = |s: &str| Ok(LuaValue::String(lua.create_string(s)?));
    match field {
        "diffuse" => colour(m.diffuse),
        "ambient" => colour(m.ambient),
        "specular" => colour(m.specular),
        "emissive" => colour(m.emissive),
        "shininess" => Ok(LuaValue::Number(m.shininess as f64)),
        "opacity" => Ok(LuaValue::Number(m.opacity as f64)),
        "alpha_cutoff" => Ok(LuaValue::Number(m.alpha_cutoff as f64)),
        "normal_scale" => Ok(LuaValue::Number(m.normal_scale as f64)),
        "metallic" => Ok(LuaValue::Number(m.metallic as f64)),
        "roughness" => Ok(LuaValue::Number(m.roughness as f64)),
        "normal_green_down" => Ok(LuaValue::Boolean(m.normal_green_down)),
        "normal_two_channel" => Ok(LuaValue::Boolean(m.normal_two_channel)),
        "height_scale" => Ok(LuaValue::Number(m.height_scale as f64)),
        "displacement_levels" => Ok(LuaValue::Number(f64::from(m.displacement_levels))),
        "displacement_edge_pixels" => Ok(LuaValue::Number(f64::from(m.displacement_edge_pixels))),
        "surface_detail" => s(m.surface_detail.name()),
        "parallax_shadows" => Ok(LuaValue::Boolean(m.parallax_shadows)),
        "parallax_depth_offset" => Ok(LuaValue::Boolean(m.parallax_depth_offset)),
        "unlit" => Ok(LuaValue::Boolean(m.unlit)),
        "shader" => match &m.custom_shader {
            Some(source) => s(source),
            None => Ok(LuaValue::Nil),
        },
        "alpha_mode" => s(match m.alpha_mode {
            AlphaMode::Opaque => "opaque",
            AlphaMode::Mask => "mask",
            AlphaMode::Blend => "blend",
        }),
        "normal_mode" => s(match m.normal_mode {
            NormalMapMode::TangentSpace => "tangent",
            NormalMapMode::ObjectSpace => "object",
            NormalMapMode::None => "none",
        }),
        "shading" => s(match m.shading {
            ShadingModel::BlinnPhong => "blinn-phong",
            ShadingModel::Phong => "phong",
            ShadingModel::Pbr => "pbr",
        }),
        "diffuse_texture" => tex(m.diffuse_texture),
        "normal_texture" => tex(m.normal_texture),
        "height_texture" => tex(m.height_texture),
        "id" => Ok(LuaValue::Integer(0)),
        _ => Err(where_error(
            lua,
            format!("materials have no field `{field}`; they have: {}", MATERIAL_FIELDS.join(", ")),
        )),
    }
}

impl UserData for MaterialHandle {
    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        methods.add_meta_method(MetaMethod::Index, |lua, h, field: String| {
            if field == "id" {
                return Ok(LuaValue::Integer(i64::from(h.0.0)));
            }
            let m = shared(lua)?.world.material(h.0).map_err(|e| where_error(lua, e))?;
            get_material_field(lua, &m, &field)
        });
        methods.add_meta_method(MetaMethod::NewIndex, |lua, h, (field, value): (String, LuaValue)| {
            let world = shared(lua)?.world.clone();
            let count = world.texture_count();
            world
                .update_material(h.0, |m| set_material_field(m, &field, &value, count))
                .map_err(|e| where_error(lua, e))?
                .map_err(|e| where_error(lua, e))
        });
        methods.add_meta_method(MetaMethod::ToString, |_, h, ()| Ok(format!("material#{}", h.0.0)));
        methods.add_meta_method(MetaMethod::Eq, |_, h, o: LuaValue| Ok(is_same::<MaterialHandle>(&o, *h)));
    }
}

/// `relief.material{…}`.
pub(crate) fn create_material(lua: &Lua, args: Option<Table>) -> mlua::Result<MaterialHandle> {
    let world = shared(lua)?.world.clone();
    let count = world.texture_count();
    let mut m = Material::default();
    let mut mode_given = false;
    if let Some(args) = args {
        for pair in args.pairs::<LuaValue, LuaValue>() {
            let (key, value) = pair?;
            let LuaValue::String(key) = key else {
                return Err(where_error(lua, "relief.material takes a table of named fields"));
            };
            let key = key.to_string_lossy();
            mode_given |= key == "normal_mode";
            set_material_field(&mut m, &key, &value, count)
                .map_err(|e| where_error(lua, format!("relief.material: {e}")))?;
        }
    }
    // A normal texture with no mode given is meant to be used, and most maps are tangent-space.
    if m.normal_texture.is_some() && !mode_given {
        m.normal_mode = NormalMapMode::TangentSpace;
    }
    charge::add_asset(lua, "a new material", MATERIAL_BYTES)?;
    Ok(MaterialHandle(world.add_material(m)))
}

fn positive(lua: &Lua, what: &str, v: Option<f64>, default: f32) -> mlua::Result<f32> {
    let v = v.map_or(default, |v| v as f32);
    if !(v.is_finite() && v > 0.0) {
        return Err(where_error(lua, format!("{what} must be a finite number greater than 0, not {v}")));
    }
    Ok(v)
}

fn count(lua: &Lua, what: &str, v: Option<i64>, default: u32, min: u32) -> mlua::Result<u32> {
    const MAX: u32 = 1024;
    let v = v.unwrap_or(i64::from(default));
    if v < i64::from(min) || v > i64::from(MAX) {
        return Err(where_error(lua, format!("{what} must be a whole number from {min} to {MAX}, not {v}")));
    }
    Ok(v as u32)
}

fn add_mesh(lua: &Lua, mesh: Mesh) -> mlua::Result<MeshHandle> {
    let bytes = mesh_bytes(&mesh);
    charge::add_asset(lua, &format!("a mesh of {bytes} bytes"), bytes)?;
    Ok(MeshHandle(shared(lua)?.world.add_mesh(mesh)))
}

/// `relief.mesh`: the built-in primitives (sizes in scene units).
pub(crate) fn mesh_table(lua: &Lua) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    t.set(
        "cube",
        lua.create_function(|lua, size: Option<f64>| {
            add_mesh(lua, primitives::cube(positive(lua, "relief.mesh.cube: size", size, 1.0)?))
        })?,
    )?;
    t.set(
        "quad",
        lua.create_function(|lua, (w, h): (Option<f64>, Option<f64>)| {
            let w = positive(lua, "relief.mesh.quad: width", w, 1.0)?;
            let h = positive(lua, "relief.mesh.quad: height", h, w)?;
            add_mesh(lua, primitives::quad(w, h))
        })?,
    )?;
    t.set(
        "plane",
        lua.create_function(|lua, (w, d): (Option<f64>, Option<f64>)| {
            let w = positive(lua, "relief.mesh.plane: width", w, 1.0)?;
            let d = positive(lua, "relief.mesh.plane: depth", d, w)?;
            add_mesh(lua, primitives::plane(w, d))
        })?,
    )?;
    t.set(
        "sphere",
        lua.create_function(|lua, (r, seg, rings): (Option<f64>, Option<i64>, Option<i64>)| {
            let r = positive(lua, "relief.mesh.sphere: radius", r, 0.5)?;
            let seg = count(lua, "relief.mesh.sphere: segments", seg, 32, 3)?;
            let rings = count(lua, "relief.mesh.sphere: rings", rings, 16, 2)?;
            add_mesh(lua, primitives::uv_sphere(r, seg, rings))
        })?,
    )?;
    t.set(
        "torus",
        lua.create_function(|lua, (major, minor, ms, ns): (Option<f64>, Option<f64>, Option<i64>, Option<i64>)| {
            let major = positive(lua, "relief.mesh.torus: major radius", major, 1.0)?;
            let minor = positive(lua, "relief.mesh.torus: minor radius", minor, 0.25)?;
            let ms = count(lua, "relief.mesh.torus: major segments", ms, 48, 3)?;
            let ns = count(lua, "relief.mesh.torus: minor segments", ns, 16, 3)?;
            add_mesh(lua, primitives::torus(major, minor, ms, ns))
        })?,
    )?;
    Ok(t)
}

/// `..` resolved without touching the file system, so a path that does not exist is still judged.
fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// Where a script may read `requested`: inside the script's folder or an allowed folder, judged
/// both before and after symlinks are resolved.
pub(crate) fn resolve_readable(script_dir: &Path, allowed: &[PathBuf], requested: &str) -> Result<PathBuf, String> {
    let p = Path::new(requested);
    let joined = normalize(&if p.is_absolute() { p.to_path_buf() } else { script_dir.join(p) });
    let inside = |q: &Path| allowed.iter().any(|root| q.starts_with(root));
    let refusal = || {
        let roots: Vec<String> = allowed.iter().map(|r| r.display().to_string()).collect();
        format!(
            "`{requested}` is outside the folders this script may read ({}); start relief with --allow-path DIR to allow another folder",
            roots.join(", ")
        )
    };
    if !inside(&joined) {
        return Err(refusal());
    }
    let canonical =
        joined.canonicalize().map_err(|e| format!("cannot open `{requested}` ({}): {e}", joined.display()))?;
    if !inside(&canonical) {
        return Err(refusal());
    }
    Ok(canonical)
}

fn load_texture(lua: &Lua, path: &str, options: Option<&Table>) -> mlua::Result<TextureHandle> {
    let shared = shared(lua)?;
    let fail = |m: String| where_error(lua, format!("relief.texture.load: {m}"));
    let mut srgb = true;
    let mut filter = Filter::Linear;
    let mut wrap = Wrap::Repeat;
    let mut mipmaps = true;
    if let Some(o) = options {
        for pair in o.pairs::<String, LuaValue>() {
            let (key, value) = pair?;
            match (key.as_str(), &value) {
                ("srgb", LuaValue::Boolean(b)) => srgb = *b,
                ("mipmaps", LuaValue::Boolean(b)) => mipmaps = *b,
                ("filter", LuaValue::String(s)) => {
                    filter = match s.to_string_lossy().as_str() {
                        "linear" => Filter::Linear,
                        "nearest" => Filter::Nearest,
                        other => return Err(fail(format!("filter \"{other}\" is not one of: linear, nearest"))),
                    }
                }
                ("wrap", LuaValue::String(s)) => {
                    wrap = match s.to_string_lossy().as_str() {
                        "repeat" => Wrap::Repeat,
                        "clamp" => Wrap::ClampToEdge,
                        "mirror" => Wrap::MirroredRepeat,
                        other => return Err(fail(format!("wrap \"{other}\" is not one of: repeat, clamp, mirror"))),
                    }
                }
                (k, v) => {
                    return Err(fail(format!(
                        "option `{k}` = {} is not understood; options are srgb (bool), mipmaps (bool), filter (\"linear\"/\"nearest\"), wrap (\"repeat\"/\"clamp\"/\"mirror\")",
                        type_name(v)
                    )));
                }
            }
        }
    }
    let resolved = resolve_readable(&shared.script_dir, &shared.allowed, path).map_err(fail)?;
    shared.read(&resolved);
    // The importers' bounded read: regular files only (a FIFO, device or folder is refused before
    // it is opened, so nothing blocks) and at most `MAX_FILE_BYTES`.
    let bytes = relief_assets::read_bounded(&resolved).map_err(|e| {
        fail(format!(
            "cannot read `{path}`: {e} (textures are read only from regular files of at most {} bytes)",
            relief_assets::MAX_FILE_BYTES
        ))
    })?;
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| fail(format!("cannot read `{path}`: {e}")))?;
    // The decoded image lives on the Rust heap: it may take only what the memory limit has left.
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(charge::room(lua)? as u64);
    reader.limits(limits);
    let image = reader
        .decode()
        .map_err(|e| fail(format!("cannot decode `{path}` (PNG, JPEG and WebP are supported): {e}")))?
        .into_rgba8();
    let (w, h) = image.dimensions();
    charge::add_asset(lua, &format!("the texture `{path}` ({w}×{h})"), image.as_raw().len())?;
    let space = if srgb { ColorSpace::Srgb } else { ColorSpace::Linear };
    let mut texture = Texture::new(w, h, image.into_raw(), space).map_err(|e| fail(format!("`{path}`: {e}")))?;
    texture.filter = filter;
    texture.wrap_u = wrap;
    texture.wrap_v = wrap;
    texture.mipmaps = mipmaps;
    Ok(TextureHandle(shared.world.add_texture(texture)))
}

/// `relief.load_model(path [, parent])`: imports a glTF or OBJ file found below the script's folder
/// (or an `--allow-path` folder) into the hierarchy, under a new entity named after the file, and
/// returns that entity.
pub(crate) fn load_model(
    lua: &Lua,
    path: &str,
    parent: Option<relief_core::world::EntityId>,
) -> mlua::Result<LuaValue> {
    let shared = shared(lua)?;
    let fail = |m: String| where_error(lua, format!("relief.load_model(\"{path}\"): {m}"));
    let resolved = resolve_readable(&shared.script_dir, &shared.allowed, path).map_err(fail)?;
    // The model file was checked above; the files it names (textures, buffers, material
    // libraries) must be inside the sandbox too. The importer asks before reading each, so one
    // outside is never read; the check after the import then refuses the whole model, naming it.
    let allowed = shared.allowed.clone();
    let policy: relief_assets::ReadPolicy = std::sync::Arc::new(move |file: &std::path::Path| {
        match file.canonicalize() {
            Ok(canonical) if !allowed.iter().any(|root| canonical.starts_with(root)) => {
                Err(format!("`{}` is outside the folders this script may read", file.display()))
            }
            // Inside, or not there at all (the read then fails as for any missing file).
            _ => Ok(()),
        }
    });
    let options = relief_assets::ImportOptions { read_policy: Some(policy), ..Default::default() };
    shared.read(&resolved);
    let (imported, _) = relief_assets::import_with(&resolved, &options).map_err(|e| fail(e.to_string()))?;
    for dependency in imported.dependencies.iter().filter(|d| d.is_file()) {
        shared.read(dependency);
        let inside = dependency
            .canonicalize()
            .is_ok_and(|canonical| shared.allowed.iter().any(|root| canonical.starts_with(root)));
        if !inside {
            let roots: Vec<String> = shared.allowed.iter().map(|r| r.display().to_string()).collect();
            return Err(fail(format!(
                "the model reads `{}`, which is outside the folders this script may read ({}); start relief with --allow-path DIR to allow another folder",
                dependency.display(),
                roots.join(", ")
            )));
        }
    }
    let world = &shared.world;
    let name = resolved.file_stem().map_or_else(|| "model".to_string(), |s| s.to_string_lossy().into_owned());
    let group = world
        .spawn(parent.unwrap_or_else(|| world.root()), relief_core::world::EntityKind::Entity, &name)
        .map_err(|e| fail(e.to_string()))?;
    let bytes = imported.meshes.iter().map(|m| mesh_bytes(&m.mesh)).sum::<usize>()
        + imported.textures.iter().map(|t| t.rgba8.len()).sum::<usize>()
        + imported.nodes.len() * ENTITY_BYTES;
    charge::add_asset(lua, &format!("the model `{path}` ({bytes} bytes of meshes, textures and entities)"), bytes)?;
    imported.instantiate(world, group).map_err(|e| fail(e.to_string()))?;
    Ok(LuaValue::UserData(push_entity(lua, group)?))
}

fn builtin_texture(lua: &Lua, name: &'static str, make: fn() -> Texture) -> mlua::Result<TextureHandle> {
    let shared = shared(lua)?;
    let mut cache = shared.builtin_textures.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(id) = cache.get(name) {
        return Ok(TextureHandle(*id));
    }
    let id = shared.world.add_texture(make());
    cache.insert(name, id);
    Ok(TextureHandle(id))
}

/// The most WGSL `relief.shader.load` reads, bytes.
const MAX_SHADER_BYTES: usize = 1 << 20;

/// `relief.shader.load(path)`: a WGSL file below the script's folder (or an `--allow-path` one),
/// as a string for a material's `shader`; a host that watches files reloads when it changes.
fn load_shader(lua: &Lua, path: &str) -> mlua::Result<String> {
    let shared = shared(lua)?;
    let fail = |m: String| where_error(lua, format!("relief.shader.load(\"{path}\"): {m}"));
    let resolved = resolve_readable(&shared.script_dir, &shared.allowed, path).map_err(fail)?;
    shared.read(&resolved);
    let bytes = relief_assets::read_bounded(&resolved).map_err(|e| fail(format!("cannot read it: {e}")))?;
    if bytes.len() > MAX_SHADER_BYTES {
        return Err(fail(format!("{} bytes is more than a shader may have ({MAX_SHADER_BYTES})", bytes.len())));
    }
    // Returned into Lua, whose own memory limit counts it.
    String::from_utf8(bytes).map_err(|e| fail(format!("not UTF-8 text: {e}")))
}

/// `relief.shader`.
pub(crate) fn shader_table(lua: &Lua) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    t.set(
        "load",
        lua.create_function(|lua, path: LuaValue| match path {
            LuaValue::String(p) => load_shader(lua, &p.to_string_lossy()),
            other => Err(where_error(
                lua,
                format!("relief.shader.load needs a path (a string), not a {}", type_name(&other)),
            )),
        })?,
    )?;
    Ok(t)
}

/// `relief.texture`.
pub(crate) fn texture_table(lua: &Lua) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    t.set(
        "load",
        lua.create_function(|lua, (path, options): (LuaValue, Option<Table>)| match path {
            LuaValue::String(p) => load_texture(lua, &p.to_string_lossy(), options.as_ref()),
            other => Err(where_error(
                lua,
                format!("relief.texture.load needs a path (a string), not a {}", type_name(&other)),
            )),
        })?,
    )?;
    t.set(
        "brick_diffuse",
        lua.create_function(|lua, ()| builtin_texture(lua, "brick_diffuse", relief_core::demo::brick_diffuse))?,
    )?;
    t.set(
        "brick_normal",
        lua.create_function(|lua, ()| builtin_texture(lua, "brick_normal", relief_core::demo::brick_normal))?,
    )?;
    t.set(
        "brick_height",
        lua.create_function(|lua, ()| builtin_texture(lua, "brick_height", relief_core::demo::brick_height_texture))?,
    )?;
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_judged_after_dot_dot_and_symlinks() {
        let base = std::env::temp_dir().join(format!("relief-script-paths-{}", std::process::id()));
        let dir = base.join("scene");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("ok.png"), b"x").unwrap();
        std::fs::write(base.join("secret.png"), b"x").unwrap();
        let dir = dir.canonicalize().unwrap();
        let allowed = vec![dir.clone()];
        assert!(resolve_readable(&dir, &allowed, "ok.png").is_ok());
        assert!(resolve_readable(&dir, &allowed, "./sub/../ok.png").is_ok());
        let e = resolve_readable(&dir, &allowed, "../secret.png").unwrap_err();
        assert!(e.contains("outside the folders"), "{e}");
        assert!(resolve_readable(&dir, &allowed, "/etc/passwd").unwrap_err().contains("outside"));
        assert!(resolve_readable(&dir, &allowed, "../nonexistent.png").unwrap_err().contains("outside"));
        #[cfg(unix)]
        {
            let link = dir.join("link.png");
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink(base.join("secret.png"), &link).unwrap();
            let e = resolve_readable(&dir, &allowed, "link.png").unwrap_err();
            assert!(e.contains("outside"), "a symlink out of the folder is refused: {e}");
        }
        let _ = std::fs::remove_dir_all(&base);
    }
}
