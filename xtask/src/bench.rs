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
    series_repeats: usize,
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
        // Per mesh: its triangles (from mesh-graph's log) and each stage's median time and
        // largest peak, for the summary.
        type Cells = Vec<(f64, Option<f64>)>;
        let mut summary: Vec<(String, Option<usize>, Cells)> = Vec::new();
        for mesh in &meshes {
            let name = mesh.file_name().unwrap().to_string_lossy().to_string();
            let mut input = mesh.clone();
            let mut cells = Vec::new();
            let mut triangles = None;
            for stage in &stages {
                let out = tmp.join(format!("{stage}.bin"));
                let run = time_repeated(&bin.join(stage), &input, &out, series_repeats)?;
                if *stage == "mesh-graph" {
                    triangles = loaded_counts(&run.log).map(|(_, t)| t);
                }
                let size =
                    std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0) as f64 / (1 << 20) as f64;
                println!("| {name} | {stage} | {:.2} | {} | {size:.1} |", run.secs, mib(run.peak));
                cells.push((run.secs, run.peak));
                if *stage == "skinweights" {
                    // The other writer, on the same rig (not in the summary's total).
                    let glb = tmp.join("gltf-write.glb");
                    let run = time_repeated(&bin.join("gltf-write"), &out, &glb, series_repeats)?;
                    let size = std::fs::metadata(&glb).map(|m| m.len()).unwrap_or(0) as f64
                        / (1 << 20) as f64;
                    println!(
                        "| {name} | gltf-write | {:.2} | {} | {size:.1} |",
                        run.secs,
                        mib(run.peak)
                    );
                }
                input = out;
            }
            summary.push((name, triangles, cells));
        }
        println!();
        println!("| mesh | faces | {} | total |", stages.join(" | "));
        println!("|---|---:|{}---:|", "---:|".repeat(stages.len()));
        for (name, triangles, cells) in &summary {
            let faces = triangles.map_or_else(|| "?".into(), |t| format!("{:.1}k", t as f64 / 1e3));
            let row: Vec<String> =
                cells.iter().map(|(t, p)| format!("{t:.2} s / {} MiB", mib(*p))).collect();
            let total: f64 = cells.iter().map(|c| c.0).sum();
            println!("| {name} | {faces} | {} | {total:.2} s |", row.join(" | "));
        }
        println!(
            "(each stage run {series_repeats} times in a row: the median wall time and the largest peak memory; frames in {})",
            tmp.parent().unwrap_or(&tmp).display()
        );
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
    loaded_counts(&String::from_utf8_lossy(&o.stderr)).map(|(v, _)| v)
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

/// A stage run `repeats` times on the same input.
struct Repeated {
    /// Median wall seconds.
    secs: f64,
    /// The largest peak memory reported (MiB).
    peak: Option<f64>,
    /// The last run's stderr.
    log: String,
}

/// Runs a stage `repeats` times; says on stderr when a run's output differs from the
/// first's (every stage is meant to be deterministic).
fn time_repeated(bin: &Path, input: &Path, out: &Path, repeats: usize) -> Result<Repeated, String> {
    let (mut times, mut peak, mut first, mut log) = (Vec::new(), None::<f64>, None, String::new());
    for k in 0..repeats.max(1) {
        let (secs, p, err) = time_stage_logged(bin, input, out)?;
        times.push(secs);
        peak = match (peak, p) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        log = err;
        if repeats > 1 {
            let digest = file_digest(out)?;
            match first {
                None => first = Some(digest),
                Some(d) if d != digest => eprintln!(
                    "xtask: warning: {} on {}: run {} wrote other bytes than run 1",
                    bin.display(),
                    input.display(),
                    k + 1
                ),
                Some(_) => {}
            }
        }
    }
    Ok(Repeated { secs: median(&mut times), peak, log })
}

/// A 64-bit digest of a file's bytes (to compare runs, not for security).
fn file_digest(path: &Path) -> Result<u64, String> {
    use std::hash::Hasher;
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let k = f.read(&mut buf).map_err(|e| format!("{}: {e}", path.display()))?;
        if k == 0 {
            return Ok(h.finish());
        }
        h.write(&buf[..k]);
    }
}

/// The vertices and triangles in `mesh-graph`'s "loaded …: V vertices, T triangles" line.
fn loaded_counts(log: &str) -> Option<(usize, usize)> {
    let line = log.lines().find(|l| l.contains(": loaded "))?;
    let mut counts = line.rsplit(": ").next()?.split(", ");
    let mut first = || counts.next()?.split_whitespace().next()?.parse().ok();
    Some((first()?, first()?))
}

fn mib(peak: Option<f64>) -> String {
    peak.map_or_else(|| "?".to_string(), |p| format!("{p:.0}"))
}

/// Runs one stage; returns wall seconds and the peak memory it reported.
fn time_stage(bin: &Path, input: &Path, out: &Path) -> Result<(f64, Option<f64>), String> {
    time_stage_logged(bin, input, out).map(|(secs, peak, _)| (secs, peak))
}

/// [`time_stage`], with the stage's stderr.
fn time_stage_logged(
    bin: &Path,
    input: &Path,
    out: &Path,
) -> Result<(f64, Option<f64>, String), String> {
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
    Ok((secs, peak, err.into_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_read_from_the_loaded_line() {
        let log = "mesh-graph: loaded /d/a b: c.obj: 49999 vertices, 99994 triangles (obj)\n\
                   mesh-graph: 49999 vertices, 99994 triangles, 149991 edges";
        assert_eq!(loaded_counts(log), Some((49999, 99994)));
        assert_eq!(loaded_counts("mesh-graph: 3 vertices, 1 triangles"), None);
    }

    #[test]
    fn runs_are_compared_by_their_bytes() {
        let d = std::env::temp_dir().join(format!("xtask-digest-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let (a, b, c) = (d.join("a"), d.join("b"), d.join("c"));
        let big: Vec<u8> = (0..3_000_000u32).map(|i| (i % 251) as u8).collect();
        std::fs::write(&a, &big).unwrap();
        std::fs::write(&b, &big).unwrap();
        let mut other = big.clone();
        other[2_500_000] ^= 1;
        std::fs::write(&c, &other).unwrap();
        assert_eq!(file_digest(&a).unwrap(), file_digest(&b).unwrap());
        assert_ne!(file_digest(&a).unwrap(), file_digest(&c).unwrap());
        std::fs::remove_dir_all(&d).unwrap();
    }
}
