//! `cargo xtask pipeline`: every existing stage, in order, on one mesh.
//!
//! The writer follows OUT's extension: `.glb`/`.gltf` → `gltf-write`, anything else →
//! `collada-write`.
//!
//! Without `--keep` the stages are connected by OS pipes, exactly as a user's shell would;
//! with `--keep DIR` each stage writes its frame into DIR, with a picture of it
//! (`rig-inspect --png`), and the next one reads it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use crate::{build_release, existing_stages, root, run_ok, USAGE_ERROR};

struct Args {
    mesh: PathBuf,
    out: Option<PathBuf>,
    keep: Option<PathBuf>,
    /// Extra arguments per stage.
    extra: Vec<(&'static str, String)>,
}

/// Extra arguments of `stage` in `extra`.
fn extra_for<'a>(extra: &'a [(&'static str, String)], stage: &str) -> Vec<&'a str> {
    extra.iter().filter(|(s, _)| *s == stage).map(|(_, a)| a.as_str()).collect()
}

/// Pipeline options handed on to a stage: (our flag, stage, its flag, what the value is —
/// `None` for a switch). `writer` stands for whichever writer runs last.
const FORWARDED: [(&str, &str, &str, Option<&str>); 10] = [
    ("--joints", "skeletonize", "--joints", Some("a joint count")),
    ("--skeleton-kind", "skeletonize", "--skeleton-kind", Some("auto, biped, quadruped or none")),
    ("--names", "skeletonize", "--names", Some("mixamo, unity or blender")),
    ("--skeleton", "skinweights", "--skeleton", Some("a skeleton file")),
    ("--method", "skinweights", "--method", Some("heat or geodesic")),
    ("--heat-strength", "skinweights", "--heat-strength", Some("a number")),
    ("--distance-to", "skinweights", "--distance-to", Some("joints or bones")),
    ("--demo-animation", "writer", "--demo-animation", None),
    ("--collada-version", "collada-write", "--version", Some("a COLLADA version")),
    ("--up-axis", "writer", "--up-axis", Some("x, y or z")),
];

fn parse(args: &[String]) -> Result<Args, String> {
    let mut mesh = None;
    let mut out = None;
    let mut keep = None;
    let mut extra = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value =
            |what: &str| it.next().cloned().ok_or(format!("{USAGE_ERROR}{a} needs {what}"));
        if let Some(&(_, stage, to, what)) = FORWARDED.iter().find(|f| f.0 == a) {
            extra.push((stage, to.to_string()));
            if let Some(what) = what {
                extra.push((stage, value(what)?));
            } else if a == "--demo-animation" {
                // An optional clip name.
                if let Some(clip) =
                    it.clone().next().filter(|c| ["bend", "walk"].contains(&c.as_str()))
                {
                    extra.push((stage, clip.clone()));
                    it.next();
                }
            }
            continue;
        }
        match a.as_str() {
            "-o" | "--output" => out = Some(PathBuf::from(value("a path")?)),
            "--keep" => keep = Some(PathBuf::from(value("a directory")?)),
            s if s.starts_with('-') => return Err(format!("{USAGE_ERROR}unknown option `{s}`")),
            s if mesh.is_none() => mesh = Some(PathBuf::from(s)),
            s => return Err(format!("{USAGE_ERROR}unexpected argument `{s}`")),
        }
    }
    let mesh = mesh.unwrap_or_else(|| root().join("fixtures/cat_lowres.obj"));
    Ok(Args { mesh, out, keep, extra })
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

pub fn run(args: &[String]) -> Result<(), String> {
    let a = parse(args)?;
    if !a.mesh.is_file() {
        return Err(format!("{}: no such file", a.mesh.display()));
    }
    let glb = a
        .out
        .as_deref()
        .and_then(|o| o.extension())
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"));
    let writer = if glb { "gltf-write" } else { "collada-write" };
    let mut stages = existing_stages();
    if glb {
        if a.extra.iter().any(|(s, _)| *s == "collada-write") {
            return Err("--collada-version is for .dae output".into());
        }
        for s in &mut stages {
            if *s == "collada-write" {
                *s = "gltf-write";
            }
        }
    }
    let extra: Vec<(&'static str, String)> = a
        .extra
        .iter()
        .map(|(s, v)| (if *s == "writer" { writer } else { *s }, v.clone()))
        .collect();
    let mut packages = stages.clone();
    packages.push("rig-inspect");
    let bin = build_release(&packages)?;
    let stem = mesh_stem(&a.mesh);
    let last = *stages.last().ok_or("no stage crates found")?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| root().join("out").join(format!("{stem}.{}", extension(last))));
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
    }
    eprintln!("xtask: {} on {}", stages.join(" | "), a.mesh.display());
    match &a.keep {
        Some(dir) => run_kept(&bin, &stages, &a.mesh, &out, dir, &stem, &extra)?,
        None => run_piped(&bin, &stages, &a.mesh, &out, &extra)?,
    }
    eprintln!("xtask: wrote {}", out.display());
    if last != writer {
        run_ok(Command::new(bin.join("rig-inspect")).arg(&out), "rig-inspect on the result")?;
    }
    Ok(())
}

fn run_kept(
    bin: &Path,
    stages: &[&str],
    mesh: &Path,
    out: &Path,
    dir: &Path,
    stem: &str,
    extra: &[(&'static str, String)],
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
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
        run_ok(
            Command::new(bin.join(stage))
                .arg(&input)
                .arg("-o")
                .arg(&target)
                .args(extra_for(extra, stage)),
            &format!("stage `{stage}`"),
        )?;
        if last && !writer {
            std::fs::copy(&target, out).map_err(|e| format!("{}: {e}", out.display()))?;
        }
        if !writer {
            let png = dir.join(format!("{stem}.{}.png", extension(stage)));
            let mut pictures = vec![(png, Vec::new())];
            if *stage == "skinweights" {
                let posed = dir.join(format!("{stem}.rig.posed.png"));
                pictures.push((posed, vec!["--pose"]));
            }
            for (png, args) in pictures {
                run_ok(
                    Command::new(bin.join("rig-inspect"))
                        .arg(&target)
                        .arg("--png")
                        .arg(&png)
                        .args(args),
                    &format!("rig-inspect --png on {}", target.display()),
                )?;
            }
        }
        input = target;
    }
    eprintln!("xtask: kept every stage's output in {}", dir.display());
    Ok(())
}

fn run_piped(
    bin: &Path,
    stages: &[&str],
    mesh: &Path,
    out: &Path,
    extra: &[(&'static str, String)],
) -> Result<(), String> {
    let mut children: Vec<(&str, Child)> = Vec::new();
    let mut prev: Option<std::process::ChildStdout> = None;
    for (i, stage) in stages.iter().enumerate() {
        let mut cmd = Command::new(bin.join(stage));
        cmd.args(extra_for(extra, stage));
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
