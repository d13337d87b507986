//! Where Ashlar keeps what it can make again (the demo scene, SAM embeddings, photo
//! thumbnails): `$XDG_CACHE_HOME/ashlar`, else `~/.cache/ashlar`.

use std::path::PathBuf;

/// The user's Ashlar cache folder (not created here); `None` when neither
/// `XDG_CACHE_HOME` nor `HOME` is set.
pub fn user_cache_root() -> Option<PathBuf> {
    let var = |name: &str| {
        std::env::var_os(name)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("XDG_CACHE_HOME")
        .or_else(|| var("HOME").map(|home| home.join(".cache")))
        .map(|cache| cache.join("ashlar"))
}
