//! pyEIT's DistMesh (Python; `pyeit` from PyPI) on a ball, run beside ours by `bench mesh
//! ball --pyeit`: the goal of 100× pyEIT's speed measured side by side in one run, not
//! against a stored time. pyEIT has no distance to a triangle surface, so its own analytic
//! ball is the one suite it meshes as given. The script is `pyeit_distmesh.py`; the
//! interpreter is `$EITMESH_PYTHON` (a virtual environment holding pyeit), else python3.

use crate::geometry::vec3::P3;

const SCRIPT: &str = include_str!("pyeit_distmesh.py");

/// pyEIT's mesh of a ball: the seconds its `distmesh.build` took, nodes, tets and its version.
#[derive(Debug, Clone, PartialEq)]
pub struct PyEitMesh {
    pub seconds: f64,
    pub p: Vec<P3>,
    pub t: Vec<[u32; 4]>,
    pub version: String,
}

/// What to do when the interpreter or pyeit is missing.
const INSTALL: &str = "install pyEIT in a virtual environment (on Debian: apt-get install python3-venv; python3 -m venv ~/pyeit && ~/pyeit/bin/pip install pyeit==1.2.4) and run with EITMESH_PYTHON=~/pyeit/bin/python";

/// The interpreter to run pyEIT with: `$EITMESH_PYTHON`, else python3.
fn python() -> String {
    std::env::var("EITMESH_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Whether the interpreter can import pyeit (checked before any meshing starts).
pub fn check() -> Result<(), String> {
    let python = python();
    let ran = std::process::Command::new(&python)
        .args(["-c", "import pyeit, numpy"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status();
    match ran {
        Ok(status) if status.success() => Ok(()),
        Ok(_) => Err(format!("pyEIT: {python} cannot import pyeit; {INSTALL}")),
        Err(e) => Err(format!("pyEIT: cannot run {python}: {e}; {INSTALL}")),
    }
}

/// pyEIT's mesh of the ball of `radius` at about `nodes` nodes: its initial nodes are a
/// cubic lattice of spacing h0 cut to the unit ball, so h0 = (4π/3 / nodes)^⅓; the nodes
/// are scaled to `radius`.
pub fn mesh_ball(radius: f64, nodes: usize) -> Result<PyEitMesh, String> {
    let python = python();
    let h0 = (4.0 * std::f64::consts::PI / 3.0 / nodes.max(1) as f64).cbrt();
    let dir = std::env::temp_dir().join(format!("eitmesh-pyeit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("pyEIT: cannot make {}: {e}", dir.display()))?;
    let (script, out) = (dir.join("pyeit_distmesh.py"), dir.join("mesh.txt"));
    let ran = std::fs::write(&script, SCRIPT).map_err(|e| format!("pyEIT: cannot write {}: {e}", script.display())).and_then(|_| {
        log::info!("bench: pyEIT's DistMesh on the unit ball at h0 = {h0:.4} ({python})");
        let status = std::process::Command::new(&python)
            .arg(&script)
            .arg(format!("{h0}"))
            .arg(&out)
            .status()
            .map_err(|e| format!("pyEIT: cannot run {python}: {e}; {INSTALL}"))?;
        if !status.success() {
            return Err(format!("pyEIT: {python} {} failed ({status}): is pyeit installed? {INSTALL}", script.display()));
        }
        std::fs::read_to_string(&out).map_err(|e| format!("pyEIT: cannot read {}: {e}", out.display()))
    });
    let _ = std::fs::remove_dir_all(&dir);
    let mut mesh = parse(&ran?)?;
    mesh.p.iter_mut().for_each(|x| *x = x.map(|c| c * radius));
    Ok(mesh)
}

/// The script's output: "seconds nodes tets version", the nodes, the tets (each tet
/// turned to positive volume: pyEIT's come either way round).
fn parse(text: &str) -> Result<PyEitMesh, String> {
    let bad = |what: &str| format!("pyEIT's output: {what}");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().ok_or_else(|| bad("empty"))?.split_whitespace().collect();
    let [seconds, nodes, tets, version] = head[..] else { return Err(bad("the first line is not \"seconds nodes tets version\"")) };
    let seconds: f64 = seconds.parse().map_err(|_| bad("seconds is not a number"))?;
    let (nodes, tets): (usize, usize) = (nodes.parse().map_err(|_| bad("nodes is not a count"))?, tets.parse().map_err(|_| bad("tets is not a count"))?);
    let numbers = |line: Option<&str>, k: usize| -> Result<Vec<f64>, String> {
        let v: Vec<f64> = line
            .ok_or_else(|| bad("fewer lines than it says"))?
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad("a line that is not numbers"))?;
        if v.len() == k {
            Ok(v)
        } else {
            Err(bad(&format!("a line of {} numbers, not {k}", v.len())))
        }
    };
    let p: Vec<P3> = (0..nodes).map(|_| numbers(lines.next(), 3).map(|v| [v[0], v[1], v[2]])).collect::<Result<_, _>>()?;
    let mut t = Vec::with_capacity(tets);
    for _ in 0..tets {
        let v = numbers(lines.next(), 4)?;
        if v.iter().any(|&i| i < 0.0 || i >= nodes as f64 || i.fract() != 0.0) {
            return Err(bad("a tet whose corner is not a node"));
        }
        let x = [v[0] as u32, v[1] as u32, v[2] as u32, v[3] as u32];
        let [a, b, c, d] = x.map(|i| p[i as usize]);
        t.push(if crate::volume::quality::volume(a, b, c, d) < 0.0 { [x[0], x[2], x[1], x[3]] } else { x });
    }
    Ok(PyEitMesh { seconds, p, t, version: version.to_string() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scripts_output_is_read_with_every_tet_turned_positive_and_bad_output_refused() {
        let text = "1.5 5 2 1.2.4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 1 1\n0 1 2 3\n0 2 1 4\n";
        let m = parse(text).expect("well formed");
        assert_eq!((m.seconds, m.p.len(), m.version.as_str()), (1.5, 5, "1.2.4"));
        // The two tets as given are of opposite orientations: one is turned.
        let given = [[0, 1, 2, 3], [0, 2, 1, 4]];
        assert_eq!(m.t.iter().zip(&given).filter(|(a, b)| a != b).count(), 1, "{:?}", m.t);
        for (t, g) in m.t.iter().zip(&given) {
            let (mut a, mut b) = (*t, *g);
            a.sort_unstable();
            b.sort_unstable();
            assert_eq!(a, b);
            let [a, b, c, d] = t.map(|i| m.p[i as usize]);
            assert!(crate::volume::quality::volume(a, b, c, d) > 0.0, "{t:?}");
        }
        for (broken, says) in [
            ("", "empty"),
            ("1.5 5 2\n", "first line"),
            ("1.5 5 2 1.2.4\n0 0 0\n", "fewer lines"),
            (&text.replace("0 2 1 4", "0 2 1 9"), "not a node"),
            (&text.replace("1 1 1", "1 1"), "2 numbers"),
        ] {
            let err = parse(broken).expect_err(broken);
            assert!(err.contains(says), "{err}");
        }
    }
}
