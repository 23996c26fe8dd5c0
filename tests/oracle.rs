//! The tests' own measures (tests/common/quality.rs) against known values, and the crate's
//! radius ratio, dihedral angles and volumes against them on random tets: the goals the
//! other tests assert rest on these.

mod common;

use common::quality::{six_volume, tet_shape, triangle_area};

const REGULAR: [[f64; 3]; 4] = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
const CORNER: [[f64; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

#[test]
fn the_tests_measures_give_the_known_values_of_known_tets() {
    // The regular tet: radius ratio 1, every dihedral arccos ⅓ (70.53°).
    let [a, b, c, d] = REGULAR;
    let (rr, least) = tet_shape(a, b, c, d).unwrap();
    assert!((rr - 1.0).abs() < 1e-12, "{rr}");
    assert!((least - (1.0f64 / 3.0).acos().to_degrees()).abs() < 1e-9, "{least}");
    // The corner of a cube: r_in = 1/(3 + √3), R = √3/2, so 3 r_in/R = √3 − 1; its least
    // dihedral is between an axis plane and the slanted face, arccos(1/√3) = 54.74°.
    let [a, b, c, d] = CORNER;
    let (rr, least) = tet_shape(a, b, c, d).unwrap();
    assert!((rr - (3f64.sqrt() - 1.0)).abs() < 1e-12, "{rr}");
    assert!((least - (1.0 / 3f64.sqrt()).acos().to_degrees()).abs() < 1e-9, "{least}");
    // A flat sliver (a square lifted 0.01 at one corner) is seen as flat; a flat tet is none.
    let (rr, least) = tet_shape([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.01]).unwrap();
    assert!(rr < 0.05 && least < 2.0, "{rr} {least}");
    assert!(tet_shape([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]).is_none());
    // Areas: a 3-4-5 triangle has 6, the corner's slanted face √3/2.
    assert!((triangle_area([0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 4.0, 0.0]) - 6.0).abs() < 1e-12);
    assert!((triangle_area(b, c, d) - 0.75f64.sqrt()).abs() < 1e-15);
    assert_eq!(six_volume(a, b, c, d), 1.0);
    assert_eq!(six_volume(b, a, c, d), -1.0);
}

/// A small deterministic generator (SplitMix64), so the tets are the same on every run.
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// The crate's radius ratio and least dihedral agree with the definitions on 20,000 random
/// tets (from near-regular, where its clamp at 1 would hide an over-estimate, to slivers),
/// and its volume with the determinant's.
#[test]
fn the_crates_shape_measures_agree_with_the_definitions_on_random_tets() {
    let mut state = 7;
    let mut seen = (f64::INFINITY, 0.0f64);
    for k in 0..20_000 {
        // Corners of the regular tet moved by up to `spread` (small: near-regular).
        let spread = [0.02, 0.2, 1.0, 3.0][k % 4];
        let mut p = REGULAR;
        for x in p.iter_mut().flatten() {
            *x += spread * (2.0 * uniform(&mut state) - 1.0);
        }
        let [a, b, c, d] = p;
        let Some((rr, least)) = tet_shape(a, b, c, d) else { continue };
        let [a, b, c, d] = if six_volume(a, b, c, d) > 0.0 { p } else { [b, a, c, d] };
        let ours = eitmesh::volume::quality::radius_ratio(a, b, c, d);
        assert!((ours - rr).abs() <= 1e-9, "radius ratio {ours} against {rr} for {p:?}");
        let dihedral = eitmesh::volume::quality::least_dihedral(a, b, c, d);
        assert!((dihedral - least).abs() <= 1e-6, "least dihedral {dihedral} against {least} for {p:?}");
        let v = eitmesh::volume::quality::volume(a, b, c, d);
        assert!((6.0 * v - six_volume(a, b, c, d)).abs() <= 1e-12 * six_volume(a, b, c, d).abs().max(1.0));
        seen = (seen.0.min(rr), seen.1.max(rr));
    }
    assert!(seen.0 < 0.05 && seen.1 > 0.999, "radius ratios {seen:?}: slivers to near-regular");
}

/// The msh parser of the tests on a file written by hand in each version: one tet and a
/// boundary triangle, in the groups their tags name.
#[test]
fn the_tests_gmsh_parser_reads_a_file_written_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let v22 = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n2 1 \"skin\"\n3 1 \"volume\"\n$EndPhysicalNames\n$Nodes\n4\n\
               1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1.5\n$EndNodes\n$Elements\n2\n1 2 2 1 1 1 3 2\n2 4 2 1 1 1 2 3 4\n$EndElements\n";
    let v41 = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n2 1 \"skin\"\n3 1 \"volume\"\n$EndPhysicalNames\n$Nodes\n1 4 1 4\n\
               3 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n0 1 0\n0 0 1.5\n$EndNodes\n$Elements\n2 2 1 2\n2 1 2 1\n1 1 3 2\n3 1 4 1\n2 1 2 3 4\n$EndElements\n";
    for text in [v22, v41] {
        let path = dir.path().join("m.msh");
        std::fs::write(&path, text).unwrap();
        let (p, groups) = common::quality::read_msh(&path);
        assert_eq!(p, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.5]]);
        assert_eq!(groups["skin"], vec![vec![0, 2, 1]]);
        assert_eq!(groups["volume"], vec![vec![0, 1, 2, 3]]);
    }
}

#[test]
fn the_point_triangle_distance_finds_the_face_the_edges_and_the_corners() {
    use common::surface::point_triangle_distance as d;
    let (a, b, c) = ([0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]);
    assert_eq!(d([0.5, 0.5, 3.0], a, b, c), 3.0);
    assert_eq!(d([1.0, -2.0, 0.0], a, b, c), 2.0);
    assert_eq!(d([-3.0, -4.0, 0.0], a, b, c), 5.0);
    assert!((d([2.0, 2.0, 0.0], a, b, c) - 2f64.sqrt()).abs() < 1e-15);
    assert_eq!(d([5.0, 0.0, 4.0], a, b, c), 5.0);
}
