//! Helpers shared by the integration tests.
#![allow(dead_code, unused_imports)]

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use rig_ir::MeshGraph;

pub use test_data::{root as workspace_root, shared_data};

pub fn fixtures() -> PathBuf {
    workspace_root().join("fixtures")
}

/// Rows of a tab-separated file with a header line, as (header, rows).
pub fn read_tsv(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split('\t').map(str::to_string).collect();
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| header.iter().cloned().zip(l.split('\t').map(str::to_string)).collect())
        .collect()
}

pub fn load_graph(path: &Path) -> MeshGraph {
    let source =
        mesh_io::load_path(path, None).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    mesh_graph::run(source, &mesh_graph::Options::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Components of the graph E, by BFS (independent of the union-find in the stage).
pub fn graph_components(g: &MeshGraph) -> Vec<u32> {
    let n = g.welded.positions.len();
    let mut adj = vec![Vec::new(); n];
    for e in &g.edges {
        adj[e.a as usize].push(e.b);
        adj[e.b as usize].push(e.a);
    }
    let mut label = vec![u32::MAX; n];
    let mut next = 0;
    for s in 0..n {
        if label[s] != u32::MAX {
            continue;
        }
        label[s] = next;
        let mut q = VecDeque::from([s as u32]);
        while let Some(v) = q.pop_front() {
            for &w in &adj[v as usize] {
                if label[w as usize] == u32::MAX {
                    label[w as usize] = next;
                    q.push_back(w);
                }
            }
        }
        next += 1;
    }
    label
}

pub fn component_count(g: &MeshGraph) -> u32 {
    graph_components(g).iter().max().map_or(0, |m| m + 1)
}
