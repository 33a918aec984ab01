//! `cargo xtask bench`: criterion benches, then a size series over real meshes: each
//! stage binary's wall time and peak memory (the stage's own `VmHWM` report); then, when
//! CGAL is installed, the whole pipeline side by side with CGAL's mean-curvature skeleton
//! (`../shared/peers/cgal_skel.cpp`) on every dev mesh it accepts, interleaved, with the
//! ratio per mesh.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::{build_release, existing_stages, root, run_ok};

/// Whether to compare with CGAL.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Peers {
    Auto,
    Cgal,
    None,
}

pub fn run(
    quick: bool,
    peers: Peers,
    peer_max_vertices: usize,
    repeats: usize,
) -> Result<(), String> {
    // Find (or build) the peer first: a missing required peer fails before the long run.
    let cgal = match peers {
        Peers::None => None,
        Peers::Auto | Peers::Cgal => match cgal_driver() {
            Ok(p) => Some(p),
            Err(e) if peers == Peers::Cgal => return Err(e),
            Err(e) => {
                eprintln!("xtask: no CGAL comparison: {e}");
                None
            }
        },
    };
    if !quick {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        run_ok(
            Command::new(cargo).current_dir(root()).args(["bench", "-p", "benches"]),
            "cargo bench",
        )?;
    }
    let stages = existing_stages();
    let mut packages = stages.clone();
    packages.push("gltf-write");
    let bin = build_release(&packages)?;
    let data = std::env::var_os("MESHRIG_DATA")
        .map_or_else(|| root().join("../shared/data"), PathBuf::from);
    let mut meshes: Vec<PathBuf> = ["bob_small.ply", "spot_triangulated.obj", "cat_lowres.obj"]
        .iter()
        .map(|m| root().join("fixtures").join(m))
        .collect();
    // wuson (51 parts) times the watertight proxy; the others are clean.
    for m in ["wuson.obj", "armadillo_29k.obj", "koala_100k.obj", "koala_1600k_subdiv.ply.gz"] {
        let p = data.join("meshes").join(m);
        if p.is_file() {
            meshes.push(p);
        } else {
            eprintln!("xtask: {} not found, left out of the series", p.display());
        }
    }
    let tmp = bench_dir().join(format!("meshrig-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| e.to_string())?;
    // The frames are removed whatever happens (in /dev/shm they hold memory until reboot).
    let result = (|| -> Result<(), String> {
        println!("| mesh | stage | wall s | peak MiB | output MiB |");
        println!("|---|---|---:|---:|---:|");
        for mesh in &meshes {
            let mut input = mesh.clone();
            for stage in &stages {
                let out = tmp.join(format!("{stage}.bin"));
                let (secs, peak) = time_stage(&bin.join(stage), &input, &out)?;
                let size =
                    std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0) as f64 / (1 << 20) as f64;
                let name = mesh.file_name().unwrap().to_string_lossy();
                let peak = peak.map_or_else(|| "?".to_string(), |p| format!("{p:.0}"));
                println!("| {name} | {stage} | {secs:.2} | {peak} | {size:.1} |");
                if *stage == "skinweights" {
                    // The other writer, on the same rig.
                    let glb = tmp.join("gltf-write.glb");
                    let (secs, peak) = time_stage(&bin.join("gltf-write"), &out, &glb)?;
                    let size = std::fs::metadata(&glb).map(|m| m.len()).unwrap_or(0) as f64
                        / (1 << 20) as f64;
                    let peak = peak.map_or_else(|| "?".to_string(), |p| format!("{p:.0}"));
                    println!("| {name} | gltf-write | {secs:.2} | {peak} | {size:.1} |");
                }
                input = out;
            }
        }
        match &cgal {
            Some(driver) => {
                compare_with_cgal(&bin, &stages, driver, &data, &tmp, repeats, peer_max_vertices)
            }
            None => Ok(()),
        }
    })();
    let _ = std::fs::remove_dir_all(&tmp);
    result
}

/// Where the series writes its frames: `MESHRIG_BENCH_TMP`, else `/dev/shm` (memory: the
/// stages' own time, as in a pipe — the first write of a 130 MB frame to a virtual
/// machine's disk cost 0.1–1.2 s of kernel time, more than some stages), else the
/// system's temporary folder.
fn bench_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("MESHRIG_BENCH_TMP") {
        return PathBuf::from(d);
    }
    let shm = Path::new("/dev/shm");
    if shm.is_dir() && std::fs::metadata(shm).is_ok_and(|m| !m.permissions().readonly()) {
        return shm.to_path_buf();
    }
    std::env::temp_dir()
}

/// CGAL's skeleton driver: `MESHRIG_CGAL_SKEL`, else `target/peers/cgal_skel`, built from
/// `../shared/peers` when missing or older than its source (needs CGAL's and Eigen's
/// headers).
fn cgal_driver() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("MESHRIG_CGAL_SKEL") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!("MESHRIG_CGAL_SKEL={} is not a file", p.display()))
        };
    }
    let peers = root().join("../shared/peers");
    let source = peers.join("cgal_skel.cpp");
    if !source.is_file() {
        return Err(format!("{} not found", source.display()));
    }
    if !Path::new("/usr/include/CGAL/version.h").is_file()
        || !Path::new("/usr/include/eigen3").is_dir()
    {
        return Err("CGAL is not installed (apt-get install -y libcgal-dev libeigen3-dev)".into());
    }
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root().join("target"), PathBuf::from);
    let out = target.join("peers/cgal_skel");
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    if modified(&out).is_none() || modified(&out) < modified(&source) {
        std::fs::create_dir_all(out.parent().unwrap()).map_err(|e| e.to_string())?;
        eprintln!("xtask: building CGAL's skeleton driver (about a minute)");
        run_ok(
            Command::new("bash").arg(peers.join("build.sh")).arg(&out),
            "building ../shared/peers/cgal_skel.cpp",
        )?;
    }
    Ok(out)
}

/// The whole pipeline (the five stages through files, as in the series) against CGAL's
/// whole process on every mesh it accepts (closed, one component), A B A B interleaved
/// (the machine is shared; absolute times drift), medians.
fn compare_with_cgal(
    bin: &Path,
    stages: &[&str],
    driver: &Path,
    data: &Path,
    tmp: &Path,
    repeats: usize,
    max_vertices: usize,
) -> Result<(), String> {
    let mut meshes: Vec<PathBuf> = std::fs::read_dir(data.join("meshes"))
        .map_err(|e| format!("{}: {e}", data.join("meshes").display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.to_string_lossy();
            [".obj", ".off", ".ply"].iter().any(|x| name.ends_with(x))
        })
        .collect();
    meshes.sort();
    let mut rows = Vec::new();
    for mesh in &meshes {
        let name = mesh.file_name().unwrap().to_string_lossy().to_string();
        // The size first (CGAL takes minutes on large meshes), from mesh-graph's log.
        if file_vertices(bin, mesh).is_some_and(|v| v > max_vertices) {
            println!("xtask: {name} has more than --peer-max-vertices {max_vertices} vertices: not compared");
            continue;
        }
        // One CGAL run decides whether it accepts the mesh (a refusal is immediate).
        let (first, line) = time_cgal(driver, mesh)?;
        let vertices = field(&line, "vertices").and_then(|v| v.parse::<usize>().ok());
        if field(&line, "status") != Some("ok") {
            let why = field(&line, "reason").unwrap_or("no RESULT line");
            println!("xtask: CGAL refuses {name} ({why}): not compared");
            continue;
        }
        let (mut ours, mut theirs, mut skel) = (Vec::new(), vec![first], Vec::new());
        skel.extend(field(&line, "skel_s").and_then(|s| s.parse::<f64>().ok()));
        for rep in 0..repeats {
            ours.push(time_pipeline(bin, stages, mesh, tmp)?);
            if rep + 1 < repeats {
                let (t, line) = time_cgal(driver, mesh)?;
                theirs.push(t);
                skel.extend(field(&line, "skel_s").and_then(|s| s.parse::<f64>().ok()));
            }
        }
        rows.push((name, vertices, median(&mut ours), median(&mut theirs), median(&mut skel)));
    }
    println!();
    println!("| mesh | vertices | meshrig pipeline s | CGAL process s | CGAL skeleton s | ratio |");
    println!("|---|---:|---:|---:|---:|---:|");
    rows.sort_by_key(|r| r.1.unwrap_or(0));
    for (name, v, ours, theirs, skel) in rows {
        let v = v.map_or_else(|| "?".into(), |v| v.to_string());
        println!(
            "| {name} | {v} | {ours:.2} | {theirs:.2} | {skel:.2} | {:.3} |",
            ours / theirs.max(1e-9)
        );
    }
    println!(
        "(medians of {repeats} interleaved runs; ratio = meshrig's five stages, OBJ to skinned .dae, over CGAL's whole process: load, skeleton)"
    );
    Ok(())
}

/// The vertices in a mesh file, as `mesh-graph` reports them when it loads it.
fn file_vertices(bin: &Path, mesh: &Path) -> Option<usize> {
    let o =
        Command::new(bin.join("mesh-graph")).arg(mesh).arg("-o").arg("/dev/null").output().ok()?;
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err.lines().find(|l| l.contains(": loaded "))?;
    let counts = line.rsplit(": ").next()?;
    counts.split_whitespace().next()?.parse().ok()
}

/// `key=value` from a driver's `RESULT` line.
fn field<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    line.split_whitespace().find_map(|kv| kv.strip_prefix(key)?.strip_prefix('='))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// CGAL's whole process: wall seconds and its `RESULT` line.
fn time_cgal(driver: &Path, mesh: &Path) -> Result<(f64, String), String> {
    let start = Instant::now();
    let o = Command::new(driver)
        .arg(mesh)
        .output()
        .map_err(|e| format!("cannot start {}: {e}", driver.display()))?;
    let secs = start.elapsed().as_secs_f64();
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out.lines().find(|l| l.starts_with("RESULT")).unwrap_or("").to_string();
    Ok((secs, line))
}

/// The five stages in sequence through files: total wall seconds.
fn time_pipeline(bin: &Path, stages: &[&str], mesh: &Path, tmp: &Path) -> Result<f64, String> {
    let mut input = mesh.to_path_buf();
    let mut total = 0.0;
    for stage in stages {
        let out = tmp.join(format!("peer-{stage}.bin"));
        total += time_stage(&bin.join(stage), &input, &out)?.0;
        input = out;
    }
    Ok(total)
}

/// Runs one stage; returns wall seconds and the peak memory it reported.
fn time_stage(bin: &Path, input: &Path, out: &Path) -> Result<(f64, Option<f64>), String> {
    let start = Instant::now();
    let o = Command::new(bin).arg(input).arg("-o").arg(out).output().map_err(|e| e.to_string())?;
    let secs = start.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&o.stderr);
    if !o.status.success() {
        return Err(format!("{} failed on {}: {err}", bin.display(), input.display()));
    }
    let peak = err
        .lines()
        .rev()
        .find_map(|l| l.split("peak memory ").nth(1))
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok());
    Ok((secs, peak))
}
