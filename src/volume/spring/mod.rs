//! The spring mesher (DistMesh, Persson and Strang 2004, in 3D): nodes joined by the edges
//! of their Delaunay triangulation repel like compressed springs, F = k (L0 − L) for L < L0,
//! L0 following h(x); nodes that leave the domain are put back on the surface (its closest
//! point); electrode contour nodes stay fixed. Repeated, retriangulating when nodes have
//! moved enough, until the nodes are at rest. Each triangulation is found on a thread of
//! its own while the nodes move on along the old edges, and taken up a fixed number of
//! iterations later (the same mesh whatever the threads' timing). The first iterations,
//! whose moves are large, go without a triangulation: every pair of nodes nearer than
//! their rest length repels (`pair_repulsion`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::iter::Either;
use rayon::prelude::*;

pub mod force;
pub mod pair_repulsion;

use crate::geometry::level_set::{LevelSet, Nearby};
use crate::geometry::vec3::{sq, sub};
use crate::volume::delaunay::{Delaunay, DelaunayError};
use crate::volume::sizing::Sizing;
use crate::volume::spring::force::push;
use crate::volume::tets::retain_unless;

use crate::geometry::vec3::P3;

#[derive(Debug, Clone, PartialEq)]
pub struct SpringParams {
    pub max_iterations: usize,
    /// Stop when no interior node moves more than this share of h in an iteration.
    pub tolerance: f64,
    pub seed: u64,
    /// The boundary nodes are all fixed (given): a node pushed out of the domain is out of
    /// the mesh at once (it pushes no node) and dropped with the next triangulation,
    /// instead of put back onto the surface.
    pub boundary_fixed: bool,
    /// Tets whose centroid is at most this share of h outside are kept.
    pub keep_outside: f64,
    /// The Euler step.
    pub delta_t: f64,
    /// The step halves when the mean interior move exceeds this many times its least since
    /// the step was set (`STEADY`; infinite: never).
    pub steady: f64,
}

impl Default for SpringParams {
    fn default() -> Self {
        // 200 iterations: the spring rarely comes to rest sooner (one to three nodes wander
        // along the boundary), and its last ones still count. At the paper's size 150 gave a
        // mean radius ratio of 0.9089 and 120 gave 0.9076 (0.9101 at 200), phantom seeds 3
        // and 4 under 0.90. Heavy-ball momentum along the edges (each node keeping 0.4 of its
        // last move) reached the same quality in 160, but its nodes move farther and set off
        // more triangulations: no faster (three alternating rounds), and at step 0.45 the
        // halved spring came out at 0.86 instead of within 0.07 of the default's 0.936.
        SpringParams { max_iterations: 200, tolerance: 1e-3, seed: 1, boundary_fixed: false, keep_outside: KEEP_OUTSIDE, delta_t: DELTA_T, steady: STEADY }
    }
}

/// Nodes at rest and their triangulation (tets inside the domain).
#[derive(Debug, Clone)]
pub struct SpringResult {
    pub p: Vec<P3>,
    pub t: Vec<[u32; 4]>,
    pub fixed: usize,
    pub iterations: usize,
    pub retriangulations: usize,
    /// The tets of the first triangulation, for the before/after quality picture.
    pub first: (Vec<P3>, Vec<[u32; 4]>),
    pub distance_queries: usize,
    /// Nodes put back on the surface (the boundary nodes).
    pub on_surface: Vec<bool>,
    /// A lower bound of each node's distance inside (its last distance less its move since).
    pub depth: Vec<f64>,
    /// The last triangulation and the tets' sides, for the later stages to repair.
    pub sides: TetSides,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpringError {
    #[error("no node falls inside the surface at h = {0}: is the surface closed, and h smaller than it?")]
    Empty(f64),
    #[error(transparent)]
    Delaunay(#[from] DelaunayError),
}

// The spring's tuned constants. Each was chosen on the mean radius ratio and the time of
// `eitmesh run` on phantom seeds 1-3 (with the ball and the scalp of `eitmesh bench mesh`
// as checks); the measurements are in the commits that set them.

/// The Euler step: DistMesh's 2D value. At 0.1 the graded phantom had not settled in 200
/// iterations; from 0.3 on the moves grow until the mesh falls apart.
const DELTA_T: f64 = 0.2;
/// The step halves when the mean move grows past this many times the least it has been
/// (from iteration 10 on): the guard against a step too large, idle at 0.2.
const STEADY: f64 = 1.3;
/// DistMesh's force scale: rest lengths this much over h, so that the springs push.
const F_SCALE: f64 = 1.1;
/// Iterations the nodes move on along the old edges while the next triangulation is found
/// on another thread; longer runs on stale edges and loses quality.
const TRIANGULATION_LAG: usize = 3;
/// A node has moved far when it has gone this share of its local h (DistMesh: 0.1);
/// fewer triangulations at the same quality, the later stages taking the slivers.
const RETRIANGULATE: f64 = 0.25;
/// A triangulation is due when one node in this many has moved far, or any one twice as
/// far: a few wanderers no longer set off most of them.
const FEW_FAR: usize = 2000;
/// A node's h is looked up again when it has moved this share of it (h changes by at most
/// `GRADIENT` times the move, so by 1.25 % of h at most in between).
const H_FRESH: f64 = 0.05;
/// A node searched for in full keeps the surface's triangles within this share of h round
/// it, and is answered from them while they must hold its nearest.
const NEARBY: f64 = 0.25;
/// Iterations at the start moved by the repulsion of near pairs instead of the edges: the
/// first moves (up to h/2) are too large for a repair of the triangulation to follow.
const PAIR_ITERATIONS: usize = 45;
/// The pairs' rest length, in h: pairs within the first triangulation's scale (1.47 h)
/// pushed too hard, 1.1 h crowds the nodes.
const PAIR_REST: f64 = 1.25;
/// Tets whose centroid is at most this share of h outside are kept (sliding boundary).
pub const KEEP_OUTSIDE: f64 = 0.05;

/// Meshes the inside of `level_set` to `sizing`, with `fixed` nodes that never move.
/// `bbox` bounds the surface. `progress` is told the iteration number.
pub fn spring_mesh(
    level_set: &LevelSet,
    bbox: (P3, P3),
    sizing: &Sizing,
    fixed: &[P3],
    surface: &[P3],
    params: &SpringParams,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SpringResult, SpringError> {
    let (h_min, _) = sizing.range();
    let geps = 0.1 * h_min;
    let (mut p, mut known) = initial_nodes_known(level_set, bbox, sizing, fixed, surface, params.seed);
    let nfix = fixed.len();
    // The free nodes along the Hilbert curve: the edges' and the sizing table's memory is
    // then read nearly in order (the lattice came in rows).
    let order = crate::volume::delaunay::spatial_sort::hilbert_order(&p[nfix..]);
    let free: Vec<P3> = order.iter().map(|&i| p[nfix + i as usize]).collect();
    let free_known: Vec<Option<f64>> = order.iter().map(|&i| known[nfix + i as usize]).collect();
    p.truncate(nfix);
    p.extend(free);
    known.truncate(nfix);
    known.extend(free_known);
    if p.len() <= nfix + 4 {
        return Err(SpringError::Empty(h_min));
    }
    // Last signed distance of each node (or, for a node deep inside, a bound over it: the
    // node is asked once it has moved that far), and how far it has moved since. A deep
    // node's exact distance was the costliest query of all (on a ball, from near its
    // centre the search visits every triangle: 0.85 s of the spring's 4.5 s at 100k nodes).
    let mut dist: Vec<f64> = p.par_iter().zip(&known).map(|(&x, k)| k.unwrap_or_else(|| level_set.distance(x))).collect();
    let mut queries = known.iter().filter(|k| k.is_none()).count();
    let mut moved_since = vec![0.0f64; p.len()];
    // The surface's triangles round each node where it was last searched for in full.
    let mut nearby = vec![Nearby::default(); p.len()];
    let mut at_triangulation = p.clone();
    // How far each node may go from there before the next triangulation (squared).
    // h at each node, and where the node was when it was looked up.
    let mut node_h: Vec<f64> = p.par_iter().map(|&x| sizing.at(x)).collect();
    let mut h_at = p.clone();
    // This iteration's h, found beside the moves' check (every entry written each time).
    let mut fresh_h = node_h.clone();
    let mut reach = reaches(&node_h);
    let mut sides = TetSides::default();
    // The first triangulation (for the report) and its nodes: the first after the pairs' iterations.
    let mut first: Option<(Vec<P3>, Vec<[u32; 4]>)> = None;
    let mut edges = Springs::of(Vec::new(), p.len());
    let mut retriangulations = 0;
    let mut iterations = 0;
    // Nodes pushed out of the domain (with every boundary node given): out of the mesh at
    // once (held still, pushing no node and counted in no trigger) and dropped with the
    // next triangulation, whenever that is due.
    let mut escaped = vec![false; p.len()];
    let mut any_escaped = false;
    let mut delta_t = params.delta_t;
    let mut calmest = f64::INFINITY;
    // Seconds spent triangulating (in the background), in the forces and waiting for a
    // triangulation, for the log.
    let (mut triangulating, mut pushing, mut waiting) = (0.0, 0.0, 0.0);
    std::thread::scope(|scope| -> Result<(), SpringError> {
        // A triangulation under way on another thread: the nodes as they were when it started,
        // and the iteration that takes it up (always the same one, whatever the threads do).
        let mut pending: Option<(usize, std::thread::ScopedJoinHandle<'_, Triangulated>)> = None;
        for it in 0..params.max_iterations {
            iterations = it + 1;
            progress(iterations);
            if pending.as_ref().is_some_and(|(due, _)| it >= *due) {
                let (_, handle) = pending.take().expect("checked above");
                let clock = std::time::Instant::now();
                let done = handle.join().expect("the triangulating thread does not panic");
                waiting += clock.elapsed().as_secs_f64();
                sides = done.sides;
                let (tets, springs) = done.tets?;
                edges = springs;
                if first.is_none() {
                    first = Some((done.nodes.clone(), tets));
                }
                at_triangulation = done.nodes;
                reach = done.reach;
                triangulating += done.seconds;
            }
            // (An escaped node's move does not count: the triangulation drops it.) In the same
            // pass, h at each node for this iteration's forces (a triangulation started below
            // still takes its reach from the last): looked up again only where the node has
            // moved H_FRESH of it since (a dropped node's goes with it).
            let (far, very_far) = p
                .par_iter()
                .zip(&at_triangulation)
                .zip(&reach)
                .zip(&escaped)
                .zip(fresh_h.par_iter_mut().zip(&node_h).zip(&mut h_at))
                .map(|((((&x, b), r), &out), ((fresh, &h), at))| {
                    *fresh = if sq(sub(x, *at)) > (H_FRESH * h).powi(2) {
                        *at = x;
                        sizing.at(x)
                    } else {
                        h
                    };
                    if out {
                        return (0, false);
                    }
                    let d = sq(sub(x, *b));
                    ((d > *r) as usize, d > 4.0 * *r)
                })
                .reduce(|| (0, false), |x, y| (x.0 + y.0, x.1 || y.1));
            let moved_far = very_far || far * FEW_FAR >= p.len();
            // The first triangulation starts so as to be taken up when the pairs' iterations end.
            let first_due = it + TRIANGULATION_LAG == PAIR_ITERATIONS;
            if pending.is_none() && it + TRIANGULATION_LAG >= PAIR_ITERATIONS && (moved_far || first_due) {
                if std::mem::take(&mut any_escaped) {
                    let gone = escaped.clone();
                    drop_nodes(&mut p, &mut dist, &mut moved_since, &mut nearby, &mut escaped, &mut sides);
                    // The edges in use until the new triangulation comes, renumbered.
                    retain_unless(&mut at_triangulation, &gone);
                    retain_unless(&mut reach, &gone);
                    retain_unless(&mut node_h, &gone);
                    retain_unless(&mut fresh_h, &gone);
                    retain_unless(&mut h_at, &gone);
                    edges = Springs::of(renumber_edges(&edges.edges, &gone), p.len());
                }
                // The nodes move on along the old edges for TRIANGULATION_LAG iterations while
                // the new ones are found (the spring's forces run on the other core).
                let nodes = p.clone();
                let near = depth(&dist, &moved_since);
                let next_reach = reaches(&node_h);
                let mut own = std::mem::take(&mut sides);
                pending = Some((
                    it + TRIANGULATION_LAG,
                    scope.spawn(move || {
                        let clock = std::time::Instant::now();
                        // The edges too: off the loop's thread (0.04 s a time at the paper's size).
                        let tets = own.inside_tets(level_set, &nodes, &near, geps).map(|t| {
                            let springs = Springs::of(edges_of(&t), nodes.len());
                            (t, springs)
                        });
                        Triangulated { sides: own, tets, nodes, reach: next_reach, seconds: clock.elapsed().as_secs_f64() }
                    }),
                ));
                retriangulations += 1;
            }
            let clock = std::time::Instant::now();
            // h at each node, as found above; an edge's is the mean of its ends' (a sixth of
            // the lookups of h at the edges' midpoints, which were a tenth of the mesher's time).
            std::mem::swap(&mut node_h, &mut fresh_h);
            let force = if it < PAIR_ITERATIONS {
                crate::volume::spring::pair_repulsion::pair_forces(&p, &node_h, &escaped, PAIR_REST, nfix)
            } else {
                edges.forces(&p, &node_h, &escaped)
            };
            pushing += clock.elapsed().as_secs_f64();
            // Interior moves, kept only for the debug log's percentile.
            let log_moves = it % 10 == 0 && log::log_enabled!(log::Level::Debug);
            // The free nodes move, by fixed chunks in parallel; each chunk's largest and
            // summed interior moves are added up in order (the same whatever the threads),
            // with the nodes that may have crossed the surface: those whose last |d| does not
            // exceed their movement since.
            let chunks: Vec<Moves> = p[nfix..]
                .par_chunks_mut(MOVE_CHUNK)
                .zip(moved_since[nfix..].par_chunks_mut(MOVE_CHUNK))
                .enumerate()
                .map(|(c, (ps, since))| {
                    let mut out = Moves::default();
                    for (k, (x, m)) in ps.iter_mut().zip(since).enumerate() {
                        let i = nfix + c * MOVE_CHUNK + k;
                        if escaped[i] {
                            continue;
                        }
                        let step = force[i].map(|f| delta_t * f);
                        *x = [x[0] + step[0], x[1] + step[1], x[2] + step[2]];
                        let len = sq(step).sqrt();
                        *m += len;
                        if dist[i] < -geps {
                            let share = len / node_h[i];
                            out.largest = out.largest.max(share);
                            out.sum += share;
                            out.counted += 1;
                            if log_moves {
                                out.shares.push(share);
                            }
                        }
                        if *m >= -dist[i] {
                            out.need.push(i);
                        }
                    }
                    out
                })
                .collect();
            let (mut max_move, mut sum_move, mut counted) = (0.0f64, 0.0f64, 0usize);
            let mut moves: Vec<f64> = Vec::new();
            let mut need: Vec<usize> = Vec::new();
            for c in chunks {
                max_move = max_move.max(c.largest);
                sum_move += c.sum;
                counted += c.counted;
                moves.extend(c.shares);
                need.extend(c.need);
            }
            queries += need.len();
            // A node is within its last |d| and its movement since of the surface.
            let answers: Vec<((f64, P3), Option<Nearby>)> =
                need.par_iter().map(|&i| level_set.query_nearby(p[i], dist[i].abs() + moved_since[i], NEARBY * node_h[i], &nearby[i])).collect();
            let mut newly_escaped = 0;
            for (&i, ((d, q), around)) in need.iter().zip(answers) {
                if let Some(around) = around {
                    nearby[i] = around;
                }
                if d > 0.0 && params.boundary_fixed {
                    // One node too many where it was: it goes (putting it back inside only
                    // starts it rocking).
                    escaped[i] = true;
                    dist[i] = d;
                    newly_escaped += 1;
                    any_escaped = true;
                } else if d > 0.0 {
                    p[i] = q;
                    dist[i] = 0.0;
                } else {
                    dist[i] = d;
                }
                moved_since[i] = 0.0;
            }
            // At rest when no interior node moves more than the tolerance. (Stopping when 99 %
            // have stopped, logged here, halves the phantom's time but costs 0.01-0.02 of mean
            // radius ratio.)
            if it % 10 == 0 && !moves.is_empty() && log::log_enabled!(log::Level::Debug) {
                let k = moves.len() * 99 / 100;
                let p99 = *moves.select_nth_unstable_by(k, f64::total_cmp).1;
                log::debug!("spring: iteration {it}, interior moves: largest {max_move:.4} h, 99 % under {p99:.4} h; {newly_escaped} escaped, {retriangulations} triangulations");
            }
            let mean_move = sum_move / counted.max(1) as f64;
            if it >= 10 && mean_move > params.steady * calmest {
                delta_t *= 0.5;
                calmest = f64::INFINITY;
                log::info!("spring: the moves grew at iteration {it} (mean {mean_move:.4} h): step halved to {delta_t}");
            } else if it >= 10 {
                calmest = calmest.min(mean_move);
            }
            if max_move < params.tolerance {
                log::debug!("spring: at rest after {} iterations (interior moves under {} h)", it + 1, params.tolerance);
                break;
            }
        }
        if let Some((_, handle)) = pending.take() {
            sides = handle.join().expect("the triangulating thread does not panic").sides;
        }
        Ok(())
    })?;
    if any_escaped {
        drop_nodes(&mut p, &mut dist, &mut moved_since, &mut nearby, &mut escaped, &mut sides);
    }
    log::debug!(
        "spring: {triangulating:.2} s triangulating ({retriangulations} times), {pushing:.2} s in the forces, {waiting:.2} s waiting for a triangulation"
    );
    // The final cut keeps every tet whose centroid is inside or within a twentieth of h
    // outside: flat tets on a scan's noisy surface then close the boundary instead of leaving
    // cracks, and the boundary follows the surface without the dents a margin would leave
    // (the flat tets let in are slivers, which sliver removal deals with).
    let depth = depth(&dist, &moved_since);
    let t = sides.inside_tets(level_set, &p, &depth, -params.keep_outside * h_min)?;
    let first = first.unwrap_or_else(|| (p.clone(), t.clone()));
    let on_surface = (0..p.len()).map(|i| i < nfix || dist[i] == 0.0).collect();
    Ok(SpringResult { p, t, fixed: nfix, iterations, retriangulations: retriangulations + 1, first, distance_queries: queries, on_surface, depth, sides })
}

/// Fixed nodes first; then surface points thinned to h(x) (so that thin parts such as the
/// nipple have boundary nodes from the start); then a body-centred cubic lattice at the
/// smallest h, thinned to the local h(x) (kept with probability (h_min / h)³), inside the
/// surface and clear of the nodes before it.
pub fn initial_nodes(level_set: &LevelSet, bbox: (P3, P3), sizing: &Sizing, fixed: &[P3], surface: &[P3], seed: u64) -> Vec<P3> {
    initial_nodes_known(level_set, bbox, sizing, fixed, surface, seed).0
}

/// `initial_nodes`, with what is known of each one's signed distance: exact where the
/// level set was asked, a bound over it (d(x) ≤ d(c) + |x − c|) where a block or a box of
/// `sides_by_halves` was decided by its centre c, nothing for the fixed and surface nodes.
fn initial_nodes_known(level_set: &LevelSet, bbox: (P3, P3), sizing: &Sizing, fixed: &[P3], surface: &[P3], seed: u64) -> (Vec<P3>, Vec<Option<f64>>) {
    let (h_min, _) = sizing.range();
    let a = 1.1 * h_min;
    let (lo, hi) = bbox;
    let n: [usize; 3] = std::array::from_fn(|k| ((hi[k] - lo[k]) / a).ceil() as usize + 1);
    let mut lattice = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                // A little jitter keeps the lattice out of exact cospherical ties.
                let base = [
                    lo[0] + i as f64 * a + 1e-3 * a * ((i * 7 + j * 3 + k) % 11) as f64,
                    lo[1] + j as f64 * a + 1e-3 * a * ((j * 5 + k) % 7) as f64,
                    lo[2] + k as f64 * a + 1e-3 * a * ((k * 3 + i) % 5) as f64,
                ];
                lattice.push(base);
                lattice.push([base[0] + a / 2.0, base[1] + a / 2.0, base[2] + a / 2.0]);
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let draws: Vec<f64> = (0..lattice.len()).map(|_| rng.random()).collect();
    // The lattice's blocks of BLOCK³ cells: one wholly deeper inside than 0.2 of the
    // largest h, or wholly outside, decides for its points without asking the level set for
    // each (the signed distance is 1-Lipschitz).
    let blocks = n.map(|x| x.div_ceil(BLOCK));
    let block_of = |m: usize| {
        let c = m / 2;
        let (i, j, k) = (c / (n[1] * n[2]), (c / n[2]) % n[1], c % n[2]);
        ((i / BLOCK) * blocks[1] + j / BLOCK) * blocks[2] + k / BLOCK
    };
    let mut boxes = vec![([f64::MAX; 3], [f64::MIN; 3]); blocks.iter().product()];
    for (m, x) in lattice.iter().enumerate() {
        let b = &mut boxes[block_of(m)];
        b.0 = std::array::from_fn(|k| b.0[k].min(x[k]));
        b.1 = std::array::from_fn(|k| b.1[k].max(x[k]));
    }
    let h_max = sizing.range().1;
    // Each block's decision (inside, outside or neither) with its centre and distance.
    let sure: Vec<(Option<bool>, P3, f64)> = boxes
        .par_iter()
        .map(|(lo, hi)| {
            let centre: P3 = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
            let r = 0.5 * sq(sub(*hi, *lo)).sqrt();
            let d = level_set.distance(centre);
            let sure = if d + r < -0.2 * h_max {
                Some(true)
            } else if d - r > 0.0 {
                Some(false)
            } else {
                None
            };
            (sure, centre, d)
        })
        .collect();
    // Each point the thinning keeps: with its distance bound where its block is wholly
    // inside (decided); with its h where the block is neither (its side still to find).
    let (mut kept, mut undecided): (Vec<(usize, P3, f64)>, Vec<(usize, P3, f64)>) = lattice
        .par_iter()
        .zip(&draws)
        .enumerate()
        .filter_map(|(m, (x, u))| {
            // A block wholly outside decides first (without h there).
            let (sure, centre, d) = sure[block_of(m)];
            if sure == Some(false) {
                return None;
            }
            let h = sizing.at(*x);
            if *u >= (h_min / h).powi(3) {
                return None;
            }
            Some(if sure == Some(true) { Either::Left((m, *x, d + sq(sub(*x, centre)).sqrt())) } else { Either::Right((m, *x, h)) })
        })
        .partition_map(|e| e);
    // The undecided block by block, each split about its points' centre until decided.
    undecided.par_sort_unstable_by_key(|s| (block_of(s.0), s.0));
    let blocks: Vec<&[(usize, P3, f64)]> = undecided.chunk_by(|a, b| block_of(a.0) == block_of(b.0)).collect();
    let decided: Vec<(usize, P3, f64)> = blocks
        .into_par_iter()
        .flat_map_iter(|b| {
            let mut deep = Vec::new();
            sides_by_halves(level_set, b, &mut deep);
            deep
        })
        .collect();
    // In lattice order (the thinning below takes them in turn).
    kept.extend(decided);
    kept.par_sort_unstable_by_key(|s| s.0);
    // Greedy thinning on a grid of cell h_min over the box (each cell's taken points chained
    // from its head): a point is taken if no taken point lies within `share`·h of it. (The
    // lattice goes first: the grid then takes its place at the peak of memory.)
    drop((lattice, draws, sure));
    let (glo, ghi) = bbox;
    let origin = glo.map(|c| c - 2.0 * h_min);
    let dims: [i64; 3] = std::array::from_fn(|k| ((ghi[k] - origin[k]) / h_min).ceil() as i64 + 4);
    let mut head = vec![u32::MAX; dims.iter().product::<i64>() as usize];
    let mut next: Vec<u32> = Vec::new();
    // The points' cells, clamped to the grid (the nodes lie within a lattice cell of the box).
    let cell = |x: &P3| -> [i64; 3] { std::array::from_fn(|k| (((x[k] - origin[k]) / h_min).floor() as i64).clamp(0, dims[k] - 1)) };
    let slot = |c: [i64; 3]| ((c[2] * dims[1] + c[1]) * dims[0] + c[0]) as usize;
    let mut p: Vec<P3> = Vec::new();
    let mut known: Vec<Option<f64>> = Vec::new();
    // Takes `x` with what is known of its distance, unless a taken point is too near.
    let mut take = |x: P3, share: f64, force: bool, dist: Option<f64>| {
        let r = share * sizing.at(x);
        let reach = (r / h_min).ceil() as i64;
        let c = cell(&x);
        if !force {
            for dz in (c[2] - reach).max(0)..=(c[2] + reach).min(dims[2] - 1) {
                for dy in (c[1] - reach).max(0)..=(c[1] + reach).min(dims[1] - 1) {
                    for dx in (c[0] - reach).max(0)..=(c[0] + reach).min(dims[0] - 1) {
                        let mut q = head[slot([dx, dy, dz])];
                        while q != u32::MAX {
                            if sq(sub(p[q as usize], x)) < r * r {
                                return;
                            }
                            q = next[q as usize];
                        }
                    }
                }
            }
        }
        let at = slot(c);
        next.push(head[at]);
        head[at] = p.len() as u32;
        p.push(x);
        known.push(dist);
    };
    for &f in fixed {
        take(f, 0.0, true, None);
    }
    for &s in surface {
        take(s, 0.8, false, None);
    }
    for (_, x, dist) in kept {
        take(x, 0.6, false, Some(dist));
    }
    (p, known)
}

/// Which side each tet of the last triangulation fell on, with its centroid and distance
/// then: a tet that comes back, whose centroid has moved less than its distance from the
/// cut, is on the same side without asking the level set again (most tets against a fixed
/// surface, whose nodes never move).
#[derive(Debug, Clone, Default)]
pub struct TetSides {
    /// Tets (vertices sorted; `GONE` for a tet of dropped nodes) with their centroid and
    /// distance then.
    last: Vec<([u32; 4], Side)>,
    /// Where in `last` each slot of the triangulation has its tet (`u32::MAX`: nowhere). A
    /// repair keeps the slots of the tets it leaves alone.
    slot: Vec<u32>,
    /// The last triangulation, repaired for the next nodes rather than built again, and
    /// which of its vertices have gone since.
    dt: Option<(Delaunay, Vec<bool>)>,
    /// Which of the last triangulation's slots `inside_tets` kept.
    kept: Vec<bool>,
}

impl TetSides {
    /// Forgets the tets of the nodes marked `gone` and renumbers the others as the nodes
    /// will be once those are dropped (the order kept, so each key stays sorted).
    pub fn renumber(&mut self, gone: &[bool]) {
        let index = kept_index(gone);
        if let Some((dt, dropped)) = &mut self.dt {
            // Mark the newly gone among the triangulation's vertices still there.
            let mut still = dropped.iter_mut().filter(|d| !**d);
            for &g in gone {
                if let Some(d) = still.next() {
                    *d = g;
                }
            }
            debug_assert_eq!(dt.points().len(), dropped.len());
        }
        // The renumbering keeps the order, so each key stays sorted.
        for (k, _) in self.last.iter_mut() {
            *k = if k.iter().any(|&i| i == u32::MAX || gone[i as usize]) { GONE } else { k.map(|i| index[i as usize]) };
        }
    }

    /// The Delaunay triangulation of `p`: the last one repaired (see `Delaunay::move_points`;
    /// nodes after the last one's are put in), or a new one.
    /// Also says whether it was built anew (its tets' slots then mean nothing).
    fn triangulation(&mut self, p: &[P3]) -> Result<(Delaunay, bool), SpringError> {
        let clock = std::time::Instant::now();
        Ok(match self.dt.take() {
            Some((mut dt, gone)) if gone.iter().filter(|g| !**g).count() <= p.len() => {
                let how = dt.move_points(&gone, p)?;
                log::trace!("triangulation: {how:?} ({:.3} s)", clock.elapsed().as_secs_f64());
                (dt, how == crate::volume::delaunay::Moved::Rebuilt)
            }
            _ => (Delaunay::new(p)?, true),
        })
    }

    /// All the Delaunay tets of `p` (inside and out), from the last triangulation repaired,
    /// with each one's neighbours across the faces opposite its corners (their places in
    /// the list; `u32::MAX` for none, outside the hull).
    pub fn delaunay_tets(&mut self, p: &[P3]) -> Result<(Vec<[u32; 4]>, Vec<[u32; 4]>), SpringError> {
        let (dt, _) = self.triangulation(p)?;
        let ids = dt.finite_tet_ids();
        let mut place = vec![u32::MAX; dt.slots()];
        ids.iter().enumerate().for_each(|(k, &id)| place[id as usize] = k as u32);
        let all = ids.iter().map(|&id| dt.tet(id)).collect();
        let neighbours = ids.par_iter().map(|&id| dt.neighbours(id).map(|n| n.map_or(u32::MAX, |n| place[n as usize]))).collect();
        self.dt = Some((dt, vec![false; p.len()]));
        self.kept.clear();
        Ok((all, neighbours))
    }

    /// Delaunay tets of `p` whose centroid lies inside by more than `geps`. `depth[i]` is a
    /// lower bound of node i's distance inside the surface (0 if unknown): a tet whose centroid
    /// is nearer a vertex than that vertex's depth (less geps) lies inside without asking the
    /// level set.
    /// Each tet's side is remembered for the next call, and the triangulation is repaired.
    pub fn inside_tets(&mut self, level_set: &LevelSet, p: &[P3], depth: &[f64], geps: f64) -> Result<Vec<[u32; 4]>, SpringError> {
        let (dt, rebuilt) = self.triangulation(p)?;
        let ids = dt.finite_tet_ids();
        let all: Vec<[u32; 4]> = ids.par_iter().map(|&id| dt.tet(id)).collect();
        let limit = -geps;
        let (last, slot) = (&self.last, &self.slot);
        // A rebuilt triangulation's slots are new: the tets are looked up by their vertices.
        let mut by_key: Vec<([u32; 4], Side)> = if rebuilt { last.iter().filter(|e| e.0 != GONE).copied().collect() } else { Vec::new() };
        by_key.par_sort_unstable_by(|a, b| a.0.cmp(&b.0));
        let judged: Vec<(bool, Option<Side>)> = all
            .par_iter()
            .zip(&ids)
            .map(|(t, &id)| {
                let corners = t.map(|i| p[i as usize]);
                let centre = [0, 1, 2].map(|k| corners.iter().map(|x| x[k]).sum::<f64>() / 4.0);
                // The signed distance is 1-Lipschitz: d(centre) ≤ −depth(v) + |centre − v|.
                let bound = t.iter().zip(corners).map(|(&i, x)| sq(sub(centre, x)).sqrt() - depth[i as usize]).fold(f64::MAX, f64::min);
                if bound < limit {
                    return (true, None);
                }
                let shape = Shape::of(corners);
                let flat = shape.flat;
                let mut key = *t;
                key.sort_unstable();
                let then = if rebuilt {
                    by_key.binary_search_by(|e| e.0.cmp(&key)).ok().map(|at| by_key[at].1)
                } else {
                    slot.get(id as usize).and_then(|&at| last.get(at as usize)).filter(|e| e.0 == key).map(|e| e.1)
                };
                if let Some(then) = then {
                    // A flat tet's side also depends on whether it lies in the surface: it is
                    // the same only if the tet has not moved (the 7,000 flat tets of a
                    // phantom's flat base, whose nodes never move, were most of the queries).
                    if !flat && sq(sub(centre, then.centre)).sqrt() < (then.dist - limit).abs() {
                        return (then.dist < limit, Some(then));
                    }
                    if flat && centre == then.centre {
                        return (then.dist < limit && !then.in_surface, Some(then));
                    }
                }
                // The centroid is within its last |d| and its movement since of the surface.
                let near = then.map(|then| then.dist.abs() + sq(sub(centre, then.centre)).sqrt());
                let (dist, in_surface) = side(level_set, corners, &shape, near);
                (dist < limit && !in_surface, Some(Side { centre, dist, in_surface }))
            })
            .collect();
        // The sides to remember, in order, each tet's key sorted; their places by slot.
        let next: Vec<([u32; 4], Side)> = all
            .par_iter()
            .zip(&judged)
            .filter_map(|(t, (_, memo))| {
                memo.map(|side| {
                    let mut key = *t;
                    key.sort_unstable();
                    (key, side)
                })
            })
            .collect();
        let mut slot = vec![u32::MAX; dt.slots()];
        let mut kept = vec![false; dt.slots()];
        let mut remembered = 0;
        for (&id, (keep, memo)) in ids.iter().zip(&judged) {
            kept[id as usize] = *keep;
            if memo.is_some() {
                slot[id as usize] = remembered;
                remembered += 1;
            }
        }
        let inside = all.into_par_iter().zip(judged).filter(|(_, (keep, _))| *keep).map(|(t, _)| t).collect();
        (self.last, self.slot, self.kept) = (next, slot, kept);
        self.dt = Some((dt, vec![false; p.len()]));
        Ok(inside)
    }

    /// Whether each of the `n` nodes is on the boundary of the last `inside_tets` (on a face
    /// of a kept tet whose neighbour across it was not kept): the same as
    /// `boundary::on_boundary` of those tets, from the triangulation's own neighbours.
    /// None if the nodes have been renumbered since.
    pub fn boundary_nodes(&self, n: usize) -> Option<Vec<bool>> {
        let Some((dt, gone)) = self.dt.as_ref().filter(|_| !self.kept.is_empty()) else { return None };
        if gone.len() != n || gone.contains(&true) {
            return None;
        }
        use std::sync::atomic::{AtomicBool, Ordering::Relaxed};
        let on: Vec<AtomicBool> = (0..n).map(|_| AtomicBool::new(false)).collect();
        (0..self.kept.len() as u32).into_par_iter().filter(|&id| self.kept[id as usize]).for_each(|id| {
            let x = dt.tet(id);
            for (i, nb) in dt.neighbours(id).into_iter().enumerate() {
                if nb.is_none_or(|nb| !self.kept[nb as usize]) {
                    (0..4).filter(|&k| k != i).for_each(|k| on[x[k] as usize].store(true, Relaxed));
                }
            }
        });
        Some(on.into_iter().map(AtomicBool::into_inner).collect())
    }
}

/// The key of a remembered tet one of whose nodes has been dropped.
const GONE: [u32; 4] = [u32::MAX; 4];

/// Where a tet's centroid was when its side was found, its signed distance then, and
/// whether it was a flat tet lying in the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Side {
    centre: P3,
    dist: f64,
    in_surface: bool,
}

/// Whether tet `t` belongs to the domain: its centroid's signed distance is below `limit`,
/// and it is not a flat tet lying in the surface (coplanar nodes of a flat cap on the hull
/// belong to neither side). Also returns that distance.
pub fn keeps(level_set: &LevelSet, p: &[P3], t: [u32; 4], limit: f64) -> (bool, f64) {
    let corners = t.map(|i| p[i as usize]);
    let (dist, in_surface) = side(level_set, corners, &Shape::of(corners), None);
    (dist < limit && !in_surface, dist)
}

/// What the side of a tet depends on besides the level set: its centroid, longest edge and
/// whether it is flat.
struct Shape {
    centre: P3,
    longest: f64,
    flat: bool,
}

impl Shape {
    fn of([a, b, c, d]: [P3; 4]) -> Shape {
        let centre = [0, 1, 2].map(|k| (a[k] + b[k] + c[k] + d[k]) / 4.0);
        let longest = [(a, b), (a, c), (a, d), (b, c), (b, d), (c, d)].iter().map(|&(x, y)| sq(sub(x, y))).fold(0.0, f64::max).sqrt();
        let flat = crate::volume::quality::volume(a, b, c, d).abs() < 1e-6 * longest.powi(3);
        Shape { centre, longest, flat }
    }
}

/// The signed distance of a tet's centroid, and whether it is a flat tet lying in the
/// surface; `near`, if known, bounds the centroid's distance from the surface.
fn side(level_set: &LevelSet, corners: [P3; 4], shape: &Shape, near: Option<f64>) -> (f64, bool) {
    let dist = match near {
        Some(bound) => level_set.distance_within(shape.centre, bound),
        None => level_set.distance(shape.centre),
    };
    // Only a flat tet whose corners are all on the surface lies in it; a flat one inside
    // stays (removing it would leave a cavity).
    let in_surface = shape.flat && dist > -0.1 * shape.longest && corners.iter().all(|&x| level_set.is_within(x, 1e-3 * shape.longest));
    (dist, in_surface)
}

/// Points at most this many are asked their distance one by one (`sides_by_halves`).
const ASK_EACH: usize = 8;

/// The lattice points `points` (index, place, h) of a block neither wholly inside nor
/// outside that lie deeper inside than 0.2 h, into `kept` with what is known of their
/// signed distance: the box's centre c is asked, and a point whose bound d(c) + |x − c|
/// is under −0.2 h is kept with it, one with d(c) − |x − c| > 0 is out (the distance is
/// 1-Lipschitz); the rest are split into the box's eight octants about c, and asked one by
/// one once few. The same points are kept as by asking each (the bounds decide only what
/// the distance would). On the ball's suite at 50k nodes the initial nodes took 0.05 s
/// instead of 0.12 s asking each (phantom, the paper's size: 0.12 s instead of 0.14 s).
fn sides_by_halves(level_set: &LevelSet, points: &[(usize, P3, f64)], kept: &mut Vec<(usize, P3, f64)>) {
    if points.len() <= ASK_EACH {
        for &(m, x, h) in points {
            let d = level_set.distance(x);
            if d < -0.2 * h {
                kept.push((m, x, d));
            }
        }
        return;
    }
    let (lo, hi) = points
        .iter()
        .fold(([f64::MAX; 3], [f64::MIN; 3]), |(lo, hi), s| (std::array::from_fn(|k| lo[k].min(s.1[k])), std::array::from_fn(|k| hi[k].max(s.1[k]))));
    let c: P3 = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
    let d = level_set.distance(c);
    let mut octants: [Vec<(usize, P3, f64)>; 8] = Default::default();
    for &(m, x, h) in points {
        let r = sq(sub(x, c)).sqrt();
        if d + r < -0.2 * h {
            kept.push((m, x, d + r));
        } else if d - r <= 0.0 {
            octants[(0..3).map(|k| usize::from(x[k] > c[k]) << k).sum::<usize>()].push((m, x, h));
        }
    }
    for o in &octants {
        sides_by_halves(level_set, o, kept);
    }
}

/// Lattice cells per side of the initial nodes' blocks.
const BLOCK: usize = 6;

/// Free nodes moved per chunk of the spring's step.
const MOVE_CHUNK: usize = 4096;

/// What a chunk of the free nodes' moves found: the largest and summed interior moves (as
/// shares of h), how many, each one for the log, and the nodes that may have crossed the
/// surface.
#[derive(Default)]
struct Moves {
    largest: f64,
    sum: f64,
    counted: usize,
    shares: Vec<f64>,
    need: Vec<usize>,
}

/// Drops the nodes marked `escaped` (and their distances, moves and nearby triangles),
/// renumbering the remembered sides.
fn drop_nodes(p: &mut Vec<P3>, dist: &mut Vec<f64>, moved_since: &mut Vec<f64>, nearby: &mut Vec<Nearby>, escaped: &mut Vec<bool>, sides: &mut TetSides) {
    sides.renumber(escaped);
    retain_unless(p, escaped);
    retain_unless(dist, escaped);
    retain_unless(moved_since, escaped);
    retain_unless(nearby, escaped);
    *escaped = vec![false; p.len()];
}

/// A triangulation found in the background, with the state it was found from.
struct Triangulated {
    sides: TetSides,
    /// The tets inside, and their edges as springs.
    tets: Result<(Vec<[u32; 4]>, Springs), SpringError>,
    nodes: Vec<P3>,
    reach: Vec<f64>,
    seconds: f64,
}

/// The squared distance each node may move before a new triangulation is due, from h at
/// the nodes.
fn reaches(node_h: &[f64]) -> Vec<f64> {
    node_h.iter().map(|&h| (RETRIANGULATE * h).powi(2)).collect()
}

/// Each node's index once the nodes marked `gone` are dropped (order kept; `u32::MAX` for
/// the gone).
fn kept_index(gone: &[bool]) -> Vec<u32> {
    let mut next = 0;
    gone.iter()
        .map(|&g| {
            if g {
                u32::MAX
            } else {
                next += 1;
                next - 1
            }
        })
        .collect()
}

/// The edges without the nodes marked `gone`, the others renumbered as `retain_unless`
/// leaves them.
fn renumber_edges(edges: &[[u32; 2]], gone: &[bool]) -> Vec<[u32; 2]> {
    let index = kept_index(gone);
    edges.iter().filter(|e| !gone[e[0] as usize] && !gone[e[1] as usize]).map(|e| e.map(|v| index[v as usize])).collect()
}

pub fn depth(dist: &[f64], moved_since: &[f64]) -> Vec<f64> {
    dist.iter().zip(moved_since).map(|(d, m)| (-d - m).max(0.0)).collect()
}

/// The tets' edges, sorted and each once: each share of the tets buckets its edges by
/// their smaller node (a counting sort), then each node's buckets are merged, each end
/// taken once and sorted on its own (a global sort of the 6 per tet was most of this); the
/// shares and the nodes go in parallel, and the result is the same however they are shared.
fn edges_of(t: &[[u32; 4]]) -> Vec<[u32; 2]> {
    let n = t.par_iter().flat_map_iter(|x| x.iter().copied()).max().map_or(0, |m| m as usize + 1);
    let share = t.len().div_ceil(rayon::current_num_threads()).max(1);
    let buckets: Vec<(Vec<usize>, Vec<u32>)> = t.par_chunks(share).map(|ts| bucketed(ts, n)).collect();
    const BLOCK: usize = 4096;
    let blocks: Vec<Vec<[u32; 2]>> = (0..n.div_ceil(BLOCK))
        .into_par_iter()
        .map_init(
            || vec![u32::MAX; n],
            |seen, b| {
                // Each larger end once (marked with the node it was seen from), then sorted:
                // a fifth of the entries, most edges being in five or so tets.
                let mut e = Vec::new();
                let mut bucket = Vec::new();
                for a in b * BLOCK..(n.min((b + 1) * BLOCK)) {
                    bucket.clear();
                    for (start, other) in &buckets {
                        for &c in &other[start[a]..start[a + 1]] {
                            if seen[c as usize] != a as u32 {
                                seen[c as usize] = a as u32;
                                bucket.push(c);
                            }
                        }
                    }
                    bucket.sort_unstable();
                    e.extend(bucket.iter().map(|&c| [a as u32, c]));
                }
                e
            },
        )
        .collect();
    blocks.concat()
}

/// The edges of tets `t` (with nodes under `n`) by their smaller node: node a's larger
/// ends are `other[start[a]..start[a + 1]]`, with repeats.
fn bucketed(t: &[[u32; 4]], n: usize) -> (Vec<usize>, Vec<u32>) {
    const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    let mut start = vec![0usize; n + 1];
    for x in t {
        for (a, b) in PAIRS {
            start[x[a].min(x[b]) as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut other = vec![0u32; start[n]];
    for x in t {
        for (a, b) in PAIRS {
            let (lo, hi) = (x[a].min(x[b]), x[a].max(x[b]));
            other[fill[lo as usize]] = hi;
            fill[lo as usize] += 1;
        }
    }
    (start, other)
}

/// The springs: the edges (each once, sorted) and each node's neighbours along them.
struct Springs {
    edges: Vec<[u32; 2]>,
    /// Node i's springs are `around[start[i]..start[i + 1]]`: the node at the other end
    /// (the high half) and the edge (the low half).
    start: Vec<u32>,
    around: Vec<u64>,
}

impl Springs {
    /// Built in parts of the edges, as `Stars` are: each node's springs in edge order.
    fn of(edges: Vec<[u32; 2]>, nodes: usize) -> Springs {
        use crate::volume::incidence::{parts, places};
        use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
        let parts = parts(&edges);
        let (start, mut at) = places(nodes, &parts);
        let around: Vec<AtomicU64> = (0..start[nodes]).into_par_iter().map(|_| AtomicU64::new(0)).collect();
        parts.par_iter().zip(&mut at).for_each(|(&(first, part), at)| {
            for (e, &[a, b]) in part.iter().enumerate() {
                for (from, to) in [(a, b), (b, a)] {
                    around[at[from as usize]].store((to as u64) << 32 | (first + e) as u64, Relaxed);
                    at[from as usize] += 1;
                }
            }
        });
        // (The springs in place: the same size and alignment.)
        Springs { edges, start: start.into_iter().map(|x| x as u32).collect(), around: around.into_iter().map(AtomicU64::into_inner).collect() }
    }

    /// Net spring force on each node: repulsive only, L0 scaled so that the springs' total
    /// volume matches the nodes' (DistMesh's Fscale · (ΣL³/Σh³)^⅓). An edge's h is the mean
    /// of `node_h` at its ends. Each edge's length and h are found once; each node sums its own
    /// springs (no scattered sums, and the same forces whatever the thread count: the
    /// scale's sums go by fixed chunks, in order). The springs of nodes marked `out` (gone
    /// from the domain, to be dropped) count for nothing.
    fn forces(&self, p: &[P3], node_h: &[f64], out: &[bool]) -> Vec<P3> {
        const CHUNK: usize = 1 << 14;
        // Each spring's length and mean h (0 for a spring of a node out: no rest length,
        // no push), read back at both ends.
        let mut spring = vec![[0.0f64; 2]; self.edges.len()];
        let sums: Vec<(f64, f64)> = self
            .edges
            .par_chunks(CHUNK)
            .zip(spring.par_chunks_mut(CHUNK))
            .map(|(es, ss)| {
                es.iter().zip(ss).fold((0.0, 0.0), |(sl, sh), (&[a, b], s)| {
                    let l = sq(sub(p[a as usize], p[b as usize])).sqrt();
                    if out[a as usize] || out[b as usize] {
                        *s = [l, 0.0];
                        return (sl, sh);
                    }
                    let h = 0.5 * (node_h[a as usize] + node_h[b as usize]);
                    *s = [l, h];
                    (sl + l.powi(3), sh + h.powi(3))
                })
            })
            .collect();
        let (sl, sh) = sums.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        let scale = F_SCALE * (sl / sh).cbrt();
        (0..p.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| {
                let mut f = [0.0; 3];
                for &x in &self.around[self.start[i] as usize..self.start[i + 1] as usize] {
                    let [l, h] = spring[x as u32 as usize];
                    push(&mut f, sub(p[i], p[(x >> 32) as usize]), l, h * scale);
                }
                f
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_initial_nodes_known_distances_are_bounds_over_the_true_ones_exact_where_asked() {
        let ball = crate::geometry::icosphere::icosphere(10.0, 3);
        let ls = LevelSet::new(&ball.v, &ball.f).expect("a closed ball");
        let sizing = Sizing::new(0.8, 1.0, Vec::new());
        let fixed = [[0.0, 0.0, 9.9]];
        let (p, known) = initial_nodes_known(&ls, ([-10.0; 3], [10.0; 3]), &sizing, &fixed, &ball.v, 5);
        assert_eq!(p, initial_nodes(&ls, ([-10.0; 3], [10.0; 3]), &sizing, &fixed, &ball.v, 5));
        assert_eq!(p.len(), known.len());
        let (mut exact, mut bounded) = (0, 0);
        for (x, k) in p.iter().zip(&known) {
            let Some(k) = *k else { continue };
            let d = ls.distance(*x);
            assert!(k < 0.0 && k >= d - 1e-12, "at {x:?}: known {k}, the level set says {d}");
            if k == d {
                exact += 1
            } else {
                bounded += 1
            }
        }
        // The fixed node and the surface's come with nothing known; the lattice's all known,
        // deep ones by a block's or a halving box's bound.
        assert_eq!(known.iter().filter(|k| k.is_none()).count(), p.len() - exact - bounded);
        assert!(known[0].is_none() && exact > 100 && bounded > 100, "{exact} exact, {bounded} bounded of {}", p.len());
    }

    #[test]
    fn halving_keeps_the_points_that_asking_each_keeps_with_bounds_over_their_distances() {
        let ball = crate::geometry::icosphere::icosphere(10.0, 3);
        let ls = LevelSet::new(&ball.v, &ball.f).expect("a closed ball");
        // Random points round the surface, h growing with x.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let points: Vec<(usize, P3, f64)> = (0..4000)
            .map(|m| {
                let x: P3 = std::array::from_fn(|_| rng.random_range(-12.0..12.0));
                (m, x, 0.5 + 0.05 * (x[0] + 12.0))
            })
            .collect();
        let want: Vec<usize> = points.iter().filter(|(_, x, h)| ls.distance(*x) < -0.2 * h).map(|s| s.0).collect();
        let mut kept = Vec::new();
        sides_by_halves(&ls, &points, &mut kept);
        kept.sort_by_key(|s| s.0);
        assert_eq!(kept.iter().map(|s| s.0).collect::<Vec<_>>(), want);
        let mut bounded = 0;
        for &(_, x, known) in &kept {
            let d = ls.distance(x);
            assert!(known >= d - 1e-12 && known < 0.0, "at {x:?}: known {known}, the level set says {d}");
            bounded += usize::from(known != d);
        }
        assert!(bounded > want.len() / 2, "most deep points are decided by a box's centre: {bounded} of {}", want.len());
    }

    #[test]
    fn a_node_out_of_the_domain_pushes_no_node_and_counts_in_no_scale() {
        // Nodes in a row, each spring a little shorter than its rest length.
        let p: Vec<P3> = (0..6).map(|i| [0.3 * i as f64 + 0.001 * (i * i) as f64, 0.002 * i as f64, 0.0]).collect();
        let h = vec![1.0; 6];
        let row: Vec<[u32; 2]> = (0..5).map(|i| [i, i + 1]).collect();
        let mut out = vec![false; 6];
        out[3] = true;
        let got = Springs::of(row.clone(), 6).forces(&p, &h, &out);
        // The same as the row without node 3's springs.
        let without: Vec<[u32; 2]> = row.into_iter().filter(|e| !e.contains(&3)).collect();
        let want = Springs::of(without, 6).forces(&p, &h, &[false; 6]);
        for i in [0, 1, 2, 4, 5] {
            assert_eq!(got[i], want[i], "node {i}");
        }
        // Node 2 is pushed away from node 1 alone, node 4 away from node 5 alone.
        assert!(got[2][0] > 0.0 && got[4][0] < 0.0, "{:?} {:?}", got[2], got[4]);
    }

    #[test]
    fn each_nodes_springs_are_its_edges_in_edge_order_whatever_the_threads() {
        let mut next = crate::testing::below(3);
        // Tets of four distinct nodes.
        let t: Vec<[u32; 4]> =
            (0..3000).map(|_| [next(300), next(300), next(300), next(300)]).filter(|x| (0..4).all(|i| (0..i).all(|j| x[i] != x[j]))).collect();
        let edges = edges_of(&t);
        // Node 300 is in no edge.
        let n = 301;
        for threads in [1, 2, 3, 8] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
            let springs = pool.install(|| Springs::of(edges.clone(), n));
            for v in 0..n {
                let want: Vec<u64> = edges
                    .iter()
                    .enumerate()
                    .filter_map(|(e, &[a, b])| {
                        let other = if a as usize == v { b } else { a };
                        (a as usize == v || b as usize == v).then_some((other as u64) << 32 | e as u64)
                    })
                    .collect();
                let got = &springs.around[springs.start[v] as usize..springs.start[v + 1] as usize];
                assert_eq!(got, want.as_slice(), "node {v} on {threads} threads");
            }
        }
    }

    #[test]
    fn edges_are_each_once_and_sorted_as_a_plain_sort_gives_them() {
        let t = [[0u32, 1, 2, 3], [1, 2, 3, 4], [3, 2, 5, 1], [7, 0, 3, 2]];
        let mut plain: Vec<[u32; 2]> =
            t.iter().flat_map(|x| [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(a, b)| [x[a].min(x[b]), x[a].max(x[b])])).collect();
        plain.sort_unstable();
        plain.dedup();
        assert_eq!(edges_of(&t), plain);
        assert!(edges_of(&[]).is_empty());
        // Many tets over more nodes than a block holds, shared out to threads in parts.
        let mut next = crate::testing::below(7);
        let many: Vec<[u32; 4]> = (0..40_000)
            .map(|_| {
                let a = next(9_000);
                [a, a + 1 + next(40), a + 1 + next(40), 9_100 + next(900)]
            })
            .filter(|x| x[1] != x[2])
            .collect();
        let mut plain: Vec<[u32; 2]> =
            many.iter().flat_map(|x| [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(a, b)| [x[a].min(x[b]), x[a].max(x[b])])).collect();
        plain.sort_unstable();
        plain.dedup();
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
            assert_eq!(pool.install(|| edges_of(&many)), plain, "{threads} threads");
        }
    }

    #[test]
    fn the_boundary_nodes_from_the_triangulation_are_those_of_the_kept_tets_faces_used_once() {
        let ball = crate::geometry::icosphere::icosphere(1.0, 2);
        let level_set = LevelSet::new(&ball.v, &ball.f).expect("a closed ball");
        let mut draw = crate::testing::uniform(5);
        let mut next = || draw() * 2.4 - 1.2;
        let mut p: Vec<P3> = (0..3000).map(|_| [next(), next(), next()]).collect();
        let mut sides = TetSides::default();
        for round in 0..3 {
            let depth = vec![0.0; p.len()];
            let t = sides.inside_tets(&level_set, &p, &depth, 0.0).expect("a triangulation");
            let want = crate::volume::boundary::faces::on_boundary(p.len(), &t, &crate::volume::incidence::Stars::new(p.len(), &t));
            assert!(want.iter().filter(|b| **b).count() > 100, "round {round}: a boundary");
            assert_eq!(sides.boundary_nodes(p.len()), Some(want), "round {round}");
            // The nodes move a little and the triangulation is repaired.
            p.iter_mut().for_each(|x| x.iter_mut().for_each(|c| *c += 0.01 * next()));
        }
        sides.renumber(&(0..p.len()).map(|i| i == 7).collect::<Vec<_>>());
        assert_eq!(sides.boundary_nodes(p.len() - 1), None, "not after a renumbering");
    }

    #[test]
    fn edges_of_dropped_nodes_go_and_the_others_are_renumbered() {
        let gone = [false, true, false, false, true, false];
        assert_eq!(renumber_edges(&[[0, 1], [0, 2], [2, 3], [3, 4], [3, 5]], &gone), vec![[0, 1], [1, 2], [2, 3]]);
    }

    #[test]
    fn renumbering_forgets_the_dropped_nodes_tets_and_shifts_the_others() {
        let mut sides = TetSides::default();
        let side = |c: f64, dist: f64| Side { centre: [c; 3], dist, in_surface: false };
        sides.last = vec![([0, 1, 2, 3], side(1.0, -0.5)), ([1, 3, 4, 5], side(2.0, -0.25)), ([2, 4, 5, 6], side(3.0, 0.5))];
        // Node 2 goes: the tets with it are forgotten, nodes 3-6 become 2-5; the places stay.
        sides.renumber(&[false, false, true, false, false, false, false]);
        assert_eq!(sides.last, vec![(GONE, side(1.0, -0.5)), ([1, 2, 3, 4], side(2.0, -0.25)), (GONE, side(3.0, 0.5))]);
    }
}
