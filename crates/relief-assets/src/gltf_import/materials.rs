//! Images, textures and materials of a glTF: parallel image decoding, texture slots with their
//! samplers and transforms, and the metallic-roughness material with its Blinn-Phong twin.

use super::*;

impl Importer {
    /// The decoded image, from the cache [`Importer::decode_images`] filled for every image a
    /// material uses.
    pub(super) fn image(&self, image: &gltf::Image) -> Result<Rc<Decoded>, String> {
        self.images
            .get(&image.index())
            .cloned()
            .unwrap_or_else(|| Err(format!("image {} was not decoded", image.index())))
    }

    /// Decodes every image a material uses, in parallel, into the cache [`Importer::image`] reads.
    /// Failures are cached too and reported by the texture that meets them. Every image's header
    /// is read first, and the texels of every texture the materials will make (one per texture
    /// and colour space) are counted against the budget before any image is decoded.
    pub(super) fn decode_images(&mut self, document: &gltf::Document, threads: usize) -> Result<(), ImportError> {
        enum Input<'b> {
            Bytes(&'b [u8]),
            Owned(Vec<u8>),
            File { file: PathBuf, beside: Option<PathBuf> },
            Failed(String),
        }
        // Each texture use as `texture()` will key it: (texture, sRGB).
        let mut uses: Vec<(gltf::Texture, bool)> = Vec::new();
        for m in document.materials() {
            let pbr = m.pbr_metallic_roughness();
            uses.extend(pbr.base_color_texture().map(|i| (i.texture(), true)));
            uses.extend(pbr.metallic_roughness_texture().map(|i| (i.texture(), false)));
            uses.extend(m.normal_texture().map(|i| (i.texture(), false)));
            uses.extend(m.occlusion_texture().map(|i| (i.texture(), false)));
            uses.extend(m.emissive_texture().map(|i| (i.texture(), true)));
            // Warnings wait for the material itself (`Importer::material`), so each is said once.
            let (height, _) = height::parse(m.extras().as_deref().map(|r| r.get()), document.textures().len(), "");
            uses.extend(height.and_then(|h| document.textures().nth(h.texture)).map(|t| (t, false)));
        }
        uses.sort_by_key(|(t, srgb)| (t.index(), *srgb));
        uses.dedup_by_key(|(t, srgb)| (t.index(), *srgb));
        let mut used: Vec<gltf::Image> = uses.iter().filter_map(|(t, _)| image_of(document, t)).collect();
        used.sort_by_key(gltf::Image::index);
        used.dedup_by_key(|i| i.index());
        let mut dependencies = Vec::new();
        let (buffers, base_dir) = (&self.buffers, &self.base_dir);
        let inputs: Vec<(usize, Input)> = used
            .iter()
            .map(|image| {
                // `Image::source` unwraps what validation does not check; a malformed image costs
                // its textures, not the import.
                let json = &document.as_json().images[image.index()];
                let malformed = match (&json.uri, &json.buffer_view, &json.mime_type) {
                    (None, None, _) => Some("the image has neither a uri nor a bufferView"),
                    (_, Some(_), None) => Some("the image's bufferView comes without a mimeType"),
                    _ => None,
                };
                if let Some(why) = malformed {
                    return (image.index(), Input::Failed(why.into()));
                }
                let input = match image.source() {
                    gltf::image::Source::View { view, .. } => match view_bytes(buffers, &view) {
                        Ok(bytes) => Input::Bytes(bytes),
                        Err(e) => Input::Failed(e),
                    },
                    gltf::image::Source::Uri { uri, .. } => match uri::resolve(uri, base_dir) {
                        Ok(UriSource::Data { bytes, .. }) => Input::Owned(bytes),
                        Ok(UriSource::File(file)) => {
                            // Exporters sometimes write absolute or foreign paths; the file beside
                            // the model with the same name is what was meant. Both are watched, so
                            // either appearing later reloads the model.
                            let beside = file.file_name().map(|name| base_dir.join(name)).filter(|b| *b != file);
                            dependencies.push(file.clone());
                            dependencies.extend(beside.clone());
                            Input::File { file, beside }
                        }
                        Err(e) => Input::Failed(e),
                    },
                };
                (image.index(), input)
            })
            .collect();
        self.out.dependencies.extend(dependencies);
        let policy = &self.options;
        // Headers only: reading a file costs its (bounded) size, decoding it the declared texels.
        let headers: Vec<(usize, Result<images::Encoded, String>)> = inputs
            .into_iter()
            .map(|(index, input)| {
                let header = match input {
                    Input::Bytes(bytes) => images::Encoded::new(bytes),
                    Input::Owned(bytes) => images::Encoded::new(bytes),
                    Input::File { file, beside } => {
                        policy.may_read(&file).and_then(|()| images::read_header(&file)).or_else(|first| match beside {
                            Some(beside) if beside.is_file() => {
                                policy.may_read(&beside).and_then(|()| images::read_header(&beside))
                            }
                            _ => Err(first),
                        })
                    }
                    Input::Failed(e) => Err(e),
                };
                (index, header)
            })
            .collect();
        let declared: HashMap<usize, u64> =
            headers.iter().filter_map(|(i, h)| h.as_ref().ok().map(|h| (*i, h.texels()))).collect();
        let texels = uses
            .iter()
            .filter_map(|(t, _)| image_of(document, t).and_then(|i| declared.get(&i.index())))
            .fold(0u64, |sum, &n| sum.saturating_add(n));
        self.meter.take(BudgetItem::Texels, texels).map_err(|over| over.into_error(&self.path))?;
        let decoded = relief_core::parallel::run_jobs(
            headers,
            threads,
            usize::MAX,
            |(_, header)| header.as_ref().map_or(0, |h| usize::try_from(h.texels()).unwrap_or(usize::MAX)),
            |(index, header), _| (index, header.and_then(|h| h.decode())),
        );
        for (index, result) in decoded {
            self.images.insert(index, result.map(Rc::new));
        }
        Ok(())
    }

    /// The texture for one use, decoded and converted once per (texture, colour space).
    fn texture(
        &mut self,
        document: &gltf::Document,
        texture: &gltf::Texture,
        color_space: ColorSpace,
        slot: &str,
        material: &str,
    ) -> TextureId {
        let key = TextureKey { texture: texture.index(), srgb: color_space == ColorSpace::Srgb };
        if let Some(&id) = self.textures.get(&key) {
            return id;
        }
        let image = image_of(document, texture);
        let decoded = match &image {
            Some(image) => self.image(image),
            None => Err("it names no image Relief can read".into()),
        };
        let mut t = match decoded {
            Ok(decoded) => decoded.to_texture(color_space),
            Err(e) => {
                let image = image.map_or_else(|| "none".to_string(), |i| i.index().to_string());
                let message = format!(
                    "{}: material `{material}`: {slot} texture {} (image {image}) cannot be used ({e}); a magenta/black checker stands in",
                    self.path.display(),
                    texture.index(),
                );
                self.out.warn(message);
                // The checker keeps its own nearest filter, whatever the sampler says, to stay crisp.
                let id = self.out.textures.len();
                self.out.textures.push(images::fallback_texture(color_space));
                self.textures.insert(key, id);
                return id;
            }
        };
        let sampler = texture.sampler();
        t.filter = match sampler.mag_filter() {
            Some(MagFilter::Nearest) => Filter::Nearest,
            _ => Filter::Linear,
        };
        t.mipmaps = !matches!(sampler.min_filter(), Some(MinFilter::Nearest | MinFilter::Linear));
        let wrap = |mode| match mode {
            WrappingMode::Repeat => Wrap::Repeat,
            WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        };
        t.wrap_u = wrap(sampler.wrap_s());
        t.wrap_v = wrap(sampler.wrap_t());
        let id = self.out.textures.len();
        self.out.textures.push(t);
        self.textures.insert(key, id);
        id
    }

    /// `KHR_texture_transform` on a normal or occlusion texture, which the gltf crate leaves as
    /// JSON. A malformed one is ignored with a warning, as the texture still reads sensibly without.
    fn raw_transform(
        &mut self,
        value: Option<&gltf::json::Value>,
        material: &str,
    ) -> Option<gltf::json::extensions::texture::TextureTransform> {
        let parsed = gltf::json::deserialize::from_value(value?.clone());
        match parsed {
            Ok(t) => Some(t),
            Err(e) => {
                let message =
                    format!("{}: material `{material}`: {TRANSFORM} is malformed ({e}); ignored", self.path.display());
                self.out.warn(message);
                None
            }
        }
    }

    pub(super) fn materials(&mut self, document: &gltf::Document) {
        for m in document.materials() {
            let material = self.material(document, &m);
            self.out.materials.push(material);
        }
    }

    fn material(&mut self, document: &gltf::Document, m: &gltf::Material) -> Material {
        let name = m.name().map_or_else(|| format!("#{}", m.index().unwrap_or(0)), str::to_string);
        let pbr = m.pbr_metallic_roughness();
        let [r, g, b, a] = pbr.base_color_factor();
        let base = Vec3::new(r, g, b);
        let mut out = from_metallic_roughness(base, a, pbr.metallic_factor(), pbr.roughness_factor());
        let transform = |info_set: u32, t: Option<gltf::json::extensions::texture::TextureTransform>| match t {
            Some(t) => UvTransform {
                set: t.tex_coord.unwrap_or(info_set),
                offset: Vec2::from(t.offset.0),
                rotation: t.rotation.0,
                scale: Vec2::from(t.scale.0),
            },
            None => UvTransform { set: info_set, ..UvTransform::default() },
        };
        // The gltf crate parses KHR_texture_transform only on plain texture infos; its public
        // wrapper hides the parsed struct, so the same JSON is read back from each.
        let parsed = |info: &gltf::texture::Info| {
            info.texture_transform().map(|t| gltf::json::extensions::texture::TextureTransform {
                offset: gltf::json::extensions::texture::TextureTransformOffset(t.offset()),
                rotation: gltf::json::extensions::texture::TextureTransformRotation(t.rotation()),
                scale: gltf::json::extensions::texture::TextureTransformScale(t.scale()),
                tex_coord: t.tex_coord(),
                extras: Default::default(),
            })
        };
        if let Some(info) = pbr.base_color_texture() {
            out.diffuse_texture = Some(self.texture(document, &info.texture(), ColorSpace::Srgb, "base colour", &name));
            out.diffuse_uv = transform(info.tex_coord(), parsed(&info));
        }
        if let Some(info) = pbr.metallic_roughness_texture() {
            let id = self.texture(document, &info.texture(), ColorSpace::Linear, "metallic-roughness", &name);
            out.metallic_roughness_texture = Some(id);
            out.metallic_roughness_uv = transform(info.tex_coord(), parsed(&info));
            // The renderer multiplies the factors by this texture per texel (blue metal, green rough).
        }
        if let Some(normal) = m.normal_texture() {
            out.normal_texture = Some(self.texture(document, &normal.texture(), ColorSpace::Linear, "normal", &name));
            out.normal_mode = NormalMapMode::TangentSpace;
            out.normal_scale = normal.scale();
            out.normal_uv = transform(normal.tex_coord(), self.raw_transform(normal.extension_value(TRANSFORM), &name));
        }
        if let Some(occlusion) = m.occlusion_texture() {
            out.occlusion_texture =
                Some(self.texture(document, &occlusion.texture(), ColorSpace::Linear, "occlusion", &name));
            out.occlusion_strength = occlusion.strength();
            let t = self.raw_transform(occlusion.extension_value(TRANSFORM), &name);
            out.occlusion_uv = transform(occlusion.tex_coord(), t);
        }
        // KHR_materials_emissive_strength scales the factor; emissive is HDR linear RGB, so the
        // product is stored and the renderer needs nothing new.
        out.emissive = Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0);
        if let Some(info) = m.emissive_texture() {
            out.emissive_texture = Some(self.texture(document, &info.texture(), ColorSpace::Srgb, "emissive", &name));
            out.emissive_uv = transform(info.tex_coord(), parsed(&info));
        }
        let what = format!("{}: material `{name}`", self.path.display());
        let (height, warnings) =
            height::parse(m.extras().as_deref().map(|r| r.get()), document.textures().len(), &what);
        for w in warnings {
            self.out.warn(w);
        }
        if let Some(h) = height
            && let Some(texture) = document.textures().nth(h.texture)
        {
            out.height_texture = Some(self.texture(document, &texture, ColorSpace::Linear, "height", &name));
            out.height_scale = h.scale;
            out.surface_detail = h.method;
            out.parallax_shadows = h.shadows;
            out.parallax_depth_offset = h.depth_offset;
            out.displacement_levels = h.levels;
            out.displacement_edge_pixels = h.edge_pixels;
        }
        out.alpha_mode = match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask,
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        // glTF's alphaCutoff applies to MASK only: a blended glTF material keeps every fragment,
        // however transparent (Relief's own materials keep the thesis's test in Blend mode too).
        out.alpha_cutoff = if out.alpha_mode == AlphaMode::Blend { 0.0 } else { m.alpha_cutoff().unwrap_or(0.5) };
        out.double_sided = m.double_sided();
        out.unlit = m.unlit();
        out
    }

    /// glTF's default material (base colour 1, metallic 1, roughness 1) for primitives without one.
    pub(super) fn default_material(&mut self) -> usize {
        *self.default_material.get_or_insert_with(|| {
            self.out.materials.push(from_metallic_roughness(Vec3::ONE, 1.0, 1.0, 1.0));
            self.out.materials.len() - 1
        })
    }
}

/// The image a texture shows: its `EXT_texture_webp` source where it has one (WebP is decoded
/// here, so it wins over the PNG or JPEG fallback), else its core `source`, which a file
/// requiring `EXT_texture_webp` may leave out.
fn image_of<'a>(document: &'a gltf::Document, texture: &gltf::Texture<'a>) -> Option<gltf::Image<'a>> {
    let webp = texture.extension_value(WEBP).and_then(|w| w.get("source")).and_then(gltf::json::Value::as_u64);
    webp.and_then(|i| document.images().nth(i as usize)).or_else(|| texture.source())
}

/// A glTF material: PBR shading from the base colour, metallic and roughness. The Blinn-Phong
/// fields hold the documented conversion (`relief_core::shading::surface_params`: specular =
/// lerp(0.04, base, metallic), shininess = 2/α² − 2 with α = roughness²) for tools that read
/// them; the renderer converts per pixel, with the textures applied, when Blinn-Phong is forced.
fn from_metallic_roughness(base: Vec3, alpha: f32, metallic: f32, roughness: f32) -> Material {
    let metallic = metallic.clamp(0.0, 1.0);
    let roughness = roughness.clamp(0.0, 1.0);
    let alpha_ggx = (roughness * roughness).max(1e-3);
    Material {
        diffuse: base,
        shading: ShadingModel::Pbr,
        opacity: alpha,
        specular: Vec3::splat(0.04).lerp(base, metallic),
        shininess: (2.0 / (alpha_ggx * alpha_ggx) - 2.0).clamp(1.0, 1024.0),
        metallic,
        roughness,
        ..Material::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metallic_roughness_maps_to_a_blinn_phong_lobe() {
        let rough = from_metallic_roughness(Vec3::ONE, 1.0, 0.0, 1.0);
        let smooth = from_metallic_roughness(Vec3::ONE, 1.0, 0.0, 0.2);
        assert!(rough.shininess < smooth.shininess);
        assert_eq!(rough.specular, Vec3::splat(0.04));
        let gold = from_metallic_roughness(Vec3::new(1.0, 0.8, 0.3), 1.0, 1.0, 0.5);
        assert_eq!(gold.specular, Vec3::new(1.0, 0.8, 0.3));
    }
}
