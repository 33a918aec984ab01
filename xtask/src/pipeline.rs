//! `cargo xtask pipeline`: every existing stage, in order, on one mesh.
//!
//! Without `--keep` the stages are connected by OS pipes, exactly as a user's shell would;
//! with `--keep DIR` each stage writes its frame into DIR, with a picture of it
//! (`rig-inspect --png`), and the next one reads it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use crate::{build_release, existing_stages, root};

struct Args {
    mesh: PathBuf,
    out: Option<PathBuf>,
    keep: Option<PathBuf>,
}

fn parse(args: &[String]) -> Result<Args, String> {
    let mut mesh = None;
    let mut out = None;
    let mut keep = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-o" | "--output" => out = Some(PathBuf::from(it.next().ok_or("-o needs a path")?)),
            "--keep" => keep = Some(PathBuf::from(it.next().ok_or("--keep needs a directory")?)),
            s if s.starts_with('-') => return Err(format!("unknown option `{s}`")),
            s if mesh.is_none() => mesh = Some(PathBuf::from(s)),
            s => return Err(format!("unexpected argument `{s}`")),
        }
    }
    let mesh = mesh.unwrap_or_else(|| root().join("fixtures/cat_lowres.obj"));
    Ok(Args { mesh, out, keep })
}

/// File extension of what a stage writes.
fn extension(stage: &str) -> &'static str {
    match stage {
        "mesh-graph" => "graph",
        "contract" => "contracted",
        "skeletonize" => "skeleton",
        "skinweights" => "rig",
        "collada-write" => "dae",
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
    let stages = existing_stages();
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
        Some(dir) => run_kept(&bin, &stages, &a.mesh, &out, dir, &stem)?,
        None => run_piped(&bin, &stages, &a.mesh, &out)?,
    }
    eprintln!("xtask: wrote {}", out.display());
    if last != "collada-write" {
        let st =
            Command::new(bin.join("rig-inspect")).arg(&out).status().map_err(|e| e.to_string())?;
        if !st.success() {
            return Err("rig-inspect failed on the result".into());
        }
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
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut input = mesh.to_path_buf();
    for (i, stage) in stages.iter().enumerate() {
        let target = dir.join(format!("{stem}.{}", extension(stage)));
        let st = Command::new(bin.join(stage))
            .arg(&input)
            .arg("-o")
            .arg(&target)
            .status()
            .map_err(|e| format!("cannot start `{stage}`: {e}"))?;
        if !st.success() {
            return Err(format!("stage `{stage}` failed ({st}); its message is above"));
        }
        if i + 1 == stages.len() {
            std::fs::copy(&target, out).map_err(|e| format!("{}: {e}", out.display()))?;
        }
        if *stage != "collada-write" {
            let png = dir.join(format!("{stem}.{}.png", extension(stage)));
            let st = Command::new(bin.join("rig-inspect"))
                .arg(&target)
                .arg("--png")
                .arg(&png)
                .status()
                .map_err(|e| format!("cannot start rig-inspect: {e}"))?;
            if !st.success() {
                return Err(format!("rig-inspect --png failed on {}", target.display()));
            }
        }
        input = target;
    }
    eprintln!("xtask: kept every stage's output in {}", dir.display());
    Ok(())
}

fn run_piped(bin: &Path, stages: &[&str], mesh: &Path, out: &Path) -> Result<(), String> {
    let mut children: Vec<(&str, Child)> = Vec::new();
    let mut prev: Option<std::process::ChildStdout> = None;
    for (i, stage) in stages.iter().enumerate() {
        let mut cmd = Command::new(bin.join(stage));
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
