//! Dirichlet conditions by symmetric elimination.
//!
//! Splitting the dofs into free `f` and constrained `c` (with known `u_c`), `K u = b` becomes
//! `K_ff u_f = b_f − K_fc u_c`. The free–free block of an SPD matrix is SPD, so the reduced
//! system keeps Cholesky and CG applicable (unlike row replacement, which breaks symmetry).

use std::collections::BTreeMap;

use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use crate::FemError;

/// Nodal values `u[nodes[k]] = values[k]`. A node may appear more than once with the same
/// value; two different values for one node are an error at [`reduce`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Dirichlet {
    pub nodes: Vec<u32>,
    pub values: Vec<f64>,
}

impl Dirichlet {
    /// An empty set of conditions.
    pub fn new() -> Dirichlet {
        Dirichlet::default()
    }

    /// Adds `u = value` on every node of `nodes`.
    pub fn set(mut self, nodes: &[u32], value: f64) -> Dirichlet {
        self.nodes.extend_from_slice(nodes);
        self.values.extend(std::iter::repeat_n(value, nodes.len()));
        self
    }

    /// Adds `u = value(node)` on every node of `nodes`.
    pub fn set_with(mut self, nodes: &[u32], value: impl Fn(u32) -> f64) -> Dirichlet {
        self.nodes.extend_from_slice(nodes);
        self.values.extend(nodes.iter().map(|&n| value(n)));
        self
    }

    /// The constrained nodes and their values, sorted by node and checked: lengths agree,
    /// nodes are in `0..n`, values are finite, duplicates agree.
    pub fn resolve(&self, n: usize) -> Result<BTreeMap<u32, f64>, FemError> {
        if self.nodes.len() != self.values.len() {
            return Err(FemError::LengthMismatch {
                what: "Dirichlet values (one per node)",
                expected: self.nodes.len(),
                got: self.values.len(),
            });
        }
        let mut map = BTreeMap::new();
        for (k, (&node, &value)) in self.nodes.iter().zip(&self.values).enumerate() {
            if node as usize >= n {
                return Err(FemError::NodeOutOfRange {
                    what: "Dirichlet entry",
                    index: k,
                    node,
                    nodes: n,
                });
            }
            if !value.is_finite() {
                return Err(FemError::NonFinite {
                    what: "Dirichlet values",
                    index: k,
                });
            }
            if let Some(&first) = map.get(&node) {
                if first != value {
                    return Err(FemError::DirichletConflict {
                        node,
                        first,
                        second: value,
                    });
                }
            } else {
                map.insert(node, value);
            }
        }
        Ok(map)
    }
}

/// `K_ff u_f = b_f − K_fc u_c` and the bookkeeping to return to the full vector.
#[derive(Debug, Clone)]
pub struct ReducedSystem {
    /// `K_ff` (free × free), with the pattern of `K` restricted to free rows and columns.
    pub matrix: SparseColMat<usize, f64>,
    /// `b_f − K_fc u_c`.
    pub rhs: Vec<f64>,
    /// The full-system index of each free dof, increasing.
    pub free: Vec<u32>,
    /// The full vector with the constrained values filled in and zeros at free dofs.
    full: Vec<f64>,
}

impl ReducedSystem {
    /// The full solution: `u_c` at constrained dofs, `solution_free` at free ones.
    pub fn expand(&self, solution_free: &[f64]) -> Result<Vec<f64>, FemError> {
        if solution_free.len() != self.free.len() {
            return Err(FemError::LengthMismatch {
                what: "free solution",
                expected: self.free.len(),
                got: solution_free.len(),
            });
        }
        let mut u = self.full.clone();
        for (&i, &x) in self.free.iter().zip(solution_free) {
            u[i as usize] = x;
        }
        Ok(u)
    }

    /// Number of full-system dofs.
    pub fn n_full(&self) -> usize {
        self.full.len()
    }
}

/// Eliminates the constrained dofs of `K u = rhs` symmetrically (see the module doc).
/// `K` must have sorted row indices (every matrix of [`crate::Assembler`] does). Deterministic:
/// sequential in column order.
pub fn reduce(
    k: &SparseColMat<usize, f64>,
    rhs: &[f64],
    dirichlet: &Dirichlet,
) -> Result<ReducedSystem, FemError> {
    let n = k.nrows();
    if k.ncols() != n {
        return Err(FemError::NotSquare {
            nrows: n,
            ncols: k.ncols(),
        });
    }
    if rhs.len() != n {
        return Err(FemError::LengthMismatch {
            what: "right-hand side",
            expected: n,
            got: rhs.len(),
        });
    }
    let bc = dirichlet.resolve(n)?;
    let mut full = vec![0.0; n];
    // index of each dof in the free numbering, or None when constrained.
    let mut map: Vec<Option<usize>> = vec![None; n];
    let mut free = Vec::with_capacity(n - bc.len());
    for i in 0..n {
        if let Some(&v) = bc.get(&(i as u32)) {
            full[i] = v;
        } else {
            map[i] = Some(free.len());
            free.push(i as u32);
        }
    }
    let kr = k.as_ref();
    let mut new_ptr = Vec::with_capacity(free.len() + 1);
    new_ptr.push(0usize);
    let mut new_rows = Vec::new();
    let mut new_vals = Vec::new();
    let mut b: Vec<f64> = free.iter().map(|&i| rhs[i as usize]).collect();
    for j in 0..n {
        let (rows, vals) = (kr.symbolic().row_idx_of_col_raw(j), kr.val_of_col(j));
        if rows.windows(2).any(|w| w[0] >= w[1]) {
            return Err(FemError::PatternMismatch {
                detail: format!("row indices of column {j} are not sorted"),
            });
        }
        match map[j] {
            Some(_) => {
                for (&i, &v) in rows.iter().zip(vals) {
                    if let Some(fi) = map[i] {
                        new_rows.push(fi);
                        new_vals.push(v);
                    }
                }
                new_ptr.push(new_rows.len());
            }
            None => {
                let uc = full[j];
                if uc != 0.0 {
                    for (&i, &v) in rows.iter().zip(vals) {
                        if let Some(fi) = map[i] {
                            b[fi] -= v * uc;
                        }
                    }
                }
            }
        }
    }
    let nf = free.len();
    let symbolic = SymbolicSparseColMat::new_checked(nf, nf, new_ptr, None, new_rows);
    Ok(ReducedSystem {
        matrix: SparseColMat::new(symbolic, new_vals),
        rhs: b,
        free,
        full,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Assembler;
    use crate::structured::box_mesh;

    /// Reduce then expand: the reduced matrix is `K` restricted to the free dofs, the reduced
    /// rhs is `b_f − K_fc u_c` (checked against a dense computation, 1e-12: a handful of O(1)
    /// products), and `expand` puts the constrained values back and the free ones in place.
    #[test]
    fn reduce_expand_round_trip() {
        let mesh = box_mesh([3, 2, 2], [1.0; 3]);
        let asm = Assembler::new(&mesh).unwrap();
        let k = asm.stiffness(&1.0).unwrap();
        let n = asm.n_nodes();
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let x0 = &mesh.node_sets["x_min"];
        let x1 = &mesh.node_sets["x_max"];
        // x0 twice with equal values: allowed.
        let bc = Dirichlet::new().set(x0, 1.5).set(x1, -0.5).set(x0, 1.5);
        let sys = reduce(&k, &rhs, &bc).unwrap();
        assert_eq!(sys.free.len(), n - x0.len() - x1.len());
        let dense = k.to_dense();
        let uc = |i: usize| {
            if x0.contains(&(i as u32)) {
                Some(1.5)
            } else if x1.contains(&(i as u32)) {
                Some(-0.5)
            } else {
                None
            }
        };
        let kf = sys.matrix.to_dense();
        for (a, &i) in sys.free.iter().enumerate() {
            let want = rhs[i as usize]
                - (0..n)
                    .filter_map(|j| uc(j).map(|u| dense[(i as usize, j)] * u))
                    .sum::<f64>();
            assert!((sys.rhs[a] - want).abs() < 1e-12);
            for (b, &j) in sys.free.iter().enumerate() {
                assert_eq!(kf[(a, b)], dense[(i as usize, j as usize)]);
            }
        }
        let xf: Vec<f64> = (0..sys.free.len()).map(|a| 10.0 + a as f64).collect();
        let u = sys.expand(&xf).unwrap();
        for (i, &ui) in u.iter().enumerate() {
            match uc(i) {
                Some(v) => assert_eq!(ui, v),
                None => {
                    let a = sys.free.iter().position(|&f| f as usize == i).unwrap();
                    assert_eq!(ui, xf[a]);
                }
            }
        }
        assert!(matches!(
            sys.expand(&xf[1..]),
            Err(FemError::LengthMismatch { .. })
        ));
    }

    /// Two different values on one node are an error naming the node; so is a node outside
    /// the mesh or a NaN value.
    #[test]
    fn conflicting_values_are_an_error() {
        let k = Assembler::new(&box_mesh([1, 1, 1], [1.0; 3]))
            .unwrap()
            .stiffness(&1.0)
            .unwrap();
        let rhs = vec![0.0; 8];
        let bc = Dirichlet::new().set(&[0, 3], 1.0).set(&[3], 2.0);
        assert_eq!(
            reduce(&k, &rhs, &bc).err(),
            Some(FemError::DirichletConflict {
                node: 3,
                first: 1.0,
                second: 2.0
            })
        );
        let bc = Dirichlet::new().set(&[8], 0.0);
        assert!(matches!(
            reduce(&k, &rhs, &bc),
            Err(FemError::NodeOutOfRange { node: 8, .. })
        ));
        let bc = Dirichlet::new().set(&[1], f64::NAN);
        assert!(matches!(
            reduce(&k, &rhs, &bc),
            Err(FemError::NonFinite { .. })
        ));
        let bc = Dirichlet {
            nodes: vec![1, 2],
            values: vec![0.0],
        };
        assert!(matches!(
            reduce(&k, &rhs, &bc),
            Err(FemError::LengthMismatch { .. })
        ));
    }
}
