//! The search for the data folder: `HANDPOSE_DATA`, else the checkout's sibling `shared/data`.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// The environment variable naming the data folder; when set (and not empty) it is the only
/// place looked at.
pub const DATA_ENV: &str = "HANDPOSE_DATA";

/// The data folder, if there is one (see the crate's documentation for where it is looked for).
pub fn data_dir() -> Option<PathBuf> {
    let found = lookup_here();
    found.exists.then_some(found.path)
}

/// Where the data folder is or would be: [`data_dir`] when there is one, else the place it is
/// expected (`HANDPOSE_DATA` as given, else `shared/data` beside the checkout), so that a
/// command-line default built from it names that place in its error.
pub fn default_data_dir() -> PathBuf {
    lookup_here().path
}

/// The outcome of a search: the chosen place and whether it holds a folder.
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct Found {
    pub(crate) path: PathBuf,
    pub(crate) exists: bool,
}

/// The search from this process's environment, current directory and executable.
pub(crate) fn lookup_here() -> Found {
    let env = std::env::var_os(DATA_ENV);
    let cwd = std::env::current_dir().ok();
    let exe = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf));
    let starts: Vec<&Path> = cwd.iter().chain(&exe).map(PathBuf::as_path).collect();
    lookup(env.as_deref(), &starts)
}

/// The search itself, on explicit inputs so that tests need not touch the process's
/// environment (which parallel tests share).
pub(crate) fn lookup(env: Option<&OsStr>, starts: &[&Path]) -> Found {
    if let Some(dir) = env.filter(|v| !v.is_empty()) {
        let path = PathBuf::from(dir);
        return Found {
            exists: path.is_dir(),
            path,
        };
    }
    let siblings: Vec<PathBuf> = starts
        .iter()
        .filter_map(|s| workspace_root(s))
        .map(beside)
        .collect();
    if let Some(path) = siblings.iter().find(|p| p.is_dir()) {
        return Found {
            path: path.clone(),
            exists: true,
        };
    }
    // Outside any checkout, `../shared/data` from the current directory is the convention left.
    let path = siblings
        .into_iter()
        .next()
        .or_else(|| starts.first().map(|s| beside(s)))
        .unwrap_or_else(|| PathBuf::from("../shared/data"));
    Found {
        exists: path.is_dir(),
        path,
    }
}

/// `shared/data` next to `dir`, spelt without `..` so that messages show a plain path.
fn beside(dir: &Path) -> PathBuf {
    match dir.parent() {
        Some(parent) => parent.join("shared").join("data"),
        None => dir.join("shared").join("data"),
    }
}

/// The nearest folder at or above `start` whose `Cargo.toml` declares the workspace.
fn workspace_root(start: &Path) -> Option<&Path> {
    start
        .ancestors()
        .find(|dir| declares_workspace(&dir.join("Cargo.toml")))
}

/// Whether a manifest has a `[workspace]` table (members only have `x.workspace = true` keys).
fn declares_workspace(manifest: &Path) -> bool {
    std::fs::read_to_string(manifest).is_ok_and(|text| {
        text.lines()
            .any(|line| line.split('#').next().unwrap_or("").trim() == "[workspace]")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    /// A checkout `<at>/handpose`: a workspace with one member crate.
    fn checkout(at: &Path) -> PathBuf {
        let ws = at.join("handpose");
        fs::create_dir_all(ws.join("crates/a/src")).unwrap();
        fs::write(
            ws.join("Cargo.toml"),
            "[workspace] # the root\nmembers = [\"crates/*\"]\n",
        )
        .unwrap();
        fs::write(
            ws.join("crates/a/Cargo.toml"),
            "[package]\nname = \"a\"\nversion.workspace = true\n",
        )
        .unwrap();
        ws
    }

    #[test]
    fn the_checkouts_sibling_is_found_from_a_member_crate() {
        let tmp = tempfile::tempdir().unwrap();
        let ws = checkout(tmp.path());
        let data = tmp.path().join("shared/data");
        fs::create_dir_all(&data).unwrap();
        let found = lookup(None, &[&ws.join("crates/a")]);
        assert_eq!(
            found,
            Found {
                path: data,
                exists: true
            }
        );
    }

    #[test]
    fn without_the_sibling_nothing_higher_up_is_taken() {
        let tmp = tempfile::tempdir().unwrap();
        // A `shared/data` two levels up is not the checkout's sibling.
        fs::create_dir_all(tmp.path().join("shared/data")).unwrap();
        let inner = tmp.path().join("inner");
        let ws = checkout(&inner);
        let found = lookup(None, &[&ws.join("crates/a")]);
        assert_eq!(
            found,
            Found {
                path: inner.join("shared/data"),
                exists: false
            }
        );
    }

    #[test]
    fn the_variable_wins_and_a_missing_folder_there_means_no_data() {
        let tmp = tempfile::tempdir().unwrap();
        let ws = checkout(tmp.path());
        fs::create_dir_all(tmp.path().join("shared/data")).unwrap();
        let elsewhere = tmp.path().join("elsewhere");
        let start = ws.join("crates/a");
        let found = lookup(Some(elsewhere.as_os_str()), &[&start]);
        assert_eq!(
            found,
            Found {
                path: elsewhere.clone(),
                exists: false
            }
        );
        fs::create_dir_all(&elsewhere).unwrap();
        assert!(lookup(Some(elsewhere.as_os_str()), &[&start]).exists);
        // Set but empty is unset.
        assert_eq!(
            lookup(Some(OsStr::new("")), &[&start]).path,
            tmp.path().join("shared/data")
        );
    }

    #[test]
    fn the_executables_checkout_is_the_second_place() {
        let tmp = tempfile::tempdir().unwrap();
        let ws = checkout(tmp.path());
        fs::create_dir_all(tmp.path().join("shared/data")).unwrap();
        let outside = tempfile::tempdir().unwrap();
        let exe_dir = ws.join("target/release");
        fs::create_dir_all(&exe_dir).unwrap();
        let found = lookup(None, &[outside.path(), &exe_dir]);
        assert_eq!(found.path, tmp.path().join("shared/data"));
        assert!(found.exists);
    }

    #[test]
    fn outside_any_checkout_the_current_directorys_sibling_is_expected() {
        let outside = tempfile::tempdir().unwrap();
        let here = outside.path().join("here");
        fs::create_dir_all(&here).unwrap();
        let found = lookup(None, &[&here]);
        assert_eq!(
            found,
            Found {
                path: outside.path().join("shared/data"),
                exists: false
            }
        );
    }

    #[test]
    fn only_a_workspace_table_marks_the_root() {
        let tmp = tempfile::tempdir().unwrap();
        let ws = checkout(tmp.path());
        assert!(declares_workspace(&ws.join("Cargo.toml")));
        assert!(!declares_workspace(&ws.join("crates/a/Cargo.toml")));
        assert!(!declares_workspace(&ws.join("no/Cargo.toml")));
        assert_eq!(workspace_root(&ws.join("crates/a/src")), Some(ws.as_path()));
    }
}
