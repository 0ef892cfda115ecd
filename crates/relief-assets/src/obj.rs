//! OBJ/MTL import through `tobj`: polygons triangulated (fans), one index per vertex, `Ka Kd Ks Ns
//! d/Tr Ke`, `map_Kd`, and `norm` / `map_Bump` / `bump` with their `-bm` multiplier.
//!
//! OBJ's conventions differ from Relief's in one place only: `vt` has v pointing *up* the image
//! (origin bottom-left), so every UV goes through [`geometry::v_up_uv_to_relief`] once, here. Positions and
//! normals are already right-handed with +Y up. Missing normals are generated smooth (OBJ
//! exporters that omit them mean a smooth surface); tangents come from MikkTSpace where a normal map
//! is used. MTL colours are taken as linear RGB, as Blender writes them.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};
use relief_core::heightmap::{HeightField, NormalFilter, normal_map_rgba8};
use relief_core::texture::{ColorSpace, Texture, TextureId};
use relief_core::{AlphaMode, Material, NormalMapMode};

use crate::geometry::{self, GeometryError, MissingNormals, RawPrimitive, Shading};
use crate::images::{self, Decoded};
use crate::{ImportError, Imported, ImportedNode};

/// A texture statement's options and file: `map_Bump -bm 0.5 -o 0 0 file name.png`.
#[derive(Debug, PartialEq)]
pub struct TextureStatement {
    /// `-bm`: bump multiplier (1 when absent).
    pub bump_multiplier: f32,
    pub file: String,
}

/// Parses the options MTL allows before a texture's file name; the file name may contain spaces.
pub fn parse_texture_statement(s: &str) -> TextureStatement {
    let tokens: Vec<&str> = s.split_whitespace().collect();
    let mut bump_multiplier = 1.0;
    let mut i = 0;
    while i < tokens.len() {
        let numeric = |t: Option<&&str>| t.is_some_and(|t| t.parse::<f32>().is_ok());
        let args = match tokens[i] {
            "-bm" => {
                if let Some(v) = tokens.get(i + 1).and_then(|t| t.parse::<f32>().ok()) {
                    bump_multiplier = v;
                }
                1
            }
            "-blendu" | "-blendv" | "-boost" | "-texres" | "-clamp" | "-imfchan" | "-type" | "-cc" => 1,
            "-mm" => 2,
            // Up to three numbers follow.
            "-o" | "-s" | "-t" => (1..=3).take_while(|k| numeric(tokens.get(i + k))).count(),
            _ => break,
        };
        i += 1 + args;
    }
    TextureStatement { bump_multiplier, file: tokens.get(i..).unwrap_or_default().join(" ") }
}

struct ObjImporter {
    path: PathBuf,
    model_dir: PathBuf,
    /// (file, sRGB, bump slot, -bm bits) → (texture, converted from a height map).
    textures: HashMap<(PathBuf, bool, bool, u32), (TextureId, bool)>,
    out: Imported,
}

impl ObjImporter {
    /// `file` relative to the MTL's folder; failing that, the same file name beside the model
    /// (absolute and Windows paths from other machines point nowhere here).
    fn resolve(&self, mtl_dir: &Path, file: &str) -> PathBuf {
        let file = file.replace('\\', "/");
        let direct = mtl_dir.join(&file);
        if direct.is_file() {
            return direct;
        }
        match Path::new(&file).file_name() {
            Some(name) if self.model_dir.join(name).is_file() => self.model_dir.join(name),
            _ => direct,
        }
    }

    /// Loads (once) the texture for a statement; with `bump`, a grey image is a height map and is
    /// converted to a normal map (the second value says so).
    fn texture_of(
        &mut self,
        mtl_dir: &Path,
        statement: &TextureStatement,
        color_space: ColorSpace,
        bump: bool,
    ) -> (TextureId, bool) {
        let file = self.resolve(mtl_dir, &statement.file);
        let key = (file.clone(), color_space == ColorSpace::Srgb, bump, statement.bump_multiplier.to_bits());
        if let Some(&done) = self.textures.get(&key) {
            return done;
        }
        let mut from_height = false;
        let texture = match images::decode_file(&file) {
            Ok(decoded) if bump && decoded.is_greyscale() => {
                from_height = true;
                height_to_normal_texture(&decoded, statement.bump_multiplier)
            }
            Ok(decoded) => decoded.to_texture(color_space),
            Err(e) => {
                self.out.warn(format!(
                    "{}: texture `{}` cannot be used ({e}); a magenta/black checker stands in",
                    self.path.display(),
                    statement.file
                ));
                images::fallback_texture(color_space)
            }
        };
        let id = self.out.textures.len();
        self.out.textures.push(texture);
        self.textures.insert(key, (id, from_height));
        (id, from_height)
    }

    fn material(&mut self, m: &tobj::Material, mtl_dir: &Path) -> Material {
        let rgb = |c: Option<[f32; 3]>, default: Vec3| c.map_or(default, Vec3::from);
        let defaults = Material::default();
        let mut out = Material {
            ambient: rgb(m.ambient, defaults.ambient),
            diffuse: rgb(m.diffuse, defaults.diffuse),
            specular: rgb(m.specular, defaults.specular),
            emissive: rgb(m.emissive, defaults.emissive),
            shininess: m.shininess.filter(|s| s.is_finite()).map_or(defaults.shininess, |s| s.clamp(1.0, 4096.0)),
            ..defaults
        };
        // `d` is opacity; `Tr` (some exporters) is its complement.
        let transparency = m.unknown_param.get("Tr").and_then(|t| t.trim().parse::<f32>().ok());
        out.opacity = m.dissolve.or(transparency.map(|t| 1.0 - t)).unwrap_or(1.0).clamp(0.0, 1.0);
        if out.opacity < 1.0 {
            out.alpha_mode = AlphaMode::Blend;
        }
        if let Some(map) = &m.diffuse_texture {
            let statement = parse_texture_statement(map);
            out.diffuse_texture = Some(self.texture_of(mtl_dir, &statement, ColorSpace::Srgb, false).0);
        }
        // `norm` names a normal map outright; `map_Bump`/`bump` is a height map by the MTL
        // specification but a normal map in most exports, so the image decides (see `texture`).
        let (normal, bump) = match (m.unknown_param.get("norm"), &m.normal_texture) {
            (Some(norm), _) => (Some(norm), false),
            (None, Some(bump)) => (Some(bump), true),
            (None, None) => (None, false),
        };
        if let Some(map) = normal {
            let statement = parse_texture_statement(map);
            let (id, from_height) = self.texture_of(mtl_dir, &statement, ColorSpace::Linear, bump);
            out.normal_texture = Some(id);
            out.normal_mode = NormalMapMode::TangentSpace;
            // A converted height map already has -bm in its slopes.
            out.normal_scale = if from_height { 1.0 } else { statement.bump_multiplier };
        }
        out
    }
}

/// A grey height image (0..1 from black to white) to a tangent-space normal map, OpenGL convention.
fn height_to_normal_texture(decoded: &Decoded, multiplier: f32) -> Texture {
    let w = decoded.width;
    let field = HeightField::new(w, decoded.height, |x, y| {
        f32::from(decoded.rgba8[(y as usize * w as usize + x as usize) * 4]) / 255.0
    });
    let rgba8 = normal_map_rgba8(&field, geometry::BUMP_STRENGTH * multiplier, NormalFilter::Sobel);
    Decoded { width: w, height: decoded.height, rgba8 }.to_texture(ColorSpace::Linear)
}

pub fn import(path: &Path) -> Result<Imported, ImportError> {
    crate::uri::check_readable(path).map_err(|source| ImportError::Io { path: path.to_path_buf(), source })?;
    let file = std::fs::File::open(path).map_err(|source| ImportError::Io { path: path.to_path_buf(), source })?;
    let model_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    // Loading the MTL through this callback records where it is, since its textures are relative
    // to it rather than to the OBJ.
    let mtl_dirs: std::cell::RefCell<Vec<PathBuf>> = Default::default();
    let (models, materials) = tobj::load_obj_buf(&mut std::io::BufReader::new(file), &options, |mtl| {
        let mtl_path = model_dir.join(mtl);
        mtl_dirs.borrow_mut().push(mtl_path.parent().map(Path::to_path_buf).unwrap_or_default());
        // A device or an oversized file is refused before tobj reads it (it reads to the end).
        if crate::uri::check_readable(&mtl_path).is_err() {
            return Err(tobj::LoadError::OpenFileFailed);
        }
        tobj::load_mtl(&mtl_path)
    })
    .map_err(|source| ImportError::Obj { path: path.to_path_buf(), source })?;

    let mut importer = ObjImporter {
        path: path.to_path_buf(),
        model_dir: model_dir.clone(),
        textures: HashMap::new(),
        out: Imported::default(),
    };
    let materials = match materials {
        Ok(m) => m,
        Err(e) => {
            importer
                .out
                .warn(format!("{}: material library cannot be read ({e}); default materials used", path.display()));
            Vec::new()
        }
    };
    let mtl_dir = mtl_dirs.borrow().last().cloned().unwrap_or_else(|| model_dir.clone());
    for m in &materials {
        let material = importer.material(m, &mtl_dir);
        importer.out.materials.push(material);
    }
    let mut default_material = None;
    let mut root =
        ImportedNode::new(path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned()), None);
    for model in models {
        let m = &model.mesh;
        if m.indices.is_empty() {
            importer.out.warn(format!("{}: object `{}` has no faces; skipped", path.display(), model.name));
            continue;
        }
        let material = match m.material_id.filter(|&i| i < importer.out.materials.len()) {
            Some(i) => i,
            None => *default_material.get_or_insert_with(|| {
                importer.out.materials.push(Material::default());
                importer.out.materials.len() - 1
            }),
        };
        let fail = |why: String| ImportError::ObjMesh { path: path.to_path_buf(), name: model.name.clone(), why };
        let vertex_count = m.positions.len() / 3;
        let attribute = |values: &[f32], n: usize, name: &str| -> Result<Option<Vec<f32>>, ImportError> {
            match values.len() {
                0 => Ok(None),
                len if len == vertex_count * n => Ok(Some(values.to_vec())),
                len => Err(fail(format!("{len} {name} values for {vertex_count} vertices"))),
            }
        };
        let raw = RawPrimitive {
            name: model.name.clone(),
            positions: m.positions.chunks_exact(3).map(Vec3::from_slice).collect(),
            normals: attribute(&m.normals, 3, "normal")?.map(|v| v.chunks_exact(3).map(Vec3::from_slice).collect()),
            uv0: attribute(&m.texcoords, 2, "texture coordinate")?
                .map(|v| v.chunks_exact(2).map(|c| geometry::v_up_uv_to_relief(Vec2::from_slice(c))).collect()),
            colors: attribute(&m.vertex_color, 3, "colour")?
                .map(|v| v.chunks_exact(3).map(|c| Vec3::from_slice(c).extend(1.0)).collect::<Vec<Vec4>>()),
            indices: m.indices.clone(),
            ..Default::default()
        };
        let mat = &importer.out.materials[material];
        let shading = Shading {
            normal_mapped: mat.normal_texture.is_some() && raw.uv0.is_some(),
            normal_uv_set: 0,
            missing_normals: MissingNormals::Smooth,
        };
        let imported = geometry::finish(raw, shading, &mut importer.out.warnings).map_err(|e| match e {
            GeometryError::Invalid(why) => fail(why),
            GeometryError::Mesh(source) => {
                ImportError::Mesh { path: path.to_path_buf(), name: model.name.clone(), source }
            }
        })?;
        root.instances.push((importer.out.meshes.len(), material));
        importer.out.meshes.push(imported);
    }
    importer.out.nodes.push(root);
    Ok(importer.out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_flip_maps_obj_corners_to_image_corners() {
        // OBJ (0, 0) is the image's bottom-left: Relief's (0, 1).
        assert_eq!(geometry::v_up_uv_to_relief(Vec2::ZERO), Vec2::new(0.0, 1.0));
        assert_eq!(geometry::v_up_uv_to_relief(Vec2::new(1.0, 1.0)), Vec2::new(1.0, 0.0));
    }

    #[test]
    fn texture_statements_parse_options_and_spaced_names() {
        assert_eq!(
            parse_texture_statement("-bm 0.5 -o 0.1 0.2 -clamp on my normal.png"),
            TextureStatement { bump_multiplier: 0.5, file: "my normal.png".into() }
        );
        assert_eq!(
            parse_texture_statement("plain.png"),
            TextureStatement { bump_multiplier: 1.0, file: "plain.png".into() }
        );
        assert_eq!(parse_texture_statement("-s 2 x.png").file, "x.png");
    }
}
