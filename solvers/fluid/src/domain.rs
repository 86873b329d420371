//! The voxelized flow domain: which lattice nodes are fluid, and for every link from a fluid
//! node to a wall, where the wall cuts it (the fraction q the interpolated bounce-back needs).

use crate::lattice::{C, Q};

/// A box of lattice nodes at integer coordinates (x, y, z), x fastest, each fluid or solid.
#[derive(Debug, Clone, PartialEq)]
pub struct Domain {
    pub dims: [usize; 3],
    /// Periodic along each axis; a non-periodic face is a wall half-way beyond the outer nodes.
    pub periodic: [bool; 3],
    pub(crate) solid: Vec<bool>,
    /// Per node: u32::MAX for a solid node or a fluid node with no wall link, else its index in
    /// `links`.
    pub(crate) boundary: Vec<u32>,
    /// Per boundary node and direction i: the fraction q ∈ (0, 1] of the link from the node
    /// towards −c_i at which the wall lies, or a negative value when x − c_i is fluid.
    pub(crate) links: Vec<[f32; Q]>,
}

/// Bisection steps for a link's wall fraction (2⁻⁴⁰ of a cell).
const BISECTION_STEPS: usize = 40;

impl Domain {
    /// The domain whose fluid is where the level set `phi` (lattice units: a signed distance is
    /// best, but any continuous function works) is negative at the node; each wall link's q is
    /// the root of `phi` along it by bisection, q = ½ where a link leaves the box through a
    /// non-periodic face.
    pub fn from_level_set(
        dims: [usize; 3],
        periodic: [bool; 3],
        phi: impl Fn([f64; 3]) -> f64,
    ) -> Domain {
        let n = dims[0] * dims[1] * dims[2];
        let mut solid = vec![false; n];
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    let p = [x as f64, y as f64, z as f64];
                    solid[x + dims[0] * (y + dims[1] * z)] = phi(p) >= 0.0;
                }
            }
        }
        let mut d = Domain {
            dims,
            periodic,
            solid,
            boundary: vec![u32::MAX; n],
            links: Vec::new(),
        };
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    let p = [x as f64, y as f64, z as f64];
                    let link = d.wall_link_fractions([x, y, z], |c| {
                        let at = |t: f64| phi([0, 1, 2].map(|a| p[a] - t * c[a] as f64));
                        let (mut lo, mut hi) = (0.0, 1.0);
                        for _ in 0..BISECTION_STEPS {
                            let mid = 0.5 * (lo + hi);
                            if at(mid) < 0.0 { lo = mid } else { hi = mid }
                        }
                        (0.5 * (lo + hi)).max(1e-6)
                    });
                    if let Some(link) = link {
                        let cell = d.index(x, y, z);
                        d.boundary[cell] = d.links.len() as u32;
                        d.links.push(link);
                    }
                }
            }
        }
        d
    }

    /// A box with every node fluid (walls only at its non-periodic faces).
    pub fn open_box(dims: [usize; 3], periodic: [bool; 3]) -> Domain {
        Domain::from_level_set(dims, periodic, |_| -1.0)
    }

    pub fn len(&self) -> usize {
        self.solid.len()
    }

    pub fn is_empty(&self) -> bool {
        self.solid.is_empty()
    }

    #[inline]
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.dims[0] * (y + self.dims[1] * z)
    }

    pub fn is_solid(&self, cell: usize) -> bool {
        self.solid[cell]
    }

    /// Fluid nodes.
    pub fn fluid_count(&self) -> usize {
        self.solid.iter().filter(|s| !**s).count()
    }

    /// Fluid nodes with at least one wall link.
    pub fn boundary_count(&self) -> usize {
        self.links.len()
    }

    /// The wall fractions of the fluid node at `node` (x, y, z), in the layout of `links`: for
    /// each direction i ≥ 1 whose link towards x − c_i ends at a solid node, `wall(c_i)`, the
    /// fraction q ∈ (0, 1] at which the wall cuts it; ½ where the link leaves the box through a
    /// non-periodic face (the half-way wall); negative where x − c_i is fluid. `None` for a solid
    /// node and for a fluid node with no wall link. Reads only `solid`, so it can run before
    /// `boundary` and `links` are filled.
    pub(crate) fn wall_link_fractions(
        &self,
        node: [usize; 3],
        mut wall: impl FnMut([i32; 3]) -> f64,
    ) -> Option<[f32; Q]> {
        if self.solid[self.index(node[0], node[1], node[2])] {
            return None;
        }
        let mut link = [-1.0f32; Q];
        let mut any = false;
        for (i, c) in C.iter().enumerate().skip(1) {
            let from = [0, 1, 2].map(|a| node[a] as i64 - c[a] as i64);
            let q = match self.wrap(from) {
                None => 0.5,
                Some(s) if self.solid[s] => wall(*c),
                Some(_) => continue,
            };
            link[i] = q as f32;
            any = true;
        }
        any.then_some(link)
    }

    /// The node at integer coordinates `p` after periodic wrapping, or None outside the box.
    #[inline]
    pub(crate) fn wrap(&self, p: [i64; 3]) -> Option<usize> {
        let mut q = [0usize; 3];
        for a in 0..3 {
            let n = self.dims[a] as i64;
            let v = if self.periodic[a] {
                p[a].rem_euclid(n)
            } else if (0..n).contains(&p[a]) {
                p[a]
            } else {
                return None;
            };
            q[a] = v as usize;
        }
        Some(self.index(q[0], q[1], q[2]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plane wall at z = 2.3 above fluid: the links of the node at z = 2 that point down from
    /// the wall cut it at q = 0.3 (face) and 0.3 (edges, the same height fraction).
    #[test]
    fn wall_fractions_of_a_plane() {
        let d = Domain::from_level_set([4, 4, 6], [true, true, false], |p| p[2] - 2.3);
        let cell = d.index(1, 1, 2);
        let link = d.links[d.boundary[cell] as usize];
        for (i, c) in C.iter().enumerate() {
            if c[2] == -1 {
                assert!((link[i] - 0.3).abs() < 1e-6, "direction {i}: {}", link[i]);
            } else if i > 0 {
                assert!(link[i] < 0.0, "direction {i}");
            }
        }
        assert!(d.is_solid(d.index(0, 0, 3)));
        // The bottom face (non-periodic) is half-way beyond z = 0.
        let bottom = d.links[d.boundary[d.index(0, 0, 0)] as usize];
        assert_eq!(bottom[5], 0.5);
    }
}
