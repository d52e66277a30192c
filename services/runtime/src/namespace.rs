//! A run's iceoryx2 namespace: every run (and every test) gets its own resource prefix
//! and root path, derived from its run id, so parallel runs never see each other; and
//! the run's shared memory is removed when it ends.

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

    /// Every file this run left in shared memory and under its root path.
    pub fn leftover_files(&self) -> Vec<PathBuf> {
        let prefix = self.prefix();
        let mut files: Vec<PathBuf> = std::fs::read_dir(SHM_DIR)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|entry| entry.file_name().to_string_lossy().starts_with(&prefix))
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
}
