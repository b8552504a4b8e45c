//! Where a mesh URI of a robot description points on this machine.
//!
//! `package://NAME/REST` is looked up as ROS and Pinocchio do
//! (`pinocchio::retrieveResourcePath`): `DIR/NAME/REST` for each `DIR` of the
//! caller's `package_dirs`, then of `ROS_PACKAGE_PATH`; then, for files shipped
//! inside a package folder, in the description's own folder and its ancestors
//! (`ANCESTOR/NAME/REST`, or `ANCESTOR/REST` when the ancestor is named `NAME`).
//! `file://PATH` is `PATH`; a relative path is relative to the description's
//! folder. A URI that names no existing file is kept as written, so that the
//! caller can still see what the file asked for.

use std::path::{Path, PathBuf};

/// The file `uri` names, or `uri` unchanged when it cannot be found.
pub fn resolve_uri(uri: &str, folder: Option<&Path>, package_dirs: &[PathBuf]) -> String {
    let shown = |p: PathBuf| p.to_string_lossy().into_owned();
    if let Some(rest) = uri.strip_prefix("package://") {
        return find_in_packages(rest, folder, package_dirs).map_or_else(|| uri.to_string(), shown);
    }
    if let Some(path) = uri.strip_prefix("file://") {
        return path.to_string();
    }
    let p = Path::new(uri);
    match folder {
        Some(dir) if p.is_relative() && !uri.contains("://") => shown(dir.join(p)),
        _ => uri.to_string(),
    }
}

/// The file of `NAME/REST` (the part after `package://`), if one exists.
fn find_in_packages(
    rest: &str,
    folder: Option<&Path>,
    package_dirs: &[PathBuf],
) -> Option<PathBuf> {
    let ros: Vec<PathBuf> = std::env::var_os("ROS_PACKAGE_PATH")
        .map(|v| std::env::split_paths(&v).collect())
        .unwrap_or_default();
    let direct = package_dirs
        .iter()
        .chain(&ros)
        .map(|dir| dir.join(rest))
        .find(|p| p.is_file());
    if direct.is_some() {
        return direct;
    }
    let (name, inner) = rest.split_once('/')?;
    folder?.ancestors().find_map(|anc| {
        [anc.join(rest), anc.join(inner)]
            .into_iter()
            .enumerate()
            .find(|(k, p)| (*k == 0 || anc.file_name().is_some_and(|f| f == name)) && p.is_file())
            .map(|(_, p)| p)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_resolve_to_existing_files() {
        let root = std::env::temp_dir().join(format!("arm5dof-resolve-{}", std::process::id()));
        let mesh = root.join("share/pkg/meshes/a.stl");
        std::fs::create_dir_all(mesh.parent().unwrap()).unwrap();
        std::fs::write(&mesh, b"solid").unwrap();
        let urdf_dir = root.join("share/pkg/urdf");
        std::fs::create_dir_all(&urdf_dir).unwrap();
        let expect = mesh.to_string_lossy().into_owned();
        let uri = "package://pkg/meshes/a.stl";
        // through package_dirs, and from the description's folder without them
        assert_eq!(resolve_uri(uri, None, &[root.join("share")]), expect);
        assert_eq!(resolve_uri(uri, Some(&urdf_dir), &[]), expect);
        // not found: kept as written
        assert_eq!(
            resolve_uri("package://other/x.stl", Some(&urdf_dir), &[]),
            "package://other/x.stl"
        );
        assert_eq!(resolve_uri("file:///abs/x.stl", None, &[]), "/abs/x.stl");
        assert_eq!(
            resolve_uri("../meshes/a.stl", Some(&urdf_dir), &[]),
            urdf_dir.join("../meshes/a.stl").to_string_lossy()
        );
        std::fs::remove_dir_all(&root).unwrap();
    }
}
