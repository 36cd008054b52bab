//! The network terms against dense references built here straight from the
//! configuration, independent of `DimGraph`'s sparse structures.

// The dense references index like the textbook formulas they transcribe.
#![allow(clippy::needless_range_loop)]

use std::collections::HashSet;
use std::time::Instant;

use fmu_network::faults::splitmix64;
use fmu_network::laplacian::{DimGraph, MAX_DENSE_BLOCK};
use fmu_network::topology::{AgentKind, AgentSpec, Dim, EdgeSpec, NetworkConfig, PinSpec};

struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(1);
        splitmix64(self.0 ^ 0x5EED_0000_0000)
    }
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// Dense L = D − A of dimension `dim` with the given weights (global indices).
fn dense_l(cfg: &NetworkConfig, dim: Dim, edge_w: &[f64], pin_w: &[f64]) -> Vec<Vec<f64>> {
    let ids = cfg.agents_with(dim);
    let local = |id: usize| ids.iter().position(|&x| x == id);
    let n = ids.len();
    let mut l = vec![vec![0.0; n]; n];
    for (e, w) in cfg.edges.iter().zip(edge_w) {
        if let (Some(j), Some(i)) = (local(e.from), local(e.to)) {
            l[i][i] += w;
            l[i][j] -= w;
        }
    }
    for (p, w) in cfg.pins.iter().zip(pin_w) {
        if let Some(i) = local(p.agent) {
            l[i][i] += w;
        }
    }
    l
}

fn nominal(cfg: &NetworkConfig) -> (Vec<f64>, Vec<f64>) {
    (
        cfg.edges.iter().map(|e| e.weight).collect(),
        cfg.pins.iter().map(|p| p.weight).collect(),
    )
}

fn matvec(a: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    a.iter()
        .map(|row| row.iter().zip(x).map(|(r, x)| r * x).sum())
        .collect()
}

fn transpose(a: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = a.len();
    (0..n).map(|c| (0..n).map(|r| a[r][c]).collect()).collect()
}

/// Gaussian elimination with partial pivoting: the reference solve.
fn dense_solve(a: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut m: Vec<Vec<f64>> = a
        .iter()
        .zip(b)
        .map(|(row, &bi)| {
            let mut r = row.clone();
            r.push(bi);
            r
        })
        .collect();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&x, &y| m[x][k].abs().total_cmp(&m[y][k].abs()))
            .unwrap();
        m.swap(k, p);
        for r in k + 1..n {
            let f = m[r][k] / m[k][k];
            for c in k..=n {
                m[r][c] -= f * m[k][c];
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|c| m[r][c] * x[c]).sum();
        x[r] = (m[r][n] - s) / m[r][r];
    }
    x
}

fn dense_inverse(a: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = a.len();
    let cols: Vec<Vec<f64>> = (0..n)
        .map(|c| {
            let e: Vec<f64> = (0..n).map(|r| if r == c { 1.0 } else { 0.0 }).collect();
            dense_solve(a, &e)
        })
        .collect();
    transpose(&cols)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn add_edge(cfg: &mut NetworkConfig, seen: &mut HashSet<(usize, usize)>, from: usize, to: usize, w: f64) {
    if from != to && seen.insert((from, to)) {
        cfg.edges.push(EdgeSpec { from, to, weight: w });
    }
}

/// A random mixed UAV/UGV graph that contains a spanning tree from the
/// leader in every dimension. `group == 0`: cycles anywhere (extra edges
/// between any pair with probability `p_extra`); `group > 0`: agents are cut
/// into runs of 1..=group consecutive agents (in a random order), cycles only
/// inside a run, so strongly connected components stay small.
fn random_config(n: usize, seed: u64, group: usize, p_extra: f64) -> (NetworkConfig, usize) {
    let mut rng = Rng(seed << 20);
    let mut cfg = NetworkConfig::paper();
    cfg.faults.clear();
    cfg.edges.clear();
    cfg.pins.clear();
    cfg.agents = (1..=n)
        .map(|id| AgentSpec {
            id,
            kind: if rng.uniform() < 0.5 {
                AgentKind::Uav
            } else {
                AgentKind::Ugv
            },
            name: None,
        })
        .collect();
    let kind = |cfg: &NetworkConfig, id: usize| cfg.agents[id - 1].kind;
    let mut perm: Vec<usize> = (1..=n).collect();
    for k in (1..n).rev() {
        perm.swap(k, rng.below(k + 1));
    }
    let mut seen = HashSet::new();
    let pin = |cfg: &mut NetworkConfig, agent: usize, rng: &mut Rng| {
        if !cfg.pins.iter().any(|p| p.agent == agent) {
            cfg.pins.push(PinSpec {
                agent,
                weight: rng.range(0.2, 2.0),
            });
        }
    };
    // Spanning tree: each agent hears an earlier one that carries all its dims.
    for p in 0..n {
        let v = perm[p];
        if p == 0 || rng.uniform() < 0.03 {
            pin(&mut cfg, v, &mut rng);
        }
        if p == 0 {
            continue;
        }
        let mut parent = None;
        for _ in 0..20 {
            let q = p - 1 - rng.below(p.min(40));
            let u = perm[q];
            if kind(&cfg, v) == AgentKind::Ugv || kind(&cfg, u) == AgentKind::Uav {
                parent = Some(u);
                break;
            }
        }
        match parent {
            Some(u) => {
                let w = rng.range(0.2, 2.0);
                add_edge(&mut cfg, &mut seen, u, v, w);
            }
            None => pin(&mut cfg, v, &mut rng),
        }
    }
    let mut largest = 1;
    if group == 0 {
        for i in 1..=n {
            for j in 1..=n {
                if rng.uniform() < p_extra {
                    let w = rng.range(0.05, 5.0);
                    add_edge(&mut cfg, &mut seen, j, i, w);
                }
            }
        }
        largest = n;
    } else {
        let mut start = 0;
        while start < n {
            let len = (1 + rng.below(group)).min(n - start);
            largest = largest.max(len);
            let run = &perm[start..start + len];
            // Edges back from later to earlier members close cycles inside the run.
            for a in 1..len {
                for _ in 0..2 {
                    let from = run[a];
                    let to = run[rng.below(a)];
                    let w = rng.range(0.05, 5.0);
                    add_edge(&mut cfg, &mut seen, from, to, w);
                }
            }
            start += len;
        }
        // Forward edges (earlier to later in the order) add fan-in but no cycles.
        for p in 1..n {
            for _ in 0..2 {
                let q = rng.below(p);
                let w = rng.range(0.2, 2.0);
                add_edge(&mut cfg, &mut seen, perm[q], perm[p], w);
            }
        }
    }
    cfg.validate().unwrap();
    (cfg, largest)
}

/// solve(L x) == x, xi == L(ζ − ζ0), transpose_mul == Lᵀw, all dense-checked.
fn check_against_dense(cfg: &NetworkConfig, rng: &mut Rng, what: &str) {
    let (ew, pw) = nominal(cfg);
    for dim in Dim::ALL {
        let g = DimGraph::new(cfg, dim).unwrap();
        let n = g.n();
        assert_eq!(g.agents(), cfg.agents_with(dim).as_slice());
        let l = dense_l(cfg, dim, &ew, &pw);
        let mut out = vec![f64::NAN; n];

        let x: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect();
        let b = matvec(&l, &x);
        g.solve(&b, &mut out);
        let scale = x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let err = max_abs_diff(&out, &x);
        assert!(err < 1e-10 * scale, "{what} {dim:?}: solve(Lx) off by {err}");
        let reference = dense_solve(&l, &b);
        assert!(max_abs_diff(&out, &reference) < 1e-10 * scale, "{what} {dim:?}");

        let zeta0 = rng.range(-2.0, 2.0);
        let zeta: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect();
        let tilde: Vec<f64> = zeta.iter().map(|z| z - zeta0).collect();
        g.xi(&zeta, zeta0, &ew, &pw, &mut out);
        assert!(
            max_abs_diff(&out, &matvec(&l, &tilde)) < 1e-12,
            "{what} {dim:?}: xi"
        );

        let w: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect();
        g.transpose_mul(&w, &mut out);
        let lt = transpose(&l);
        assert!(
            max_abs_diff(&out, &matvec(&lt, &w)) < 1e-12,
            "{what} {dim:?}: Lᵀw"
        );

        g.mul(&w, &mut out);
        assert!(max_abs_diff(&out, &matvec(&l, &w)) < 1e-12, "{what} {dim:?}: Lw");
    }
}

/// Dependency sets equal the structural non-zeros of L and Lᵀ, and for L⁻¹
/// the transitive closure of "listens to" (reflexive), computed densely.
fn check_deps_against_dense(cfg: &NetworkConfig, what: &str) {
    let (ew, pw) = nominal(cfg);
    for dim in Dim::ALL {
        let g = DimGraph::new(cfg, dim).unwrap();
        let n = g.n();
        let l = dense_l(cfg, dim, &ew, &pw);
        let nz = |row: &[f64]| -> Vec<usize> { (0..row.len()).filter(|&k| row[k] != 0.0).collect() };
        // Warshall: hears[i][k] iff k reaches i (or k == i).
        let mut hears: Vec<Vec<bool>> = (0..n).map(|i| (0..n).map(|k| l[i][k] != 0.0).collect()).collect();
        for m in 0..n {
            for i in 0..n {
                if hears[i][m] {
                    for k in 0..n {
                        hears[i][k] |= hears[m][k];
                    }
                }
            }
        }
        // L⁻¹ of an M-matrix is positive exactly there; the dense inverse agrees.
        let inv = dense_inverse(&l);
        let lt = transpose(&l);
        for i in 0..n {
            assert_eq!(g.xi_deps(i), nz(&l[i]), "{what} {dim:?} xi_deps({i})");
            assert_eq!(g.lt_deps(i), nz(&lt[i]), "{what} {dim:?} lt_deps({i})");
            let c: Vec<usize> = (0..n).filter(|&k| hears[i][k]).collect();
            for k in 0..n {
                if hears[i][k] {
                    assert!(inv[i][k] > 0.0, "{what} {dim:?} (L⁻¹)[{i}][{k}] = {}", inv[i][k]);
                }
            }
            assert_eq!(
                g.solve_deps(i, g.n()),
                Some(c.clone()),
                "{what} {dim:?} solve_deps({i})"
            );
            assert_eq!(g.solve_deps(i, c.len()), Some(c.clone()));
            assert_eq!(g.solve_deps(i, c.len() - 1), None);
        }
    }
}

#[test]
fn paper_graph_terms_match_dense_per_dimension() {
    let cfg = NetworkConfig::paper();
    check_against_dense(&cfg, &mut Rng(1), "paper");
    let z = DimGraph::new(&cfg, Dim::Z).unwrap();
    assert_eq!(z.agents(), &[1, 2, 3, 4, 5]);
    // Only the UAV-to-UAV edges survive in z: 1→2, 2→3, 3→4, 5→4.
    assert_eq!(z.edges().len(), 4);
    assert_eq!(z.pins(), &[(0, 0), (4, 1)]);
}

#[test]
fn paper_graph_is_acyclic_so_blocks_are_scalars() {
    let cfg = NetworkConfig::paper();
    for dim in Dim::ALL {
        let g = DimGraph::new(&cfg, dim).unwrap();
        assert_eq!(g.max_block_size(), 1);
        assert_eq!(g.factor_len(), g.n());
    }
}

#[test]
fn edges_and_pins_carry_global_indices() {
    let cfg = NetworkConfig::paper();
    for dim in Dim::ALL {
        let g = DimGraph::new(&cfg, dim).unwrap();
        for &(j, i, e) in g.edges() {
            assert_eq!(cfg.edges[e].from, g.agents()[j]);
            assert_eq!(cfg.edges[e].to, g.agents()[i]);
        }
        for &(i, p) in g.pins() {
            assert_eq!(cfg.pins[p].agent, g.agents()[i]);
        }
        for (l, &id) in g.agents().iter().enumerate() {
            assert_eq!(g.local_index(id), Some(l));
        }
    }
    let z = DimGraph::new(&cfg, Dim::Z).unwrap();
    assert_eq!(z.local_index(6), None);
}

#[test]
fn xi_uses_faulty_weights_by_global_index() {
    let cfg = NetworkConfig::paper();
    let (mut ew, mut pw) = nominal(&cfg);
    ew[cfg.edge_index(1, 2).unwrap()] = 1.37;
    ew[cfg.edge_index(6, 7).unwrap()] = 0.61;
    pw[cfg.pin_index(5).unwrap()] = 0.52;
    let mut rng = Rng(9);
    for dim in Dim::ALL {
        let g = DimGraph::new(&cfg, dim).unwrap();
        let lf = dense_l(&cfg, dim, &ew, &pw);
        let zeta: Vec<f64> = (0..g.n()).map(|_| rng.range(-3.0, 3.0)).collect();
        let zeta0 = 0.7;
        let tilde: Vec<f64> = zeta.iter().map(|z| z - zeta0).collect();
        let mut out = vec![0.0; g.n()];
        g.xi(&zeta, zeta0, &ew, &pw, &mut out);
        assert!(max_abs_diff(&out, &matvec(&lf, &tilde)) < 1e-12, "{dim:?}");
    }
}

#[test]
fn xi_vanishes_at_consensus_on_the_leader() {
    let cfg = NetworkConfig::paper();
    let (ew, pw) = nominal(&cfg);
    let g = DimGraph::new(&cfg, Dim::X).unwrap();
    let zeta = vec![123.456_789; g.n()];
    let mut out = vec![f64::NAN; g.n()];
    g.xi(&zeta, 123.456_789, &ew, &pw, &mut out);
    assert!(out.iter().all(|&v| v == 0.0), "{out:?}");
}

#[test]
fn dependency_sets_on_the_paper_graph() {
    let cfg = NetworkConfig::paper();
    let x = DimGraph::new(&cfg, Dim::X).unwrap();
    let ids = |g: &DimGraph, v: Vec<usize>| -> Vec<usize> { v.into_iter().map(|l| g.agents()[l]).collect() };
    let at = |g: &DimGraph, id: usize| g.local_index(id).unwrap();

    assert_eq!(ids(&x, x.xi_deps(at(&x, 7))), [2, 6, 7]);
    assert_eq!(ids(&x, x.xi_deps(at(&x, 1))), [1]);
    assert_eq!(ids(&x, x.xi_deps(at(&x, 4))), [3, 4, 5]);

    assert_eq!(ids(&x, x.solve_deps(at(&x, 9), 9).unwrap()), [1, 2, 3, 4, 5, 9]);
    assert_eq!(ids(&x, x.solve_deps(at(&x, 7), 9).unwrap()), [1, 2, 6, 7]);
    assert_eq!(ids(&x, x.solve_deps(at(&x, 5), 9).unwrap()), [5]);
    assert_eq!(x.solve_deps(at(&x, 7), 4).map(|v| v.len()), Some(4));
    assert_eq!(x.solve_deps(at(&x, 7), 3), None);

    assert_eq!(ids(&x, x.lt_deps(at(&x, 2))), [2, 3, 7]);
    assert_eq!(ids(&x, x.lt_deps(at(&x, 1))), [1, 2, 6]);
    assert_eq!(ids(&x, x.lt_deps(at(&x, 9))), [9]);

    // In z the UGVs are gone: 1's only listener is 2.
    let z = DimGraph::new(&cfg, Dim::Z).unwrap();
    assert_eq!(ids(&z, z.lt_deps(at(&z, 1))), [1, 2]);
    assert_eq!(ids(&z, z.solve_deps(at(&z, 4), 5).unwrap()), [1, 2, 3, 4, 5]);

    check_deps_against_dense(&cfg, "paper");
}

#[test]
fn random_graphs_with_cycles_match_dense() {
    let mut rng = Rng(77);
    let mut saw_cycle = false;
    for seed in 0..25 {
        let n = 5 + (seed as usize * 7) % 45;
        let (cfg, _) = random_config(n, seed, 0, 0.08);
        check_against_dense(&cfg, &mut rng, &format!("seed {seed}"));
        check_deps_against_dense(&cfg, &format!("seed {seed}"));
        let x = DimGraph::new(&cfg, Dim::X).unwrap();
        saw_cycle |= x.max_block_size() > 3;
    }
    assert!(saw_cycle, "the generator should produce non-trivial cycles");
}

#[test]
fn bidirectional_ring_is_one_block_and_solves() {
    // Every agent talks to both neighbours: a single 300-agent component.
    let n = 300;
    let mut cfg = NetworkConfig::paper();
    cfg.faults.clear();
    cfg.agents = (1..=n)
        .map(|id| AgentSpec {
            id,
            kind: AgentKind::Ugv,
            name: None,
        })
        .collect();
    cfg.edges = (1..=n)
        .flat_map(|i| {
            let j = i % n + 1;
            [(i, j, 1.0), (j, i, 0.5)]
        })
        .map(|(from, to, weight)| EdgeSpec { from, to, weight })
        .collect();
    cfg.pins = vec![PinSpec {
        agent: 1,
        weight: 0.3,
    }];
    let g = DimGraph::new(&cfg, Dim::X).unwrap();
    assert_eq!(g.max_block_size(), n);
    assert_eq!(DimGraph::new(&cfg, Dim::Z).unwrap().n(), 0);
    check_against_dense(&cfg, &mut Rng(5), "ring");
}

#[test]
fn component_larger_than_the_dense_limit_is_refused() {
    let n = MAX_DENSE_BLOCK + 1;
    let mut cfg = NetworkConfig::paper();
    cfg.faults.clear();
    cfg.agents = (1..=n)
        .map(|id| AgentSpec {
            id,
            kind: AgentKind::Ugv,
            name: None,
        })
        .collect();
    cfg.edges = (1..=n)
        .map(|i| EdgeSpec {
            from: i,
            to: i % n + 1,
            weight: 1.0,
        })
        .collect();
    cfg.pins = vec![PinSpec {
        agent: 1,
        weight: 1.0,
    }];
    cfg.validate().unwrap();
    let err = DimGraph::new(&cfg, Dim::X).unwrap_err();
    assert!(err.contains("strongly connected component"), "{err}");
}

#[test]
fn long_chain_does_not_recurse() {
    // 200 000 agents in a line: a recursive SCC search would overflow the
    // test thread's stack; the iterative one must not.
    let n = 200_000;
    let mut cfg = NetworkConfig::paper();
    cfg.faults.clear();
    cfg.agents = (1..=n)
        .map(|id| AgentSpec {
            id,
            kind: AgentKind::Ugv,
            name: None,
        })
        .collect();
    cfg.edges = (1..n)
        .map(|i| EdgeSpec {
            from: i,
            to: i + 1,
            weight: 1.0,
        })
        .collect();
    cfg.pins = vec![PinSpec {
        agent: 1,
        weight: 1.0,
    }];
    let g = DimGraph::new(&cfg, Dim::X).unwrap();
    // L = bidiagonal(1, −1): L⁻¹ of ξ = e_1 is all ones down the chain.
    let mut xi = vec![0.0; n];
    xi[0] = 1.0;
    let mut c = vec![0.0; n];
    g.solve(&xi, &mut c);
    assert!(c.iter().all(|&v| v == 1.0));
    assert_eq!(g.solve_deps(n - 1, 1000), None);
    assert_eq!(g.solve_deps(5, 1000), Some((0..=5).collect()));
}

#[test]
fn swarm_of_2000_with_cycles_solves_accurately_and_fast() {
    let n = 2000;
    let (cfg, largest_run) = random_config(n, 2024, 8, 0.0);
    let (ew, pw) = nominal(&cfg);
    let mut rng = Rng(3);

    let t0 = Instant::now();
    let graphs: Vec<DimGraph> = Dim::ALL
        .iter()
        .map(|&d| DimGraph::new(&cfg, d).unwrap())
        .collect();
    let build = t0.elapsed();

    for g in &graphs {
        assert!(g.max_block_size() > 1, "{:?} should have cycles", g.dim());
        assert!(
            g.max_block_size() <= largest_run,
            "components stay inside their runs"
        );
        assert!(g.factor_len() <= g.n() * largest_run);
    }

    let mut worst = 0.0f64;
    let t1 = Instant::now();
    let reps = 200;
    for rep in 0..reps {
        for g in &graphs {
            let n = g.n();
            let xi: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let mut c = vec![0.0; n];
            g.solve(&xi, &mut c);
            if rep % 20 == 0 {
                // Residual with a matvec written here from the config.
                let mut r = xi.clone();
                let local: Vec<Option<usize>> = (0..=cfg.n_agents()).map(|id| g.local_index(id)).collect();
                for (e, w) in cfg.edges.iter().zip(&ew) {
                    if let (Some(j), Some(i)) = (local[e.from], local[e.to]) {
                        r[i] -= w * (c[i] - c[j]);
                    }
                }
                for (p, w) in cfg.pins.iter().zip(&pw) {
                    if let Some(i) = local[p.agent] {
                        r[i] -= w * c[i];
                    }
                }
                worst = worst.max(r.iter().fold(0.0, |m, v| m.max(v.abs())));
            }
        }
    }
    let solves = t1.elapsed();
    assert!(worst < 1e-9, "residual {worst:e}");
    // O(edges) work is ~10 ms here even unoptimised; a dense N×N solve
    // (4·10⁶ flops per call, 600 calls) or factorisation would take far longer.
    assert!(
        build.as_secs_f64() < 2.0 && solves.as_secs_f64() < 5.0,
        "build {build:?}, {} solves {solves:?}",
        3 * reps
    );
}
