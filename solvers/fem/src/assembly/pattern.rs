//! The sparsity pattern of the P1 node graph and the element scatter table.

use faer::sparse::SymbolicSparseColMat;
use rayon::prelude::*;

use crate::FemError;

/// The CSC pattern of the node graph: entry `(i, j)` exists when nodes `i` and `j` share an
/// element (the diagonal included); row indices sorted within each column.
pub(crate) fn node_graph(n_nodes: usize, tets: &[[u32; 4]]) -> SymbolicSparseColMat<usize> {
    // node → elements incidence in CSR form.
    let (start, elems) = node_elements(n_nodes, tets);
    let columns: Vec<Vec<usize>> = (0..n_nodes)
        .into_par_iter()
        .map(|j| {
            let mut rows: Vec<usize> = elems[start[j]..start[j + 1]]
                .iter()
                .flat_map(|&e| tets[e as usize].iter().map(|&n| n as usize))
                .collect();
            if rows.is_empty() {
                // A node no element touches still gets its diagonal, so the matrix stays
                // square-structured (its row is zero: Dirichlet-constrain such nodes).
                rows.push(j);
            }
            rows.sort_unstable();
            rows.dedup();
            rows
        })
        .collect();
    let mut col_ptr = Vec::with_capacity(n_nodes + 1);
    col_ptr.push(0);
    let nnz: usize = columns.iter().map(Vec::len).sum();
    let mut row_idx = Vec::with_capacity(nnz);
    for c in columns {
        row_idx.extend_from_slice(&c);
        col_ptr.push(row_idx.len());
    }
    SymbolicSparseColMat::new_checked(n_nodes, n_nodes, col_ptr, None, row_idx)
}

/// For each element, the 16 positions in the CSC value array of its local entries, local
/// entry `4a + b` being `(row = tet[a], col = tet[b])`.
pub(crate) fn scatter_table(
    pattern: &SymbolicSparseColMat<usize>,
    tets: &[[u32; 4]],
) -> Result<Vec<[u32; 16]>, FemError> {
    let nnz = pattern.row_idx().len();
    if nnz > u32::MAX as usize {
        return Err(FemError::TooLarge { nnz });
    }
    let col_ptr = pattern.col_ptr();
    let row_idx = pattern.row_idx();
    Ok(tets
        .par_iter()
        .map(|t| {
            let mut pos = [0u32; 16];
            for (b, &col) in t.iter().enumerate() {
                let (lo, hi) = (col_ptr[col as usize], col_ptr[col as usize + 1]);
                let rows = &row_idx[lo..hi];
                for (a, &row) in t.iter().enumerate() {
                    // The pattern was built from these very elements, so the row is present.
                    let k = rows.binary_search(&(row as usize)).unwrap_or(0);
                    pos[4 * a + b] = (lo + k) as u32;
                }
            }
            pos
        })
        .collect())
}

/// Node → incident elements, CSR: the elements of node `i` are `elems[start[i]..start[i+1]]`,
/// in increasing element order.
pub(crate) fn node_elements(n_nodes: usize, tets: &[[u32; 4]]) -> (Vec<usize>, Vec<u32>) {
    let mut start = vec![0usize; n_nodes + 1];
    for t in tets {
        for &n in t {
            start[n as usize + 1] += 1;
        }
    }
    for i in 0..n_nodes {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut elems = vec![0u32; start[n_nodes]];
    for (e, t) in tets.iter().enumerate() {
        for &n in t {
            elems[fill[n as usize]] = e as u32;
            fill[n as usize] += 1;
        }
    }
    (start, elems)
}
