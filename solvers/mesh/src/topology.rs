//! Mesh topology.

use std::collections::HashMap;

/// The faces used by exactly one tetrahedron, oriented outward (the tetrahedra positively
/// oriented), in tetrahedron order then local face order.
pub fn boundary_faces(tets: &[[u32; 4]]) -> Vec<[u32; 3]> {
    // Outward faces of a positively oriented tet (v0 v1 v2 v3): opposite v0, v1, v2, v3.
    const FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
    let key = |f: [u32; 3]| {
        let mut k = f;
        k.sort_unstable();
        k
    };
    let mut count: HashMap<[u32; 3], u32> = HashMap::with_capacity(2 * tets.len());
    for t in tets {
        for f in FACES {
            *count.entry(key(f.map(|a| t[a]))).or_default() += 1;
        }
    }
    tets.iter()
        .flat_map(|t| FACES.map(|f| f.map(|a| t[a])))
        .filter(|f| count[&key(*f)] == 1)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_tets_sharing_a_face_have_six_outward_boundary_faces() {
        // Reference: a bipyramid; the shared face (1 2 3) is interior.
        let tets = [[0, 1, 2, 3], [4, 1, 3, 2]];
        let faces = boundary_faces(&tets);
        assert_eq!(faces.len(), 6);
        assert!(!faces.iter().any(|f| {
            let mut k = *f;
            k.sort();
            k == [1, 2, 3]
        }));
    }
}
