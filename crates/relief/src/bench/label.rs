//! Words drawn into the benchmark's pictures, so that a picture says which row and column is which
//! without the text beside it: a 5×7 pixel font of capitals, digits and the punctuation the labels
//! use, drawn light on a dark box at a whole-number scale.

use image::{Rgb, RgbImage};

/// Glyph rows, top first; `#` is ink. 5 columns, 7 rows.
const GLYPHS: &[(char, [&str; 7])] = &[
    ('A', [".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"]),
    ('B', ["####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."]),
    ('C', [".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."]),
    ('D', ["####.", "#...#", "#...#", "#...#", "#...#", "#...#", "####."]),
    ('E', ["#####", "#....", "#....", "####.", "#....", "#....", "#####"]),
    ('F', ["#####", "#....", "#....", "####.", "#....", "#....", "#...."]),
    ('G', [".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"]),
    ('H', ["#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"]),
    ('I', [".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."]),
    ('J', ["..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."]),
    ('K', ["#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"]),
    ('L', ["#....", "#....", "#....", "#....", "#....", "#....", "#####"]),
    ('M', ["#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"]),
    ('N', ["#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"]),
    ('O', [".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."]),
    ('P', ["####.", "#...#", "#...#", "####.", "#....", "#....", "#...."]),
    ('Q', [".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"]),
    ('R', ["####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"]),
    ('S', [".####", "#....", "#....", ".###.", "....#", "....#", "####."]),
    ('T', ["#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."]),
    ('U', ["#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."]),
    ('V', ["#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."]),
    ('W', ["#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."]),
    ('X', ["#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"]),
    ('Y', ["#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."]),
    ('Z', ["#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"]),
    ('0', [".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."]),
    ('1', ["..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."]),
    ('2', [".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"]),
    ('3', ["####.", "....#", "....#", ".###.", "....#", "....#", "####."]),
    ('4', ["...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."]),
    ('5', ["#####", "#....", "####.", "....#", "....#", "#...#", ".###."]),
    ('6', ["..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."]),
    ('7', ["#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."]),
    ('8', [".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."]),
    ('9', [".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."]),
    (' ', [".....", ".....", ".....", ".....", ".....", ".....", "....."]),
    ('(', ["...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#."]),
    (')', [".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#..."]),
    ('-', [".....", ".....", ".....", "#####", ".....", ".....", "....."]),
    ('+', [".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."]),
    (',', [".....", ".....", ".....", ".....", ".##..", "..#..", ".#..."]),
    ('.', [".....", ".....", ".....", ".....", ".....", ".##..", ".##.."]),
    ('/', ["....#", "....#", "...#.", "..#..", ".#...", "#....", "#...."]),
    ('%', ["##..#", "##..#", "...#.", "..#..", ".#...", "#..##", "#..##"]),
    (':', [".....", ".##..", ".##..", ".....", ".##..", ".##..", "....."]),
    ('=', [".....", ".....", "#####", ".....", "#####", ".....", "....."]),
    ('?', [".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#.."]),
];

const GLYPH_W: u32 = 5;
const GLYPH_H: u32 = 7;
/// Blank columns after each glyph and around the box, in font pixels.
const GAP: u32 = 1;

fn glyph(c: char) -> &'static [&'static str; 7] {
    let c = c.to_ascii_uppercase();
    let found = GLYPHS.iter().find(|(g, _)| *g == c).or_else(|| GLYPHS.iter().find(|(g, _)| *g == '?'));
    // '?' is in the table, so the search cannot come back empty; a blank cell would do regardless.
    found.map_or(&GLYPHS[36].1, |(_, rows)| rows)
}

/// The size in pixels of `text` drawn at `scale`, its box included.
pub fn size(text: &str, scale: u32) -> (u32, u32) {
    let chars = text.chars().count() as u32;
    ((chars * (GLYPH_W + GAP) + GAP) * scale, (GLYPH_H + 2 * GAP) * scale)
}

/// Draws `text` with its top-left corner at (`x`, `y`): near-white capitals on a near-black box,
/// `scale` image pixels to a font pixel, clipped at the image's edges.
pub fn draw(image: &mut RgbImage, x: u32, y: u32, text: &str, scale: u32) {
    let (w, h) = size(text, scale);
    let mut put = |px: u32, py: u32, colour: Rgb<u8>| {
        if px < image.width() && py < image.height() {
            image.put_pixel(px, py, colour);
        }
    };
    for dy in 0..h {
        for dx in 0..w {
            put(x + dx, y + dy, Rgb([16, 16, 16]));
        }
    }
    for (i, c) in text.chars().enumerate() {
        let left = x + (GAP + i as u32 * (GLYPH_W + GAP)) * scale;
        for (row, bits) in glyph(c).iter().enumerate() {
            for (col, bit) in bits.bytes().enumerate() {
                if bit != b'#' {
                    continue;
                }
                for sy in 0..scale {
                    for sx in 0..scale {
                        let top = y + (GAP + row as u32) * scale;
                        put(left + col as u32 * scale + sx, top + sy, Rgb([235, 235, 235]));
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_glyph_is_five_by_seven_and_named_once() {
        for (i, (c, rows)) in GLYPHS.iter().enumerate() {
            assert!(
                rows.iter().all(|r| r.len() == GLYPH_W as usize && r.bytes().all(|b| b == b'#' || b == b'.')),
                "{c}"
            );
            assert!(!GLYPHS[..i].iter().any(|(d, _)| d == c), "{c} twice");
        }
        assert_eq!(GLYPHS[36].0, ' ', "the fallback's index");
    }

    #[test]
    fn text_is_drawn_where_asked_and_unknown_characters_show() {
        let mut image = RgbImage::new(40, 12);
        draw(&mut image, 2, 1, "I", 1);
        // The box: 7 + 2 rows, 1 + 5 + 1 columns; the I's top bar is its second to fourth column.
        assert_eq!(size("I", 1), (7, 9));
        assert_eq!(image.get_pixel(2, 1)[0], 16, "box corner");
        assert_eq!(image.get_pixel(2 + 1 + 1, 1 + 1)[0], 235, "the I's top bar");
        assert_eq!(image.get_pixel(2 + 1, 1 + 1)[0], 16, "left of the bar");
        assert_eq!(image.get_pixel(20, 1)[0], 0, "nothing past the box");
        assert_eq!(glyph('é'), glyph('?'));
        assert_eq!(glyph('a'), glyph('A'));
    }
}
