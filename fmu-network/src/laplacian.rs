//! Per-dimension communication graphs and the network terms of the leader
//! observer (docs/model.md#leader-observer): ξ (eq. leaderstateerror) with the
//! faulty weights, and c = L⁻¹ξ_p and g = Lᵀw (eq. alpha) with the nominal
//! Laplacian L = D − A, D_ii = Σ_j a_ij + b_i.
//!
//! Every term costs O(edges). L is never inverted or stored densely: its rows
//! are permuted into strongly connected components in topological order,
//! which makes L block lower-triangular (a row i only couples to i's
//! in-neighbours, and those sit in i's own component or an upstream one).
//! Each diagonal block is factored once with dense LU; a directed acyclic
//! graph has only 1×1 blocks and the solve is plain forward substitution.
//!
//! Vectors indexed by agent use the *local* index of the dimension's
//! sub-graph (the position of the agent in [`DimGraph::agents`]); link
//! weights use the *global* index into `cfg.edges` / `cfg.pins`, so one
//! faulty-weight vector serves all dimensions.

use std::collections::HashSet;

use nalgebra::{Dyn, MatrixView, MatrixViewMut, U1};

use crate::topology::{Dim, NetworkConfig};

/// Largest strongly connected component factored densely: its block takes
/// 8·s² bytes (128 MiB here) and each solve O(s²) work.
pub const MAX_DENSE_BLOCK: usize = 4096;

/// One dimension's sub-graph: the agents having that dimension, re-indexed 0..n (local index), with nominal weights, and a factorisation of the nominal Laplacian L = D − A (D_ii = Σ_j a_ij + b_i).
#[derive(Clone, Debug)]
pub struct DimGraph {
    dim: Dim,
    agents: Vec<usize>,
    /// (from_local j, to_local i, global edge index), in cfg order.
    edges: Vec<(usize, usize, usize)>,
    /// (local i, global pin index), in cfg order.
    pins: Vec<(usize, usize)>,
    /// Nominal a_ij, parallel to `edges`.
    a: Vec<f64>,
    /// Nominal D_ii = Σ_j a_ij + b_i.
    d: Vec<f64>,
    /// In-neighbours j of each local i (CSR).
    in_ptr: Vec<usize>,
    in_src: Vec<usize>,
    /// Listeners i of each local j (CSR).
    out_ptr: Vec<usize>,
    out_dst: Vec<usize>,
    factor: BlockLu,
}

/// L permuted to block lower-triangular form and its diagonal blocks factored.
#[derive(Clone, Debug)]
struct BlockLu {
    /// Local agents by position: components contiguous, upstream components first.
    order: Vec<usize>,
    /// Component c holds positions comp_ptr[c]..comp_ptr[c+1].
    comp_ptr: Vec<usize>,
    /// In-edges from upstream components of the agent at each position (CSR
    /// over positions): these are the off-block entries −a_ij of L.
    off_ptr: Vec<usize>,
    off_src: Vec<usize>,
    off_a: Vec<f64>,
    /// Component c's s×s LU factors (row-major, unit lower part implied) at lu_ptr[c]; [`block`] views them as a matrix.
    lu_ptr: Vec<usize>,
    lu: Vec<f64>,
    /// Row exchanged with row a at elimination step a, per position (LAPACK ipiv, 0-based within the block).
    piv: Vec<usize>,
}

/// (ptr, idx, val) of a CSR built from (row, col, val) triples.
fn csr(
    n: usize,
    triples: impl Iterator<Item = (usize, usize, f64)> + Clone,
) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let mut ptr = vec![0usize; n + 1];
    for (r, _, _) in triples.clone() {
        ptr[r + 1] += 1;
    }
    for r in 0..n {
        ptr[r + 1] += ptr[r];
    }
    let mut fill = ptr.clone();
    let mut idx = vec![0usize; ptr[n]];
    let mut val = vec![0.0; ptr[n]];
    for (r, c, v) in triples {
        idx[fill[r]] = c;
        val[fill[r]] = v;
        fill[r] += 1;
    }
    (ptr, idx, val)
}

/// Strongly connected components in reverse topological order of the edges
/// followed (sinks first), by Tarjan's algorithm with an explicit call stack:
/// chains of thousands of agents would overflow the thread's stack if recursive.
fn tarjan_scc(n: usize, ptr: &[usize], adj: &[usize]) -> Vec<Vec<usize>> {
    const UNSEEN: usize = usize::MAX;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0usize; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    // (node, next position in its adjacency list): one frame per active recursion.
    let mut call: Vec<(usize, usize)> = Vec::new();
    let mut next = 0;
    let mut comps = Vec::new();
    for root in 0..n {
        if index[root] != UNSEEN {
            continue;
        }
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root);
        on_stack[root] = true;
        call.push((root, ptr[root]));
        while let Some(&(v, pos)) = call.last() {
            if pos < ptr[v + 1] {
                if let Some(top) = call.last_mut() {
                    top.1 += 1;
                }
                let w = adj[pos];
                if index[w] == UNSEEN {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    call.push((w, ptr[w]));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(u, _)) = call.last() {
                    low[u] = low[u].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut comp = Vec::new();
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        comp.push(w);
                        if w == v {
                            break;
                        }
                    }
                    comps.push(comp);
                }
            }
        }
    }
    comps
}

/// A dense block stored row-major (rows contiguous: the substitutions of
/// [`DimGraph::solve`] walk along rows), as a matrix.
type Block<'a> = MatrixView<'a, f64, Dyn, Dyn, Dyn, U1>;
/// [`Block`], writable.
type BlockMut<'a> = MatrixViewMut<'a, f64, Dyn, Dyn, Dyn, U1>;

/// The s×s block stored row-major at the start of `data`.
fn block(data: &[f64], s: usize) -> Block<'_> {
    Block::from_slice_with_strides_generic(data, Dyn(s), Dyn(s), Dyn(s), U1)
}

/// [`block`], writable.
fn block_mut(data: &mut [f64], s: usize) -> BlockMut<'_> {
    BlockMut::from_slice_with_strides_generic(data, Dyn(s), Dyn(s), Dyn(s), U1)
}

/// In-place LU with partial pivoting of the square `m`; `piv[a]` is the row
/// swapped into place a. Err(step) if the block is numerically singular.
///
/// Written out rather than nalgebra's `LU`, which multiplies by the pivot's
/// reciprocal instead of dividing by it, so its factors differ in the last bits
/// (docs/decisions.md#nalgebra-where-it-keeps-the-bits).
fn lu_factor(mut m: BlockMut<'_>, piv: &mut [usize]) -> Result<(), usize> {
    let s = m.nrows();
    let norm = m
        .row_iter()
        .map(|row| row.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    // Below this a pivot is rounding noise: the block's condition number would exceed 1/ε.
    let tiny = norm * f64::EPSILON * s as f64;
    for k in 0..s {
        // First largest, so a diagonally dominant column keeps its own row.
        let p = k + m.view_range(k.., k).icamax();
        piv[k] = p;
        let pivot = m[(p, k)];
        if !(pivot.abs() > tiny && pivot.is_finite()) {
            return Err(k);
        }
        m.swap_rows(k, p);
        for r in k + 1..s {
            let f = m[(r, k)] / pivot;
            m[(r, k)] = f;
            if f != 0.0 {
                for c in k + 1..s {
                    m[(r, c)] -= f * m[(k, c)];
                }
            }
        }
    }
    Ok(())
}

impl DimGraph {
    /// Builds dimension `dim`'s sub-graph and factors its nominal Laplacian.
    /// Fails if the graph is malformed, if some agent having `dim` is not
    /// reachable from the leader (L would be singular, Assumption 1), or if a
    /// strongly connected component exceeds [`MAX_DENSE_BLOCK`] agents.
    pub fn new(cfg: &NetworkConfig, dim: Dim) -> Result<Self, String> {
        cfg.validate_graph()?;
        cfg.check_reachable(dim)?;

        let agents = cfg.agents_with(dim);
        let n = agents.len();
        let mut local_of = vec![usize::MAX; cfg.n_agents() + 1];
        for (l, &id) in agents.iter().enumerate() {
            local_of[id] = l;
        }
        let mut edges = Vec::new();
        let mut a = Vec::new();
        for (g, e) in cfg.edges.iter().enumerate() {
            let (j, i) = (local_of[e.from], local_of[e.to]);
            if j != usize::MAX && i != usize::MAX {
                edges.push((j, i, g));
                a.push(e.weight);
            }
        }
        let mut pins = Vec::new();
        let mut d = vec![0.0; n];
        for (g, p) in cfg.pins.iter().enumerate() {
            let i = local_of[p.agent];
            if i != usize::MAX {
                pins.push((i, g));
                d[i] += p.weight;
            }
        }
        for (&(_, i, _), &w) in edges.iter().zip(&a) {
            d[i] += w;
        }

        let (in_ptr, in_src, in_a) = csr(n, edges.iter().zip(&a).map(|(&(j, i, _), &w)| (i, j, w)));
        let (out_ptr, out_dst, _) = csr(n, edges.iter().map(|&(j, i, _)| (j, i, 0.0)));

        let factor = Self::factor(dim, &agents, &d, &in_ptr, &in_src, &in_a, &out_ptr, &out_dst)?;
        Ok(DimGraph {
            dim,
            agents,
            edges,
            pins,
            a,
            d,
            in_ptr,
            in_src,
            out_ptr,
            out_dst,
            factor,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn factor(
        dim: Dim,
        agents: &[usize],
        d: &[f64],
        in_ptr: &[usize],
        in_src: &[usize],
        in_a: &[f64],
        out_ptr: &[usize],
        out_dst: &[usize],
    ) -> Result<BlockLu, String> {
        let n = agents.len();
        // Following j → i (information flow), Tarjan emits downstream
        // components first; reversed, every component follows the ones it listens to.
        let mut comps = tarjan_scc(n, out_ptr, out_dst);
        comps.reverse();

        let mut order = Vec::with_capacity(n);
        let mut comp_ptr = Vec::with_capacity(comps.len() + 1);
        let mut comp_of = vec![0usize; n];
        comp_ptr.push(0);
        for (c, comp) in comps.iter_mut().enumerate() {
            comp.sort_unstable();
            for &i in comp.iter() {
                comp_of[i] = c;
            }
            order.extend_from_slice(comp);
            comp_ptr.push(order.len());
        }

        let mut off_ptr = Vec::with_capacity(n + 1);
        let mut off_src = Vec::new();
        let mut off_a = Vec::new();
        off_ptr.push(0);
        for &i in &order {
            for e in in_ptr[i]..in_ptr[i + 1] {
                let j = in_src[e];
                if comp_of[j] != comp_of[i] {
                    off_src.push(j);
                    off_a.push(in_a[e]);
                }
            }
            off_ptr.push(off_src.len());
        }

        let mut pos_in_block = vec![0usize; n];
        let mut lu_ptr = Vec::with_capacity(comps.len() + 1);
        let mut lu = Vec::new();
        let mut piv = vec![0usize; n];
        lu_ptr.push(0);
        for (c, comp) in comps.iter().enumerate() {
            let s = comp.len();
            if s > MAX_DENSE_BLOCK {
                return Err(format!(
                    "dimension {}: {s} agents form one strongly connected component (agents {}, ...), \
                     more than the {MAX_DENSE_BLOCK} that are factored densely; \
                     remove some edges that close cycles",
                    dim.name(),
                    comp[..5]
                        .iter()
                        .map(|&l| agents[l].to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            let base = lu.len();
            lu.resize(base + s * s, 0.0);
            let mut block = block_mut(&mut lu[base..], s);
            for (p, &i) in comp.iter().enumerate() {
                pos_in_block[i] = p;
            }
            for (r, &i) in comp.iter().enumerate() {
                block[(r, r)] = d[i];
                for e in in_ptr[i]..in_ptr[i + 1] {
                    let j = in_src[e];
                    if comp_of[j] == c {
                        block[(r, pos_in_block[j])] -= in_a[e];
                    }
                }
            }
            let k0 = comp_ptr[c];
            if let Err(step) = lu_factor(block, &mut piv[k0..k0 + s]) {
                let ids = comp.iter().map(|&l| agents[l].to_string()).collect::<Vec<_>>();
                return Err(format!(
                    "dimension {}: the Laplacian block of agents {} is numerically singular \
                     (pivot {step}); the weights into this group from outside it are too weak \
                     relative to those inside it",
                    dim.name(),
                    ids.join(", ")
                ));
            }
            lu_ptr.push(lu.len());
        }

        Ok(BlockLu {
            order,
            comp_ptr,
            off_ptr,
            off_src,
            off_a,
            lu_ptr,
            lu,
            piv,
        })
    }

    pub fn dim(&self) -> Dim {
        self.dim
    }

    /// Global agent ids, ascending; the local index is the position.
    pub fn agents(&self) -> &[usize] {
        &self.agents
    }

    pub fn n(&self) -> usize {
        self.agents.len()
    }

    /// Local index of global agent `id`, if it has this dimension.
    pub fn local_index(&self, id: usize) -> Option<usize> {
        self.agents.binary_search(&id).ok()
    }

    /// Edges of this sub-graph as (from_local, to_local, global edge index into cfg.edges); pins as (local, global pin index into cfg.pins).
    pub fn edges(&self) -> &[(usize, usize, usize)] {
        &self.edges
    }

    pub fn pins(&self) -> &[(usize, usize)] {
        &self.pins
    }

    /// Size of the largest diagonal block (strongly connected component); 1 for a DAG.
    pub fn max_block_size(&self) -> usize {
        self.factor
            .comp_ptr
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0)
    }

    /// Number of stored factor entries, Σ over blocks of s²: O(n) unless cycles are long.
    pub fn factor_len(&self) -> usize {
        self.factor.lu.len()
    }

    /// ξ_i = Σ_j a_ij^f (ζ_i − ζ_j) + b_i^f (ζ_i − ζ_0) (eq. leaderstateerror) with the *faulty* weights: `edge_w[e]`, `pin_w[p]` indexed by GLOBAL edge/pin index (cfg order). O(edges).
    pub fn xi(&self, zeta: &[f64], zeta0: f64, edge_w: &[f64], pin_w: &[f64], out: &mut [f64]) {
        debug_assert_eq!(zeta.len(), self.n());
        debug_assert_eq!(out.len(), self.n());
        out.fill(0.0);
        // Summing weighted differences rather than D_ii ζ_i − Σ a_ij ζ_j keeps
        // ξ accurate when the estimates agree to many digits (ξ → 0 at consensus).
        for &(j, i, g) in &self.edges {
            out[i] += edge_w[g] * (zeta[i] - zeta[j]);
        }
        for &(i, g) in &self.pins {
            out[i] += pin_w[g] * (zeta[i] - zeta0);
        }
    }

    /// [`xi`](Self::xi) where faults change what a receiver gets over some links:
    /// Σ_j a_ij^f (ζ_i − r_ij) + b_i^f (ζ_i − r_i0), with r_ij = `edge_recv[g]` and r_i0 =
    /// `pin_recv[p]` where those are `Some` (global indices, like the weights) and the
    /// sender's current ζ_j, ζ_0 where `None`. The same sums in the same order as `xi`, so
    /// that links without a received value of their own give the same bits. O(edges).
    #[allow(clippy::too_many_arguments)]
    pub fn xi_received(
        &self,
        zeta: &[f64],
        zeta0: f64,
        edge_w: &[f64],
        pin_w: &[f64],
        edge_recv: &[Option<f64>],
        pin_recv: &[Option<f64>],
        out: &mut [f64],
    ) {
        debug_assert_eq!(zeta.len(), self.n());
        debug_assert_eq!(out.len(), self.n());
        out.fill(0.0);
        for &(j, i, g) in &self.edges {
            let zj = edge_recv[g].unwrap_or(zeta[j]);
            out[i] += edge_w[g] * (zeta[i] - zj);
        }
        for &(i, g) in &self.pins {
            let z0 = pin_recv[g].unwrap_or(zeta0);
            out[i] += pin_w[g] * (zeta[i] - z0);
        }
    }

    /// y = L x with the nominal L. O(edges).
    pub fn mul(&self, x: &[f64], out: &mut [f64]) {
        debug_assert_eq!(x.len(), self.n());
        debug_assert_eq!(out.len(), self.n());
        for ((o, &d), &xi) in out.iter_mut().zip(&self.d).zip(x) {
            *o = d * xi;
        }
        for (&(j, i, _), &a) in self.edges.iter().zip(&self.a) {
            out[i] -= a * x[j];
        }
    }

    /// c = L⁻¹ ξ with the nominal L (solve, never form the inverse). O(edges) for acyclic graphs.
    ///
    /// Block forward substitution: each component's right-hand side collects
    /// the already solved upstream values, then its LU factors are applied in
    /// place in `out`, so no scratch memory is needed. Cost O(edges + Σ s²).
    pub fn solve(&self, xi: &[f64], out: &mut [f64]) {
        debug_assert_eq!(xi.len(), self.n());
        debug_assert_eq!(out.len(), self.n());
        let f = &self.factor;
        for c in 0..f.comp_ptr.len() - 1 {
            let (k0, k1) = (f.comp_ptr[c], f.comp_ptr[c + 1]);
            // Row i: D_ii c_i − Σ_{j in block} a_ij c_j = ξ_i + Σ_{j upstream} a_ij c_j.
            for k in k0..k1 {
                let mut rhs = xi[f.order[k]];
                for e in f.off_ptr[k]..f.off_ptr[k + 1] {
                    rhs += f.off_a[e] * out[f.off_src[e]];
                }
                out[f.order[k]] = rhs;
            }
            let m = &f.order[k0..k1];
            let s = m.len();
            if s == 1 {
                out[m[0]] /= f.lu[f.lu_ptr[c]];
                continue;
            }
            let lu = block(&f.lu[f.lu_ptr[c]..f.lu_ptr[c + 1]], s);
            for (a, &p) in f.piv[k0..k1].iter().enumerate() {
                if p != a {
                    out.swap(m[a], m[p]);
                }
            }
            // Written out rather than nalgebra's triangular solves: those need the
            // block's right-hand side gathered into a vector of its own, and its
            // backward solve subtracts the columns right to left, which rounds
            // differently (docs/decisions.md#nalgebra-where-it-keeps-the-bits).
            for r in 1..s {
                let mut acc = out[m[r]];
                for col in 0..r {
                    acc -= lu[(r, col)] * out[m[col]];
                }
                out[m[r]] = acc;
            }
            for r in (0..s).rev() {
                let mut acc = out[m[r]];
                for col in r + 1..s {
                    acc -= lu[(r, col)] * out[m[col]];
                }
                out[m[r]] = acc / lu[(r, r)];
            }
        }
    }

    /// g = Lᵀ w with the nominal L. O(edges).
    ///
    /// g_j = D_jj w_j − Σ_{i listens to j} a_ij w_i: agent j's term gathers
    /// from its listeners, the reverse of the direction information flows.
    pub fn transpose_mul(&self, w: &[f64], out: &mut [f64]) {
        debug_assert_eq!(w.len(), self.n());
        debug_assert_eq!(out.len(), self.n());
        for ((o, &d), &wi) in out.iter_mut().zip(&self.d).zip(w) {
            *o = d * wi;
        }
        for (&(j, i, _), &a) in self.edges.iter().zip(&self.a) {
            out[j] -= a * w[i];
        }
    }

    /// Local indices of the inputs each output depends on, for modelDescription dependencies: for ξ_i: i and its in-neighbours; for c_i: all agents upstream of i (ancestors) and i; for g_i: i and the agents that listen to i. Return None for c_i if that set is larger than `limit`.
    ///
    /// All three return ascending local indices.
    pub fn xi_deps(&self, i: usize) -> Vec<usize> {
        Self::with_self(i, &self.in_src[self.in_ptr[i]..self.in_ptr[i + 1]])
    }

    /// c_i = [L⁻¹ξ]_i depends on ζ_k exactly when k = i or k reaches i by a
    /// directed path ((L⁻¹)_ik > 0 for the M-matrix L iff such a path exists).
    pub fn solve_deps(&self, i: usize, limit: usize) -> Option<Vec<usize>> {
        // A hash set rather than an n-sized mask: called once per agent,
        // an O(n) clear each time would make the whole table O(n²).
        let mut seen = HashSet::from([i]);
        let mut todo = vec![i];
        while let Some(k) = todo.pop() {
            for &j in &self.in_src[self.in_ptr[k]..self.in_ptr[k + 1]] {
                if seen.insert(j) {
                    if seen.len() > limit {
                        return None;
                    }
                    todo.push(j);
                }
            }
        }
        if seen.len() > limit {
            return None;
        }
        let mut deps: Vec<usize> = seen.into_iter().collect();
        deps.sort_unstable();
        Some(deps)
    }

    pub fn lt_deps(&self, i: usize) -> Vec<usize> {
        Self::with_self(i, &self.out_dst[self.out_ptr[i]..self.out_ptr[i + 1]])
    }

    fn with_self(i: usize, others: &[usize]) -> Vec<usize> {
        let mut v = Vec::with_capacity(others.len() + 1);
        v.push(i);
        v.extend_from_slice(others);
        v.sort_unstable();
        v.dedup();
        v
    }
}
