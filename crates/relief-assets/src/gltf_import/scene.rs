//! The node tree of a glTF: nodes with their transforms, meshes, cameras and lights, and
//! `EXT_mesh_gpu_instancing` instances as child nodes.

use super::*;

impl Importer {
    pub(super) fn nodes(
        &mut self,
        document: &gltf::Document,
        mesh_instances: &[Vec<(usize, usize)>],
    ) -> Result<(), ImportError> {
        let roots: Vec<gltf::Node> = match document.default_scene().or_else(|| document.scenes().next()) {
            Some(scene) => scene.nodes().collect(),
            None => {
                let mut is_child = vec![false; document.nodes().len()];
                for n in document.nodes() {
                    for c in n.children() {
                        is_child[c.index()] = true;
                    }
                }
                document.nodes().filter(|n| !is_child[n.index()]).collect()
            }
        };
        let mut visited = vec![false; document.nodes().len()];
        // Depth-first without recursion, so a deep (or hostile) hierarchy cannot exhaust the stack.
        let mut stack: Vec<(gltf::Node, Option<usize>)> = roots.into_iter().rev().map(|n| (n, None)).collect();
        while let Some((node, parent)) = stack.pop() {
            if std::mem::replace(&mut visited[node.index()], true) {
                return Err(ImportError::Node {
                    path: self.path.clone(),
                    node: node.index(),
                    why: "is reached twice in the hierarchy (a node has one parent and no cycles)".into(),
                });
            }
            let name = node.name().map_or_else(|| format!("node{}", node.index()), str::to_string);
            let mut out = ImportedNode::new(name.clone(), parent);
            let (t, r, s) = node.transform().decomposed();
            out.translation = Vec3::from(t);
            out.rotation = Quat::from_array(r).normalize();
            out.scale = Vec3::from(s);
            if !(out.translation.is_finite() && out.rotation.is_finite() && out.scale.is_finite()) {
                return Err(ImportError::Node {
                    path: self.path.clone(),
                    node: node.index(),
                    why: "has a non-finite transform".into(),
                });
            }
            let mut instanced = Vec::new();
            if let Some(mesh) = node.mesh() {
                let drawn = mesh_instances.get(mesh.index()).cloned().unwrap_or_default();
                match node.extension_value(INSTANCING) {
                    Some(value) => instanced = self.gpu_instances(document, &node, &name, value, &drawn)?,
                    None => {
                        self.meter
                            .take(BudgetItem::Instances, drawn.len() as u64)
                            .map_err(|over| over.into_error(&self.path))?;
                        out.instances = drawn;
                    }
                }
            }
            out.camera = node.camera().map(|c| camera(&c, &name));
            out.light = node.light().map(|l| light(&l, &name));
            let index = self.out.nodes.len();
            self.out.nodes.push(out);
            // Each instance's transform applies before the node's, so each is a child of it.
            for mut instance in instanced {
                instance.parent = Some(index);
                self.out.nodes.push(instance);
            }
            let children: Vec<gltf::Node> = node.children().collect();
            stack.extend(children.into_iter().rev().map(|c| (c, Some(index))));
        }
        Ok(())
    }

    /// `EXT_mesh_gpu_instancing`: one node per instance, carrying the instance's TRS and the
    /// node's mesh (the renderer draws each as its own object). Missing attributes are the
    /// identity; attributes of different lengths are an error.
    fn gpu_instances(
        &mut self,
        document: &gltf::Document,
        node: &gltf::Node,
        name: &str,
        value: &gltf::json::Value,
        drawn: &[(usize, usize)],
    ) -> Result<Vec<ImportedNode>, ImportError> {
        let fail = |why: String| ImportError::Node { path: self.path.clone(), node: node.index(), why };
        let attribute = |key: &str| -> Result<Option<gltf::Accessor>, ImportError> {
            match value.get("attributes").and_then(|a| a.get(key)) {
                None => Ok(None),
                Some(index) => index
                    .as_u64()
                    .and_then(|i| document.accessors().nth(i as usize))
                    .map(Some)
                    .ok_or_else(|| fail(format!("{INSTANCING} {key} names no accessor ({index})"))),
            }
        };
        let (translation, rotation, scale) = (attribute("TRANSLATION")?, attribute("ROTATION")?, attribute("SCALE")?);
        // The counts the accessors declare, compared and budgeted before any is read: each
        // instance becomes a node (even when its mesh draws nothing) drawing every primitive.
        let lengths: Vec<usize> = [&translation, &rotation, &scale].into_iter().flatten().map(|a| a.count()).collect();
        let count = lengths.first().copied();
        if lengths.iter().any(|&n| Some(n) != count) {
            return Err(fail(format!("{INSTANCING} attributes have different lengths {lengths:?}")));
        }
        let nodes = count.unwrap_or(1) as u64;
        self.meter
            .take(BudgetItem::Instances, nodes.saturating_mul(drawn.len().max(1) as u64))
            .map_err(|over| over.into_error(&self.path))?;
        let Some(count) = count else {
            self.out
                .warn(format!("{}: node `{name}`: {INSTANCING} has no attributes; drawn once", self.path.display()));
            let mut once = ImportedNode::new(format!("{name}#0"), None);
            once.instances = drawn.to_vec();
            return Ok(vec![once]);
        };
        let translations = translation.map(|a| self.read_vec3(&a)).transpose()?;
        let rotations = rotation.map(|a| self.read_vec4(&a)).transpose()?;
        let scales = scale.map(|a| self.read_vec3(&a)).transpose()?;
        // Sparse substitutions cannot change a count, so the lengths still agree; this only
        // keeps the indexing below in range whatever the reader did.
        let read =
            [translations.as_ref().map(Vec::len), rotations.as_ref().map(Vec::len), scales.as_ref().map(Vec::len)];
        if read.iter().flatten().any(|&n| n != count) {
            return Err(fail(format!("{INSTANCING} attributes read as {read:?} for {count} instances")));
        }
        (0..count)
            .map(|i| {
                let mut instance = ImportedNode::new(format!("{name}#{i}"), None);
                instance.translation = translations.as_ref().map_or(Vec3::ZERO, |t| t[i]);
                instance.rotation = rotations.as_ref().map_or(Quat::IDENTITY, |r| Quat::from_vec4(r[i]).normalize());
                instance.scale = scales.as_ref().map_or(Vec3::ONE, |s| s[i]);
                if !(instance.translation.is_finite() && instance.rotation.is_finite() && instance.scale.is_finite()) {
                    return Err(fail(format!("{INSTANCING} instance {i} has a non-finite transform")));
                }
                instance.instances = drawn.to_vec();
                Ok(instance)
            })
            .collect()
    }
}

fn camera(c: &gltf::Camera, node: &str) -> ImportedCamera {
    let name = c.name().map_or_else(|| node.to_string(), str::to_string);
    match c.projection() {
        gltf::camera::Projection::Perspective(p) => ImportedCamera {
            name,
            projection: Projection::Perspective {
                fov_y: p.yfov(),
                near: p.znear(),
                far: p.zfar().unwrap_or(INFINITE_FAR.max(p.znear() * 2.0)),
            },
            aspect_ratio: p.aspect_ratio(),
        },
        gltf::camera::Projection::Orthographic(o) => ImportedCamera {
            name,
            // ymag is the half-height; Relief's orthographic height is the full extent.
            projection: Projection::Orthographic { height: 2.0 * o.ymag(), near: o.znear(), far: o.zfar() },
            aspect_ratio: (o.ymag() != 0.0).then(|| o.xmag() / o.ymag()),
        },
    }
}

fn light(l: &gltf::khr_lights_punctual::Light, node: &str) -> ImportedLight {
    use gltf::khr_lights_punctual::Kind;
    ImportedLight {
        name: l.name().map_or_else(|| node.to_string(), str::to_string),
        kind: match l.kind() {
            Kind::Point => ImportedLightKind::Point,
            Kind::Directional => ImportedLightKind::Directional,
            Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                ImportedLightKind::Spot { inner_angle: inner_cone_angle, outer_angle: outer_cone_angle }
            }
        },
        color: Vec3::from(l.color()),
        intensity: l.intensity(),
        range: l.range(),
        attenuation: None,
    }
}
