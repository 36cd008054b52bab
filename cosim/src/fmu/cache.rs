//! [`FmuCache`]: FMU files loaded once for many runs of one process.

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::{FmuFile, Validation};

/// FMU files loaded once for many runs of one process.
///
/// A campaign worker runs hundreds of cases over the same few FMU files, and loading one
/// (the checks, unpacking the archive, two parses of its model description, opening the
/// library) is paid again by every run that loads it itself. A run given the cache
/// ([`crate::RunOptions::fmu_cache`]) takes the file already loaded; it still creates its
/// own instances, so nothing of one run's model state reaches another. An entry is reused
/// only while the file's size and modification time are those it was loaded with, under
/// the same [`Validation`]; a failed load is not kept (the next run reports it again).
///
/// An FMU that declares `canBeInstantiatedOnlyOncePerProcess="true"` keeps state in its
/// library's globals, which outlive its instances: it is never kept, so that every run
/// unpacks it afresh and opens a library of its own, and a case cannot see what the
/// previous one left there.
#[derive(Default)]
pub struct FmuCache {
    files: std::sync::Mutex<Vec<CachedFmu>>,
}

struct CachedFmu {
    path: PathBuf,
    stamp: Option<(u64, std::time::SystemTime)>,
    validation: Validation,
    file: std::sync::Arc<FmuFile>,
}

impl std::fmt::Debug for FmuCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuCache").field("files", &self.len()).finish()
    }
}

/// Size and modification time: what says that a file at a path is the one loaded before.
fn stamp(path: &Path) -> Option<(u64, std::time::SystemTime)> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.len(), m.modified().ok()?))
}

impl FmuCache {
    fn entries(&self) -> std::sync::MutexGuard<'_, Vec<CachedFmu>> {
        // Entries are only pushed and removed whole: a panic elsewhere leaves them usable.
        self.files.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The FMU at `path`, loaded by [`FmuFile::load_with`] the first time (and again when
    /// the file has changed since).
    pub fn load(&self, path: &Path, validation: Validation) -> Result<std::sync::Arc<FmuFile>> {
        let now = stamp(path);
        {
            let mut files = self.entries();
            if let Some(k) = files
                .iter()
                .position(|c| c.path == path && c.validation == validation)
            {
                if now.is_some() && files[k].stamp == now {
                    return Ok(files[k].file.clone());
                }
                files.remove(k);
            }
        }
        let file = std::sync::Arc::new(FmuFile::load_with(path, validation)?);
        if file
            .desc()
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process)
        {
            return Ok(file);
        }
        self.entries().push(CachedFmu {
            path: path.to_owned(),
            stamp: now,
            validation,
            file: file.clone(),
        });
        Ok(file)
    }

    /// Drops the entries of `path` (a file about to be deleted); runs holding it keep it
    /// until they end.
    pub fn forget(&self, path: &Path) {
        self.entries().retain(|c| c.path != path);
    }

    /// FMU files held.
    pub fn len(&self) -> usize {
        self.entries().len()
    }

    /// True when no FMU file is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
