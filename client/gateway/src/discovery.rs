//! Which instances this host has: every instance keeps its iceoryx2 files
//! in a directory of its own under this user's base (`/run/usm` for the
//! service), named after it, so the names there are the candidates. A
//! candidate without a running usmd is tried again at the next scan.

use std::collections::BTreeSet;

use usm_shm_schema::InstanceName;
use usm_shm_schema::instance_dir::this_users_base;

/// The instance names under this user's base, sorted; none if it is absent.
pub fn candidates() -> BTreeSet<InstanceName> {
    let Ok(entries) = std::fs::read_dir(&this_users_base().path) else {
        return BTreeSet::new();
    };
    entries
        .filter_map(Result::ok)
        .filter(|entry| entry.file_type().is_ok_and(|kind| kind.is_dir()))
        .filter_map(|entry| {
            let name = entry.file_name();
            InstanceName::new(name.to_str()?).ok()
        })
        .collect()
}
