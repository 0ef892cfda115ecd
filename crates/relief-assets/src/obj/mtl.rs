//! The MTL side of an OBJ: its libraries read through `tobj` (after patching the text `tobj`
//! cannot take), their texture statements, and the conversion of each material and its textures.

use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_core::texture::{ColorSpace, TextureId};
use relief_core::{AlphaMode, Material, NormalMapMode};

use super::ObjImporter;
use crate::ImportError;
use crate::budget::BudgetItem;
use crate::images;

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

    pub(super) fn material(&mut self, m: &tobj::Material, mtl_dir: &Path) -> Result<Material, ImportError> {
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
pub(super) fn load_mtl(path: &Path) -> Result<Vec<tobj::Material>, String> {
    let bytes = crate::uri::read_bounded(path).map_err(|e| e.to_string())?;
    // `tobj` gives up on the whole library at a byte that is not UTF-8; a stray Latin-1 byte in a
    // name should cost that character only.
    let text = expand_single_value_colors(&String::from_utf8_lossy(&bytes))?;
    // Should another malformed line make it panic, that is a broken file, reported like any other.
    let parsed = std::panic::catch_unwind(|| tobj::load_mtl_buf(&mut text.as_bytes()))
        .map_err(|_| "a malformed line stopped the MTL parser".to_string())?;
    parsed.map(|(materials, _)| materials).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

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
