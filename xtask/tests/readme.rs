//! The README's options table names only options the binaries have: every `-x`/`--name`
//! in a row is in that stage's `--help` (for "every stage", in each stage's).

use std::path::{Path, PathBuf};
use std::process::Command;

const STAGES: [&str; 6] =
    ["mesh-graph", "contract", "skeletonize", "skinweights", "collada-write", "gltf-write"];

fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().to_path_buf()
}

fn help(bin: &str) -> String {
    let path = bin_dir().join(bin);
    assert!(path.is_file(), "{} is missing: build the workspace first", path.display());
    let o = Command::new(&path).arg("--help").output().unwrap();
    assert!(o.status.success(), "{bin} --help");
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn every_option_in_the_readme_table_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let table = readme.split("## Options").nth(1).expect("an Options section");
    let table = &table[..table.find("\n## ").unwrap()];
    let mut checked = 0;
    for row in table.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| stage")) {
        let cells: Vec<&str> = row.split(" | ").collect();
        let stage = cells[0].trim_start_matches("| ").trim();
        let bins: Vec<&str> = match stage {
            "every stage" => STAGES.to_vec(),
            s => vec![s],
        };
        // The flags: each backticked span's first word, and the words after commas.
        let flags: Vec<&str> = cells[1]
            .split('`')
            .skip(1)
            .step_by(2)
            .filter_map(|span| span.split_whitespace().next())
            .filter(|w| w.starts_with('-'))
            .collect();
        assert!(!flags.is_empty(), "{row}");
        for bin in bins {
            let text = help(bin);
            for flag in &flags {
                let found = text
                    .split(|c: char| c.is_whitespace() || c == ',' || c == '[' || c == '=')
                    .any(|w| w == *flag);
                assert!(found, "README: `{bin} {flag}` is not in `{bin} --help`");
                checked += 1;
            }
        }
    }
    assert!(checked >= 30, "{checked} options checked");
}
