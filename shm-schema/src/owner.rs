//! Who owns an instance. iceoryx2 0.10 makes its files owner-only, so two
//! processes of different Unix users cannot talk through them, and it
//! reports the case only as a bare internal error (or, for root, as a peer
//! that never answers). The owner of the instance's files in /dev/shm, or
//! of its directory (crate::instance_dir), gives the words: "permission
//! denied for instance X (owned by user Y)", and the path that showed it.

use std::fs::Metadata;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use crate::services::InstanceName;

/// Where iceoryx2 keeps the shared-memory files of every instance.
pub(crate) const SHM_DIR: &str = "/dev/shm";

/// The user that owns an instance's files, when it is not `own_uid`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ForeignOwner {
    pub uid: u32,
    /// The user's name from /etc/passwd, or the uid as text.
    pub name: String,
    /// The file or directory found to be theirs.
    pub path: PathBuf,
}

impl ForeignOwner {
    /// The owner of `path` (whose `metadata` is given), unless it is `own_uid`.
    pub fn of(path: &Path, metadata: &Metadata, own_uid: u32) -> Option<ForeignOwner> {
        let uid = metadata.uid();
        (uid != own_uid).then(|| ForeignOwner {
            uid,
            name: user_name(uid),
            path: path.to_path_buf(),
        })
    }
}

/// The other user whose files make up `instance`, if any: `None` when the
/// instance's files (if there are any) all belong to `own_uid`.
pub fn foreign_owner(instance: &InstanceName, own_uid: u32) -> Option<ForeignOwner> {
    foreign_owner_in(Path::new(SHM_DIR), instance, own_uid)
}

fn foreign_owner_in(dir: &Path, instance: &InstanceName, own_uid: u32) -> Option<ForeignOwner> {
    let prefix = instance.file_prefix();
    let entries = std::fs::read_dir(dir).ok()?;
    entries
        .flatten()
        .filter(|entry| entry.file_name().to_string_lossy().starts_with(&prefix))
        .find_map(|entry| ForeignOwner::of(&entry.path(), &entry.metadata().ok()?, own_uid))
}

/// The name of `uid` in /etc/passwd, or the number when it has none.
pub fn user_name(uid: u32) -> String {
    std::fs::read_to_string("/etc/passwd")
        .ok()
        .and_then(|passwd| {
            passwd.lines().find_map(|line| {
                let mut fields = line.split(':');
                let name = fields.next()?;
                let listed: u32 = fields.nth(1)?.parse().ok()?;
                (listed == uid).then(|| name.to_string())
            })
        })
        .unwrap_or_else(|| uid.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_of_this_user_are_not_foreign_and_names_are_looked_up() {
        let dir = std::env::temp_dir().join(format!("usm-owner-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let instance = InstanceName::new("owned").unwrap();
        std::fs::write(dir.join("usm_owned_x.data"), b"").unwrap();
        let mine = std::fs::metadata(dir.join("usm_owned_x.data"))
            .unwrap()
            .uid();
        assert_eq!(foreign_owner_in(&dir, &instance, mine), None);
        let other = foreign_owner_in(&dir, &instance, mine + 1).unwrap();
        assert_eq!(other.uid, mine);
        assert_eq!(other.path, dir.join("usm_owned_x.data"));
        assert_eq!(
            foreign_owner_in(&dir, &InstanceName::new("none").unwrap(), 12345),
            None
        );
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(user_name(0), "root");
        assert_eq!(user_name(4_000_000_000), "4000000000");
    }
}
