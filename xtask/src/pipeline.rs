//! `cargo xtask pipeline`: the stage binaries as a pipeline, on one mesh or a batch.
//!
//! One mesh: `mesh-graph | contract | skeletonize | skinweights | collada-write` (or
//! `gltf-write` for a `.glb`/`.gltf` OUT) piped, or through files with `--keep DIR` (every
//! frame and a picture of each). Several meshes (or a directory): each runs through files
//! in its own folder of OUT, `-j N` at a time, past failures; `summary.json`,
//! `summary.csv` and an HTML contact sheet (`index.html`) of the stage pictures go to OUT.

use std::collections::VecDeque;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::Instant;

use crate::{build_release, existing_stages, root, run_ok, USAGE_ERROR};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Dae,
    Glb,
    Gltf,
}

/// Rig MESH (default: fixtures/cat_lowres.obj) with the stage binaries, built in release
/// mode first. Several meshes, or a directory, are a batch: each is rigged in its own
/// process chain, N at a time, past failures, with a summary and a contact sheet.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh files (OBJ, OFF, PLY, STL, glTF/GLB, COLLADA, FBX, optionally .gz) or
    /// directories of them.
    #[arg(value_name = "MESH")]
    meshes: Vec<PathBuf>,
    /// One mesh: the output file (.dae; .glb or .gltf is written by gltf-write)
    /// [default: out/<mesh>.dae]. A batch: the output directory [default: out/batch].
    #[arg(short, long, value_name = "OUT")]
    output: Option<PathBuf>,
    /// One mesh: keep every stage's frame, and a picture of each, in DIR.
    #[arg(long, value_name = "DIR")]
    keep: Option<PathBuf>,
    /// A batch: rig this many meshes at once [default: the number of cores].
    #[arg(short, long, value_name = "N")]
    jobs: Option<usize>,
    /// A batch: the format every mesh is written in.
    #[arg(long, value_enum, default_value_t = Format::Dae)]
    format: Format,
    /// skeletonize: exactly N joints.
    #[arg(long, value_name = "N")]
    joints: Option<String>,
    /// skeletonize: auto, biped, quadruped or none.
    #[arg(long, value_name = "KIND")]
    skeleton_kind: Option<String>,
    /// skeletonize: mixamo, unity or blender.
    #[arg(long, value_name = "SCHEME")]
    names: Option<String>,
    /// skinweights: a skeleton file to skin instead of the extracted skeleton.
    #[arg(long, value_name = "FILE")]
    skeleton: Option<String>,
    /// skinweights: heat or geodesic.
    #[arg(long, value_name = "METHOD")]
    method: Option<String>,
    /// skinweights: bone heat's strength.
    #[arg(long, value_name = "C")]
    heat_strength: Option<String>,
    /// skinweights: joints or bones.
    #[arg(long, value_name = "TO")]
    distance_to: Option<String>,
    /// The writer: add the bend (default) or walk demo clip.
    #[arg(long, value_name = "CLIP", num_args = 0..=1, default_missing_value = "bend")]
    demo_animation: Option<String>,
    /// collada-write: 1.5.0 or 1.4.1.
    #[arg(long, value_name = "VERSION")]
    collada_version: Option<String>,
    /// The writer: x, y or z.
    #[arg(long, value_name = "AXIS")]
    up_axis: Option<String>,
    /// Any other option for one stage: STAGE=ARGS, the arguments split at white space
    /// (`--stage-args "skeletonize=--no-symmetry --spine-segment 0.08"`); repeatable.
    #[arg(long, value_name = "STAGE=ARGS")]
    stage_args: Vec<String>,
    /// Pass -q to every stage (no progress or summary lines).
    #[arg(short, long)]
    quiet: bool,
}

/// Extra arguments per stage (`writer` stands for whichever writer runs last).
fn stage_args(a: &Args) -> Result<Vec<(String, String)>, String> {
    let mut out: Vec<(String, String)> = Vec::new();
    let mut put = |stage: &str, flag: &str, value: &Option<String>| {
        if let Some(v) = value {
            out.push((stage.into(), flag.into()));
            out.push((stage.into(), v.clone()));
        }
    };
    put("skeletonize", "--joints", &a.joints);
    put("skeletonize", "--skeleton-kind", &a.skeleton_kind);
    put("skeletonize", "--names", &a.names);
    put("skinweights", "--skeleton", &a.skeleton);
    put("skinweights", "--method", &a.method);
    put("skinweights", "--heat-strength", &a.heat_strength);
    put("skinweights", "--distance-to", &a.distance_to);
    put("writer", "--demo-animation", &a.demo_animation);
    put("collada-write", "--version", &a.collada_version);
    put("writer", "--up-axis", &a.up_axis);
    let known = [
        "mesh-graph",
        "contract",
        "skeletonize",
        "skinweights",
        "collada-write",
        "gltf-write",
        "writer",
    ];
    for s in &a.stage_args {
        let Some((stage, args)) = s.split_once('=') else {
            return Err(format!("{USAGE_ERROR}--stage-args {s:?}: expected STAGE=ARGS"));
        };
        if !known.contains(&stage) {
            return Err(format!(
                "{USAGE_ERROR}--stage-args {s:?}: no stage `{stage}` (one of {})",
                known.join(", ")
            ));
        }
        out.extend(args.split_whitespace().map(|x| (stage.to_string(), x.to_string())));
    }
    Ok(out)
}

/// Extra arguments of `stage`.
fn extra_for<'a>(extra: &'a [(String, String)], stage: &str) -> Vec<&'a str> {
    extra.iter().filter(|(s, _)| s == stage).map(|(_, a)| a.as_str()).collect()
}

/// File extension of what a stage writes.
fn extension(stage: &str) -> &'static str {
    match stage {
        "mesh-graph" => "graph",
        "contract" => "contracted",
        "skeletonize" => "skeleton",
        "skinweights" => "rig",
        "collada-write" => "dae",
        "gltf-write" => "glb",
        _ => "bin",
    }
}

fn mesh_stem(p: &Path) -> String {
    let name = p.file_name().and_then(|s| s.to_str()).unwrap_or("mesh");
    let name = name.strip_suffix(".gz").unwrap_or(name);
    Path::new(name).file_stem().and_then(|s| s.to_str()).unwrap_or("mesh").to_string()
}

/// Whether a file name looks like a mesh meshrig reads.
fn is_mesh(p: &Path) -> bool {
    let name = p.file_name().and_then(|s| s.to_str()).unwrap_or("").to_ascii_lowercase();
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    ["obj", "off", "ply", "stl", "glb", "gltf", "dae", "fbx"]
        .iter()
        .any(|e| name.ends_with(&format!(".{e}")))
}

/// The meshes named: files as given, directories' mesh files (sorted, not recursive).
fn expand(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| format!("{}: {e}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && is_mesh(f))
                .collect();
            found.sort();
            if found.is_empty() {
                return Err(format!("{}: no mesh files in this directory", p.display()));
            }
            out.extend(found);
        } else if p.is_file() {
            out.push(p.clone());
        } else {
            return Err(format!("{}: no such file or directory", p.display()));
        }
    }
    Ok(out)
}

pub fn run(a: Args) -> Result<(), String> {
    let extra = stage_args(&a)?;
    let batch = a.meshes.len() > 1 || a.meshes.iter().any(|p| p.is_dir());
    if batch {
        if a.keep.is_some() {
            return Err(format!(
                "{USAGE_ERROR}--keep is for one mesh (a batch keeps every frame in OUT)"
            ));
        }
        return run_batch(&a, &extra);
    }
    if a.jobs.is_some() {
        return Err(format!("{USAGE_ERROR}-j is for a batch (several meshes or a directory)"));
    }
    let mesh = a.meshes.first().cloned().unwrap_or_else(|| root().join("fixtures/cat_lowres.obj"));
    if !mesh.is_file() {
        return Err(format!("{}: no such file", mesh.display()));
    }
    let glb = a
        .output
        .as_deref()
        .and_then(|o| o.extension())
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"));
    let stages = stages_for(glb, &extra)?;
    let extra = resolve_writer(&extra, &stages);
    let bin = build(&stages)?;
    let stem = mesh_stem(&mesh);
    let last = *stages.last().ok_or("no stage crates found")?;
    let out = a
        .output
        .clone()
        .unwrap_or_else(|| root().join("out").join(format!("{stem}.{}", extension(last))));
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
    }
    eprintln!("xtask: {} on {}", stages.join(" | "), mesh.display());
    let quiet = a.quiet.then_some("-q");
    match &a.keep {
        Some(dir) => run_kept(&bin, &stages, &mesh, &out, dir, &stem, &extra, quiet, None)
            .map(|_| ())
            .map_err(|f| f.message)?,
        None => run_piped(&bin, &stages, &mesh, &out, &extra, quiet)?,
    }
    eprintln!("xtask: wrote {}", out.display());
    if !last.ends_with("-write") {
        run_ok(Command::new(bin.join("rig-inspect")).arg(&out), "rig-inspect on the result")?;
    }
    Ok(())
}

/// The stages, with gltf-write as the writer for glTF output.
fn stages_for(glb: bool, extra: &[(String, String)]) -> Result<Vec<&'static str>, String> {
    let mut stages = existing_stages();
    if glb {
        if extra.iter().any(|(s, _)| s == "collada-write") {
            return Err(format!("{USAGE_ERROR}--collada-version is for .dae output"));
        }
        for s in &mut stages {
            if *s == "collada-write" {
                *s = "gltf-write";
            }
        }
    }
    Ok(stages)
}

/// `writer` arguments go to the last stage.
fn resolve_writer(extra: &[(String, String)], stages: &[&str]) -> Vec<(String, String)> {
    let writer = stages.last().copied().unwrap_or("collada-write");
    extra
        .iter()
        .map(|(s, v)| (if s == "writer" { writer.to_string() } else { s.clone() }, v.clone()))
        .collect()
}

fn build(stages: &[&str]) -> Result<PathBuf, String> {
    let mut packages = stages.to_vec();
    packages.push("rig-inspect");
    build_release(&packages)
}

/// Why a kept run stopped: the stage and its last stderr line.
#[derive(Debug)]
struct Failure {
    stage: String,
    line: String,
    message: String,
}

/// What one mesh's run measured.
#[derive(Debug, Default)]
struct Measured {
    seconds: Vec<(String, f64)>,
    peak_mib: Option<f64>,
    joints: Option<u64>,
    pictures: Vec<PathBuf>,
}

/// Runs the stages through files in `dir` (every frame kept, a picture of each). With
/// `log`, the stages' stderr goes to that file instead of the terminal.
#[allow(clippy::too_many_arguments)]
fn run_kept(
    bin: &Path,
    stages: &[&str],
    mesh: &Path,
    out: &Path,
    dir: &Path,
    stem: &str,
    extra: &[(String, String)],
    quiet: Option<&str>,
    log: Option<&Path>,
) -> Result<Measured, Failure> {
    let fail = |stage: &str, line: String| Failure {
        stage: stage.to_string(),
        message: format!("stage `{stage}` failed: {line}"),
        line,
    };
    std::fs::create_dir_all(dir).map_err(|e| fail("xtask", format!("{}: {e}", dir.display())))?;
    let mut measured = Measured::default();
    let mut input = mesh.to_path_buf();
    for (i, stage) in stages.iter().enumerate() {
        let last = i + 1 == stages.len();
        let writer = last && stage.ends_with("-write");
        // A writer writes OUT itself (a .gltf brings its .bin along).
        let target = if writer {
            out.to_path_buf()
        } else {
            dir.join(format!("{stem}.{}", extension(stage)))
        };
        let mut cmd = Command::new(bin.join(stage));
        cmd.arg(&input).arg("-o").arg(&target).args(quiet).args(extra_for(extra, stage));
        let start = Instant::now();
        let stderr = match log {
            None => {
                let st = cmd.status().map_err(|e| fail(stage, format!("cannot start: {e}")))?;
                if !st.success() {
                    return Err(fail(stage, format!("{st}; its message is above")));
                }
                String::new()
            }
            Some(log) => {
                let o = cmd
                    .stderr(Stdio::piped())
                    .output()
                    .map_err(|e| fail(stage, format!("cannot start: {e}")))?;
                let text = String::from_utf8_lossy(&o.stderr).into_owned();
                append(log, &text).map_err(|e| fail("xtask", format!("{}: {e}", log.display())))?;
                if !o.status.success() {
                    let line = text.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
                    let line =
                        if line.is_empty() { o.status.to_string() } else { line.to_string() };
                    return Err(fail(stage, line));
                }
                text
            }
        };
        measured.seconds.push((stage.to_string(), start.elapsed().as_secs_f64()));
        for line in stderr.lines() {
            if let Some(mib) = number_before(line, " MiB", "peak memory ") {
                measured.peak_mib = Some(measured.peak_mib.map_or(mib, |m: f64| m.max(mib)));
            }
            if *stage == "skeletonize" {
                if let Some(n) =
                    line.strip_prefix("skeletonize: ").and_then(|r| r.split(' ').next())
                {
                    if let Ok(n) = n.parse::<u64>() {
                        if line.contains(" joints, ") {
                            measured.joints = Some(n);
                        }
                    }
                }
            }
        }
        if last && !writer {
            std::fs::copy(&target, out)
                .map_err(|e| fail("xtask", format!("{}: {e}", out.display())))?;
        }
        if !writer {
            let png = dir.join(format!("{stem}.{}.png", extension(stage)));
            let mut pictures = vec![(png, Vec::new())];
            if *stage == "skinweights" {
                pictures.push((dir.join(format!("{stem}.rig.posed.png")), vec!["--pose"]));
            }
            for (png, args) in pictures {
                let mut cmd = Command::new(bin.join("rig-inspect"));
                cmd.arg(&target).arg("--png").arg(&png).args(args);
                if log.is_some() {
                    cmd.stderr(Stdio::null());
                }
                let ok = cmd.status().is_ok_and(|s| s.success());
                if !ok {
                    return Err(fail("rig-inspect", format!("no picture of {}", target.display())));
                }
                measured.pictures.push(png);
            }
        }
        input = target;
    }
    if log.is_none() {
        eprintln!("xtask: kept every stage's output in {}", dir.display());
    }
    Ok(measured)
}

/// The number just before `unit` in `line`, after `marker`.
fn number_before(line: &str, unit: &str, marker: &str) -> Option<f64> {
    let rest = &line[line.find(marker)? + marker.len()..];
    rest[..rest.find(unit)?].trim().parse().ok()
}

fn append(path: &Path, text: &str) -> std::io::Result<()> {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new().create(true).append(true).open(path)?;
    f.write_all(text.as_bytes())
}

fn run_piped(
    bin: &Path,
    stages: &[&str],
    mesh: &Path,
    out: &Path,
    extra: &[(String, String)],
    quiet: Option<&str>,
) -> Result<(), String> {
    let mut children: Vec<(&str, Child)> = Vec::new();
    let mut prev: Option<std::process::ChildStdout> = None;
    for (i, stage) in stages.iter().enumerate() {
        let mut cmd = Command::new(bin.join(stage));
        cmd.args(quiet).args(extra_for(extra, stage));
        match prev.take() {
            None => {
                cmd.arg(mesh);
            }
            Some(p) => {
                cmd.stdin(Stdio::from(p));
            }
        }
        if i + 1 == stages.len() {
            cmd.arg("-o").arg(out);
        } else {
            cmd.stdout(Stdio::piped());
        }
        let mut child = cmd.spawn().map_err(|e| format!("cannot start `{stage}`: {e}"))?;
        prev = child.stdout.take();
        children.push((stage, child));
    }
    // Report the first stage that failed: later ones fail only for lack of input.
    let mut failed = None;
    for (stage, mut child) in children {
        let st = child.wait().map_err(|e| e.to_string())?;
        if !st.success() && failed.is_none() {
            failed = Some(format!("stage `{stage}` failed ({st}); its message is above"));
        }
    }
    failed.map_or(Ok(()), Err)
}

/// One mesh of a batch.
#[derive(Debug)]
struct Row {
    mesh: PathBuf,
    name: String,
    output: PathBuf,
    result: Result<Measured, Failure>,
    seconds: f64,
}

fn run_batch(a: &Args, extra: &[(String, String)]) -> Result<(), String> {
    let meshes = expand(&a.meshes)?;
    let format = a.format;
    let glb = format != Format::Dae;
    let stages = stages_for(glb, extra)?;
    let extra = resolve_writer(extra, &stages);
    let out = a.output.clone().unwrap_or_else(|| root().join("out/batch"));
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = a.jobs.unwrap_or(cores).max(1);
    if a.jobs == Some(0) {
        return Err(format!("{USAGE_ERROR}-j 0: at least one job"));
    }
    let bin = build(&stages)?;
    // Unique folder names: the file stem, numbered when two meshes share one.
    let mut names: Vec<String> = Vec::new();
    for m in &meshes {
        let stem = mesh_stem(m);
        let mut name = stem.clone();
        let mut k = 2;
        while names.contains(&name) {
            name = format!("{stem}-{k}");
            k += 1;
        }
        names.push(name);
    }
    let ext = match format {
        Format::Dae => "dae",
        Format::Glb => "glb",
        Format::Gltf => "gltf",
    };
    eprintln!(
        "xtask: {} meshes, {} at a time: {} -> {}",
        meshes.len(),
        jobs.min(meshes.len()),
        stages.join(" | "),
        out.display()
    );
    let queue: Mutex<VecDeque<usize>> = Mutex::new((0..meshes.len()).collect());
    let rows: Mutex<Vec<Option<Row>>> = Mutex::new((0..meshes.len()).map(|_| None).collect());
    let done = Mutex::new(0usize);
    let quiet = a.quiet.then_some("-q");
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(meshes.len()) {
            scope.spawn(|| loop {
                let Some(i) = queue.lock().unwrap().pop_front() else { break };
                let name = &names[i];
                let dir = out.join(name);
                let output = out.join(format!("{name}.{ext}"));
                let log = dir.join("log.txt");
                let _ = std::fs::create_dir_all(&dir);
                let _ = std::fs::remove_file(&log);
                let start = Instant::now();
                let result = run_kept(
                    &bin,
                    &stages,
                    &meshes[i],
                    &output,
                    &dir,
                    name,
                    &extra,
                    quiet,
                    Some(&log),
                );
                let seconds = start.elapsed().as_secs_f64();
                let n = {
                    let mut d = done.lock().unwrap();
                    *d += 1;
                    *d
                };
                match &result {
                    Ok(m) => eprintln!(
                        "xtask: [{n}/{}] {name}: ok, {} joints, {seconds:.2} s",
                        meshes.len(),
                        m.joints.map_or("?".into(), |j| j.to_string())
                    ),
                    Err(f) => eprintln!(
                        "xtask: [{n}/{}] {name}: FAILED in {}: {}",
                        meshes.len(),
                        f.stage,
                        f.line
                    ),
                }
                rows.lock().unwrap()[i] = Some(Row {
                    mesh: meshes[i].clone(),
                    name: name.clone(),
                    output,
                    result,
                    seconds,
                });
            });
        }
    });
    let rows: Vec<Row> = rows.into_inner().unwrap().into_iter().flatten().collect();
    write_summary(&out, &rows, &stages)?;
    let failed = rows.iter().filter(|r| r.result.is_err()).count();
    eprintln!(
        "xtask: {} of {} meshes rigged; summary in {}, contact sheet {}",
        rows.len() - failed,
        rows.len(),
        out.join("summary.csv").display(),
        out.join("index.html").display()
    );
    if failed > 0 {
        return Err(format!(
            "{failed} of {} meshes failed (see {})",
            rows.len(),
            out.join("summary.csv").display()
        ));
    }
    Ok(())
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn html(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Writes `name` in `dir` through a temporary file (no partial file on failure).
fn write_atomic(dir: &Path, name: &str, text: &str) -> Result<(), String> {
    let tmp = dir.join(format!(".{name}.tmp"));
    let path = dir.join(name);
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, &path))
        .map_err(|e| format!("{}: {e}", path.display()))
}

fn relative(p: &Path, base: &Path) -> String {
    p.strip_prefix(base).unwrap_or(p).to_string_lossy().into_owned()
}

fn write_summary(out: &Path, rows: &[Row], stages: &[&str]) -> Result<(), String> {
    // JSON
    let items: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            let (status, error, joints, peak, times) = match &r.result {
                Ok(m) => ("ok", None, m.joints, m.peak_mib, &m.seconds[..]),
                Err(f) => ("failed", Some(f.line.clone()), None, None, &[][..]),
            };
            let times: serde_json::Map<String, serde_json::Value> =
                times.iter().map(|(s, t)| (s.clone(), serde_json::json!(t))).collect();
            serde_json::json!({
                "mesh": r.mesh.to_string_lossy(),
                "name": r.name,
                "status": status,
                "error": error,
                "output": if status == "ok" { Some(relative(&r.output, out)) } else { None },
                "joints": joints,
                "seconds": r.seconds,
                "stage_seconds": times,
                "peak_memory_mib": peak,
            })
        })
        .collect();
    let json = serde_json::to_string_pretty(&serde_json::json!({ "meshes": items }))
        .map_err(|e| e.to_string())?;
    write_atomic(out, "summary.json", &(json + "\n"))?;
    // CSV
    let mut csv = String::from("mesh,status,error,joints,seconds");
    for s in stages {
        let _ = write!(csv, ",{s}_seconds");
    }
    csv.push_str(",peak_memory_mib,output\n");
    for r in rows {
        let mesh = csv_field(&r.mesh.to_string_lossy());
        match &r.result {
            Ok(m) => {
                let _ = write!(
                    csv,
                    "{mesh},ok,,{},{:.3}",
                    m.joints.map_or(String::new(), |j| j.to_string()),
                    r.seconds
                );
                for s in stages {
                    let t = m
                        .seconds
                        .iter()
                        .find(|(x, _)| x == s)
                        .map_or(String::new(), |(_, t)| format!("{t:.3}"));
                    let _ = write!(csv, ",{t}");
                }
                let peak = m.peak_mib.map_or(String::new(), |p| format!("{p}"));
                let _ = writeln!(csv, ",{peak},{}", csv_field(&relative(&r.output, out)));
            }
            Err(f) => {
                let error = csv_field(&f.line);
                let _ = write!(csv, "{mesh},failed,{error},,{:.3}", r.seconds);
                for _ in stages {
                    csv.push(',');
                }
                csv.push_str(",,\n");
            }
        }
    }
    write_atomic(out, "summary.csv", &csv)?;
    // Contact sheet.
    let mut page = String::from(
        "<!doctype html>\n<meta charset=\"utf-8\">\n<title>meshrig batch</title>\n<style>body{font-family:sans-serif} td{vertical-align:top;padding:4px} img{width:200px} .failed{color:#b00}</style>\n<h1>meshrig batch</h1>\n<table>\n<tr><th>mesh</th><th>result</th><th>stage pictures</th></tr>\n",
    );
    for r in rows {
        let _ = write!(
            page,
            "<tr><td><b>{}</b><br>{}</td>",
            html(&r.name),
            html(&r.mesh.to_string_lossy())
        );
        match &r.result {
            Ok(m) => {
                let _ = write!(
                    page,
                    "<td>ok<br>{} joints<br>{:.2} s<br><a href=\"{}\">{}</a></td><td>",
                    m.joints.map_or("?".into(), |j| j.to_string()),
                    r.seconds,
                    html(&relative(&r.output, out)),
                    html(&relative(&r.output, out))
                );
                for p in &m.pictures {
                    let rel = html(&relative(p, out));
                    let _ = write!(page, "<a href=\"{rel}\"><img src=\"{rel}\" alt=\"{rel}\"></a>");
                }
                page.push_str("</td></tr>\n");
            }
            Err(f) => {
                let _ = writeln!(
                    page,
                    "<td class=\"failed\">failed in {}<br>{}</td><td><a href=\"{}/log.txt\">log</a></td></tr>",
                    html(&f.stage),
                    html(&f.line),
                    html(&r.name)
                );
            }
        }
    }
    page.push_str("</table>\n");
    write_atomic(out, "index.html", &page)
}
