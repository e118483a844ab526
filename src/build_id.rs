//! Which build of sheardem made a run: the package version and a digest of the running
//! executable. A run's `summary.json` carries it, and a study or sweep takes a finished run
//! from its output directory only when the same build made it, so that an upgraded sheardem
//! does not mix the old build's runs into a new diagnosis.
use std::hash::Hasher;
use std::io::Read;
use std::sync::OnceLock;

/// `sheardem VERSION build DIGEST`, the digest a 64-bit hash of the executable's bytes
/// ("unknown" where the executable cannot be read).
pub fn build_id() -> &'static str {
    static ID: OnceLock<String> = OnceLock::new();
    ID.get_or_init(|| {
        let digest = std::env::current_exe()
            .and_then(std::fs::File::open)
            .and_then(digest_of)
            .map(|d| format!("{d:016x}"))
            .unwrap_or_else(|_| "unknown".to_string());
        format!("sheardem {} build {digest}", env!("CARGO_PKG_VERSION"))
    })
}

/// A 64-bit hash of everything `r` yields.
fn digest_of(mut r: impl Read) -> std::io::Result<u64> {
    // `DefaultHasher::new` has fixed keys: the same bytes give the same digest in every
    // process of one build
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = r.read(&mut buf)?;
        if n == 0 {
            return Ok(h.finish());
        }
        h.write(&buf[..n]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_digest_follows_the_bytes_and_is_the_same_in_every_call() {
        let a = digest_of(&b"sheardem"[..]).unwrap();
        assert_eq!(a, digest_of(&b"sheardem"[..]).unwrap());
        assert_ne!(a, digest_of(&b"sheardeM"[..]).unwrap());
        // chunking does not matter: one read or many give the same digest
        let long = vec![7u8; 3 << 20];
        let chained = std::io::Read::chain(&long[..1 << 20], &long[1 << 20..]);
        assert_eq!(digest_of(&long[..]).unwrap(), digest_of(chained).unwrap());
    }

    #[test]
    fn the_build_id_names_the_version_and_a_digest_of_this_executable() {
        let id = build_id();
        assert!(id.starts_with(&format!("sheardem {} build ", env!("CARGO_PKG_VERSION"))));
        let digest = id.rsplit(' ').next().unwrap();
        assert_eq!(digest.len(), 16, "{id}");
        assert!(u64::from_str_radix(digest, 16).is_ok(), "{id}");
    }
}
