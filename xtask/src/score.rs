//! `cargo xtask score`: rig the dev rigs and score them with `../shared/tools/score_rig.py`.
//!
//! Three tables, each row one `.dae` scored by the shared scorer (RigNet's metrics):
//! - `skin`: the ground-truth skeleton (`skinweights --skeleton *_gt.json` on the bind-pose
//!   mesh), so skin quality is measured apart from skeleton quality;
//! - `full`: the whole pipeline with `--joints` = the ground truth's joint count, scored
//!   against the ground truth (skeleton and skin);
//! - `default`: the whole pipeline with the default skeleton (its own joint count), scored
//!   against the ground truth — what a user gets without `--joints`; for a rig whose ground
//!   truth lacks parts ours has ([`GT_LACKS`]: the elephant's ears and trunk), a second row
//!   scores our skeleton without them;
//! - `nogt`: the whole pipeline on every dev mesh, no-ground-truth metrics.
//!
//! Every table has a row per skinning method: `--method M` (repeatable) picks them, by
//! default bone heat and the paper's geodesic weights. Extra arguments go to `skinweights`
//! (e.g. `--heat-strength 2`, `--distance-to joints --falloff 4`); `--skeletonize ARG`
//! hands one argument to `skeletonize` instead.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::{build_release, root, run_ok, STAGES_AND_INSPECT};

/// (rig folder, bind mesh, ground truth, has weights)
const RIGS: [(&str, &str, &str, bool); 6] = [
    ("webxr_hand_left", "webxr_hand_left_bind.obj", "webxr_hand_left_gt.json", true),
    ("elephant", "elephant_bind.obj", "elephant_gt.json", true),
    ("arm", "arm_bind.obj", "arm_gt.json", true),
    ("test_animation", "test_animation_bind.obj", "test_animation_gt.json", false),
    ("riggedsimple", "riggedsimple_bind.obj", "riggedsimple_gt.json", true),
    ("simpleskin", "simpleskin_bind.obj", "simpleskin_gt.json", true),
];

/// Rigs whose ground truth has no joints where ours has branches: each rig's named joint
/// whose generic-named branches (and everything below them) are left out of a second row
/// (the elephant's ground truth has no ears and no trunk: ours hang from `Head`).
const GT_LACKS: [(&str, &str, &str); 1] = [("elephant", "Head", "ears and trunk")];

struct Ctx {
    bin: PathBuf,
    python: String,
    scorer: PathBuf,
    tmp: PathBuf,
    skin_args: Vec<String>,
    skel_args: Vec<String>,
    methods: Vec<String>,
}

impl Ctx {
    fn stage(&self, name: &str, input: &Path, out: &Path, args: &[String]) -> Result<(), String> {
        run_ok(
            Command::new(self.bin.join(name)).arg(input).arg("-q").arg("-o").arg(out).args(args),
            name,
        )
    }

    /// The whole pipeline (or, with `skeleton`, mesh-graph + skinweights --skeleton) → .dae.
    fn rig(
        &self,
        mesh: &Path,
        tag: &str,
        method: &str,
        joints: Option<usize>,
        skeleton: Option<&Path>,
    ) -> Result<PathBuf, String> {
        let t = |ext: &str| self.tmp.join(format!("{tag}.{ext}"));
        self.stage("mesh-graph", mesh, &t("graph"), &[])?;
        let mut skin_args = vec!["--method".to_string(), method.to_string()];
        skin_args.extend(self.skin_args.iter().cloned());
        let skin_input = match skeleton {
            Some(s) => {
                skin_args.push("--skeleton".into());
                skin_args.push(s.display().to_string());
                t("graph")
            }
            None => {
                self.stage("contract", &t("graph"), &t("contracted"), &[])?;
                let mut j: Vec<String> =
                    joints.map_or(Vec::new(), |n| vec!["--joints".into(), n.to_string()]);
                j.extend(self.skel_args.iter().cloned());
                self.stage("skeletonize", &t("contracted"), &t("skeleton"), &j)?;
                t("skeleton")
            }
        };
        self.stage("skinweights", &skin_input, &t("rig"), &skin_args)?;
        self.stage("collada-write", &t("rig"), &t("dae"), &[])?;
        Ok(t("dae"))
    }

    /// Writes the skeleton frame's joints as a skeleton-only `skel-gt-v1` file on `mesh`
    /// (the scorer reads it as a rig), without the generic-named branches off the joint
    /// named `under` and everything below them; returns how many joints it kept.
    fn prune(
        &self,
        skeleton: &Path,
        under: &str,
        mesh: &Path,
        out: &Path,
    ) -> Result<usize, String> {
        let dump = Command::new(self.bin.join("rig-inspect"))
            .arg(skeleton)
            .arg("--json")
            .stderr(Stdio::inherit())
            .output()
            .map_err(|e| format!("cannot start rig-inspect: {e}"))?;
        if !dump.status.success() {
            return Err(format!("rig-inspect --json {} failed", skeleton.display()));
        }
        let frame: serde_json::Value =
            serde_json::from_slice(&dump.stdout).map_err(|e| format!("rig-inspect: {e}"))?;
        let joints = frame["joints"].as_array().ok_or("rig-inspect: no joints")?;
        let name = |j: usize| joints[j]["name"].as_str().unwrap_or("");
        let parent = |j: usize| joints[j]["parent"].as_u64().map(|p| p as usize);
        // A joint goes when its walk up through generic names ends at `under`.
        let goes = |mut j: usize| loop {
            if !name(j).starts_with("joint_") {
                return false;
            }
            match parent(j) {
                Some(p) if name(p) == under => return true,
                Some(p) if p < joints.len() => j = p,
                _ => return false,
            }
        };
        let kept: Vec<usize> = (0..joints.len()).filter(|&j| !goes(j)).collect();
        // Each kept joint's nearest kept ancestor.
        let up = |j: usize| {
            let mut p = parent(j);
            while let Some(q) = p.filter(|&q| q < joints.len()) {
                match kept.iter().position(|&k| k == q) {
                    Some(i) => return Some(i),
                    None => p = parent(q),
                }
            }
            None
        };
        let out_joints: Vec<serde_json::Value> = kept
            .iter()
            .map(|&j| {
                serde_json::json!({
                    "name": name(j),
                    "parent": up(j).map_or(-1, |i| i as i64),
                    "position": joints[j]["position"],
                })
            })
            .collect();
        let doc = serde_json::json!({
            "format": "skel-gt-v1",
            "mesh_file": mesh.display().to_string(),
            "joints": out_joints,
        });
        std::fs::write(out, doc.to_string()).map_err(|e| format!("{}: {e}", out.display()))?;
        Ok(kept.len())
    }

    /// Scorer JSON for `pred` (against `gt`, or `--nogt`).
    fn score(
        &self,
        gt: Option<&Path>,
        pred: &Path,
        tag: &str,
    ) -> Result<serde_json::Value, String> {
        let json = self.tmp.join(format!("{tag}.score.json"));
        let mut cmd = Command::new(&self.python);
        cmd.arg(&self.scorer);
        match gt {
            Some(g) => cmd.arg(g).arg(pred).arg("--skip-nogt"),
            None => cmd.arg("--nogt").arg(pred),
        };
        cmd.arg("--json").arg(&json).arg("--quiet").stdout(Stdio::null());
        run_ok(&mut cmd, "score_rig.py")?;
        let text = std::fs::read_to_string(&json).map_err(|e| e.to_string())?;
        // Python's json writes NaN and Infinity, which JSON does not have.
        let text =
            text.replace("-Infinity", "null").replace("Infinity", "null").replace("NaN", "null");
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", json.display()))
    }
}

fn num(v: &serde_json::Value, path: &[&str]) -> String {
    let mut cur = v;
    for p in path {
        match cur.get(p) {
            Some(x) => cur = x,
            None => return "-".into(),
        }
    }
    match cur.as_f64() {
        Some(x) if x.fract() == 0.0 && x.abs() < 1e9 => format!("{x}"),
        // Deformation errors are a few thousandths: keep a fourth digit there.
        Some(x) if x.abs() < 0.01 => format!("{x:.4}"),
        Some(x) => format!("{x:.3}"),
        None => match cur.as_bool() {
            Some(b) => b.to_string(),
            None => "-".into(),
        },
    }
}

fn gt_joint_count(gt: &Path) -> Result<usize, String> {
    let text = std::fs::read_to_string(gt).map_err(|e| format!("{}: {e}", gt.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    v.get("joints").and_then(|j| j.as_array()).map(Vec::len).ok_or("no joints".into())
}

pub fn run(args: &[String]) -> Result<(), String> {
    const TABLES: [&str; 4] = ["skin", "full", "default", "nogt"];
    let mut tables = TABLES.to_vec();
    let mut skin_args = Vec::new();
    let mut skel_args = Vec::new();
    let mut methods = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--method" => {
                let m = it.next().filter(|m| ["heat", "geodesic"].contains(&m.as_str()));
                methods.push(m.ok_or("--method needs heat or geodesic")?.clone());
            }
            "--skeletonize" => {
                skel_args.push(it.next().ok_or("--skeletonize needs an argument")?.clone());
            }
            "--only" => {
                let t = it.next().filter(|t| TABLES.contains(&t.as_str()));
                let t = t.ok_or("--only needs skin, full, default or nogt")?;
                tables.retain(|x| x == t);
            }
            _ => skin_args.push(a.clone()),
        }
    }
    let shared = root().join("../shared");
    let installer = shared.join("tools/install-scorer.sh");
    let out = Command::new("bash")
        .arg(&installer)
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("{}: {e}", installer.display()))?;
    if !out.status.success() {
        return Err(format!("{} failed", installer.display()));
    }
    let python =
        String::from_utf8_lossy(&out.stdout).trim().lines().last().unwrap_or("").to_string();
    let bin = build_release(&STAGES_AND_INSPECT)?;
    let tmp = std::env::temp_dir().join(format!("meshrig-score-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| e.to_string())?;
    if methods.is_empty() {
        methods = vec!["heat".into(), "geodesic".into()];
    }
    let ctx = Ctx {
        bin,
        python,
        scorer: shared.join("tools/score_rig.py"),
        tmp,
        skin_args,
        skel_args,
        methods,
    };
    let result = tables_run(&ctx, &tables, &shared.join("data"));
    let _ = std::fs::remove_dir_all(&ctx.tmp);
    result
}

/// The whole pipeline scored against each dev rig's ground truth: with `--joints` = the
/// ground truth's count (`exact`), or with the default skeleton (counts differ; the table
/// says both).
fn gt_table(ctx: &Ctx, data: &Path, exact: bool) -> Result<(), String> {
    match exact {
        true => println!("\n### whole pipeline, `--joints` = the ground truth's count\n"),
        false => println!("\n### whole pipeline, default skeleton, against the ground truth\n"),
    }
    println!("| rig | method | joints | cd_j2j | cd_j2b | cd_b2b | iou | skin precision | recall | avg_l1 | retarget_avg |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let tag = if exact { "full" } else { "default" };
    for (dir, mesh, gt, weighted) in RIGS {
        for method in &ctx.methods {
            let d = data.join("rigged").join(dir);
            let n = gt_joint_count(&d.join(gt))?;
            let dae = match ctx.rig(
                &d.join(mesh),
                &format!("{dir}-{tag}"),
                method,
                exact.then_some(n),
                None,
            ) {
                Ok(p) => p,
                Err(e) => {
                    println!("| {dir} | {method} | {n} | {e} | | | | | | | |");
                    continue;
                }
            };
            let s = ctx.score(Some(&d.join(gt)), &dae, &format!("{dir}-{tag}"))?;
            let k = |m: &str| num(&s, &["skeleton", m]);
            let w = |m: &str| if weighted { num(&s, &["skinning", m]) } else { "-".into() };
            let joints = match exact {
                true => n.to_string(),
                false => format!("{} / {n}", k("n_joints_pred")),
            };
            println!(
                "| {dir} | {method} | {joints} | {} | {} | {} | {} | {} | {} | {} | {} |",
                k("cd_j2j"),
                k("cd_j2b"),
                k("cd_b2b"),
                k("iou"),
                w("precision"),
                w("recall"),
                w("avg_l1"),
                w("retarget_avg")
            );
            let lacks = GT_LACKS.iter().find(|l| l.0 == dir).filter(|_| !exact);
            if let Some(&(_, under, what)) = lacks {
                let skeleton = ctx.tmp.join(format!("{dir}-{tag}.skeleton"));
                let pruned = ctx.tmp.join(format!("{dir}-{tag}-pruned.json"));
                let kept = ctx.prune(&skeleton, under, &d.join(mesh), &pruned)?;
                let s = ctx.score(Some(&d.join(gt)), &pruned, &format!("{dir}-{tag}-pruned"))?;
                let k = |m: &str| num(&s, &["skeleton", m]);
                println!(
                    "| {dir} without the {what} | {method} | {kept} / {n} | {} | {} | {} | {} | - | - | - | - |",
                    k("cd_j2j"),
                    k("cd_j2b"),
                    k("cd_b2b"),
                    k("iou"),
                );
            }
        }
    }
    Ok(())
}

fn tables_run(ctx: &Ctx, tables: &[&str], data: &Path) -> Result<(), String> {
    eprintln!("xtask: skinweights {}", ctx.skin_args.join(" "));

    if tables.contains(&"skin") {
        println!("\n### skin weights on the ground-truth skeleton\n");
        println!("| rig | method | joints | precision | recall | avg_l1 | retarget_avg | retarget_max | bestfit_avg |");
        println!("|---|---|---:|---:|---:|---:|---:|---:|---:|");
        for (dir, mesh, gt, weighted) in RIGS {
            if !weighted {
                continue;
            }
            for method in &ctx.methods {
                let d = data.join("rigged").join(dir);
                let dae = ctx.rig(
                    &d.join(mesh),
                    &format!("{dir}-skin"),
                    method,
                    None,
                    Some(&d.join(gt)),
                )?;
                let s = ctx.score(Some(&d.join(gt)), &dae, &format!("{dir}-skin"))?;
                let k = |m: &str| num(&s, &["skinning", m]);
                println!(
                    "| {dir} | {method} | {} | {} | {} | {} | {} | {} | {} |",
                    num(&s, &["skeleton", "n_joints_gt"]),
                    k("precision"),
                    k("recall"),
                    k("avg_l1"),
                    k("retarget_avg"),
                    k("retarget_max"),
                    k("bestfit_avg")
                );
            }
        }
    }
    for (table, exact) in [("full", true), ("default", false)] {
        if tables.contains(&table) {
            gt_table(ctx, data, exact)?;
        }
    }
    if tables.contains(&"nogt") {
        println!("\n### whole pipeline, no ground truth\n");
        println!("| mesh | method | joints | outside | centredness | far_weight_mass | dominant far | islands | max infl | weight sum err | single tree |");
        println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
        for m in test_data::dev_meshes() {
            for method in &ctx.methods {
                let name = m.file_name().unwrap_or_default().to_string_lossy().to_string();
                let dae = ctx.rig(&m, &format!("{name}-nogt"), method, None, None)?;
                let s = ctx.score(None, &dae, &format!("{name}-nogt"))?;
                let g = |k: &str| {
                    let v = s.get("nogt").unwrap_or(&s);
                    num(v, &[k])
                };
                println!(
                    "| {name} | {method} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    num(&s, &["n_joints"]),
                    g("frac_joints_outside_mesh"),
                    g("centredness_asymmetry"),
                    g("far_weight_mass"),
                    g("frac_dominant_geodesically_far"),
                    g("joints_with_weight_islands"),
                    g("max_influences"),
                    g("weight_sum_err_max"),
                    g("skeleton_is_single_tree")
                );
            }
        }
    }
    Ok(())
}
