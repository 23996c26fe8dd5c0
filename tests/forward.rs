//! The complete-electrode-model solve against exact answers: a bar with its two end faces as
//! electrodes (resistance L/(σA) plus the two contact terms z/A, which P1 holds exactly),
//! reciprocity, and EIDORS's own layout read back by Octave.

mod common;

use eitmesh::forward::{currents, forward, Cem, ForwardParams, Pattern};
use eitmesh::mesh::EitModel;

/// A bar [0, a] × [0, b] × [0, l] of n × m × k cubes, each cut into six positive tets;
/// electrode 1 the face z = 0, electrode 2 the face z = l.
fn bar(a: f64, b: f64, l: f64, (n, m, k): (usize, usize, usize)) -> EitModel {
    let id = |i: usize, j: usize, q: usize| (i + (n + 1) * (j + (m + 1) * q)) as u32;
    let mut nodes = Vec::new();
    for q in 0..=k {
        for j in 0..=m {
            for i in 0..=n {
                nodes.push([a * i as f64 / n as f64, b * j as f64 / m as f64, l * q as f64 / k as f64]);
            }
        }
    }
    let mut tets = Vec::new();
    for q in 0..k {
        for j in 0..m {
            for i in 0..n {
                let c = |di: usize, dj: usize, dq: usize| id(i + di, j + dj, q + dq);
                // Kuhn's six tets along the diagonal from (0,0,0) to (1,1,1).
                let (o, x) = (c(0, 0, 0), c(1, 1, 1));
                for path in [
                    [c(1, 0, 0), c(1, 1, 0)],
                    [c(1, 0, 0), c(1, 0, 1)],
                    [c(0, 1, 0), c(1, 1, 0)],
                    [c(0, 1, 0), c(0, 1, 1)],
                    [c(0, 0, 1), c(1, 0, 1)],
                    [c(0, 0, 1), c(0, 1, 1)],
                ] {
                    let t = [o, path[0], path[1], x];
                    let [p, r, s, u] = t.map(|v| nodes[v as usize]);
                    let vol = eitmesh::geometry::measures::volume(p, r, s, u);
                    tets.push(if vol > 0.0 { t } else { [t[1], t[0], t[2], t[3]] });
                }
            }
        }
    }
    let mut boundary = Vec::new();
    let mut tag = Vec::new();
    for j in 0..m {
        for i in 0..n {
            for (q, e) in [(0, 1), (k, 2)] {
                let (p, r, s, u) = (id(i, j, q), id(i + 1, j, q), id(i + 1, j + 1, q), id(i, j + 1, q));
                boundary.extend([[p, r, s], [p, s, u]]);
                tag.extend([e, e]);
            }
        }
    }
    let ground = id(n / 2, m / 2, k / 2);
    EitModel {
        electrode_centres: vec![[a / 2.0, b / 2.0, 0.0], [a / 2.0, b / 2.0, l]],
        nodes,
        tets,
        boundary,
        boundary_electrode: tag,
        electrode_ids: vec![1, 2],
        ground,
        z_contact: 0.01,
    }
}

#[test]
fn a_bar_between_two_end_electrodes_has_the_exact_resistance() {
    let (a, b, l) = (0.02, 0.03, 0.1);
    for (sigma, z, cells) in [(0.3, 0.01, (2, 3, 5)), (2.0, 1e-4, (3, 2, 7)), (0.05, 0.5, (1, 1, 1))] {
        let model = EitModel { z_contact: z, ..bar(a, b, l, cells) };
        let cem = Cem::new(&model, &[sigma], z).unwrap();
        let current = 1e-3;
        let solved = cem.solve(&[vec![-current, current]]).unwrap();
        let u = &solved[0].electrodes;
        let area = a * b;
        let want = current * (l / (sigma * area) + 2.0 * z / area);
        let got = u[1] - u[0];
        assert!(((got - want) / want).abs() < 1e-6, "σ {sigma}, z {z}: {got} V against {want} V");
        assert!((cem.areas[0] - area).abs() < 1e-12 && (cem.areas[1] - area).abs() < 1e-12);
    }
}

#[test]
fn a_bar_with_a_conductivity_per_tet_adds_its_layers_in_series() {
    // Two layers along the bar, σ1 below l/2 and σ2 above: resistance l/2 (1/σ1 + 1/σ2)/A + 2z/A.
    let (a, b, l) = (0.01, 0.01, 0.04);
    let model = bar(a, b, l, (2, 2, 4));
    let sigma: Vec<f64> =
        model.tets.iter().map(|t| if t.iter().map(|&v| model.nodes[v as usize][2]).sum::<f64>() / 4.0 < l / 2.0 { 0.2 } else { 0.8 }).collect();
    let cem = Cem::new(&model, &sigma, model.z_contact).unwrap();
    let u = &cem.solve(&[vec![-1.0, 1.0]]).unwrap()[0].electrodes;
    let want = l / 2.0 * (1.0 / 0.2 + 1.0 / 0.8) / (a * b) + 2.0 * model.z_contact / (a * b);
    assert!(((u[1] - u[0] - want) / want).abs() < 1e-6, "{} against {want}", u[1] - u[0]);
}

/// An EIT model of a ball meshed by our mesher, with six electrodes.
fn ball_model() -> EitModel {
    ball_model_at(5, 3.0, 1.3)
}

/// The ball of [`ball_model`] from an icosphere of `level`, at edge length `h` and `ratio`.
fn ball_model_at(level: u32, h: f64, ratio: f64) -> EitModel {
    let s = common::icosphere(50.0, level);
    let electrodes: Vec<eitmesh::mesh::Electrode> = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]
        .iter()
        .enumerate()
        .map(|(i, n)| eitmesh::mesh::Electrode {
            id: 2 * i as u32 + 3,
            code: String::new(),
            centre: n.map(|c| 50.0 * c),
            normal: *n,
            radius: 8.0,
            confidence: 1.0,
        })
        .collect();
    let vm = eitmesh::volume::mesher::mesh_volume(&s, None, &electrodes, &eitmesh::volume::mesher::MeshParams::new(h, ratio), &|_, _| {}).unwrap();
    EitModel::new(&vm.mesh, &electrodes, 1e-3, 0.01).unwrap()
}

#[test]
fn the_transfer_impedances_are_reciprocal_and_the_currents_balance() {
    let model = ball_model();
    let cem = Cem::new(&model, &[0.3], 0.01).unwrap();
    let n = model.electrode_ids.len();
    // One unit current out of electrode 1 and into each other in turn: the columns of the
    // transfer impedance matrix, which must be symmetric.
    let patterns: Vec<Vec<f64>> = (1..n)
        .map(|j| {
            (0..n)
                .map(|e| {
                    if e == 0 {
                        -1.0
                    } else if e == j {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let solved = cem.solve(&patterns).unwrap();
    let z = |i: usize, j: usize| solved[j - 1].electrodes[i] - solved[j - 1].electrodes[0];
    let scale = (1..n).map(|i| z(i, i).abs()).fold(0.0, f64::max);
    for i in 1..n {
        for j in 1..n {
            assert!((z(i, j) - z(j, i)).abs() < 1e-9 * scale, "Z[{i}][{j}] = {} against Z[{j}][{i}] = {}", z(i, j), z(j, i));
        }
    }
    // The currents through the contacts, (U_l − u)/z over each electrode, are the ones driven.
    let faces = model.electrode_faces();
    for (p, s) in patterns.iter().zip(&solved) {
        for (l, f) in faces.iter().enumerate() {
            let through: f64 = f
                .iter()
                .map(|t| {
                    let area = eitmesh::geometry::measures::triangle_area(&model.nodes, *t);
                    let mean_u = t.iter().map(|&v| s.nodes[v as usize]).sum::<f64>() / 3.0;
                    area * (s.electrodes[l] - mean_u) / 0.01
                })
                .sum();
            assert!((through - p[l]).abs() < 1e-9, "electrode {l}: {through} A through the contact against {} A", p[l]);
        }
    }
}

#[test]
fn forward_gives_mean_zero_potentials_for_eidors_patterns() {
    let model = ball_model();
    let solved = forward(&model, &ForwardParams::default()).unwrap();
    assert_eq!(solved.currents, currents(Pattern::Adjacent, 6, 1e-3));
    for (row, p) in solved.electrodes.iter().zip(&solved.currents) {
        assert!(row.iter().sum::<f64>().abs() < 1e-12);
        // Current leaves at the −I electrode, which is the lowest; enters at the +I one, the highest.
        let low = p.iter().position(|&i| i < 0.0).unwrap();
        let high = p.iter().position(|&i| i > 0.0).unwrap();
        assert!(row.iter().all(|&u| u >= row[low] && u <= row[high]), "{row:?}");
    }
}

/// Runs Octave on `script`; the tests need it (Debian package `octave`, which `.ci/install` installs).
fn octave(script: &str) -> String {
    let out = std::process::Command::new("octave")
        .args(["--no-gui", "--quiet", "--no-window-system", "--eval", script])
        .output()
        .expect("octave runs (apt-get install octave, as .ci/install does)");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "octave failed:\n{text}\n{}", String::from_utf8_lossy(&out.stderr));
    text
}

/// fwd_model.mat as Octave loads it: every field of EIDORS's layout, in metres, the
/// electrodes in the order of electrodes.json with their marker IDs beside, each electrode's
/// faces the boundary triangles of its group, the ground node on no electrode.
#[test]
fn fwd_model_mat_loads_in_octave_with_eidors_fields() {
    let model = ball_model();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fwd_model.mat");
    eitmesh::io::mat::write_fwd_model(&path, &model, "ball", "eitmesh test", "mm").unwrap();
    let script = format!(
        r#"load('{}');
        f = fwd_model;
        want = {{'type','name','nodes','elems','boundary','boundary_numbers','gnd_node','electrode','mat_idx','normalize_measurements','solve','jacobian','system_mat'}};
        for k = 1:numel(want); if ~isfield(f, want{{k}}); printf('missing %s\n', want{{k}}); end; end
        printf('type %s name %s solve %s jacobian %s system_mat %s units %s\n', f.type, f.name, f.solve, f.jacobian, f.system_mat, units);
        printf('sizes %d %d %d %d %d %d %d\n', size(f.nodes), size(f.elems), size(f.boundary), numel(f.electrode));
        printf('normalize %d gnd %d matidx %d\n', f.normalize_measurements, f.gnd_node, numel(f.mat_idx{{1}}));
        printf('ids'); printf(' %d', electrode_ids); printf('\n');
        printf('nodes %.17g %.17g %.17g\n', f.nodes(end,:));
        printf('elem %d %d %d %d\n', f.elems(end,:));
        for e = 1:numel(f.electrode)
          el = f.electrode(e);
          on_gnd = any(el.nodes == f.gnd_node);
          same = isequal(unique(el.faces(:)), el.nodes(:));
          printf('electrode %d faces %d z %g gnd %d nodes_match %d\n', e, size(el.faces,1), el.z_contact, on_gnd, same);
        end"#,
        path.display()
    );
    let text = octave(&script);
    assert!(!text.contains("missing"), "{text}");
    assert!(text.contains("type fwd_model name ball solve eidors_default jacobian eidors_default system_mat eidors_default units m"), "{text}");
    let (n, t, b) = (model.nodes.len(), model.tets.len(), model.boundary.len());
    assert!(text.contains(&format!("sizes {n} 3 {t} 4 {b} 3 6")), "{text}");
    assert!(text.contains(&format!("normalize 0 gnd {} matidx {t}", model.ground + 1)), "{text}");
    assert!(text.contains("ids 3 5 7 9 11 13"), "{text}");
    let last = model.nodes[n - 1];
    let node_line = text.lines().find(|l| l.starts_with("nodes ")).unwrap();
    let got: Vec<f64> = node_line.split(' ').skip(1).map(|x| x.parse().unwrap()).collect();
    assert_eq!(got, last.to_vec(), "coordinates in metres, to the last bit");
    let tet = model.tets[t - 1].map(|i| i + 1);
    assert!(text.contains(&format!("elem {} {} {} {}", tet[0], tet[1], tet[2], tet[3])), "{text}");
    let faces = model.electrode_faces();
    for (e, f) in faces.iter().enumerate() {
        assert!(text.contains(&format!("electrode {} faces {} z 0.01 gnd 0 nodes_match 1", e + 1, f.len())), "{text}");
    }
    // And read back by our own reader, the same model.
    let (back, _) = eitmesh::io::mat::read_fwd_model(&path).unwrap();
    assert_eq!(
        (back.nodes, back.tets, back.boundary, back.boundary_electrode, back.ground),
        (model.nodes, model.tets, model.boundary, model.boundary_electrode, model.ground)
    );
}

/// mesh_pyeit.npz through examples/pyeit_forward.py, as a user runs it: pyEIT takes it with
/// no glue and its voltages (point electrodes) carry the signs of ours (complete electrodes):
/// the current's way out lowest and way in highest on every pattern, and every electrode not
/// driven with a potential of the sign of ours.
#[test]
fn mesh_pyeit_npz_runs_in_pyeit_with_the_signs_of_our_solve() {
    // Coarse: pyEIT assembles tet by tet in Python.
    let model = ball_model_at(4, 5.0, 1.0);
    eprintln!("{} nodes, {} tets", model.nodes.len(), model.tets.len());
    let dir = tempfile::tempdir().unwrap();
    let npz = dir.path().join("mesh_pyeit.npz");
    eitmesh::io::npz::write_pyeit(&npz, &model).unwrap();
    let csv = dir.path().join("pyeit.csv");
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/pyeit_forward.py");
    let python = common::python();
    let out = std::process::Command::new(&python)
        .arg(&script)
        .arg(&npz)
        .arg(&csv)
        .output()
        .unwrap_or_else(|e| panic!("{}: {e} (bash .ci/install makes target/venv with pyEIT; or set EITMESH_PYTHON)", python.display()));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let theirs: Vec<Vec<f64>> = std::fs::read_to_string(&csv).unwrap().lines().map(|l| l.split(',').map(|x| x.trim().parse().unwrap()).collect()).collect();
    let ours = forward(&model, &ForwardParams::default()).unwrap().electrodes;
    let n = ours.len();
    assert_eq!(theirs.len(), n);
    let mut compared = 0;
    for k in 0..n {
        let (out_of, into) = (k, (k + 1) % n);
        for row in [&theirs[k], &ours[k]] {
            assert!(row.iter().all(|&u| u >= row[out_of] && u <= row[into]), "pattern {}: {row:?}", k + 1);
        }
        // The electrodes not driven that carry a potential (not the ones the symmetry zeroes).
        let idle: Vec<usize> = (0..n).filter(|&e| e != out_of && e != into).collect();
        let most = idle.iter().fold(0.0f64, |a, &e| a.max(ours[k][e].abs()));
        for &e in idle.iter().filter(|&&e| ours[k][e].abs() > 0.3 * most) {
            assert_eq!(theirs[k][e].signum(), ours[k][e].signum(), "pattern {}, electrode {}: pyEIT {} V, ours {} V", k + 1, e + 1, theirs[k][e], ours[k][e]);
            compared += 1;
        }
    }
    assert!(compared >= n, "{compared} potentials compared");
}

/// The refined solve of the forward check (conjugate gradients with a two-grid cycle) gives
/// what a direct factor of the refined system gives; on the bar, whose exact potential is
/// linear, refinement changes nothing.
#[test]
fn the_refined_solve_matches_a_direct_factor_and_the_bar_does_not_change() {
    use eitmesh::forward::red_refinement::red_refinement;
    use eitmesh::forward::two_grid::solve_refined;
    let model = ball_model_at(4, 5.0, 1.0);
    let patterns = currents(Pattern::Adjacent, model.electrode_ids.len(), 1e-3);
    let cem = Cem::new(&model, &[0.3], model.z_contact).unwrap();
    let (fine, parents) = red_refinement(&model);
    assert_eq!(fine.tets.len(), 8 * model.tets.len());
    let (iterative, iterations) = solve_refined(&model, &cem, &fine, &parents, 0.3, &patterns).unwrap();
    let direct = Cem::new(&fine, &[0.3], fine.z_contact).unwrap().solve(&patterns).unwrap();
    let scale = direct.iter().flat_map(|d| &d.electrodes).fold(0.0f64, |a, u| a.max(u.abs()));
    for (it, d) in iterative.iter().zip(&direct) {
        for (a, b) in it.iter().zip(&d.electrodes) {
            assert!((a - b).abs() < 1e-8 * scale, "{a} against {b} ({iterations} iterations)");
        }
    }
    assert!(iterations < 60, "{iterations} iterations");

    let bar = bar(0.02, 0.03, 0.1, (2, 3, 5));
    let check = eitmesh::forward::check::forward_check(&bar, 0.3).unwrap();
    assert!(check.refinement_change < 1e-9 && check.reciprocity_error < 1e-12, "{check:?}");
    assert!(check.verdict.starts_with("fine enough"), "{}", check.verdict);
}

/// The potential on a ball's surface (radius `r`, conductivity σ) from a point current `i`
/// into surface point `s`, at surface point `x`, up to a constant: the Neumann series
/// Σ (2n+1)/n P_n(cos γ) · i/(4πσr) summed in closed form (Σ P_n = r/d, Σ P_n/n =
/// ln(2/(1 − t + √(2 − 2t)))).
fn sphere_point_source(r: f64, sigma: f64, i: f64, s: [f64; 3], x: [f64; 3]) -> f64 {
    let d = ((0..3).map(|k| (x[k] - s[k]).powi(2)).sum::<f64>()).sqrt();
    let t = ((0..3).map(|k| x[k] * s[k]).sum::<f64>() / (r * r)).clamp(-1.0, 1.0);
    i / (4.0 * std::f64::consts::PI * sigma * r) * (2.0 * r / d + (2.0 / (1.0 - t + (2.0 - 2.0 * t).sqrt())).ln())
}

/// Small electrodes (r = 1 mm) on a ball (r = 20 mm) against point sources on a sphere: the
/// potentials of the electrodes not driven (relative to their mean) match the analytic ones,
/// under 0.5 % at the finer h and falling by at least 1.67× as h halves.
#[test]
fn small_electrodes_on_a_ball_match_point_sources_on_a_sphere() {
    let (radius, er) = (20.0, 1.0);
    let s = common::icosphere(radius, 6);
    let directions: Vec<[f64; 3]> = (0..8)
        .map(|k| {
            let a = k as f64 * std::f64::consts::PI / 4.0;
            let z: f64 = if k % 2 == 0 { 0.3 } else { -0.2 };
            let c = (1.0 - z * z).sqrt();
            [c * a.cos(), c * a.sin(), z]
        })
        .collect();
    let electrodes: Vec<eitmesh::mesh::Electrode> = directions
        .iter()
        .enumerate()
        .map(|(i, n)| eitmesh::mesh::Electrode {
            id: i as u32 + 1,
            code: String::new(),
            centre: n.map(|c| radius * c),
            normal: *n,
            radius: er,
            confidence: 1.0,
        })
        .collect();
    let sigma = 0.3;
    let mut errors = Vec::new();
    for h in [0.8, 0.4] {
        let vm = eitmesh::volume::mesher::mesh_volume(&s, None, &electrodes, &eitmesh::volume::mesher::MeshParams::new(h, 2.0), &|_, _| {}).unwrap();
        let model = EitModel::new(&vm.mesh, &electrodes, 1e-3, 1e-4).unwrap();
        let solved = forward(&model, &ForwardParams { sigma, ..ForwardParams::default() }).unwrap();
        let (mut diff, mut norm) = (0.0, 0.0);
        for (p, got) in solved.currents.iter().zip(&solved.electrodes) {
            let out_of = p.iter().position(|&i| i < 0.0).unwrap();
            let into = p.iter().position(|&i| i > 0.0).unwrap();
            let idle: Vec<usize> = (0..8).filter(|&e| e != out_of && e != into).collect();
            let at = |e: usize| electrodes[e].centre.map(|c| c * 1e-3);
            let want: Vec<f64> = idle
                .iter()
                .map(|&e| sphere_point_source(radius * 1e-3, sigma, 1e-3, at(into), at(e)) - sphere_point_source(radius * 1e-3, sigma, 1e-3, at(out_of), at(e)))
                .collect();
            let mean_want = want.iter().sum::<f64>() / want.len() as f64;
            let mean_got = idle.iter().map(|&e| got[e]).sum::<f64>() / idle.len() as f64;
            for (k, &e) in idle.iter().enumerate() {
                diff += ((got[e] - mean_got) - (want[k] - mean_want)).powi(2);
                norm += (want[k] - mean_want).powi(2);
            }
        }
        errors.push(((diff / norm).sqrt(), vm.mesh.t.len()));
    }
    eprintln!("relative errors (error, tets): {errors:?}");
    // Measured: 0.45 % at h = 0.8 mm (45k tets), 0.18 % at 0.4 (339k): 2.5× per halving.
    assert!(errors[1].0 < 0.6 * errors[0].0, "{errors:?}");
    assert!(errors[1].0 < 0.005, "{errors:?}");
}
