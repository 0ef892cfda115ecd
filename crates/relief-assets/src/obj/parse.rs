//! The OBJ text: statements parsed (comments, continuations, relative indices, polygons fanned)
//! into runs of faces, each run then made one mesh's vertices, every error naming its line.

use std::collections::HashMap;

use glam::{Vec2, Vec3};
use relief_core::normals::{FALLBACK_NORMAL, smooth_normals};

use crate::budget::{BudgetItem, Meter, Over};
use crate::geometry::{self, RawPrimitive};

/// What objects are called before any `o` or `g` (the name `tobj` gave them, kept so that mesh
/// names do not change).
const UNNAMED_OBJECT: &str = "unnamed_object";

/// A face corner after relative indices are resolved: 0-based indices into the file's `v`, `vt`
/// and `vn` lists. Ranges are checked once the whole file is read, since nothing in OBJ forbids a
/// face naming a vertex written after it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) struct Corner {
    v: u32,
    vt: Option<u32>,
    vn: Option<u32>,
}

/// Consecutive faces sharing an object (or group) name and a material: one mesh.
#[derive(Debug)]
pub(super) struct FaceRun {
    pub name: String,
    pub material: Option<String>,
    /// Three per triangle; polygons are fanned from their first corner.
    pub corners: Vec<Corner>,
    /// The line each triangle was written on.
    pub lines: Vec<usize>,
}

/// An OBJ file's statements, before any index is trusted.
#[derive(Debug, Default)]
pub(super) struct ObjText {
    pub positions: Vec<Vec3>,
    /// Per position, the `r g b` of `v x y z r g b` where it was given.
    pub colors: Vec<Option<Vec3>>,
    /// As written (v up).
    pub texcoords: Vec<Vec2>,
    pub normals: Vec<Vec3>,
    pub runs: Vec<FaceRun>,
    /// The text after each `mtllib`, in order.
    pub libraries: Vec<String>,
    /// How many faces had fewer than three corners (skipped), and the line of the first.
    pub short_faces: Option<(usize, usize)>,
}

/// A line that cannot be read: where, under which object, and why.
#[derive(Debug)]
pub(super) struct LineError {
    pub object: String,
    pub line: usize,
    pub why: String,
}

/// Why an OBJ's text cannot be imported: a line that cannot be read, or more than the budget.
#[derive(Debug)]
pub(super) enum ParseError {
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
pub(super) fn parse_obj(text: &str, meter: &mut Meter) -> Result<ObjText, ParseError> {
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
pub(super) enum RunError {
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
pub(super) fn run_to_raw(text: &ObjText, run: &FaceRun, meter: &mut Meter) -> Result<RawPrimitive, RunError> {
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
