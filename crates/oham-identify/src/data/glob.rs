//! Which files a `[data] files` glob names.

use crate::error::IdentifyError;
use std::path::{Path, PathBuf};

/// The files a glob names, relative to `base`: `*` and `?` match within one path component;
/// sorted, without duplicates.
///
/// # Errors
/// [`IdentifyError::NoFiles`] if nothing matches.
pub fn expand_glob(base: &Path, pattern: &str) -> Result<Vec<PathBuf>, IdentifyError> {
    let pat = Path::new(pattern);
    let mut current: Vec<PathBuf> = vec![if pat.is_absolute() {
        PathBuf::from("/")
    } else {
        base.to_path_buf()
    }];
    for comp in pat.components() {
        use std::path::Component;
        let part = match comp {
            Component::Normal(p) => p.to_string_lossy().into_owned(),
            Component::ParentDir => "..".into(),
            Component::CurDir | Component::RootDir | Component::Prefix(_) => continue,
        };
        let mut next = Vec::new();
        for dir in &current {
            if part.contains(['*', '?']) {
                // A config named without a directory (`id.toml`) has the empty path as its base.
                let listed = if dir.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    dir.as_path()
                };
                let Ok(entries) = std::fs::read_dir(listed) else {
                    continue;
                };
                let mut names: Vec<String> = entries
                    .filter_map(Result::ok)
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| !n.starts_with('.') && wildcard(&part, n))
                    .collect();
                names.sort();
                next.extend(names.into_iter().map(|n| dir.join(n)));
            } else {
                let p = dir.join(&part);
                if p.exists() {
                    next.push(p);
                }
            }
        }
        current = next;
    }
    current.retain(|p| p.is_file());
    current.sort();
    current.dedup();
    if current.is_empty() {
        return Err(IdentifyError::NoFiles {
            pattern: pattern.to_string(),
        });
    }
    Ok(current)
}

/// `*` (any run) and `?` (one character) wildcard match of a whole name.
fn wildcard(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let s: Vec<char> = name.chars().collect();
    let (mut i, mut j, mut star, mut mark) = (0usize, 0usize, None::<usize>, 0usize);
    while j < s.len() {
        if i < p.len() && (p[i] == '?' || p[i] == s[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(st) = star {
            i = st + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    while i < p.len() && p[i] == '*' {
        i += 1;
    }
    i == p.len()
}

#[cfg(test)]
mod tests {
    use super::{expand_glob, wildcard};
    use std::path::{Path, PathBuf};

    #[test]
    fn a_glob_relative_to_the_empty_base_lists_the_current_directory() {
        // `oham identify id.toml` run beside its data: the config's directory is "".
        // Tests run in the package's directory, which holds Cargo.toml.
        let found = expand_glob(Path::new(""), "Cargo.tom?").unwrap();
        assert_eq!(found, vec![PathBuf::from("Cargo.toml")]);
    }

    #[test]
    fn wildcards_match_whole_names() {
        assert!(wildcard("*.txt", "25mm0x25Hz1A.txt"));
        assert!(wildcard("*Hz?A.txt", "25mm0x25Hz1A.txt"));
        assert!(!wildcard("*.csv", "a.txt"));
        assert!(!wildcard("a?", "a"));
        assert!(wildcard("*", ""));
    }
}
