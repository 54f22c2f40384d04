//! Where an instance's iceoryx2 files live: a directory of its own, which
//! every process derives from the instance name, its Unix user and the host
//! alone (the daemon and its clients never ask each other), checked to be
//! this user's, and removed by the last process of the instance to leave.

use std::fs::{DirBuilder, File};
use std::io;
use std::os::unix::fs::{DirBuilderExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use nix::errno::Errno;
use nix::fcntl::{Flock, FlockArg};
use nix::unistd::AccessFlags;
use thiserror::Error;

use crate::owner::{self, ForeignOwner};
use crate::services::InstanceName;

/// The host's directory of instances, made for the usmd user by the package
/// (tmpfiles.d, and the units' RuntimeDirectory=). Used by every user that
/// may write it (usmd, root), so those users' instances share one namespace.
pub const SYSTEM_BASE: &str = "/run/usm";

/// How long [`InstanceDir::open`] waits for another process that is
/// removing the directory (it holds it only for the removal).
const REMOVAL_WAIT: Duration = Duration::from_secs(2);

/// Instance directories: 0750 like iceoryx2's own; their files are 0600.
const INSTANCE_DIR_MODE: u32 = 0o750;

/// A private base (in /tmp) is this user's alone.
const PRIVATE_BASE_MODE: u32 = 0o700;

/// The directory that holds the instance directories of this process's user.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Base {
    pub path: PathBuf,
    /// This user's alone: created on demand, removed once empty.
    pub private: bool,
}

/// Picks the base from the user alone, never the environment (a client
/// started by cron, ssh or `sudo -u` finds the daemon a login shell
/// started): [`SYSTEM_BASE`] when this user may create entries in it, else
/// `/tmp/usm-<uid>`. Not `$XDG_RUNTIME_DIR`: logind removes it at logout,
/// under a daemon that still runs.
pub fn choose_base(system_base_usable: bool, uid: u32) -> Base {
    if system_base_usable {
        Base {
            path: PathBuf::from(SYSTEM_BASE),
            private: false,
        }
    } else {
        Base {
            path: PathBuf::from(format!("/tmp/usm-{uid}")),
            private: true,
        }
    }
}

/// Whether [`SYSTEM_BASE`] is a directory this user may create entries in.
fn system_base_usable() -> bool {
    std::fs::symlink_metadata(SYSTEM_BASE).is_ok_and(|meta| meta.is_dir())
        && nix::unistd::eaccess(SYSTEM_BASE, AccessFlags::W_OK | AccessFlags::X_OK).is_ok()
}

/// This process's base, chosen once: every iceoryx2 configuration of the
/// process then has the same root, whatever changes on the host meanwhile.
pub fn this_users_base() -> &'static Base {
    static BASE: OnceLock<Base> = OnceLock::new();
    BASE.get_or_init(|| choose_base(system_base_usable(), own_uid()))
}

/// The instance's iceoryx2 root directory for this process's user.
pub fn instance_root(instance: &InstanceName) -> PathBuf {
    this_users_base().path.join(instance.as_str())
}

/// iceoryx2's form of `path`, if it takes it.
pub(crate) fn iceoryx2_path(path: &Path) -> Option<iceoryx2::prelude::Path> {
    use iceoryx2::prelude::SemanticString;
    let text = path.to_str()?;
    iceoryx2::prelude::Path::new(text.as_bytes()).ok()
}

fn own_uid() -> u32 {
    nix::unistd::Uid::effective().as_raw()
}

#[derive(Debug, Error)]
pub enum InstanceDirError {
    #[error(
        "permission denied for instance '{instance}' (owned by user '{name}'): {path} belongs to that user; run as that user, e.g. `sudo -u {name} …`, or use another --instance (docs/security.md)",
        name = owner.name,
        path = owner.path.display()
    )]
    OwnedByOther {
        instance: String,
        owner: ForeignOwner,
    },
    #[error(
        "instance '{instance}': {path} is not a directory; remove it, or use another --instance",
        path = path.display()
    )]
    NotADirectory { instance: String, path: PathBuf },
    #[error("instance '{instance}': cannot create {path}", path = path.display())]
    Create {
        instance: String,
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    #[error(
        "instance '{instance}': cannot open {path}{access}: make it readable for its owner, or remove it if no usmd runs there",
        path = path.display(),
        access = describe_access(owner.as_deref(), *mode)
    )]
    Inaccessible {
        instance: String,
        path: PathBuf,
        /// Its owner's name and its mode, when they could be read.
        owner: Option<String>,
        mode: Option<u32>,
        #[source]
        source: io::Error,
    },
    #[error(
        "instance '{instance}': another process kept removing {path} for {secs} s; try again",
        path = path.display(),
        secs = REMOVAL_WAIT.as_secs()
    )]
    Busy { instance: String, path: PathBuf },
}

/// " (owned by user 'x', mode 750)", as far as known.
fn describe_access(owner: Option<&str>, mode: Option<u32>) -> String {
    match (owner, mode) {
        (Some(owner), Some(mode)) => format!(" (owned by user '{owner}', mode {mode:o})"),
        (Some(owner), None) => format!(" (owned by user '{owner}')"),
        (None, Some(mode)) => format!(" (mode {mode:o})"),
        (None, None) => String::new(),
    }
}

/// The instance's directory, open for this process: every process that
/// uses the instance holds one (a shared lock on the directory) from before
/// its first iceoryx2 node until after its last. Dropped by the last such
/// process, and with no node of the instance left (live or dead: a dead
/// one's details tell the next usmd what happened), it removes the
/// directory and what iceoryx2 keeps of the instance in /dev/shm.
#[derive(Debug)]
pub struct InstanceDir {
    instance: InstanceName,
    base: Base,
    path: PathBuf,
    lock: Option<Flock<File>>,
}

impl InstanceDir {
    /// Opens (creating if needed) this user's directory of `instance`,
    /// refusing another user's instance in words that name the owner and
    /// the path: before any iceoryx2 call, which would fail without saying
    /// why, or (as root) wait for answers that never come.
    pub fn open(instance: &InstanceName) -> Result<InstanceDir, InstanceDirError> {
        let own_uid = own_uid();
        // The shared memory is named by prefix alone, whatever directory:
        // another user's files there are another user's instance.
        if let Some(owner) = owner::foreign_owner(instance, own_uid) {
            return Err(InstanceDirError::OwnedByOther {
                instance: instance.to_string(),
                owner,
            });
        }
        InstanceDir::open_in(instance, this_users_base(), own_uid)
    }

    fn open_in(
        instance: &InstanceName,
        base: &Base,
        own_uid: u32,
    ) -> Result<InstanceDir, InstanceDirError> {
        let path = base.path.join(instance.as_str());
        let deadline = Instant::now() + REMOVAL_WAIT;
        let checks = DirChecks { instance, own_uid };
        loop {
            // Retry: the last process of another instance removed the empty
            // base in the meantime, or the last process of this one is
            // removing the directory now.
            let attempt = if base.private {
                checks.create_base(&base.path)
            } else {
                Ok(())
            };
            match attempt.and_then(|()| checks.open_locked(&path, base.private)) {
                Ok(lock) => {
                    return Ok(InstanceDir {
                        instance: instance.clone(),
                        base: base.clone(),
                        path,
                        lock: Some(lock),
                    });
                }
                Err(Attempt::Retry) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(1));
                }
                Err(Attempt::Retry) => {
                    return Err(InstanceDirError::Busy {
                        instance: instance.to_string(),
                        path,
                    });
                }
                Err(Attempt::Failed(error)) => return Err(error),
            }
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn instance(&self) -> &InstanceName {
        &self.instance
    }
}

impl Drop for InstanceDir {
    fn drop(&mut self) {
        let Some(lock) = self.lock.take() else {
            return;
        };
        // Exclusive only when no other process of the instance holds it.
        if lock.relock(FlockArg::LockExclusiveNonblock).is_err() {
            return;
        }
        let config = self.instance.iceoryx2_config_at(&self.path);
        if !crate::domain::has_no_nodes(&config) {
            return;
        }
        // SAFETY: no other process of the instance holds the directory, and
        // no node of it exists. One that opens it at this moment waits for
        // the lock; its node re-creates the segment, which only seeds node
        // ids, and those stay unique because they also hold pid and time.
        unsafe { crate::iceoryx2_hidden::remove_node_counter_segment(&config) };
        crate::domain::remove_orphan_connections(Path::new(crate::owner::SHM_DIR), &self.instance);
        let _ = std::fs::remove_dir_all(&self.path);
        if self.base.private {
            // Only once empty: other instances of this user may be in it.
            let _ = std::fs::remove_dir(&self.base.path);
        }
        drop(lock);
    }
}

/// One try of opening the directory.
enum Attempt {
    Retry,
    Failed(InstanceDirError),
}

impl From<InstanceDirError> for Attempt {
    fn from(error: InstanceDirError) -> Attempt {
        Attempt::Failed(error)
    }
}

/// The checks on a directory of `instance` that `own_uid` is to use.
struct DirChecks<'a> {
    instance: &'a InstanceName,
    own_uid: u32,
}

impl DirChecks<'_> {
    /// Creates the private base unless it exists, then checks it.
    fn create_base(&self, path: &Path) -> Result<(), Attempt> {
        make_dir(path, PRIVATE_BASE_MODE).map_err(|source| self.create_failed(path, source))?;
        self.check_if_present(path)?.ok_or(Attempt::Retry).map(drop)
    }

    fn create_failed(&self, path: &Path, source: io::Error) -> InstanceDirError {
        InstanceDirError::Create {
            instance: self.instance.to_string(),
            path: path.to_path_buf(),
            source,
        }
    }

    /// What the owner can fix, with the owner and mode as far as known.
    fn inaccessible(
        &self,
        path: &Path,
        metadata: Option<&std::fs::Metadata>,
        source: io::Error,
    ) -> InstanceDirError {
        InstanceDirError::Inaccessible {
            instance: self.instance.to_string(),
            path: path.to_path_buf(),
            owner: metadata.map(|meta| owner::user_name(meta.uid())),
            mode: metadata.map(|meta| meta.mode() & 0o7777),
            source,
        }
    }

    /// `path` is a directory (not a link to one) of this user: its metadata.
    fn check(&self, path: &Path) -> Result<std::fs::Metadata, InstanceDirError> {
        let metadata = std::fs::symlink_metadata(path)
            .map_err(|source| self.inaccessible(path, None, source))?;
        if !metadata.is_dir() {
            return Err(InstanceDirError::NotADirectory {
                instance: self.instance.to_string(),
                path: path.to_path_buf(),
            });
        }
        match ForeignOwner::of(path, &metadata, self.own_uid) {
            Some(owner) => Err(InstanceDirError::OwnedByOther {
                instance: self.instance.to_string(),
                owner,
            }),
            None => Ok(metadata),
        }
    }

    /// [`DirChecks::check`], but a `path` that is not there is no error:
    /// the last process of the instance may remove it at any moment.
    fn check_if_present(&self, path: &Path) -> Result<Option<std::fs::Metadata>, InstanceDirError> {
        match self.check(path) {
            Err(InstanceDirError::Inaccessible { source, .. })
                if source.kind() == io::ErrorKind::NotFound =>
            {
                Ok(None)
            }
            other => other.map(Some),
        }
    }

    /// Creates and checks the instance directory (and iceoryx2's
    /// directories in it, if there), and takes the shared lock.
    fn open_locked(&self, path: &Path, private_base: bool) -> Result<Flock<File>, Attempt> {
        match make_dir(path, INSTANCE_DIR_MODE) {
            Ok(()) => {}
            Err(error) if error.kind() == io::ErrorKind::NotFound && private_base => {
                return Err(Attempt::Retry);
            }
            Err(source) => return Err(self.create_failed(path, source).into()),
        }
        let metadata = self.check_if_present(path)?.ok_or(Attempt::Retry)?;
        let config = self.instance.iceoryx2_config_at(path);
        for inner in [config.global.node_dir(), config.global.service_dir()] {
            // Gone with the directory: the lock's check below retries.
            self.check_if_present(Path::new(inner.as_str()))?;
        }
        let file = match File::open(path) {
            Ok(file) => file,
            Err(error) if error.kind() == io::ErrorKind::NotFound => return Err(Attempt::Retry),
            Err(source) => return Err(self.inaccessible(path, Some(&metadata), source).into()),
        };
        let lock = match Flock::lock(file, FlockArg::LockSharedNonblock) {
            Ok(lock) => lock,
            Err((_, Errno::EWOULDBLOCK)) => return Err(Attempt::Retry),
            Err((_, errno)) => {
                return Err(self
                    .inaccessible(path, Some(&metadata), errno.into())
                    .into());
            }
        };
        // Still the directory at `path`, not one the last process of the
        // instance removed between our open and our lock.
        let locked = lock.metadata().map(|meta| (meta.dev(), meta.ino()));
        let present = std::fs::symlink_metadata(path).map(|meta| (meta.dev(), meta.ino()));
        match (locked, present) {
            (Ok(locked), Ok(present)) if locked == present => Ok(lock),
            _ => Err(Attempt::Retry),
        }
    }
}

/// Creates the directory unless it exists.
fn make_dir(path: &Path, mode: u32) -> io::Result<()> {
    match DirBuilder::new().mode(mode).create(path) {
        Err(error) if error.kind() == io::ErrorKind::AlreadyExists => Ok(()),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Longest instance directory path. iceoryx2 0.10 keeps every file path
    /// within 255 bytes, and its deepest file (a node's service tag,
    /// `nodes/<node id>/<prefix><hash>.service_tag`) needs about 150 of them.
    const MAX_ROOT_LEN: usize = 96;

    fn scratch_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("usm-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir(&dir).unwrap();
        dir
    }

    #[test]
    fn the_root_is_derived_from_the_host_the_user_and_the_instance() {
        assert_eq!(
            choose_base(true, 1000),
            Base {
                path: PathBuf::from("/run/usm"),
                private: false
            }
        );
        assert_eq!(
            choose_base(false, 1000),
            Base {
                path: PathBuf::from("/tmp/usm-1000"),
                private: true
            }
        );
        assert_ne!(choose_base(false, 1000), choose_base(false, 0));

        // The iceoryx2 configuration of an instance is rooted in its directory.
        let instance = InstanceName::new("axis-1").unwrap();
        let root = this_users_base().path.join("axis-1");
        assert_eq!(instance_root(&instance), root);
        let config = instance.iceoryx2_config();
        assert_eq!(Path::new(config.global.root_path().as_str()), root);
        assert_eq!(
            Path::new(config.global.node_dir().as_str()),
            root.join("nodes")
        );
        assert!(root.to_str().unwrap().len() <= MAX_ROOT_LEN);
        assert_ne!(
            InstanceName::new("axis-2").unwrap().iceoryx2_config(),
            config
        );
    }

    #[test]
    fn the_directory_is_shared_while_open_and_removed_by_the_last() {
        let scratch = scratch_dir("base");
        let base = Base {
            path: scratch.join("usm"),
            private: true,
        };
        let uid = std::fs::metadata(&scratch).unwrap().uid();
        let instance = InstanceName::new(&format!("dir-{}", std::process::id())).unwrap();
        let first = InstanceDir::open_in(&instance, &base, uid).unwrap();
        let second = InstanceDir::open_in(&instance, &base, uid).unwrap();
        let path = base.path.join(instance.as_str());
        assert_eq!(first.path(), path);
        let meta = std::fs::metadata(&path).unwrap();
        assert_eq!(meta.mode() & 0o777, INSTANCE_DIR_MODE);
        assert_eq!(
            std::fs::metadata(&base.path).unwrap().mode() & 0o777,
            PRIVATE_BASE_MODE
        );
        std::fs::write(path.join("left-by-a-node"), b"").unwrap();
        drop(first);
        assert!(path.exists(), "removed while another process held it");
        drop(second);
        assert!(!path.exists(), "the last one out left {}", path.display());
        assert!(!base.path.exists(), "the empty base stayed");
        std::fs::remove_dir_all(&scratch).unwrap();
    }

    #[test]
    fn another_users_directory_and_a_non_directory_are_named() {
        let scratch = scratch_dir("foreign");
        let base = Base {
            path: scratch.join("usm"),
            private: true,
        };
        let mine = std::fs::metadata(&scratch).unwrap().uid();
        let instance = InstanceName::new("foreign").unwrap();
        // Our directories, seen by another user.
        std::fs::create_dir_all(base.path.join("foreign")).unwrap();
        let error = InstanceDir::open_in(&instance, &base, mine + 1).unwrap_err();
        let InstanceDirError::OwnedByOther { owner, .. } = &error else {
            panic!("{error}");
        };
        assert_eq!(owner.uid, mine);
        assert_eq!(owner.path, base.path);
        let text = error.to_string();
        let expected = format!(
            "permission denied for instance 'foreign' (owned by user '{}'): {} belongs to that user",
            owner::user_name(mine),
            base.path.display()
        );
        assert!(text.starts_with(&expected), "{text}");
        // A shared base: the instance's own directory is checked.
        let shared = Base {
            private: false,
            ..base.clone()
        };
        let error = InstanceDir::open_in(&instance, &shared, mine + 1).unwrap_err();
        assert!(
            error
                .to_string()
                .contains(&format!("{} belongs", base.path.join("foreign").display())),
            "{error}"
        );
        std::fs::remove_dir(base.path.join("foreign")).unwrap();
        std::fs::write(base.path.join("foreign"), b"").unwrap();
        let error = InstanceDir::open_in(&instance, &shared, mine).unwrap_err();
        assert!(
            matches!(error, InstanceDirError::NotADirectory { .. }),
            "{error}"
        );
        assert!(error.to_string().contains("is not a directory"), "{error}");
        std::fs::remove_dir_all(&scratch).unwrap();
    }

    /// The last process out removes the directory, with iceoryx2's node
    /// directory in it, and the empty base, while another one opens it: the
    /// opener waits and opens it anew, it never reports what vanished as a
    /// directory it cannot open (a CI run saw `cannot open …/nodes: No such
    /// file`). Fails 5 of 5 without the retries.
    #[test]
    fn a_directory_removed_while_another_opens_it_is_opened_anew() {
        let scratch = scratch_dir("race");
        let base = Base {
            path: scratch.join("usm"),
            private: true,
        };
        let uid = std::fs::metadata(&scratch).unwrap().uid();
        let instance = InstanceName::new(&format!("race-{}", std::process::id())).unwrap();
        let nodes = PathBuf::from(
            instance
                .iceoryx2_config_at(&base.path.join(instance.as_str()))
                .global
                .node_dir()
                .as_str(),
        );
        let stop = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|scope| {
            let remover = scope.spawn(|| {
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    let dir = InstanceDir::open_in(&instance, &base, uid).unwrap();
                    let _ = std::fs::create_dir(&nodes);
                    drop(dir);
                }
            });
            for _ in 0..2_000 {
                match InstanceDir::open_in(&instance, &base, uid) {
                    Ok(dir) => drop(dir),
                    Err(error) => {
                        stop.store(true, std::sync::atomic::Ordering::Relaxed);
                        panic!("{error}");
                    }
                }
            }
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
            remover.join().unwrap();
        });
        std::fs::remove_dir_all(&scratch).unwrap();
    }
}
