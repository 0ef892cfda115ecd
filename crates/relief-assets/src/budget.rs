//! The import budget: how many vertices, indices, instances and texels one import may bring into
//! memory, counted from what the file declares (accessor counts, image headers, instance counts)
//! before the memory for them is allocated. It owns the counting and the limits; each importer
//! decides where its counts come from.
//!
//! A file is small and what it declares can be huge: a 700-byte glTF may claim 16 million
//! `EXT_mesh_gpu_instancing` instances, a 1 MB PNG 16384 × 16384 texels. Checking the file's size
//! bounds neither, so the totals are bounded here instead, and a file beyond them is an
//! [`crate::ImportError::OverBudget`] rather than an out-of-memory kill.

use std::path::Path;

use crate::ImportError;

/// How much one import may bring into memory, as totals over everything the file (and the
/// buffers, images and material libraries it names) holds. A file beyond any of them is refused
/// with [`ImportError::OverBudget`], found out from the counts it declares before the memory for
/// them is allocated.
///
/// What each field counts:
///
/// - `max_vertices`: vertices of the imported meshes, each primitive counted on its own (a glTF
///   primitive as its largest attribute accessor's `count`, or its triangle-list index count when
///   it has no normals, since flat normals de-index it; an OBJ as its distinct `v/vt/vn` corners,
///   and no more `v`, `vt` or `vn` statements than this each; an Assimp mesh as its vertices).
/// - `max_indices`: triangle-list indices, three per triangle (glTF strips and fans as the lists
///   they become, a non-indexed primitive as its vertex count; OBJ polygons as their fans).
/// - `max_instances`: meshes drawn, as [`crate::ImportedNode::instances`] entries over every node
///   (one object each in [`crate::Imported::to_scene`]; an OBJ draws each run of faces once); an
///   `EXT_mesh_gpu_instancing` node counts its instance count times its mesh's primitives (at
///   least one, since each instance is a node), checked from the accessors' declared counts
///   before they are read.
/// - `max_texels`: width × height over every texture made (a glTF image used both as colour and
///   as data is two textures), read from each image's header before it is decoded.
///
/// The default is sized for a 4 GiB machine, with room left for the renderer's own copies on the
/// GPU (which on llvmpipe is the same RAM): as imported, a vertex takes at most 72 bytes
/// (position 12, normal 12, UV 8, tangent 16, second UV 8, colour 16), an index 4, an instance
/// about 540 (a node with its name, measured), a texel 4 plus a third for its mip chain. So the
/// defaults, 4 Mi vertices (288 MiB), 24 Mi indices (96 MiB: 8 Mi triangles, six indices per
/// vertex as closed meshes have), 256 Ki instances (about 135 MiB) and 128 Mi texels (683 MiB
/// with mips: 32 textures of 2048²), add up to about 1.2 GiB with every limit reached at once,
/// and importing holds at most about twice a mesh's size at a time (the arrays as read beside the
/// finished mesh). The largest model in the test corpus (DamagedHelmet, 21 Mi texels; the
/// Stanford bunny, 35 K vertices) is far inside it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImportBudget {
    /// Vertices over all imported meshes.
    pub max_vertices: u64,
    /// Triangle-list indices over all imported meshes (three per triangle).
    pub max_indices: u64,
    /// Meshes drawn over all nodes, `EXT_mesh_gpu_instancing` instances included.
    pub max_instances: u64,
    /// Width × height over all textures made.
    pub max_texels: u64,
}

impl ImportBudget {
    /// What [`ImportBudget::default`] gives; see the type's documentation for the sizing.
    pub const DEFAULT: Self =
        Self { max_vertices: 4 << 20, max_indices: 24 << 20, max_instances: 256 << 10, max_texels: 128 << 20 };

    /// No limit at all, for trusted tools on machines that can take whatever the file holds.
    pub const UNLIMITED: Self =
        Self { max_vertices: u64::MAX, max_indices: u64::MAX, max_instances: u64::MAX, max_texels: u64::MAX };

    /// The limit for one kind of count.
    pub fn limit(&self, what: BudgetItem) -> u64 {
        match what {
            BudgetItem::Vertices => self.max_vertices,
            BudgetItem::Indices => self.max_indices,
            BudgetItem::Instances => self.max_instances,
            BudgetItem::Texels => self.max_texels,
        }
    }
}

impl Default for ImportBudget {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The closed set of things an [`ImportBudget`] counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BudgetItem {
    /// [`ImportBudget::max_vertices`].
    Vertices,
    /// [`ImportBudget::max_indices`].
    Indices,
    /// [`ImportBudget::max_instances`].
    Instances,
    /// [`ImportBudget::max_texels`].
    Texels,
}

impl std::fmt::Display for BudgetItem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Vertices => "vertices",
            Self::Indices => "indices",
            Self::Instances => "instances",
            Self::Texels => "texels",
        })
    }
}

/// One kind of count that went over its limit: the total counted when it did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Over {
    pub what: BudgetItem,
    pub limit: u64,
    pub found: u64,
}

impl Over {
    pub fn into_error(self, path: &Path) -> ImportError {
        ImportError::OverBudget { path: path.to_path_buf(), what: self.what, limit: self.limit, found: self.found }
    }
}

/// The running totals of one import against its budget.
#[derive(Clone, Debug)]
pub(crate) struct Meter {
    budget: ImportBudget,
    used: [u64; 4],
}

impl Meter {
    pub fn new(budget: ImportBudget) -> Self {
        Self { budget, used: [0; 4] }
    }

    fn slot(what: BudgetItem) -> usize {
        match what {
            BudgetItem::Vertices => 0,
            BudgetItem::Indices => 1,
            BudgetItem::Instances => 2,
            BudgetItem::Texels => 3,
        }
    }

    /// Counts `n` more of `what`; over the limit, nothing is counted and the total it would have
    /// made is returned, so the caller refuses before allocating for them.
    pub fn take(&mut self, what: BudgetItem, n: u64) -> Result<(), Over> {
        let used = &mut self.used[Self::slot(what)];
        let found = used.saturating_add(n);
        let limit = self.budget.limit(what);
        if found > limit {
            return Err(Over { what, limit, found });
        }
        *used = found;
        Ok(())
    }

    /// [`Meter::take`] without counting: would `n` more of `what` fit?
    pub fn check(&self, what: BudgetItem, n: u64) -> Result<(), Over> {
        self.clone().take(what, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_meter_refuses_just_over_and_accepts_at_the_limit() {
        let budget = ImportBudget { max_vertices: 10, ..ImportBudget::UNLIMITED };
        let mut meter = Meter::new(budget);
        assert_eq!(meter.take(BudgetItem::Vertices, 6), Ok(()));
        assert_eq!(
            meter.check(BudgetItem::Vertices, 5),
            Err(Over { what: BudgetItem::Vertices, limit: 10, found: 11 })
        );
        assert_eq!(meter.take(BudgetItem::Vertices, 4), Ok(()), "exactly at the limit");
        assert_eq!(meter.take(BudgetItem::Vertices, 1), Err(Over { what: BudgetItem::Vertices, limit: 10, found: 11 }));
        assert_eq!(meter.take(BudgetItem::Indices, u64::MAX), Ok(()), "other counts are not affected");
        assert_eq!(
            meter.take(BudgetItem::Indices, u64::MAX),
            Ok(()),
            "an unlimited count saturates instead of overflowing"
        );
    }

    #[test]
    fn the_default_is_the_documented_one() {
        let d = ImportBudget::default();
        assert_eq!(d, ImportBudget::DEFAULT);
        assert_eq!((d.max_vertices, d.max_indices), (4_194_304, 25_165_824));
        assert_eq!((d.max_instances, d.max_texels), (262_144, 134_217_728));
        // The sizing in the documentation: 72 bytes a vertex, 4 an index, 540 an instance, 4 and
        // a third a texel, about 1.2 GiB in all.
        let bytes = d.max_vertices * 72 + d.max_indices * 4 + d.max_instances * 540 + d.max_texels * 16 / 3;
        assert!(bytes < 1_300 << 20, "{} MiB", bytes >> 20);
    }
}
