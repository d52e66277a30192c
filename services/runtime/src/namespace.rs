//! A run's iceoryx2 namespace: every run (and every test) gets its own resource prefix
//! and root path, derived from its run id, so parallel runs never see each other; and
//! the run's shared memory is removed when it ends. A supervisor holds its run id
//! with a [`RunLock`]; the namespaces of runs whose supervisor died (their lock file
//! is there but nobody holds it) are removed by [`remove_abandoned`].

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, SemanticString};

use crate::RuntimeError;

/// Longest run id. iceoryx2's event listeners are Unix sockets whose path (root
/// path, prefix, service hash) must fit the OS's 108 bytes: with the short root
/// path below, 32 characters leave a margin.
const MAX_RUN_ID_LEN: usize = 32;

/// Where shared-memory segments live (iceoryx2 puts them here whatever the root path).
const SHM_DIR: &str = "/dev/shm";

/// The namespace of one run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunNamespace {
    run_id: String,
}

impl RunNamespace {
    /// A run id is 1–32 characters of `[A-Za-z0-9_-]`.
    pub fn new(run_id: &str) -> Result<Self, RuntimeError> {
        let invalid = |reason| RuntimeError::InvalidRunId {
            run_id: run_id.to_owned(),
            reason,
        };
        if run_id.is_empty() || run_id.len() > MAX_RUN_ID_LEN {
            return Err(invalid("must be 1 to 32 characters long"));
        }
        if !run_id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
        {
            return Err(invalid("may contain only letters, digits, '_' and '-'"));
        }
        Ok(Self {
            run_id: run_id.to_owned(),
        })
    }

    pub fn run_id(&self) -> &str {
        &self.run_id
    }

    /// Prefix of every iceoryx2 resource of this run.
    pub fn prefix(&self) -> String {
        format!("fl_{}_", self.run_id)
    }

    /// Directory of the run's node and service files and event sockets:
    /// `/dev/shm/fl/HASH/iox2`, the run id's 64-bit FNV-1a in hex (kept short for
    /// the socket paths beneath). On tmpfs, like the segments: a restart's file
    /// operations then cost half as much as on a disk, and no other process's disk
    /// traffic stretches them (docs/benchmarks.md, recovery).
    pub fn root_path(&self) -> PathBuf {
        Path::new(SHM_DIR)
            .join("fl")
            .join(format!("{:016x}", crate::source_id(&self.run_id)))
            .join("iox2")
    }

    /// The iceoryx2 configuration every node of this run uses: iceoryx2's defaults
    /// (never a config file found on the machine, so runs are hermetic) with the run's
    /// prefix and root path.
    pub fn iceoryx_config(&self) -> Result<Config, RuntimeError> {
        let mut config = Config::default();
        config.global.prefix = FileName::new(self.prefix().as_bytes())
            .map_err(|e| RuntimeError::iceoryx("prefix", e))?;
        let mut root = self.root_path().to_string_lossy().into_owned();
        root.push('/');
        config.global.set_root_path(
            &iceoryx2::prelude::Path::new(root.as_bytes())
                .map_err(|e| RuntimeError::iceoryx("root path", e))?,
        );
        Ok(config)
    }

    /// The lock file of the run id, `/dev/shm/fl.RUN_ID.lock`: no run's prefix
    /// (`fl_…_`) matches it.
    pub fn lock_path(&self) -> PathBuf {
        Path::new(SHM_DIR).join(format!("fl.{}.lock", self.run_id))
    }

    /// Takes the run id for this process: an exclusive `flock` on the lock file,
    /// which records this process's pid. Fails with [`RuntimeError::RunIdInUse`]
    /// while another process (or a child that inherited the lock) holds it.
    pub fn lock(&self) -> Result<RunLock, RuntimeError> {
        let path = self.lock_path();
        let io = |source| RuntimeError::Io {
            path: path.clone(),
            source,
        };
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(io)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut owner = String::new();
                    let _ = file.read_to_string(&mut owner);
                    return Err(RuntimeError::RunIdInUse {
                        run_id: self.run_id.clone(),
                        owner: owner.trim().parse().ok(),
                        path,
                    });
                }
                Err(TryLockError::Error(e)) => return Err(io(e)),
            }
            // A sweep may have removed the file between the open and the lock: the
            // lock counts only on the file that is at the path.
            if !is_at(&file, &path) {
                continue;
            }
            file.set_len(0).map_err(io)?;
            writeln!(file, "{}", std::process::id()).map_err(io)?;
            return Ok(RunLock {
                namespace: self.clone(),
                file,
            });
        }
    }

    /// Every file this run left in shared memory and under its root path.
    pub fn leftover_files(&self) -> Vec<PathBuf> {
        let prefix = self.prefix();
        let mut files: Vec<PathBuf> = std::fs::read_dir(SHM_DIR)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|entry| {
                entry
                    .file_name()
                    .to_str()
                    .and_then(|name| name.strip_prefix(&prefix))
                    .is_some_and(is_own_name)
            })
            .map(|entry| entry.path())
            .collect();
        collect_files(&self.root_path(), &mut files);
        files.sort();
        files
    }

    /// Removes the run's shared memory and root path. Call only when no process of the
    /// run is alive. Returns how many files were removed.
    pub fn remove_resources(&self) -> Result<usize, RuntimeError> {
        let files = self.leftover_files();
        for file in &files {
            match std::fs::remove_file(file) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(RuntimeError::Io {
                        path: file.clone(),
                        source: e,
                    });
                }
                _ => {}
            }
        }
        let run_root = self.root_path();
        if let Some(run_dir) = run_root.parent() {
            match std::fs::remove_dir_all(run_dir) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(RuntimeError::Io {
                        path: run_dir.to_owned(),
                        source: e,
                    });
                }
                _ => {}
            }
            // `/dev/shm/fl` goes with the last run (it fails while others remain).
            if let Some(all_runs) = run_dir.parent() {
                let _ = std::fs::remove_dir(all_runs);
            }
        }
        Ok(files.len())
    }
}

/// Whether a `/dev/shm` name whose start is a run's prefix belongs to that run: a
/// file of run `a_b` starts with `fl_a_` too, but then what follows up to the next
/// `_` is the rest of its run id, where iceoryx2's names go on with a 40-digit hash.
fn is_own_name(rest: &str) -> bool {
    let head = rest.split('_').next().unwrap_or_default();
    head.len() > MAX_RUN_ID_LEN || !head.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-')
}

/// A run id held by this process (see [`RunNamespace::lock`]). Dropped, it removes
/// the lock file if the run left nothing in shared memory, and releases the lock;
/// otherwise the file stays as the record of what a later sweep must remove.
#[derive(Debug)]
pub struct RunLock {
    namespace: RunNamespace,
    file: File,
}

impl RunLock {
    /// The locked file, e.g. to let child processes inherit the lock.
    pub fn file(&self) -> &File {
        &self.file
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        if self.namespace.leftover_files().is_empty() {
            let _ = std::fs::remove_file(self.namespace.lock_path());
        }
    }
}

/// Whether `file` is the file at `path` now.
fn is_at(file: &File, path: &Path) -> bool {
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(open), Ok(there)) => open.dev() == there.dev() && open.ino() == there.ino(),
        _ => false,
    }
}

/// Removes the namespace of every run whose lock file nobody holds (its supervisor
/// and the children that inherited the lock are dead), each under its lock so that
/// no new run of the id starts meanwhile. Runs without a lock file (not started by
/// a supervisor) are never touched. Returns each removed run id with its files.
pub fn remove_abandoned() -> Vec<Result<(String, Vec<PathBuf>), RuntimeError>> {
    let mut removed = Vec::new();
    for entry in std::fs::read_dir(SHM_DIR).into_iter().flatten().flatten() {
        let name = entry.file_name();
        let Some(run_id) = name
            .to_str()
            .and_then(|n| n.strip_prefix("fl."))
            .and_then(|n| n.strip_suffix(".lock"))
        else {
            continue;
        };
        let Ok(namespace) = RunNamespace::new(run_id) else {
            continue;
        };
        let path = entry.path();
        // Opened without creating: a file removed meanwhile was swept by someone else.
        let Ok(file) = OpenOptions::new().read(true).write(true).open(&path) else {
            continue;
        };
        if file.try_lock().is_err() || !is_at(&file, &path) {
            continue;
        }
        let files = namespace.leftover_files();
        removed.push(
            namespace
                .remove_resources()
                .and_then(|_| {
                    std::fs::remove_file(&path).map_err(|source| RuntimeError::Io {
                        path: path.clone(),
                        source,
                    })
                })
                .map(|()| (run_id.to_owned(), files)),
        );
    }
    removed
}

fn collect_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        if path.is_dir() {
            collect_files(&path, out);
        } else {
            out.push(path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_ids_are_validated() {
        assert!(RunNamespace::new("test-42_a").is_ok());
        assert!(RunNamespace::new("").is_err());
        assert!(RunNamespace::new("a/b").is_err());
        assert!(RunNamespace::new(&"x".repeat(49)).is_err());
    }

    #[test]
    fn prefix_and_root_path_derive_from_the_run_id() {
        let ns = RunNamespace::new("abc").unwrap();
        assert_eq!(ns.prefix(), "fl_abc_");
        assert!(
            ns.root_path()
                .ends_with(format!("fl/{:016x}/iox2", crate::source_id("abc")))
        );
        let config = ns.iceoryx_config().unwrap();
        assert_eq!(config.global.prefix.as_bytes(), b"fl_abc_");
    }

    #[test]
    fn a_run_owns_its_iceoryx_files_not_those_of_a_run_whose_id_it_begins() {
        let hash = "0354a209029e7d094a819e2d4030ea331e6caaf0";
        assert!(is_own_name(&format!("{hash}_1188422860551292043.data")));
        assert!(is_own_name(&format!("{hash}_node.0_10_3.global_mgmt")));
        // `fl_a_b_HASH…` seen from run `a`: the rest of run `a_b`'s id comes first.
        assert!(!is_own_name(&format!("b_{hash}_1188.data")));
    }

    #[test]
    fn a_run_id_is_held_by_one_lock_at_a_time_and_its_file_goes_with_it() {
        let ns = RunNamespace::new(&format!("locktest-{}", std::process::id())).unwrap();
        let lock = ns.lock().unwrap();
        let pid = std::process::id();
        match ns.lock() {
            Err(RuntimeError::RunIdInUse { owner, .. }) => assert_eq!(owner, Some(pid)),
            other => panic!("a second lock: {other:?}"),
        }
        // Held: never swept.
        assert!(
            remove_abandoned()
                .iter()
                .all(|r| r.as_ref().map_or(true, |(id, _)| id != ns.run_id()))
        );
        drop(lock);
        assert!(!ns.lock_path().exists());
        drop(ns.lock().unwrap());
    }
}
