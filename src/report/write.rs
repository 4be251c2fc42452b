//! Writing results: `metrics.json` (sorted keys, fixed formatting) and per-case CSV traces, through a temporary
//! directory renamed into place so that a failed run never leaves a half-written report.

use crate::run::CaseResult;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// `{case_id: {metric: value}}` with sorted keys and values in `{:.9e}`-free fixed formatting (shortest
/// round-trip representation, NaN as null).
pub fn metrics_json(cases: &[CaseResult]) -> String {
    let mut map: BTreeMap<&str, &BTreeMap<String, f64>> = BTreeMap::new();
    for c in cases {
        map.insert(&c.id, &c.metrics);
    }
    let mut s = String::from("{\n");
    for (i, (id, m)) in map.iter().enumerate() {
        s.push_str(&format!("  {}: {{\n", serde_json::to_string(id).unwrap()));
        for (j, (k, v)) in m.iter().enumerate() {
            let val = if v.is_finite() {
                format!("{v:?}")
            } else {
                "null".into()
            };
            s.push_str(&format!(
                "    {}: {}{}\n",
                serde_json::to_string(k).unwrap(),
                val,
                if j + 1 < m.len() { "," } else { "" }
            ));
        }
        s.push_str(&format!(
            "  }}{}\n",
            if i + 1 < map.len() { "," } else { "" }
        ));
    }
    s.push_str("}\n");
    s
}

/// An advisory lock on an output directory (or, while it does not exist yet, on its nearest existing ancestor),
/// held by a run from before its first simulation until its output is in place.
pub struct OutputLock {
    _file: std::fs::File,
}

/// The directory a run writes into: `out` itself, or the directory a symbolic link `out` points to (the link is
/// kept and its target written, never replaced by a directory of its own).
pub fn resolve_output(out: &Path) -> Result<PathBuf, String> {
    let shown = out.display();
    match std::fs::symlink_metadata(out) {
        Ok(m) if m.file_type().is_symlink() => {
            let target = std::fs::canonicalize(out).map_err(|e| {
                format!("--out {shown}: a symbolic link that does not resolve ({e}): allowed: a link to a directory")
            })?;
            if !target.is_dir() {
                return Err(format!(
                    "--out {shown}: a symbolic link to `{}`, which is not a directory: allowed: a link to a directory",
                    target.display()
                ));
            }
            Ok(target)
        }
        _ => Ok(out.to_path_buf()),
    }
}

/// The first entry under `dir` (symbolic links not followed) that is neither a regular file, a directory nor a
/// symbolic link: a FIFO, socket or device, which a run could not carry over without blocking or reading forever.
fn special_entry(dir: &Path, depth: usize) -> std::io::Result<Option<(PathBuf, &'static str)>> {
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let t = e.file_type()?;
        if t.is_dir() && depth < 8 {
            if let Some(found) = special_entry(&e.path(), depth + 1)? {
                return Ok(Some(found));
            }
        } else if !(t.is_file() || t.is_dir() || t.is_symlink()) {
            return Ok(Some((e.path(), crate::files::kind(&t))));
        }
    }
    Ok(None)
}

/// Whether process `pid` is alive (Linux: `/proc/<pid>`; elsewhere every pid counts as alive).
fn alive(pid: u32) -> bool {
    !Path::new("/proc/self").exists() || Path::new(&format!("/proc/{pid}")).exists()
}

/// Remove the staging (`.tmp-<name>-<pid>`) and retired (`.old-<name>-<pid>`) directories of `out` that a run
/// killed before it could clean up left behind (their process is gone).
fn remove_abandoned_staging(parent: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(file) = file.to_str() else { continue };
        let pid = [".tmp-", ".old-"]
            .iter()
            .filter_map(|p| file.strip_prefix(p))
            .filter_map(|rest| rest.strip_prefix(name)?.strip_prefix('-'))
            .find_map(|pid| pid.parse::<u32>().ok());
        if let Some(pid) = pid {
            if pid != std::process::id() && !alive(pid) {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    }
}

/// Check that `out` can become the output directory and lock it: it is a directory (or a link to one) or does
/// not exist, it holds no FIFO, socket or device, its nearest existing ancestor is a writable directory, and no
/// other tsbench run holds the lock. Nothing is left behind by the check.
pub fn claim_output(out: &Path) -> Result<OutputLock, String> {
    let shown = out.display();
    let resolved = resolve_output(out)?;
    let out = resolved.as_path();
    if out.exists() && !out.is_dir() {
        return Err(format!(
            "--out {shown}: exists and is not a directory: allowed: a directory or a path that does not exist"
        ));
    }
    if std::fs::symlink_metadata(out).is_ok() && std::fs::metadata(out).is_err() {
        return Err(format!(
            "--out {shown}: cannot be resolved (a symbolic link loop?): allowed: a directory or a path that does not exist"
        ));
    }
    if out.is_dir() {
        let found = special_entry(out, 0)
            .map_err(|e| format!("--out {shown}: cannot read the directory: {e}"))?;
        if let Some((path, kind)) = found {
            return Err(format!(
                "--out {shown}: holds `{}`, {kind}: allowed: regular files, directories and symbolic links only",
                path.display()
            ));
        }
    }
    let mut ancestor = out;
    while !ancestor.exists() {
        ancestor = match ancestor.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
    }
    if !ancestor.is_dir() {
        return Err(format!(
            "--out {shown}: `{}` is not a directory",
            ancestor.display()
        ));
    }
    let probe = ancestor.join(format!(".tsbench-probe-{}", std::process::id()));
    std::fs::create_dir(&probe)
        .and_then(|_| std::fs::remove_dir(&probe))
        .map_err(|e| {
            format!(
                "--out {shown}: `{}` is not writable: {e}",
                ancestor.display()
            )
        })?;
    let target = if out.is_dir() { out } else { ancestor };
    let file = std::fs::File::open(target)
        .map_err(|e| format!("--out {shown}: cannot open `{}`: {e}", target.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(OutputLock { _file: file }),
        Err(std::fs::TryLockError::WouldBlock) => Err(format!(
            "--out {shown}: another tsbench run is writing there (lock on `{}`); wait for it to finish",
            target.display()
        )),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(format!("--out {shown}: cannot lock `{}`: {e}", target.display()))
        }
    }
}

/// Removes a staging directory unless the run got as far as moving it into place.
struct Staging<'a> {
    dir: &'a Path,
    armed: bool,
}

impl Drop for Staging<'_> {
    fn drop(&mut self) {
        if self.armed {
            let _ = std::fs::remove_dir_all(self.dir);
        }
    }
}

/// Copy `from` to `to` without following symbolic links (a link is copied as a link).
fn copy_recursive(from: &Path, to: &Path) -> std::io::Result<()> {
    let t = std::fs::symlink_metadata(from)?.file_type();
    if t.is_symlink() {
        copy_link(from, to)
    } else if t.is_dir() {
        std::fs::create_dir_all(to)?;
        for e in std::fs::read_dir(from)? {
            let e = e?;
            copy_recursive(&e.path(), &to.join(e.file_name()))?;
        }
        Ok(())
    } else if t.is_file() {
        std::fs::copy(from, to).map(|_| ())
    } else {
        Err(std::io::Error::other(format!(
            "`{}` is {}: allowed: regular files, directories and symbolic links",
            from.display(),
            crate::files::kind(&t)
        )))
    }
}

#[cfg(unix)]
fn copy_link(from: &Path, to: &Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(std::fs::read_link(from)?, to)
}

#[cfg(not(unix))]
fn copy_link(from: &Path, to: &Path) -> std::io::Result<()> {
    std::fs::copy(from, to).map(|_| ())
}

/// The list of the entries a run wrote into its output directory (one name a line), kept there so that the next
/// run replaces exactly those and carries every other file over.
pub const OWN_FILES: &str = ".tsbench-files";

/// The entries of `dir` that a previous run wrote (its [`OWN_FILES`]), or None when it did not say.
fn own_files(dir: &Path) -> Option<std::collections::BTreeSet<String>> {
    let text = crate::files::read_bounded(&dir.join(OWN_FILES), 1 << 20, "the file list").ok()?;
    Some(text.lines().map(str::to_owned).collect())
}

/// The folder of an output directory where a failed run keeps the partial trace of the case that failed; the
/// next successful run drops it.
pub const FAILED_DIR: &str = "failed";

/// Write `metrics.json`, `traces/<case>.csv` and whatever `extra` puts into the directory it is given, into
/// `out` (the directory a symbolic link `out` points to). Everything is staged in a sibling directory, together
/// with the files of `out` that no earlier run wrote (a user's own files; what an earlier run wrote and this one
/// does not is dropped, so the directory holds exactly one study's output), and the staged directory replaces
/// `out` in one rename; the previous `out` is kept until that rename succeeded and restored if it fails. A
/// failure at any point leaves `out` complete and removes the staging.
pub fn write_run(
    out: &Path,
    cases: &[CaseResult],
    joint_names: impl Fn(&CaseResult) -> Vec<String> + Sync,
    traces: bool,
    extra: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let resolved = resolve_output(out)?;
    let io = |e: std::io::Error| format!("{}: {e}", out.display());
    let out = resolved.as_path();
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io)?;
    let name = out.file_name().and_then(|s| s.to_str()).unwrap_or("out");
    remove_abandoned_staging(parent, name);
    let pid = std::process::id();
    let tmp = parent.join(format!(".tmp-{name}-{pid}"));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io)?;
    }
    let mut staging = Staging {
        dir: &tmp,
        armed: true,
    };
    std::fs::create_dir_all(tmp.join("traces")).map_err(io)?;
    std::fs::File::create(tmp.join("metrics.json"))
        .and_then(|mut f| f.write_all(metrics_json(cases).as_bytes()))
        .map_err(io)?;
    // traces in parallel (each file is independent; the first error in case order is reported)
    let written: Vec<std::io::Result<()>> = cases
        .par_iter()
        .filter(|_| traces)
        .map(|c| {
            let file = c.id.replace('/', "__");
            std::fs::File::create(tmp.join("traces").join(format!("{file}.csv"))).and_then(
                |mut f| {
                    let csv =
                        crate::run::trace::csv(&c.samples, &c.joint_trace, &joint_names(c), None);
                    f.write_all(csv.as_bytes())
                },
            )
        })
        .collect();
    std::fs::write(
        tmp.join("traces/columns.csv"),
        crate::run::trace::columns_csv(),
    )
    .map_err(io)?;
    written
        .into_iter()
        .collect::<std::io::Result<()>>()
        .map_err(io)?;
    extra(&tmp)?;
    let mut mine: Vec<String> = std::fs::read_dir(&tmp)
        .map_err(io)?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .collect();
    mine.push(OWN_FILES.into());
    mine.sort();
    std::fs::write(tmp.join(OWN_FILES), mine.join("\n") + "\n").map_err(io)?;
    if out.is_dir() {
        let earlier = own_files(out);
        for entry in std::fs::read_dir(out).map_err(io)? {
            let entry = entry.map_err(io)?;
            let file = entry.file_name();
            // `failed/`: the partial traces of an earlier failed run, superseded by this one
            let theirs = file == FAILED_DIR
                || earlier
                    .as_ref()
                    .is_some_and(|own| file.to_str().is_some_and(|f| own.contains(f)));
            let staged = tmp.join(&file);
            if !theirs && std::fs::symlink_metadata(&staged).is_err() {
                copy_recursive(&entry.path(), &staged).map_err(io)?;
            }
        }
        let old = parent.join(format!(".old-{name}-{pid}"));
        std::fs::rename(out, &old).map_err(io)?;
        if let Err(e) = std::fs::rename(&tmp, out) {
            let _ = std::fs::rename(&old, out);
            return Err(io(e));
        }
        staging.armed = false;
        std::fs::remove_dir_all(&old).map_err(io)?;
    } else {
        std::fs::rename(&tmp, out).map_err(io)?;
        staging.armed = false;
    }
    Ok(())
}
