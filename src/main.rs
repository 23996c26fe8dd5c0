//! The `eitmesh` command line: subcommands only; the work is in the library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use eitmesh::electrodes::set::parse_ids;
use eitmesh::io::texture::ImageFormat;
use eitmesh::mesh::Expect;
use eitmesh::progress::Stage;
use eitmesh::{info, io, phantom, pipeline};

#[derive(Parser)]
#[command(name = "eitmesh", version, about = "Patient-specific tetrahedral meshes for breast EIT from optical 3D scans")]
struct Cli {
    /// More log lines (-v: stages, -vv: details).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ScanFormat {
    Obj,
    Ply,
}

/// What the markers are and how many must be found (`electrodes`, `run`).
#[derive(clap::Args)]
struct MarkerArgs {
    /// Marker (electrode) diameter in mm (default: measured from the markers; 10 mm, the
    /// standard's, for centres from a file).
    #[arg(long, value_parser = parse_length)]
    diameter: Option<f64>,
    /// Fail unless at least this many electrodes are identified.
    #[arg(long, conflicts_with = "expect_ids")]
    expect: Option<usize>,
    /// Fail unless these IDs are all identified, e.g. 1-32.
    #[arg(long)]
    expect_ids: Option<String>,
}

/// The mesh's sizes, for `run` and `mesh`.
#[derive(clap::Args)]
struct SizeArgs {
    /// Edge length under the electrodes (mm); default a fifth of the electrode diameter
    /// (without electrodes: the mean edge of a --fixed-surface, else a thirtieth of its extent).
    #[arg(long, value_parser = parse_length)]
    h: Option<f64>,
    /// Edge length away from the electrodes, as a multiple of h.
    #[arg(long, default_value_t = 3.0, value_parser = parse_ratio)]
    ratio: f64,
    /// Growth of the edge length per mm away from the electrodes, up to ratio·h; less
    /// grades more slowly, with more nodes and time.
    #[arg(long, default_value_t = eitmesh::volume::sizing::GRADIENT, value_parser = parse_gradient)]
    gradient: f64,
}

/// How the mesh files are written, for `run` and `mesh`.
#[derive(clap::Args)]
struct OutputArgs {
    /// mesh.msh's format: 2.2 (EIDORS, Gmsh and meshio read it; EIDORS ten times faster) or 4.1.
    #[arg(long, default_value = "2.2", value_parser = parse_msh)]
    msh: eitmesh::io::msh::MshVersion,
    /// Units of mesh.vtu, boundary.vtp and mesh.msh: mm (the scan's) or m (fwd_model.mat and
    /// mesh_pyeit.npz are always in metres).
    #[arg(long, default_value = "mm", value_parser = parse_units)]
    units: eitmesh::mesh::Units,
    /// Contact impedance of the electrodes in fwd_model.mat, Ω·m².
    #[arg(long, default_value_t = eitmesh::pipeline::Z_CONTACT, value_parser = parse_z_contact)]
    z_contact: f64,
    /// Skip the forward check (report.json's `forward`: reciprocity, and the voltages' change
    /// with every tet split into eight; about 1 s at the default size, 8 s at 280k tets).
    #[arg(long)]
    no_forward_check: bool,
}

impl OutputArgs {
    fn options(&self) -> eitmesh::pipeline::OutputOptions {
        eitmesh::pipeline::OutputOptions { msh: self.msh, units: self.units, z_contact: self.z_contact, forward_check: !self.no_forward_check }
    }
}

fn parse_msh(s: &str) -> Result<eitmesh::io::msh::MshVersion, String> {
    match s {
        "2.2" | "2" => Ok(eitmesh::io::msh::MshVersion::V22),
        "4.1" | "4" => Ok(eitmesh::io::msh::MshVersion::V41),
        _ => Err("expected 2.2 or 4.1".into()),
    }
}

fn parse_units(s: &str) -> Result<eitmesh::mesh::Units, String> {
    match s {
        "mm" => Ok(eitmesh::mesh::Units::Mm),
        "m" => Ok(eitmesh::mesh::Units::M),
        _ => Err("expected mm or m".into()),
    }
}

fn parse_pattern(s: &str) -> Result<eitmesh::forward::Pattern, String> {
    match s {
        "adjacent" => Ok(eitmesh::forward::Pattern::Adjacent),
        "opposite" => Ok(eitmesh::forward::Pattern::Opposite),
        _ => Err("expected adjacent or opposite".into()),
    }
}

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err("expected a number above 0".into()),
    }
}

fn parse_length(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err("expected a length above 0 (mm)".into()),
    }
}

fn parse_ratio(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x >= 1.0 && x.is_finite() => Ok(x),
        _ => Err("expected a multiple of h of at least 1".into()),
    }
}

fn parse_z_contact(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(z) if z > 0.0 && z.is_finite() => Ok(z),
        _ => Err(format!("expected a contact impedance above 0 in Ω·m² (EIDORS's default is {})", eitmesh::pipeline::Z_CONTACT)),
    }
}

#[derive(Subcommand)]
enum Command {
    /// Write a synthetic hand-held breast scan (scan.obj + mtl + texture, or scan.ply) and truth.json.
    Phantom {
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value = "phantom")]
        out: PathBuf,
        /// Number of electrode markers (1-64).
        #[arg(long, default_value_t = 32)]
        electrodes: usize,
        /// Marker (electrode) diameter in mm.
        #[arg(long, default_value_t = 10.0, value_parser = parse_length)]
        diameter: f64,
        /// Triangle edge length in mm.
        #[arg(long, default_value_t = 1.0, value_parser = parse_length)]
        resolution: f64,
        /// Texture width and height in pixels.
        #[arg(long, default_value_t = 2048)]
        texture_size: u32,
        #[arg(long, value_enum, default_value = "png")]
        texture_format: ImageFormat,
        /// obj: textured OBJ; ply: per-vertex colour, no texture.
        #[arg(long, value_enum, default_value = "obj")]
        format: ScanFormat,
        /// A closed surface (capped at the chest, no holes) for mesher tests.
        #[arg(long)]
        closed: bool,
        /// A member of the varied family instead: shape, scan resolution and faults, open
        /// edge, holes, markers (count, diameter, placement), skin tone and texture all drawn
        /// from the seed (the other options are ignored; truth.json records the draw).
        #[arg(long, conflicts_with = "closed")]
        vary: bool,
    },
    /// The full pipeline (`run`) on the built-in synthetic phantom scan.
    Demo {
        #[arg(long, default_value = "demo")]
        out: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Find and identify the electrodes from their colour markers (or snap given centres).
    Electrodes {
        scan: PathBuf,
        #[arg(long, default_value = "electrodes.json")]
        out: PathBuf,
        /// Write the projected scan with the markers outlined and labelled.
        #[arg(long)]
        png: Option<PathBuf>,
        #[command(flatten)]
        markers: MarkerArgs,
        /// Electrode centres from a file (x,y,z[,id] per line) instead of detection.
        #[arg(long)]
        from: Option<PathBuf>,
        /// Texture image for an OBJ or PLY scan that names none.
        #[arg(long)]
        texture: Option<PathBuf>,
    },
    /// Fix a raw scan into a closed surface: clean, clip the base with a plane, cap it, fill
    /// small holes, remesh to edge length h, check; colour is kept per vertex.
    Fix {
        scan: PathBuf,
        #[arg(long, default_value = "fixed.vtp")]
        out: PathBuf,
        /// Target edge length in mm (default: about 10,000 triangles).
        #[arg(long, value_parser = parse_length)]
        h: Option<f64>,
        /// auto (fitted to the open edge), none, or nx,ny,nz,d (keeps n·x ≥ d).
        #[arg(long, default_value = "auto")]
        plane: String,
        /// Largest hole, in mm across, filled without asking (default 6 h).
        #[arg(long, value_parser = parse_length)]
        max_hole: Option<f64>,
        /// Write what was done and measured as JSON.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Texture image for an OBJ or PLY scan that names none.
        #[arg(long)]
        texture: Option<PathBuf>,
    },
    /// The whole pipeline on a scan: markers → fixed surface → volume mesh and outputs.
    Run {
        scan: PathBuf,
        #[arg(long, default_value = "out")]
        out: PathBuf,
        #[command(flatten)]
        markers: MarkerArgs,
        #[command(flatten)]
        sizes: SizeArgs,
        /// Base plane: auto, none, or nx,ny,nz,d.
        #[arg(long, default_value = "auto")]
        plane: String,
        /// Largest hole, in mm across, filled without asking.
        #[arg(long, value_parser = parse_length)]
        max_hole: Option<f64>,
        /// Texture image for an OBJ or PLY scan that names none.
        #[arg(long)]
        texture: Option<PathBuf>,
        /// The electrodes from a file instead of colour markers: centres (`x,y,z[,id]` per
        /// line, snapped onto the scan, radius --diameter/2) or an electrodes.json.
        #[arg(long)]
        from: Option<PathBuf>,
        #[command(flatten)]
        outputs: OutputArgs,
    },
    /// Mesh the volume of a closed surface, finer under the electrodes; write mesh.vtu,
    /// boundary.vtp, mesh.msh, fwd_model.mat, mesh_pyeit.npz, electrodes.json, report.json,
    /// quality.png.
    Mesh {
        surface: PathBuf,
        #[arg(long)]
        electrodes: Option<PathBuf>,
        #[arg(long, default_value = "mesh")]
        out: PathBuf,
        #[command(flatten)]
        sizes: SizeArgs,
        /// Keep the surface's own vertices as the fixed boundary nodes (for a surface
        /// already remeshed to the sizes wanted, as `fix` makes it).
        #[arg(long)]
        fixed_surface: bool,
        #[command(flatten)]
        outputs: OutputArgs,
    },
    /// Electrode potentials of a mesh folder (its fwd_model.mat) for every current pattern,
    /// by our complete-electrode-model solve: voltages.csv and potential.vtu.
    Forward {
        /// The folder `run` or `mesh` wrote.
        dir: PathBuf,
        /// adjacent (electrodes k, k+1) or opposite (k, k+N/2), as EIDORS's mk_stim_patterns.
        #[arg(long, default_value = "adjacent", value_parser = parse_pattern)]
        pattern: eitmesh::forward::Pattern,
        /// Current of each pattern, A.
        #[arg(long, default_value_t = 1e-3, value_parser = parse_positive)]
        current: f64,
        /// Conductivity, S/m.
        #[arg(long, default_value_t = 0.3, value_parser = parse_positive)]
        sigma: f64,
        /// Contact impedance, Ω·m² (default: fwd_model.mat's).
        #[arg(long, value_parser = parse_z_contact)]
        z_contact: Option<f64>,
        /// The voltages' file (default DIR/voltages.csv); potential.vtu goes beside it.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also check the mesh: reciprocity, and the voltages' change with every tet split into eight.
        #[arg(long)]
        check: bool,
    },
    /// Write a printable sheet of markers (SVG, true scale).
    Markers {
        #[arg(long, default_value = "1-64")]
        ids: String,
        #[arg(long, default_value_t = 10.0, value_parser = parse_length)]
        diameter: f64,
        #[arg(long, default_value = "markers.svg")]
        out: PathBuf,
    },
    /// Benchmarks, peers side by side in one run.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Print what a surface file holds (counts, topology, colour, bounding box).
    Info {
        file: PathBuf,
        /// Texture image for an OBJ or PLY file that names none.
        #[arg(long)]
        texture: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// `run` with no options over a seeded sweep of the varied phantom family (`phantom
    /// --vary`), each result checked against its truth: success, markers, mesh, time.
    Corpus {
        /// How many scans.
        #[arg(long, default_value_t = 200)]
        n: usize,
        /// The first member's seed (the others follow it).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Every row as JSON.
        #[arg(long, default_value = "corpus.json")]
        out: PathBuf,
        /// Where the scans are made and run (each removed after, unless --keep).
        #[arg(long, default_value = "corpus-work")]
        work: PathBuf,
        /// Keep each scan and its outputs.
        #[arg(long)]
        keep: bool,
    },
    /// Surface fixing of the phantom scan at several resolutions (0.3 mm: ~900k triangles).
    Fix {
        /// Triangle sizes of the phantom scan, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1,0.6,0.3")]
        resolution: Vec<f64>,
        /// Edge length of the fixed surface.
        #[arg(long, default_value_t = 2.0)]
        h: f64,
        #[arg(long, default_value_t = 3)]
        repeats: usize,
    },
    /// Reading scans (the readers alone), beside trimesh when a Python with it is given.
    Read {
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// A Python with trimesh, to time it on the same files.
        #[arg(long)]
        trimesh: Option<PathBuf>,
    },
    /// report.html pages opened in headless Chromium: size, time to the first frame.
    Report {
        /// The pages (report.html of run or mesh).
        #[arg(required = true)]
        pages: Vec<PathBuf>,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// The browser.
        #[arg(long, default_value = "/usr/bin/chromium")]
        chromium: PathBuf,
    },
    /// Electrode detection on a 4k-textured phantom and a ~1M-vertex coloured one.
    Electrodes {
        #[arg(long, default_value_t = 4096)]
        texture_size: u32,
        /// Triangle size of the vertex-colour phantom (0.2 mm: about a million vertices).
        #[arg(long, default_value_t = 0.2)]
        resolution: f64,
        #[arg(long, default_value_t = 3)]
        repeats: usize,
    },
    /// A closed surface meshed by eitmesh and (with `reference`) TetGen and CGAL Mesh_3.
    Mesh {
        /// A suite (`ball`: radius 50 mm; `phantom`: seed 1 fixed, with its 32 electrodes;
        /// `scalp`: NNscalp.stl fixed; `bunny`: bun_zipper.ply fixed, in mm), or a closed
        /// surface file.
        surface: String,
        /// Target node counts for a suite, comma-separated (h chosen to give about that many).
        #[arg(long, value_delimiter = ',', default_value = "10000")]
        nodes: Vec<usize>,
        /// Edge length for a surface file (under its electrodes, if given).
        #[arg(long, value_parser = parse_length)]
        h: Option<f64>,
        /// Electrodes (electrodes.json) on a surface file: area error per mesher.
        #[arg(long)]
        electrodes: Option<PathBuf>,
        /// Edge length away from the electrodes, as a multiple of h (surface file).
        #[arg(long, default_value_t = 1.0, value_parser = parse_ratio)]
        ratio: f64,
        /// Keep the surface file's vertices as our boundary nodes (a surface remeshed to h).
        #[arg(long)]
        fixed_surface: bool,
        /// Folder holding NNscalp.stl and bun_zipper.ply.
        #[arg(long, default_value = "data")]
        data: PathBuf,
        /// Also write the rows as JSON.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also pyEIT's DistMesh (the ball suite only; a Python with pyeit, from
        /// $EITMESH_PYTHON or python3): minutes at 50k nodes.
        #[arg(long)]
        pyeit: bool,
    },
    /// Our Delaunay kernel against CGAL and TetGen (with the `reference` feature).
    Delaunay {
        /// Point counts, comma-separated (e.g. 10000,50000,1000000).
        #[arg(long, value_delimiter = ',', default_value = "50000")]
        points: Vec<usize>,
        #[arg(long, value_enum, default_value = "uniform")]
        dist: eitmesh::bench::points::Distribution,
        /// Repeats per kernel (median reported); default 5 below 200k points, else 1.
        #[arg(long)]
        repeats: Option<usize>,
        /// Instead, time the repair of our triangulation after every point moves by up to
        /// this share of the mean spacing (and one in 1,000 goes) against a rebuild.
        #[arg(long)]
        moves: Option<f64>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    eitmesh::signals::remove_temporaries_on_termination();
    let level = match cli.verbose {
        0 if matches!(cli.command, Command::Demo { .. } | Command::Electrodes { .. } | Command::Mesh { .. } | Command::Fix { .. } | Command::Run { .. }) => {
            "info"
        }
        0 if matches!(cli.command, Command::Bench { what: BenchCommand::Corpus { .. } }) => "error",
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(level)).format_timestamp(None).init();
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// What `--expect`/`--expect-ids` ask for, once `--diameter` is checked.
fn expectation(expect: Option<usize>, expect_ids: Option<String>, diameter: Option<f64>) -> Result<Expect, String> {
    if let Some(diameter) = diameter.filter(|d| !(1.0..=50.0).contains(d)) {
        return Err(format!("--diameter {diameter} mm is out of range (1 to 50)"));
    }
    Ok(match (expect, expect_ids) {
        (Some(n), _) => Expect::Count(n),
        (None, Some(ids)) => Expect::Ids(parse_ids(&ids)?),
        (None, None) => Expect::Anything,
    })
}

fn print_run(s: &pipeline::RunSummary) {
    let m = &s.mesh;
    println!(
        "{} electrodes; {} nodes, {} tets: radius ratio mean {:.3}, min {:.3}; dihedral min {:.1}°; electrode area error max {:.2} %",
        s.electrodes.electrodes.len(),
        m.nodes,
        m.tets,
        m.quality.radius_ratio_mean,
        m.quality.radius_ratio_min,
        m.quality.dihedral_min,
        m.electrodes.iter().map(|e| e.error_percent.abs()).fold(0.0, f64::max)
    );
    print_size_ratio(m);
    for f in &s.files {
        println!("  {}", f.display());
    }
}

/// The boundary's size ratio (report.json's size_ratio), where there is one.
fn print_size_ratio(m: &eitmesh::volume::mesher::MeshReport) {
    if let (Some(ratio), Some(under), Some(away)) = (m.size_ratio, m.edge_under_electrodes, m.edge_elsewhere) {
        println!("boundary edges {under:.2} under the electrodes, {away:.2} away from them: {ratio:.2}×");
    }
}

fn parse_gradient(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(g) if g > 0.0 && g.is_finite() => Ok(g),
        _ => Err(format!("expected a growth per unit length above 0 (the default is {})", eitmesh::volume::sizing::GRADIENT)),
    }
}

fn parse_plane(s: &str) -> Result<eitmesh::surface::fix::PlaneChoice, String> {
    use eitmesh::surface::fix::PlaneChoice;
    match s {
        "auto" => Ok(PlaneChoice::Auto),
        "none" => Ok(PlaneChoice::None),
        _ => {
            let c: Vec<f64> = s
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| format!("--plane {s}: expected auto, none or nx,ny,nz,d"))?;
            let c: [f64; 4] = c.try_into().map_err(|_| format!("--plane {s}: expected four numbers nx,ny,nz,d"))?;
            eitmesh::surface::base_plane::Plane::from_coefficients(c)
                .map(PlaneChoice::Given)
                .ok_or_else(|| format!("--plane {s}: the normal must be non-zero and the numbers finite"))
        }
    }
}

fn run(command: Command) -> Result<(), Box<dyn std::error::Error>> {
    match command {
        Command::Phantom { seed, out, electrodes, diameter, resolution, texture_size, texture_format, format, closed, vary } => {
            let (params, texture_format, ply, quality) = if vary {
                let m = phantom::family::member(seed);
                (m.params, m.texture_format, m.ply, m.jpeg_quality)
            } else {
                (
                    phantom::Params { seed, electrodes, diameter, resolution, texture_size, closed, ids: None, variation: None },
                    texture_format,
                    format == ScanFormat::Ply,
                    92,
                )
            };
            let texture_size = params.texture_size;
            let stage = Stage::start("phantom");
            let ph = phantom::generate(&params)?;
            stage.finish(format!(
                "{} vertices, {} triangles, {} markers, {} holes, texture {texture_size} px",
                ph.scan.v.len(),
                ph.scan.f.len(),
                ph.truth.electrodes.len(),
                ph.truth.holes.len()
            ));
            let stage = Stage::start("write");
            let files = phantom::write_at(&ph, &out, texture_format, ply, quality)?;
            stage.finish(format!("{} files in {}", files.len(), out.display()));
            for f in files {
                println!("{}", f.display());
            }
            Ok(())
        }
        Command::Demo { out, seed } => {
            let summary = pipeline::demo(&out, seed)?;
            println!(
                "demo: phantom scan with {} markers ({} vertices, {} triangles, {} boundary loops: base + holes)",
                summary.electrodes, summary.scan.vertices, summary.scan.triangles, summary.scan.boundary_loops
            );
            print_run(&summary.run);
            println!("open report.html in a browser for the whole result; mesh.vtu and boundary.vtp in ParaView (cell data: radius_ratio, min_dihedral; electrode IDs on the boundary)");
            Ok(())
        }
        Command::Electrodes { scan, out, png, markers, from, texture } => {
            let MarkerArgs { diameter, expect, expect_ids } = markers;
            let expect = expectation(expect, expect_ids, diameter)?;
            let job = pipeline::ElectrodeJob { scan, texture, out: out.clone(), png, diameter, expect, from };
            let set = pipeline::electrodes(&job)?;
            println!(
                "{} electrodes identified ({}), {} rejected: {}",
                set.electrodes.len(),
                if set.complete { "complete" } else { "incomplete" },
                set.rejected.len(),
                out.display()
            );
            Ok(())
        }
        Command::Run { scan, out, markers, sizes: SizeArgs { h, ratio, gradient }, plane, max_hole, texture, from, outputs } => {
            let MarkerArgs { diameter, expect, expect_ids } = markers;
            let expect = expectation(expect, expect_ids, diameter)?;
            let job = pipeline::RunJob {
                scan,
                texture,
                out,
                diameter,
                expect,
                h,
                ratio,
                gradient,
                plane: parse_plane(&plane)?,
                max_hole,
                from,
                outputs: outputs.options(),
            };
            let s = pipeline::run(&job)?;
            print_run(&s);
            Ok(())
        }
        Command::Fix { scan, out, h, plane, max_hole, report, texture } => {
            let params = eitmesh::surface::fix::FixParams { h, plane: parse_plane(&plane)?, max_hole, ..Default::default() };
            let (fixed, r) = pipeline::fix(&pipeline::FixJob { scan, texture, out: out.clone(), report, params })?;
            println!(
                "{}: {} vertices, {} triangles, closed; {:.1} % of triangles with all angles ≥ 30°, smallest angle {:.1}°; volume {}",
                out.display(),
                fixed.v.len(),
                fixed.f.len(),
                100.0 * r.angles.share_at_least_30,
                r.angles.min_angle,
                eitmesh::format::g(r.volume)
            );
            Ok(())
        }
        Command::Mesh { surface, electrodes, out, sizes: SizeArgs { h, ratio, gradient }, fixed_surface, outputs } => {
            let (report, files) =
                pipeline::mesh(&pipeline::MeshJob { surface, electrodes, out, h, ratio, gradient, fixed_surface, outputs: outputs.options() })?;
            println!(
                "{} nodes, {} tets: radius ratio mean {:.3}, min {:.3}; dihedral min {:.1}°",
                report.nodes, report.tets, report.quality.radius_ratio_mean, report.quality.radius_ratio_min, report.quality.dihedral_min
            );
            print_size_ratio(&report);
            for f in files {
                println!("  {}", f.display());
            }
            Ok(())
        }
        Command::Forward { dir, pattern, current, sigma, z_contact, out, check } => {
            let params = eitmesh::forward::ForwardParams { pattern, current, sigma, z_contact };
            let (solved, checked, files) = pipeline::forward(&pipeline::ForwardJob { dir, params, out, check })?;
            if let Some(c) = checked {
                println!("reciprocity error {:.1e}; {} ({} CG iterations on {} tets)", c.reciprocity_error, c.verdict, c.iterations, c.refined_tets);
            }
            let most = solved.electrodes.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
            println!("{} patterns on {} electrodes: potentials up to {most:.4} V", solved.currents.len(), solved.areas.len());
            for f in files {
                println!("  {}", f.display());
            }
            Ok(())
        }
        Command::Markers { ids, diameter, out } => {
            let ids = parse_ids(&ids)?;
            if !(1.0..=50.0).contains(&diameter) {
                return Err(format!("--diameter {diameter} mm is out of range (1 to 50)").into());
            }
            let svg = eitmesh::electrodes::sheet::sheet_svg(&ids, diameter);
            io::atomic::write_atomic(&out, |w| std::io::Write::write_all(w, svg.as_bytes()))?;
            println!("{} markers of {diameter} mm: {} (print at 100 % scale)", ids.len(), out.display());
            Ok(())
        }
        Command::Bench { what: BenchCommand::Read { files, repeats, trimesh } } => {
            let rows = eitmesh::bench::read::run(&files, repeats, trimesh.as_deref())?;
            print!("{}", eitmesh::bench::read::table(&rows, repeats));
            Ok(())
        }
        Command::Bench { what: BenchCommand::Report { pages, repeats, chromium } } => {
            let rows = eitmesh::bench::report::run(&chromium, &pages, repeats)?;
            print!("{}", eitmesh::bench::report::table(&rows, repeats));
            Ok(())
        }
        Command::Bench { what: BenchCommand::Fix { resolution, h, repeats } } => {
            let rows = eitmesh::bench::fix::run(&resolution, h, repeats)?;
            print!("{}", eitmesh::bench::fix::table(&rows));
            Ok(())
        }
        Command::Bench { what: BenchCommand::Electrodes { texture_size, resolution, repeats } } => {
            println!("case, vertices, texture, found/expected, seconds (median of {repeats})");
            for r in eitmesh::bench::electrodes::run(texture_size, resolution, repeats) {
                let tex = r.texture.map_or("-".to_string(), |t| format!("{t}x{t}"));
                println!("{}, {}, {tex}, {}/{}, {:.3}", r.case, r.vertices, r.found, r.expected, r.seconds);
            }
            Ok(())
        }
        Command::Bench { what: BenchCommand::Mesh { surface, nodes, h, electrodes, ratio, fixed_surface, data, out, pyeit } } => {
            use eitmesh::bench::mesh;
            if pyeit {
                if surface != "ball" {
                    return Err(format!("--pyeit runs on the ball suite only (pyEIT has no distance to a triangle surface), not {surface}").into());
                }
                eitmesh::bench::pyeit::check()?;
            }
            let cases: Vec<mesh::Case> = if mesh::SUITES.contains(&surface.as_str()) {
                nodes.iter().map(|&n| mesh::suite(&surface, n, &data)).collect::<Result<_, _>>()?
            } else {
                let path = PathBuf::from(&surface);
                let s = io::read_surface(&path, None)?;
                let electrodes = match &electrodes {
                    Some(p) => eitmesh::io::electrodes_json::read_electrodes(p)?.electrodes,
                    None => Vec::new(),
                };
                let h = h.ok_or("give --h for a surface file")?;
                vec![mesh::Case { name: format!("{surface}, h = {h}"), surface: s, electrodes, h, ratio, fixed_surface, ball: None }]
            };
            let mut all = Vec::new();
            for case in &cases {
                log::info!("bench mesh: {}", case.name);
                let rows = mesh::run(case, pyeit)?;
                println!("\n{} ({} surface triangles)\n", case.name, case.surface.f.len());
                print!("{}", mesh::table(&rows));
                all.push(serde_json::json!({ "case": case.name, "surface_triangles": case.surface.f.len(), "rows": rows }));
            }
            if let Some(out) = out {
                let json = serde_json::to_string_pretty(&all)?;
                io::atomic::write_atomic(&out, |w| std::io::Write::write_all(w, json.as_bytes()))?;
            }
            Ok(())
        }
        Command::Bench { what: BenchCommand::Corpus { n, seed, out, work, keep } } => {
            use eitmesh::bench::corpus;
            let bar = indicatif::ProgressBar::new(n as u64);
            bar.set_style(indicatif::ProgressStyle::with_template("corpus [{bar:30}] {pos}/{len} scans {elapsed} (eta {eta})").expect("template"));
            let rows = corpus::sweep(n, seed, &work, keep, &|_, r| {
                bar.inc(1);
                let what = match &r.error {
                    Some(e) => format!("failed: {e}"),
                    None => format!(
                        "{}/{} markers, {} wrong, {} cut by the plane, {} missed silently, radius ratio {:.3}, dihedral {:.1}°, {:.1} s",
                        r.found,
                        r.whole,
                        r.wrong,
                        r.cut_by_plane,
                        r.missed_silently,
                        r.radius_ratio_mean.unwrap_or(f64::NAN),
                        r.dihedral_min.unwrap_or(f64::NAN),
                        r.seconds
                    ),
                };
                bar.suspend(|| eprintln!("scan {} ({}, {:.2} mm, {} triangles): {what}", r.seed, r.variation.scan, r.variation.resolution, r.triangles));
            })?;
            bar.finish_and_clear();
            if !keep {
                std::fs::remove_dir(&work).ok();
            }
            let json = serde_json::to_string_pretty(&rows)?;
            io::atomic::write_atomic(&out, |w| std::io::Write::write_all(w, json.as_bytes()))?;
            print!("{}", corpus::table(&rows));
            Ok(())
        }
        Command::Bench { what: BenchCommand::Delaunay { points, dist, repeats, moves } } => {
            println!("kernel, points, tets, seconds, bytes_per_tet");
            for n in points {
                let repeats = repeats.unwrap_or(if n < 200_000 { 5 } else { 1 });
                if let Some(share) = moves {
                    let rows = eitmesh::bench::delaunay::run_moves(n, dist, repeats, share)?;
                    for r in &rows {
                        println!("{}, {}, {}, {:.3},", r.kernel, r.points, r.tets, r.seconds);
                    }
                    println!("repair/rebuild time ratio at {n}: {:.2}", rows[0].seconds / rows[1].seconds);
                    continue;
                }
                let rows = eitmesh::bench::delaunay::run(n, dist, repeats)?;
                for r in &rows {
                    let bytes = r.bytes_per_tet.map_or(String::new(), |b| format!("{b:.0}"));
                    println!("{}, {}, {}, {:.3}, {bytes}", r.kernel, r.points, r.tets, r.seconds);
                }
                if let Some(cgal) = rows.iter().find(|r| r.kernel == "cgal") {
                    println!("eitmesh/cgal time ratio at {n}: {:.2}", rows[0].seconds / cgal.seconds);
                }
            }
            Ok(())
        }
        Command::Info { file, texture, json } => {
            let mesh = io::read_surface(&file, texture.as_deref())?;
            let i = info::info(&mesh);
            if json {
                println!("{}", serde_json::to_string_pretty(&i)?);
            } else {
                println!("{}", file.display());
                println!("  vertices            {}", i.vertices);
                println!("  triangles           {}", i.triangles);
                println!("  boundary loops      {}", i.boundary_loops);
                println!("  non-manifold edges  {}", i.non_manifold_edges);
                println!("  components          {}", i.components);
                println!(
                    "  colour              {}",
                    if i.has_texture {
                        "texture"
                    } else if i.has_colour {
                        "per vertex"
                    } else {
                        "none"
                    }
                );
                let [lo, hi] = i.bounding_box;
                println!("  bounding box        [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
            }
            Ok(())
        }
    }
}
