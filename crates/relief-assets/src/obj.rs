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

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use relief_core::normals::{FALLBACK_NORMAL, smooth_normals};
use relief_core::texture::{ColorSpace, TextureId};
use relief_core::{AlphaMode, Material, NormalMapMode};

use crate::budget::{BudgetItem, Meter, Over};
use crate::geometry::{self, GeometryError, MissingNormals, RawPrimitive, Shading};
use crate::images;
use crate::{ImportError, Imported, ImportedNode};

/// A texture statement's options and file: `map_Bump -bm 0.5 -o 0 0 file name.png`.
#[derive(Debug, PartialEq)]
pub struct TextureStatement {
    /// `-bm`: bump multiplier (1 when absent).
    pub bump_multiplier: f32,
    /// The file name after the options, relative to the MTL file; it may hold spaces (each run of
    /// whitespace becomes one space).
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
    /// The caller's read policy, consulted before each material library or texture is read.
    options: crate::ImportOptions,
    /// The import's totals against `options.budget`.
    meter: Meter,
}

impl ObjImporter {
    /// `file` relative to the MTL's folder; failing that, the same file name beside the model
    /// (absolute and Windows paths from other machines point nowhere here). Both are recorded as
    /// dependencies whether or not they exist, so either one appearing later triggers a reload.
    fn resolve(&mut self, mtl_dir: &Path, file: &str) -> PathBuf {
        let file = file.replace('\\', "/");
        let direct = mtl_dir.join(&file);
        let beside = Path::new(&file).file_name().map(|name| self.model_dir.join(name)).filter(|b| *b != direct);
        // An empty name would make the folder itself a dependency, which changes with every file
        // written into it.
        if !file.trim().is_empty() {
            self.out.dependencies.push(direct.clone());
            self.out.dependencies.extend(beside.clone());
        }
        if direct.is_file() {
            return direct;
        }
        match beside {
            Some(beside) if beside.is_file() => beside,
            _ => direct,
        }
    }

    /// Loads (once) the texture for a statement; with `bump`, a grey image is a height map and is
    /// converted to a normal map (the second value says so). An unreadable image is a warning and
    /// the checker; one whose header takes the texels past the budget fails the import.
    fn texture_of(
        &mut self,
        mtl_dir: &Path,
        statement: &TextureStatement,
        color_space: ColorSpace,
        bump: bool,
    ) -> Result<(TextureId, bool), ImportError> {
        let file = self.resolve(mtl_dir, &statement.file);
        let key = (file.clone(), color_space == ColorSpace::Srgb, bump, statement.bump_multiplier.to_bits());
        if let Some(&done) = self.textures.get(&key) {
            return Ok(done);
        }
        let mut from_height = false;
        let decoded = match self.options.may_read(&file).and_then(|()| images::read_header(&file)) {
            Ok(header) => {
                // The header's size is counted before a texel is decoded.
                self.meter.take(BudgetItem::Texels, header.texels()).map_err(|over| over.into_error(&self.path))?;
                header.decode()
            }
            Err(e) => Err(e),
        };
        let texture = match decoded {
            Ok(decoded) if bump && decoded.is_greyscale() => {
                from_height = true;
                images::height_to_normal_texture(&decoded, statement.bump_multiplier)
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
        Ok((id, from_height))
    }

    fn material(&mut self, m: &tobj::Material, mtl_dir: &Path) -> Result<Material, ImportError> {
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
        // Illumination model 0 is "colour on, ambient off": the diffuse colour, unlit.
        out.unlit = m.illumination_model == Some(0);
        if let Some(map) = &m.diffuse_texture {
            let statement = parse_texture_statement(map);
            out.diffuse_texture = Some(self.texture_of(mtl_dir, &statement, ColorSpace::Srgb, false)?.0);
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
            let (id, from_height) = self.texture_of(mtl_dir, &statement, ColorSpace::Linear, bump)?;
            out.normal_texture = Some(id);
            out.normal_mode = NormalMapMode::TangentSpace;
            // A converted height map already has -bm in its slopes.
            out.normal_scale = if from_height { 1.0 } else { statement.bump_multiplier };
        }
        Ok(out)
    }
}

/// What objects are called before any `o` or `g` (the name `tobj` gave them, kept so that mesh
/// names do not change).
const UNNAMED_OBJECT: &str = "unnamed_object";

/// A face corner after relative indices are resolved: 0-based indices into the file's `v`, `vt`
/// and `vn` lists. Ranges are checked once the whole file is read, since nothing in OBJ forbids a
/// face naming a vertex written after it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Corner {
    v: u32,
    vt: Option<u32>,
    vn: Option<u32>,
}

/// Consecutive faces sharing an object (or group) name and a material: one mesh.
#[derive(Debug)]
struct FaceRun {
    name: String,
    material: Option<String>,
    /// Three per triangle; polygons are fanned from their first corner.
    corners: Vec<Corner>,
    /// The line each triangle was written on.
    lines: Vec<usize>,
}

/// An OBJ file's statements, before any index is trusted.
#[derive(Debug, Default)]
struct ObjText {
    positions: Vec<Vec3>,
    /// Per position, the `r g b` of `v x y z r g b` where it was given.
    colors: Vec<Option<Vec3>>,
    /// As written (v up).
    texcoords: Vec<Vec2>,
    normals: Vec<Vec3>,
    runs: Vec<FaceRun>,
    /// The text after each `mtllib`, in order.
    libraries: Vec<String>,
    /// How many faces had fewer than three corners (skipped), and the line of the first.
    short_faces: Option<(usize, usize)>,
}

/// A line that cannot be read: where, under which object, and why.
#[derive(Debug)]
struct LineError {
    object: String,
    line: usize,
    why: String,
}

/// Why an OBJ's text cannot be imported: a line that cannot be read, or more than the budget.
#[derive(Debug)]
enum ParseError {
    Line(LineError),
    Over(Over),
}

impl From<LineError> for ParseError {
    fn from(e: LineError) -> Self {
        Self::Line(e)
    }
}

/// One statement with its `\` continuations joined by single spaces, comments cut from each
/// physical line first (so a comment ending in `\`, a Windows folder, swallows no statement).
/// Joining appends to one buffer, so a statement continued over n lines costs O(total length),
/// where re-formatting the joined text at each line cost O(n · length).
fn logical_line<'t>(first: &'t str, rest: &mut impl Iterator<Item = (usize, &'t str)>) -> std::borrow::Cow<'t, str> {
    let mut piece = strip_comment(first).trim_end();
    let mut joined: Option<String> = None;
    while let Some(head) = piece.strip_suffix('\\') {
        let buffer = joined.get_or_insert_with(String::new);
        buffer.push_str(head);
        buffer.push(' ');
        piece = match rest.next() {
            Some((_, next)) => strip_comment(next).trim_end(),
            None => "",
        };
    }
    match joined {
        Some(mut buffer) => {
            buffer.push_str(piece);
            std::borrow::Cow::Owned(buffer)
        }
        None => std::borrow::Cow::Borrowed(piece),
    }
}

/// Cuts a `#` comment off, where `#` starts a word (a `#` inside a name is part of it).
fn strip_comment(line: &str) -> &str {
    let bytes = line.as_bytes();
    match (0..bytes.len()).find(|&i| bytes[i] == b'#' && (i == 0 || bytes[i - 1].is_ascii_whitespace())) {
        Some(at) => &line[..at],
        None => line,
    }
}

/// The numbers after a keyword, at most `N` of them, and how many there were.
fn numbers<const N: usize>(keyword: &str, words: std::str::SplitWhitespace<'_>) -> Result<([f32; N], usize), String> {
    let mut out = [0.0; N];
    let mut count = 0;
    for word in words {
        let slot = out.get_mut(count).ok_or_else(|| format!("`{keyword}` takes at most {N} numbers"))?;
        *slot = word.parse().map_err(|_| format!("`{keyword}`: `{word}` is not a number"))?;
        count += 1;
    }
    Ok((out, count))
}

/// A 1-based index, or a negative one counting back from the `count` elements written so far.
fn parse_index(text: &str, count: usize) -> Result<u32, String> {
    let value: i64 = text.parse().map_err(|_| format!("`{text}` is not a whole number"))?;
    let resolved = match value {
        0 => return Err("0 is not an index (indices count from 1)".into()),
        v if v > 0 => v - 1,
        v => i64::try_from(count).unwrap_or(i64::MAX) + v,
    };
    if resolved < 0 {
        return Err(format!("{value} reaches back past the first of the {count} written so far"));
    }
    u32::try_from(resolved).map_err(|_| format!("{value} is too large"))
}

/// One `v`, `v/vt`, `v//vn` or `v/vt/vn` corner; `counts` are the `v`, `vt` and `vn` lines so far.
fn parse_corner(token: &str, counts: [usize; 3]) -> Result<Corner, String> {
    const WHAT: [&str; 3] = ["position", "texture coordinate", "normal"];
    let mut indices = [None; 3];
    for (k, part) in token.split('/').enumerate() {
        let (Some(slot), Some(what), Some(&count)) = (indices.get_mut(k), WHAT.get(k), counts.get(k)) else {
            return Err(format!("face corner `{token}` has more than three indices (v/vt/vn)"));
        };
        if !part.is_empty() {
            let index = parse_index(part, count).map_err(|why| format!("face corner `{token}`: {what} index {why}"))?;
            *slot = Some(index);
        }
    }
    match indices {
        [Some(v), vt, vn] => Ok(Corner { v, vt, vn }),
        _ => Err(format!("face corner `{token}` has no position index")),
    }
}

/// Reads the statements Relief draws from: `v` (with optional vertex colour), `vt`, `vn`, `f`,
/// `o`/`g`, `usemtl` and `mtllib`. Points, lines, smoothing groups, curves and surfaces are
/// skipped. A trailing `\` continues a statement on the next line. `v`, `vt` and `vn` statements
/// are each held to the vertex budget, and faces' triangles to the index budget, as they are read.
fn parse_obj(text: &str, meter: &mut Meter) -> Result<ObjText, ParseError> {
    let mut out = ObjText::default();
    let mut object = UNNAMED_OBJECT.to_string();
    let mut material: Option<String> = None;
    // The run faces are added to; a new one starts at every `o`/`g` and change of material.
    let mut open_run: Option<usize> = None;
    let mut corners = Vec::new();
    let mut lines = text.lines().enumerate();
    while let Some((index, first)) = lines.next() {
        let line = index + 1;
        let statement = logical_line(first, &mut lines);
        let statement = statement.trim();
        let fail = |why: String| LineError { object: object.clone(), line, why };
        let mut words = statement.split_whitespace();
        let Some(keyword) = words.next() else { continue };
        // Positions, UVs and normals are held before they are stored: none of them can outnumber
        // the vertices the budget allows and still be used.
        let stored = match keyword {
            "v" => Some(out.positions.len()),
            "vt" => Some(out.texcoords.len()),
            "vn" => Some(out.normals.len()),
            _ => None,
        };
        if let Some(stored) = stored {
            meter.check(BudgetItem::Vertices, stored as u64 + 1).map_err(ParseError::Over)?;
        }
        // What follows the keyword, spaces and all: names may contain them.
        let rest = statement[keyword.len()..].trim();
        match keyword {
            "v" => {
                let (n, count) = numbers::<6>(keyword, words).map_err(fail)?;
                let color = match count {
                    // A fourth number is the weight of a rational curve, meaningless for polygons.
                    3 | 4 => None,
                    6 => Some(Vec3::new(n[3], n[4], n[5])),
                    _ => {
                        return Err(fail(format!(
                            "`v` takes x y z, optionally followed by w or by r g b; found {count} numbers"
                        ))
                        .into());
                    }
                };
                out.positions.push(Vec3::new(n[0], n[1], n[2]));
                out.colors.push(color);
            }
            "vt" => {
                let (n, count) = numbers::<3>(keyword, words).map_err(fail)?;
                if count == 0 {
                    return Err(fail("`vt` takes u, optionally v and w; found no numbers".into()).into());
                }
                out.texcoords.push(Vec2::new(n[0], n[1]));
            }
            "vn" => {
                let (n, count) = numbers::<3>(keyword, words).map_err(fail)?;
                if count != 3 {
                    return Err(fail(format!("`vn` takes x y z; found {count} numbers")).into());
                }
                out.normals.push(Vec3::from_array(n));
            }
            "f" => {
                let counts = [out.positions.len(), out.texcoords.len(), out.normals.len()];
                corners.clear();
                for word in words {
                    corners.push(parse_corner(word, counts).map_err(fail)?);
                }
                if corners.len() < 3 {
                    out.short_faces.get_or_insert((0, line)).0 += 1;
                    continue;
                }
                let fanned = (corners.len() as u64 - 2) * 3;
                meter.take(BudgetItem::Indices, fanned).map_err(ParseError::Over)?;
                let run = match open_run {
                    Some(run) => run,
                    None => {
                        out.runs.push(FaceRun {
                            name: object.clone(),
                            material: material.clone(),
                            corners: Vec::new(),
                            lines: Vec::new(),
                        });
                        *open_run.insert(out.runs.len() - 1)
                    }
                };
                let run = &mut out.runs[run];
                for pair in corners[1..].windows(2) {
                    run.corners.extend([corners[0], pair[0], pair[1]]);
                    run.lines.push(line);
                }
            }
            "o" | "g" => {
                object = if rest.is_empty() { UNNAMED_OBJECT.to_string() } else { rest.to_string() };
                open_run = None;
            }
            "usemtl" => {
                if rest.is_empty() {
                    return Err(fail("`usemtl` names no material".into()).into());
                }
                if material.as_deref() != Some(rest) {
                    material = Some(rest.to_string());
                    open_run = None;
                }
            }
            "mtllib" if !rest.is_empty() => out.libraries.push(rest.to_string()),
            _ => {}
        }
    }
    Ok(out)
}

/// Angle-weighted smooth normals by position index over `corners`' triangles: corners sharing a
/// `v` share the normal whatever their `vt` and `vn`, so a UV seam does not crease a surface the
/// file meant smooth. `corners` must be in range.
fn welded_smooth_normals(positions: &[Vec3], corners: &[Corner]) -> HashMap<u32, Vec3> {
    let mut local: HashMap<u32, u32> = HashMap::new();
    let mut points = Vec::new();
    let indices: Vec<u32> = corners
        .iter()
        .map(|c| {
            *local.entry(c.v).or_insert_with(|| {
                points.push(positions[c.v as usize]);
                // No more distinct positions than corners, which the u32 vertex indices hold.
                u32::try_from(points.len() - 1).unwrap_or(u32::MAX)
            })
        })
        .collect();
    let normals = smooth_normals(&points, &indices);
    local.into_iter().map(|(v, i)| (v, normals.get(i as usize).copied().unwrap_or(FALLBACK_NORMAL))).collect()
}

/// Why a run of faces cannot become a mesh: the line of the first triangle that cannot be built
/// and why, or more vertices than the budget.
enum RunError {
    Line(usize, String),
    Over(Over),
}

impl From<(usize, String)> for RunError {
    fn from((line, why): (usize, String)) -> Self {
        Self::Line(line, why)
    }
}

/// One run's vertices (one per distinct corner, in order of first use), each counted against the
/// vertex budget before it is stored.
fn run_to_raw(text: &ObjText, run: &FaceRun, meter: &mut Meter) -> Result<RawPrimitive, RunError> {
    for (triangle, &line) in run.corners.chunks_exact(3).zip(&run.lines) {
        for c in triangle {
            let in_range = |index: Option<u32>, len: usize, what: &str| match index {
                Some(i) if i as usize >= len => Err((
                    line,
                    format!("{what} index {} is out of range: the file has {len} {what}s", u64::from(i) + 1),
                )),
                _ => Ok(()),
            };
            in_range(Some(c.v), text.positions.len(), "position")?;
            in_range(c.vt, text.texcoords.len(), "texture coordinate")?;
            in_range(c.vn, text.normals.len(), "normal")?;
            let p = text.positions[c.v as usize];
            if !p.is_finite() {
                return Err(RunError::Line(
                    line,
                    format!("position {} is {p}, which is not finite", u64::from(c.v) + 1),
                ));
            }
        }
    }
    let smooth = if run.corners.iter().any(|c| c.vn.is_none()) {
        welded_smooth_normals(&text.positions, &run.corners)
    } else {
        HashMap::new()
    };
    let any_uv = run.corners.iter().any(|c| c.vt.is_some());
    let any_color = run.corners.iter().any(|c| text.colors[c.v as usize].is_some());
    let mut vertex_of: HashMap<Corner, u32> = HashMap::new();
    let (mut positions, mut normals, mut uvs, mut colors) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut indices = Vec::with_capacity(run.corners.len());
    for (c, &line) in run.corners.iter().zip(run.lines.iter().flat_map(|line| [line; 3])) {
        let next = u32::try_from(positions.len()).map_err(|_| (line, "more than 2³² vertices".to_string()))?;
        let index = match vertex_of.entry(*c) {
            std::collections::hash_map::Entry::Occupied(known) => *known.get(),
            std::collections::hash_map::Entry::Vacant(new) => {
                meter.take(BudgetItem::Vertices, 1).map_err(RunError::Over)?;
                positions.push(text.positions[c.v as usize]);
                normals.push(match c.vn {
                    Some(n) => text.normals[n as usize],
                    None => smooth.get(&c.v).copied().unwrap_or(FALLBACK_NORMAL),
                });
                // A corner without `vt` gets Relief's (0, 0), as a mesh without any UVs does.
                uvs.push(c.vt.map_or(Vec2::ZERO, |t| geometry::v_up_uv_to_relief(text.texcoords[t as usize])));
                colors.push(text.colors[c.v as usize].unwrap_or(Vec3::ONE).extend(1.0));
                *new.insert(next)
            }
        };
        indices.push(index);
    }
    Ok(RawPrimitive {
        name: run.name.clone(),
        positions,
        normals: Some(normals),
        uv0: any_uv.then_some(uvs),
        colors: any_color.then_some(colors),
        indices,
        ..Default::default()
    })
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

/// `tobj` panics on a colour statement with fewer than three numbers. The MTL specification lets
/// `Ka`, `Kd`, `Ks` and `Ke` give r alone (g and b equal to it), so such lines are expanded; a
/// statement with none or two is an error naming its line.
fn expand_single_value_colors(text: &str) -> Result<String, String> {
    let mut out = String::with_capacity(text.len() + 64);
    for (index, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if let Some(keyword @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next() {
            match words.collect::<Vec<_>>()[..] {
                [r] => {
                    out.push_str(&format!("{keyword} {r} {r} {r}\n"));
                    continue;
                }
                [_, _, _, ..] => {}
                _ => return Err(format!("line {}: `{keyword}` needs r g b (or r alone)", index + 1)),
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

/// An MTL library's materials, read by `tobj`.
fn load_mtl(path: &Path) -> Result<Vec<tobj::Material>, String> {
    let bytes = crate::uri::read_bounded(path).map_err(|e| e.to_string())?;
    // `tobj` gives up on the whole library at a byte that is not UTF-8; a stray Latin-1 byte in a
    // name should cost that character only.
    let text = expand_single_value_colors(&String::from_utf8_lossy(&bytes))?;
    // Should another malformed line make it panic, that is a broken file, reported like any other.
    let parsed = std::panic::catch_unwind(|| tobj::load_mtl_buf(&mut text.as_bytes()))
        .map_err(|_| "a malformed line stopped the MTL parser".to_string())?;
    parsed.map(|(materials, _)| materials).map_err(|e| e.to_string())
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

    #[test]
    fn comments_continuations_and_names_parse_as_written() {
        let text = "# exported from C:\\models\\\nv 0 0 0 # origin\nv 1 0 0\nv 0 1 0 1\nv 1 1 0\n\
                    o my part#1\nf 1 2 \\\n 3 4\nf 1 2\n";
        let obj = parse_obj(text, &mut Meter::new(crate::ImportBudget::UNLIMITED)).expect("parses");
        assert_eq!(obj.positions.len(), 4, "the comment ending in `\\` swallowed no statement");
        assert_eq!(obj.runs.len(), 1);
        assert_eq!(obj.runs[0].name, "my part#1", "`#` inside a name is part of it");
        assert_eq!(obj.runs[0].corners.len(), 6, "the continued quad is two triangles");
        assert_eq!(obj.runs[0].lines, [7, 7], "reported at the line the statement starts on");
        assert_eq!(obj.short_faces, Some((1, 9)));
    }
}
