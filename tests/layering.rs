//! ARCHITECTURE.md's layering: a folder of `src/` uses only the folders before it in
//! robot → sim → control → scaling → methods → run → study → report → front (doc comments may point anywhere).

use std::path::Path;

const ORDER: [&str; 9] = [
    "robot", "sim", "control", "scaling", "methods", "run", "study", "report", "front",
];

fn rank(module: &str) -> Option<usize> {
    ORDER.iter().position(|m| *m == module)
}

fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn imports_only_point_down_the_layers() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let mut wrong = Vec::new();
    for f in &all {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let own = first.trim_end_matches(".rs");
        let Some(own_rank) = rank(own) else { continue };
        let text = std::fs::read_to_string(f).unwrap();
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for (at, _) in code.match_indices("crate::") {
                let used: String = code[at + 7..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if rank(&used).is_some_and(|r| r > own_rank) {
                    wrong.push(format!("{}:{}: {own} uses {used}", rel.display(), i + 1));
                }
            }
            if let Some(rest) = code.trim_start().strip_prefix("use super::super::") {
                wrong.push(format!(
                    "{}:{}: use super::super::{rest}",
                    rel.display(),
                    i + 1
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the layering:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_robot_algorithms_do_not_form_a_circle_with_the_workspace() {
    let data = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("src/robot/algorithms/faer_cholesky.rs"),
    )
    .unwrap();
    assert!(
        !data.contains("robot::data"),
        "faer_cholesky.rs must not use Data"
    );
}
