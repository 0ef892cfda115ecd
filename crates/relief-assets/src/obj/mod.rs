//! OBJ/MTL import: polygons triangulated (fans), one vertex per distinct `v/vt/vn` corner, `Ka Kd
//! Ks Ns d/Tr Ke`, `map_Kd`, and `norm` / `map_Bump` / `bump` with their `-bm` multiplier.
//!
//! The OBJ text is parsed here and only the MTL libraries go through `tobj`: exporters write faces
//! whose corners carry different attributes (`f 1/1/1 2//1 3`), which `tobj`'s one-index output
//! cannot hold, and its errors say nothing of where. Every error here names the file and line.
//!
//! OBJ's conventions differ from Relief's in one place only: `vt` has v pointing *up* the image
//! (origin bottom-left), so every UV is flipped (`v' = 1 − v`) once, here, by the function the
//! importers share for it. Positions and
//! normals are already right-handed with +Y up. A corner without `vn` gets the smooth normal of its
//! position over the object's faces (OBJ exporters that omit normals mean a smooth surface); one
//! without `vt` gets UV (0, 0), as a mesh without UVs does. Tangents come from MikkTSpace where a
//! normal map is used. MTL colours are taken as linear RGB, as Blender writes them.
//!
//! [`Imported::dependencies`] lists each MTL library and every path a texture was looked for at,
//! found or not, so hot reload notices when one is written.
//!
//! `parse` reads the OBJ text into runs of faces and makes each run a mesh's vertices; `mtl` reads
//! the libraries through `tobj` and converts their materials and textures; this module ties them
//! into an [`Imported`].

mod mtl;
mod parse;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use relief_core::Material;
use relief_core::texture::TextureId;

use crate::budget::{BudgetItem, Meter};
use crate::geometry::{self, GeometryError, MissingNormals, Shading};
use crate::{ImportError, Imported, ImportedNode};

use mtl::load_mtl;
pub use mtl::{TextureStatement, parse_texture_statement};
use parse::{ParseError, RunError, parse_obj, run_to_raw};

/// One OBJ import in progress: where the model is, the textures read so far (each once per use),
/// the result being built and the budget it is charged to. `mtl` converts materials into it.
struct ObjImporter {
    path: PathBuf,
    model_dir: PathBuf,
    /// (file, sRGB, bump slot, -bm bits) → (texture, converted from a height map).
    textures: HashMap<(PathBuf, bool, bool, u32), (TextureId, bool)>,
    out: Imported,
    /// The caller's read policy, consulted before each material library or texture is read.
    options: crate::ImportOptions,
    /// The import's totals against `options.budget`.
    meter: Meter,
}

/// The material libraries an OBJ names, read from its text alone, for watching a model whose
/// import failed.
pub fn named_files(path: &Path) -> Vec<PathBuf> {
    let Ok(bytes) = crate::uri::read_bounded(path) else { return Vec::new() };
    let model_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    String::from_utf8_lossy(&bytes)
        .lines()
        .filter_map(|line| line.trim_start().strip_prefix("mtllib").filter(|rest| rest.starts_with([' ', '\t'])))
        .flat_map(|rest| library_paths(&model_dir, rest.trim()))
        .collect()
}

/// The files an `mtllib` statement names: its whole text when that is a file (names may contain
/// spaces), else each word (a statement may list several libraries).
fn library_paths(model_dir: &Path, text: &str) -> Vec<PathBuf> {
    let text = text.replace('\\', "/");
    let whole = model_dir.join(&text);
    let words: Vec<&str> = text.split_whitespace().collect();
    if whole.is_file() || words.len() < 2 { vec![whole] } else { words.iter().map(|w| model_dir.join(w)).collect() }
}

/// Imports an OBJ file and the MTL libraries it names, reading every other file under
/// `options`' read policy. [`crate::import`] calls it for `.obj`; an unreadable library or texture
/// is a warning, a malformed OBJ line an [`ImportError::ObjLine`].
pub fn import(path: &Path, options: &crate::ImportOptions) -> Result<Imported, ImportError> {
    let bytes =
        crate::uri::read_bounded(path).map_err(|source| ImportError::Io { path: path.to_path_buf(), source })?;
    // Object and file names in old exports are often Latin-1; a stray byte should cost a
    // character, not the file.
    let text = String::from_utf8_lossy(&bytes);
    let mut meter = Meter::new(options.budget);
    let obj = parse_obj(&text, &mut meter).map_err(|e| match e {
        ParseError::Line(e) => {
            ImportError::ObjLine { path: path.to_path_buf(), line: e.line, object: e.object, why: e.why }
        }
        ParseError::Over(over) => over.into_error(path),
    })?;
    drop(text);
    drop(bytes);
    let model_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut importer = ObjImporter {
        path: path.to_path_buf(),
        model_dir: model_dir.clone(),
        textures: HashMap::new(),
        out: Imported::default(),
        options: options.clone(),
        meter,
    };

    let mut material_of: HashMap<String, usize> = HashMap::new();
    let mut library_failed = false;
    for library in &obj.libraries {
        for mtl_path in library_paths(&model_dir, library) {
            importer.out.dependencies.push(mtl_path.clone());
            match importer.options.may_read(&mtl_path).and_then(|()| load_mtl(&mtl_path)) {
                Ok(materials) => {
                    // Textures are relative to the library, not to the OBJ.
                    let mtl_dir = mtl_path.parent().map(Path::to_path_buf).unwrap_or_else(|| model_dir.clone());
                    for m in &materials {
                        let material = importer.material(m, &mtl_dir)?;
                        // A name defined again means the later definition.
                        material_of.insert(m.name.clone(), importer.out.materials.len());
                        importer.out.materials.push(material);
                    }
                }
                Err(e) => {
                    library_failed = true;
                    importer.out.warn(format!(
                        "{}: material library {} cannot be read ({e}); default materials used",
                        path.display(),
                        mtl_path.display()
                    ));
                }
            }
        }
    }

    let mut default_material = None;
    let mut undefined = std::collections::HashSet::new();
    let mut root =
        ImportedNode::new(path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned()), None);
    for run in &obj.runs {
        let material = match run.material.as_ref().and_then(|name| material_of.get(name)) {
            Some(&i) => i,
            None => {
                // An unreadable library has been reported already; its names are expected to be missing.
                if let Some(name) = &run.material
                    && !library_failed
                    && undefined.insert(name.clone())
                {
                    importer.out.warn(format!(
                        "{}: material `{name}` is not defined in the material libraries; the default material is used",
                        path.display()
                    ));
                }
                *default_material.get_or_insert_with(|| {
                    importer.out.materials.push(Material::default());
                    importer.out.materials.len() - 1
                })
            }
        };
        let fail = |why: String| ImportError::ObjMesh { path: path.to_path_buf(), name: run.name.clone(), why };
        let raw = run_to_raw(&obj, run, &mut importer.meter).map_err(|e| match e {
            RunError::Line(line, why) => {
                ImportError::ObjLine { path: path.to_path_buf(), line, object: run.name.clone(), why }
            }
            RunError::Over(over) => over.into_error(path),
        })?;
        let mat = &importer.out.materials[material];
        let shading = Shading {
            normal_mapped: mat.normal_texture.is_some() && raw.uv0.is_some(),
            normal_uv_set: 0,
            missing_normals: MissingNormals::Smooth,
        };
        let imported = geometry::finish(raw, shading, &mut importer.out.warnings).map_err(|e| match e {
            GeometryError::Invalid(why) => fail(why),
            GeometryError::Mesh(source) => {
                ImportError::Mesh { path: path.to_path_buf(), name: run.name.clone(), source }
            }
        })?;
        importer.meter.take(BudgetItem::Instances, 1).map_err(|over| over.into_error(path))?;
        root.instances.push((importer.out.meshes.len(), material));
        importer.out.meshes.push(imported);
    }
    if obj.runs.is_empty() {
        importer.out.warn(format!("{}: no faces, so nothing to draw", path.display()));
    }
    if let Some((count, line)) = obj.short_faces {
        importer.out.warn(format!(
            "{}: {count} face(s) with fewer than three corners skipped (the first on line {line})",
            path.display()
        ));
    }
    importer.out.nodes.push(root);
    let mut seen = std::collections::HashSet::new();
    importer.out.dependencies.retain(|p| seen.insert(p.clone()));
    Ok(importer.out)
}
