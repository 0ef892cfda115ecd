//! The reports of an [`Inspection`]: the human text, one aspect a line, and one JSON object.

use serde::Serialize;

use super::classify::UNIT_TOLERANCE;
use super::{ColourTags, Convention, Curl, Encoding, Inspection, Lengths, TextureKind, TileVote};

impl Inspection {
    /// Is a normal map of either space.
    pub fn is_normal_map(&self) -> bool {
        matches!(self.kind, TextureKind::TangentSpaceNormalMap | TextureKind::ObjectSpaceNormalMap)
    }

    /// The human report, one aspect a line, starting with `name` (the file as given).
    pub fn to_text(&self, name: &str) -> String {
        let mut s = format!("{name}: {}×{}\n", self.width, self.height);
        let l = if self.encoding == Some(Encoding::Srgb) { self.lengths_srgb } else { self.lengths_linear };
        let kind = match self.kind {
            TextureKind::TangentSpaceNormalMap if self.two_channel => {
                "tangent-space normal map, two-channel (x and y in red and green)".to_string()
            }
            TextureKind::TangentSpaceNormalMap => format!(
                "tangent-space normal map ({:.1}% of texels blue-dominant, pointing out of the surface)",
                l.blue_dominant_share * 100.0
            ),
            TextureKind::ObjectSpaceNormalMap => format!(
                "object- or world-space normal map (unit vectors, only {:.1}% blue-dominant)",
                l.blue_dominant_share * 100.0
            ),
            TextureKind::Greyscale => format!(
                "not a normal map: greyscale ({:.1}% grey texels), a height, bump, roughness or mask map",
                self.grey_share * 100.0
            ),
            TextureKind::Other => format!(
                "not a normal map: {:.1}% blue-dominant, {:.1}% unit-length vectors (colour or other data)",
                l.blue_dominant_share * 100.0,
                (1.0 - l.off_share) * 100.0
            ),
        };
        s += &format!("  kind:        {kind}\n");
        if let Some(encoding) = self.encoding {
            let what = match encoding {
                Encoding::Linear => "linear data, as a normal map must be",
                Encoding::Srgb => "sRGB-encoded",
            };
            s += &format!(
                "  encoding:    {what} (mean length {:.3} as stored, {:.3} after an sRGB decode)\n",
                self.lengths_linear.mean, self.lengths_srgb.mean
            );
        }
        if self.tags != ColourTags::default() {
            let mut tags = Vec::new();
            if self.tags.srgb_chunk {
                tags.push("sRGB chunk".to_string());
            }
            if let Some(g) = self.tags.gamma {
                tags.push(format!("gAMA {g:.5}"));
            }
            if let Some(icc) = &self.tags.icc_profile {
                tags.push(format!("ICC profile `{icc}`"));
            }
            s += &format!("  file tags:   {}\n", tags.join(", "));
        }
        if let Some(normalised) = self.normalised {
            s += &format!(
                "  normalised:  {} (mean |length − 1| {:.4}, {:.2}% of texels off by more than {UNIT_TOLERANCE})\n",
                if normalised { "yes" } else { "no" },
                l.mean_error,
                l.off_share * 100.0
            );
        }
        if self.is_normal_map() {
            s += &format!("  channels:    {}\n", if self.two_channel { "two (blue constant)" } else { "three" });
        }
        if let (Some(convention), Some(curl)) = (self.convention, self.curl) {
            let what = match convention {
                Convention::OpenGl => "OpenGL (green up the image)".to_string(),
                Convention::DirectX => "DirectX (green down the image)".to_string(),
                Convention::Undetermined => match self.tiles {
                    Some(vote) if vote.opengl_share().is_some() => format!("undetermined ({})", vote.summary()),
                    _ => "undetermined (the two green signs are too close to tell)".to_string(),
                },
            };
            s += &format!("  convention:  {what}\n");
            if let Some(vote) = self.tiles
                && convention != Convention::Undetermined
            {
                s += &format!("  tiles:       {}\n", vote.summary());
            }
            let whole = self.tiles.map_or("", |v| match v.whole_map {
                Convention::OpenGl => " (reads OpenGL)",
                Convention::DirectX => " (reads DirectX)",
                Convention::Undetermined => " (undetermined)",
            });
            s += &format!(
                "  whole map:   curl energy {:.3e} with green up, {:.3e} with green down, ratio {:.2}{whole} ({} \
                 blocks of {}×{} texels)\n",
                curl.green_up,
                curl.green_down,
                curl.green_down / curl.green_up,
                curl.texels,
                curl.scale,
                curl.scale
            );
        }
        if self.problems.is_empty() {
            s += "  problems:    none\n";
        } else {
            for p in &self.problems {
                s += &format!("  problem:     {p}\n");
            }
        }
        s
    }

    /// The report as one JSON object, `name` (the file as given) included: the fields of this
    /// struct under their own names (and those of [`Curl`], [`TileVote`], [`Lengths`] and
    /// [`ColourTags`]), kinds and conventions by their `name()`, a number that is not finite as
    /// `null`. Fails only if serde_json does, which plain fields like these never make it.
    pub fn to_json(&self, name: &str) -> serde_json::Result<String> {
        serde_json::to_string(&Json {
            file: name,
            width: self.width,
            height: self.height,
            kind: self.kind,
            two_channel: self.two_channel,
            encoding: self.encoding,
            normalised: self.normalised,
            convention: self.convention,
            curl: self.curl,
            tiles: self.tiles,
            lengths_linear: self.lengths_linear,
            lengths_srgb: self.lengths_srgb,
            grey_share: self.grey_share,
            tags: &self.tags,
            problems: &self.problems,
        })
    }
}

/// The JSON object of [`Inspection::to_json`], in the order its keys are written: the file first,
/// the verdicts, then the measurements they rest on.
#[derive(Serialize)]
struct Json<'a> {
    file: &'a str,
    width: u32,
    height: u32,
    kind: TextureKind,
    two_channel: bool,
    encoding: Option<Encoding>,
    normalised: Option<bool>,
    convention: Option<Convention>,
    curl: Option<Curl>,
    tiles: Option<TileVote>,
    lengths_linear: Lengths,
    lengths_srgb: Lengths,
    grey_share: f64,
    tags: &'a ColourTags,
    problems: &'a [String],
}

/// The closed sets are written by the names `--json` documents (their `name()`).
macro_rules! serialize_by_name {
    ($($t:ty),*) => {$(
        impl Serialize for $t {
            fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                serializer.serialize_str(self.name())
            }
        }
    )*};
}
serialize_by_name!(TextureKind, Encoding, Convention);

#[cfg(test)]
mod tests {
    use relief_core::heightmap::NormalConvention;

    use super::super::test_maps::{bumps, inspect, map};
    use super::Curl;

    #[test]
    fn reports_name_the_file_and_json_is_one_object() {
        let r = inspect(&map(&bumps(), NormalConvention::DirectX));
        let text = r.to_text("bumps.png");
        assert!(text.starts_with("bumps.png: 128×128\n"), "{text}");
        assert!(text.contains("DirectX (green down the image)"), "{text}");
        let json = r.to_json("a \"quoted\"\nname").unwrap();
        assert!(json.starts_with("{\"file\":\"a \\\"quoted\\\"\\nname\""), "{json}");
        assert!(json.contains("\"kind\":\"tangent-space-normal-map\""), "{json}");
        assert!(json.contains("\"convention\":\"directx\""), "{json}");
        assert_eq!(json.matches('{').count(), json.matches('}').count());
        assert!(json.ends_with("]}"), "{json}");
    }

    /// The keys are the fields' own names (the curl's block count is `texels`, as in [`Curl`]), in
    /// the order the report has always written them, and the numbers come back as they went in.
    #[test]
    fn json_keys_are_the_fields_in_order_and_numbers_round_trip() {
        let r = inspect(&map(&bumps(), NormalConvention::OpenGl));
        let json = r.to_json("bumps.png").unwrap();
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        let top = [
            "file",
            "width",
            "height",
            "kind",
            "two_channel",
            "encoding",
            "normalised",
            "convention",
            "curl",
            "tiles",
            "lengths_linear",
            "lengths_srgb",
            "grey_share",
            "tags",
            "problems",
        ];
        let at: Vec<usize> = top.iter().map(|k| json.find(&format!("\"{k}\":")).unwrap()).collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{json}");
        assert_eq!(value.as_object().unwrap().len(), top.len(), "{json}");
        let keys = |v: &serde_json::Value| {
            let mut keys: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
            keys.sort();
            keys
        };
        let curl = r.curl.unwrap();
        assert_eq!(keys(&value["curl"]), ["green_down", "green_up", "scale", "texels"]);
        assert_eq!(value["curl"]["texels"].as_u64(), Some(curl.texels));
        assert_eq!(value["curl"]["green_down"].as_f64(), Some(curl.green_down));
        assert_eq!(
            keys(&value["tiles"]),
            [
                "directx",
                "directx_evidence",
                "flat",
                "opengl",
                "opengl_evidence",
                "side",
                "tiles",
                "undecided",
                "whole_map"
            ]
        );
        assert_eq!(value["tiles"]["whole_map"], "opengl");
        assert_eq!(keys(&value["lengths_srgb"]), ["blue_dominant_share", "mean", "mean_error", "off_share"]);
        assert_eq!(value["lengths_srgb"]["mean"].as_f64(), Some(r.lengths_srgb.mean));
        assert_eq!(keys(&value["tags"]), ["gamma", "icc_profile", "srgb_chunk"]);
        assert_eq!((value["encoding"].as_str(), value["normalised"].as_bool()), (Some("linear"), Some(true)));
        assert_eq!(value["grey_share"].as_f64(), Some(r.grey_share));
        // What is not finite has no JSON number: it is written as null.
        let mut flat = r.clone();
        flat.curl = Some(Curl { green_up: f64::NAN, ..curl });
        let json = flat.to_json("flat.png").unwrap();
        assert!(json.contains("\"curl\":{\"green_up\":null,"), "{json}");
    }
}
