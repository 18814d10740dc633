//! Collision meshes of URDF links: where the file is, reading it (STL ascii
//! and binary, OBJ, COLLADA through `mesh-loader`), and the bounding
//! capsule fitted to its points.
//!
//! A mesh part keeps its vertices, scaled and placed in its body's frame;
//! the collision scene turns them into their convex hull (the only solid a
//! support-map distance can use). The model does not need the triangles.

use super::{LinkCapsule, Pose};
use crate::error::Error;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use std::path::{Path, PathBuf};

/// A collision mesh fixed to a body: the points of the mesh, whose convex
/// hull is the part's solid.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkMesh {
    /// Name, for reports (`"<link>#<k>"`).
    pub name: String,
    /// The body it is fixed to.
    pub body: usize,
    /// The mesh vertices in the body frame (scale and placement applied),
    /// duplicates removed; at least 4, not all in one plane.
    pub vertices: Vec<Vector3<f64>>,
    /// The file it was read from (for reports).
    pub source: String,
}

/// How the URDF's collision meshes are modelled.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum MeshCollision {
    /// Each mesh is its convex hull (exact for convex meshes, conservative
    /// otherwise).
    #[default]
    Hulls,
    /// Each mesh is a capsule bounding all its vertices (fitted along its
    /// principal axis): coarser, but served by the closed-form kernels.
    Capsules,
}

/// Where the bytes of mesh files come from: the file system, or a table of
/// files compiled into the crate (the shipped robots).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) enum MeshFiles {
    /// Read from disk.
    #[default]
    Disk,
    /// `package://` URIs looked up in a table of `(uri, bytes)`.
    Embedded(&'static [(&'static str, &'static [u8])]),
}

/// Resolves a URDF mesh `filename` to a file: `package://NAME/rest` is
/// looked up as `DIR/NAME/rest` for each of `package_dirs` in turn;
/// `file://` and plain paths are used as given, relative ones against
/// `urdf_dir`.
pub(crate) fn resolve(
    filename: &str,
    package_dirs: &[PathBuf],
    urdf_dir: Option<&Path>,
) -> std::result::Result<PathBuf, String> {
    if let Some(rest) = filename.strip_prefix("package://") {
        for dir in package_dirs {
            let candidate = dir.join(rest);
            if candidate.is_file() {
                return Ok(candidate);
            }
        }
        let searched: Vec<String> = package_dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect();
        return Err(if searched.is_empty() {
            "no package_dirs to resolve a package:// path (give package_dirs)".into()
        } else {
            format!(
                "package path not found under any of package_dirs: {}",
                searched.join(", ")
            )
        });
    }
    let plain = filename.strip_prefix("file://").unwrap_or(filename);
    let path = Path::new(plain);
    let path = if path.is_relative() {
        urdf_dir.map_or_else(|| path.to_path_buf(), |d| d.join(path))
    } else {
        path.to_path_buf()
    };
    if path.is_file() {
        Ok(path)
    } else {
        Err(format!("file not found: {}", path.display()))
    }
}

/// The package folders used when none are given: the URDF's folder and
/// every folder above it (so `package://NAME/...` finds a `NAME` folder
/// beside the URDF or above it).
pub(crate) fn default_package_dirs(urdf_dir: Option<&Path>) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    let mut at = urdf_dir.map(Path::to_path_buf);
    while let Some(d) = at {
        at = d.parent().map(Path::to_path_buf);
        if !d.as_os_str().is_empty() {
            dirs.push(d);
        }
    }
    dirs
}

/// Reads the vertices of a mesh file (every mesh of the file merged), as
/// f64 in the file's units; `name` gives the format by its extension.
pub(crate) fn read_vertices(
    bytes: &[u8],
    name: &str,
) -> std::result::Result<Vec<Vector3<f64>>, String> {
    let loader = mesh_loader::Loader::default();
    let scene = loader
        .load_from_slice(bytes, name)
        .map_err(|e| e.to_string())?;
    let mut vertices = Vec::new();
    for m in &scene.meshes {
        vertices.extend(
            m.vertices
                .iter()
                .map(|v| Vector3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))),
        );
    }
    if vertices.iter().any(|v| !v.iter().all(|x| x.is_finite())) {
        return Err("the mesh has a non-finite vertex".into());
    }
    Ok(vertices)
}

/// Scales the vertices (per axis), places them in the body frame, removes
/// exact duplicates and checks that they span a volume.
pub(crate) fn place_vertices(
    vertices: &[Vector3<f64>],
    scale: &Vector3<f64>,
    placement: &Pose,
) -> std::result::Result<Vec<Vector3<f64>>, String> {
    if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
        return Err(format!(
            "scale must be finite and non-zero, got {:?}",
            scale.as_slice()
        ));
    }
    let mut placed: Vec<Vector3<f64>> = vertices
        .iter()
        .map(|v| placement.transform_point(&v.component_mul(scale)))
        .collect();
    placed.sort_by(|a, b| {
        a.x.total_cmp(&b.x)
            .then(a.y.total_cmp(&b.y))
            .then(a.z.total_cmp(&b.z))
    });
    placed.dedup();
    if placed.len() < 4 {
        return Err(format!(
            "the mesh has {} distinct vertices; a solid needs at least 4",
            placed.len()
        ));
    }
    let (_, spread) = principal_axes(&placed);
    let size = spread.max();
    if size.is_nan() || size <= 0.0 || spread.min() <= 1e-12 * size {
        return Err("the mesh is flat (its vertices lie in one plane)".into());
    }
    Ok(placed)
}

/// Centroid and covariance eigen-decomposition of a point set: the
/// principal axes (columns) and the variance along each.
fn principal_axes(points: &[Vector3<f64>]) -> (Matrix3<f64>, Vector3<f64>) {
    let n = points.len() as f64;
    let centroid = points.iter().sum::<Vector3<f64>>() / n;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p - centroid;
        cov += d * d.transpose();
    }
    let eigen = SymmetricEigen::new(cov / n);
    (eigen.eigenvectors, eigen.eigenvalues)
}

/// The capsule that bounds every point, along the points' principal axis:
/// the radius is the largest distance from the axis, and the segment is the
/// shortest one along the axis whose capsule still holds every point.
pub(crate) fn bounding_capsule(name: &str, body: usize, points: &[Vector3<f64>]) -> LinkCapsule {
    let n = points.len() as f64;
    let centroid = points.iter().sum::<Vector3<f64>>() / n;
    let (axes, spread) = principal_axes(points);
    let axis: Vector3<f64> = axes.column(spread.imax()).into();
    let along = |p: &Vector3<f64>| (p - centroid).dot(&axis);
    let off_axis = |p: &Vector3<f64>| ((p - centroid) - axis * along(p)).norm();
    let radius = points.iter().map(off_axis).fold(0.0, f64::max).max(1e-9);
    // A point at `t` along the axis and `ρ` from it lies in the capsule when
    // the segment reaches within sqrt(r² − ρ²) of t.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        let (t, rho) = (along(p), off_axis(p));
        let reach = (radius * radius - rho * rho).max(0.0).sqrt();
        lo = lo.min(t + reach);
        hi = hi.max(t - reach);
    }
    if lo > hi {
        // Every point is within the radius of one centre.
        let mid = 0.5 * (lo + hi);
        (lo, hi) = (mid, mid);
    }
    LinkCapsule {
        name: name.into(),
        body,
        from: centroid + axis * lo,
        to: centroid + axis * hi,
        radius,
    }
}

/// The error of a collision element that cannot be loaded.
pub(crate) fn mesh_error(link: &str, k: usize, file: &str, reason: &str) -> Error {
    Error::Model {
        reason: format!("link '{link}' collision {k}: mesh '{file}': {reason}"),
    }
}
