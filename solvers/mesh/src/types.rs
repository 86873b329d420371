//! The mesh types.

use std::collections::BTreeMap;

/// A point in millimetres.
pub type Point = [f64; 3];

/// A named field on nodes or cells: `components` values per entity, entity-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: String,
    pub components: usize,
    pub values: Vec<f64>,
}

impl Field {
    pub fn scalar(name: &str, values: Vec<f64>) -> Field {
        Field {
            name: name.to_string(),
            components: 1,
            values,
        }
    }

    pub fn vector(name: &str, values: Vec<[f64; 3]>) -> Field {
        Field {
            name: name.to_string(),
            components: 3,
            values: values.into_iter().flatten().collect(),
        }
    }
}

/// A linear tetrahedral mesh with tagged boundary faces.
///
/// Tetrahedra are positively oriented: `(p1 − p0) · ((p2 − p0) × (p3 − p0)) > 0`. Boundary faces
/// are oriented with their normal pointing out of the meshed volume; `face_tags[i]` names face
/// `i` through `tags` (`1 → "endocardium"`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TetMesh {
    pub nodes: Vec<Point>,
    pub tets: Vec<[u32; 4]>,
    pub faces: Vec<[u32; 3]>,
    pub face_tags: Vec<u16>,
    pub tags: BTreeMap<u16, String>,
    /// Named node sets (`apex_endocardium`).
    pub node_sets: BTreeMap<String, Vec<u32>>,
    pub node_fields: Vec<Field>,
    pub cell_fields: Vec<Field>,
}

/// A triangle surface mesh with tagged triangles (a closed cavity surface, a leaflet shell).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub nodes: Vec<Point>,
    pub tris: Vec<[u32; 3]>,
    pub tri_tags: Vec<u16>,
    pub tags: BTreeMap<u16, String>,
    pub node_sets: BTreeMap<String, Vec<u32>>,
    pub node_fields: Vec<Field>,
    pub cell_fields: Vec<Field>,
}

impl TetMesh {
    /// The tag number of a tag name.
    pub fn tag(&self, name: &str) -> Option<u16> {
        self.tags
            .iter()
            .find(|(_, n)| n.as_str() == name)
            .map(|(t, _)| *t)
    }
}

impl TriMesh {
    /// The tag number of a tag name.
    pub fn tag(&self, name: &str) -> Option<u16> {
        self.tags
            .iter()
            .find(|(_, n)| n.as_str() == name)
            .map(|(t, _)| *t)
    }
}
