//! Triangle meshes from STL and OBJ files: loaded once at import, checked, and kept with the part.
//!
//! A mesh is read with `stl_io` or `tobj`, its corners welded, scaled to metres and placed in the
//! part frame. Checks say which file is wrong and how: unreadable, empty, degenerate, or not a
//! closed surface. A closed, consistently oriented surface is what mass properties (divergence
//! theorem) and the insertion sweeps need; a few defective edges (CAD exports often leave some)
//! are tolerated and counted, more than [`MAX_DEFECT_SHARE`] of the edges are an error.

use std::collections::HashMap;
use std::io::Cursor;
use std::path::Path;
use std::sync::{Arc, OnceLock};

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

use crate::model::Aabb;

/// The share of defective edges (open, or used by more than two faces) above which a mesh is
/// rejected: beyond it volume and inertia are no longer meaningful.
pub const MAX_DEFECT_SHARE: f64 = 0.01;

/// A triangle mesh in its part's frame, in metres, with its derived solid properties.
#[derive(Debug)]
pub struct Mesh {
    /// Welded corner points in the part frame.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as indices into `vertices`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Edges that are open or shared by more than two triangles (tolerated up to the limit).
    pub defective_edges: usize,
    /// Enclosed volume in m³.
    pub volume: f64,
    /// Centre of the enclosed volume, part frame.
    pub centroid: Point3<f64>,
    /// Inertia tensor about the centroid for a density of 1 kg/m³, part-frame axes.
    pub unit_inertia: Matrix3<f64>,
    /// The collision shape, built on first use (contacts, sweeps).
    collider: OnceLock<Option<parry3d::shape::TriMesh>>,
}

/// Why a mesh file could not be used; the message names the file.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshError {
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub fix: String,
}

impl MeshError {
    fn new(message: impl Into<String>, fix: impl Into<String>) -> Self {
        MeshError {
            message: message.into(),
            fix: fix.into(),
        }
    }
}

/// Reads a mesh file (`.stl` binary or ASCII, `.obj`), scales it by `scale` metres per unit and
/// places it by `pose` in the part frame.
pub fn load_mesh(path: &Path, scale: f64, pose: &Isometry3<f64>) -> Result<Arc<Mesh>, MeshError> {
    let shown = path.display();
    let bytes = std::fs::read(path).map_err(|e| {
        MeshError::new(
            format!("cannot read mesh file {shown}: {e}"),
            "check the path (relative to the document) and the file's permissions",
        )
    })?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let (points, triangles) = match ext.as_deref() {
        Some("stl") => read_stl(&bytes),
        Some("obj") => read_obj(&bytes),
        _ => Err(MeshError::new(
            "the file is neither .stl nor .obj",
            "convert the mesh to STL or OBJ",
        )),
    }
    .map_err(|e| MeshError::new(format!("mesh file {shown}: {}", e.message), e.fix))?;
    let vertices: Vec<Point3<f64>> = points.iter().map(|p| pose * (p * scale)).collect();
    Mesh::new(vertices, triangles)
        .map_err(|e| MeshError::new(format!("mesh file {shown}: {}", e.message), e.fix))
}

/// Corner points and triangles as a file gives them, before welding.
type Soup = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// STL: binary when the length is exactly what the triangle count says, whatever the header's
/// first word; else ASCII. Some exporters begin binary headers with `solid`, which `stl_io`
/// alone takes for ASCII, so such a header is blanked before handing the bytes over.
fn read_stl(bytes: &[u8]) -> Result<Soup, MeshError> {
    let binary = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len())
    };
    let mut data = bytes.to_vec();
    if binary && data.starts_with(b"solid") {
        data[..5].copy_from_slice(b"     ");
    }
    if !binary && !data.starts_with(b"solid ") {
        return Err(MeshError::new(
            "is neither binary STL (its length does not match its triangle count) nor ASCII STL \
             (it does not start with `solid `)",
            "re-export the mesh as binary STL",
        ));
    }
    let mesh = stl_io::read_stl(&mut Cursor::new(data)).map_err(|e| {
        MeshError::new(
            format!("is not valid STL: {e}"),
            "re-export the mesh as binary STL",
        )
    })?;
    let points = mesh
        .vertices
        .iter()
        .map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    let triangles = mesh
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect();
    Ok((points, triangles))
}

/// OBJ: every object of the file, merged into one mesh (materials are ignored).
fn read_obj(bytes: &[u8]) -> Result<Soup, MeshError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(&mut Cursor::new(bytes), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| {
        MeshError::new(
            format!("is not valid OBJ: {e}"),
            "re-export the mesh as OBJ with `v` and `f` lines",
        )
    })?;
    let mut points = Vec::new();
    let mut triangles = Vec::new();
    for m in models {
        let base = points.len() as u32;
        points.extend(
            m.mesh
                .positions
                .chunks_exact(3)
                .map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)),
        );
        triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    Ok((points, triangles))
}

impl Mesh {
    /// Welds, checks and measures a mesh given in the part frame, in metres.
    pub fn new(points: Vec<Point3<f64>>, triangles: Vec<[u32; 3]>) -> Result<Arc<Mesh>, MeshError> {
        if triangles.is_empty() {
            return Err(MeshError::new(
                "has no triangles",
                "export the part's solid body, not an empty sketch",
            ));
        }
        if let Some(t) = triangles
            .iter()
            .find(|t| t.iter().any(|&i| i as usize >= points.len()))
        {
            return Err(MeshError::new(
                format!(
                    "a triangle refers to vertex {t:?}, beyond the {} given",
                    points.len()
                ),
                "re-export the mesh",
            ));
        }
        if points
            .iter()
            .any(|p| !p.coords.iter().all(|c| c.is_finite()))
        {
            return Err(MeshError::new(
                "has a vertex that is not a finite number",
                "re-export the mesh",
            ));
        }
        let (vertices, triangles) = weld(&points, &triangles);
        let defective_edges = defective_edges(&triangles);
        let edges = triangles.len() * 3 / 2;
        if defective_edges as f64 > MAX_DEFECT_SHARE * edges as f64 {
            return Err(MeshError::new(
                format!(
                    "is not a closed surface: {defective_edges} of {edges} edges are open or \
                     shared by more than two triangles"
                ),
                "repair the mesh (close holes, remove duplicate faces) or export it as one \
                 closed solid",
            ));
        }
        let (volume, centroid, unit_inertia) = solid_properties(&vertices, &triangles);
        if volume.is_nan() || volume <= 0.0 {
            return Err(MeshError::new(
                format!("encloses no volume ({volume:.3e} m³): its triangles face inwards or it is flat"),
                "export the solid with outward-facing triangles",
            ));
        }
        Ok(Arc::new(Mesh {
            vertices,
            triangles,
            defective_edges,
            volume,
            centroid,
            unit_inertia,
            collider: OnceLock::new(),
        }))
    }

    /// The axis-aligned box around the vertices, part frame.
    pub fn aabb(&self) -> Aabb {
        let mut min = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut max = Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for v in &self.vertices {
            min = min.inf(v);
            max = max.sup(v);
        }
        Aabb { min, max }
    }

    /// The mesh as a parry triangle mesh (single precision, millimetres, part frame), for proximity queries
    /// and shape casting; `None` if parry rejects it.
    pub fn collider(&self) -> Option<&parry3d::shape::TriMesh> {
        self.collider
            .get_or_init(|| {
                let v = self
                    .vertices
                    .iter()
                    .map(|p| super::to_vector(&p.coords))
                    .collect();
                parry3d::shape::TriMesh::new(v, self.triangles.clone()).ok()
            })
            .as_ref()
    }

    /// A copy whose every face is moved inwards by `depth` metres: the sweeps use it so that
    /// surfaces that touch by design (a peg in a hole of the same size) do not count as hits,
    /// while interference deeper than `depth` still does.
    ///
    /// Each vertex moves by the offset that puts it `depth` behind every distinct plane of its
    /// faces (least squares over their normals), so edges and corners recede from all their
    /// faces alike; an averaged vertex normal would barely move a rim whose big face dominates.
    pub fn eroded(&self, depth: f64) -> Option<parry3d::shape::TriMesh> {
        let mut planes: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); self.vertices.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            let Some(n) = (b - a).cross(&(c - a)).try_normalize(1e-30) else {
                continue;
            };
            for &i in t {
                let list = &mut planes[i as usize];
                if !list.iter().any(|m| m.dot(&n) > 0.985) {
                    list.push(n);
                }
            }
        }
        let v = self
            .vertices
            .iter()
            .zip(&planes)
            .map(|(p, normals)| {
                let a: Matrix3<f64> = normals.iter().map(|n| n * n.transpose()).sum();
                let b: Vector3<f64> = normals.iter().sum::<Vector3<f64>>() * depth;
                let mut offset = a
                    .svd(true, true)
                    .solve(&b, 1e-9)
                    .unwrap_or_else(|_| Vector3::zeros());
                // Sharp spikes would shoot far; keep every vertex within a few depths.
                if offset.norm() > 3.0 * depth {
                    offset *= 3.0 * depth / offset.norm();
                }
                super::to_vector(&(p - offset).coords)
            })
            .collect();
        parry3d::shape::TriMesh::new(v, self.triangles.clone()).ok()
    }
}

/// Merges corners closer than a micrometre so that triangles share vertices (STL repeats them).
fn weld(points: &[Point3<f64>], triangles: &[[u32; 3]]) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    const GRID: f64 = 1e-6;
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let remap: Vec<u32> = points
        .iter()
        .map(|p| {
            let key = [0, 1, 2].map(|k| (p[k] / GRID).round() as i64);
            *index.entry(key).or_insert_with(|| {
                vertices.push(*p);
                (vertices.len() - 1) as u32
            })
        })
        .collect();
    let triangles = triangles
        .iter()
        .map(|t| t.map(|i| remap[i as usize]))
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    (vertices, triangles)
}

/// Edges not shared by exactly one triangle in each direction.
fn defective_edges(triangles: &[[u32; 3]]) -> usize {
    let mut directed: HashMap<(u32, u32), i32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let mut bad = 0;
    for (&(a, b), &n) in &directed {
        let back = directed.get(&(b, a)).copied().unwrap_or(0);
        if n != 1 || back != 1 {
            // Count each undirected edge once.
            if a < b || back == 0 {
                bad += 1;
            }
        }
    }
    bad
}

/// Volume, centroid and inertia about the centroid (density 1) of a closed surface, by signed
/// tetrahedra from a reference point inside its box (which keeps the sums well conditioned).
fn solid_properties(
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
) -> (f64, Point3<f64>, Matrix3<f64>) {
    let mut min = vertices[0];
    let mut max = vertices[0];
    for v in vertices {
        min = min.inf(v);
        max = max.sup(v);
    }
    let o = nalgebra::center(&min, &max);
    let mut volume = 0.0;
    let mut first = Vector3::zeros();
    // Second moments ∫ x_i x_j dV about `o`.
    let mut second = Matrix3::zeros();
    // Covariance of the canonical tetrahedron (0, e1, e2, e3), scaled by its determinant.
    let canonical = Matrix3::new(2.0, 1.0, 1.0, 1.0, 2.0, 1.0, 1.0, 1.0, 2.0) / 120.0;
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize] - o);
        let m = Matrix3::from_columns(&[a, b, c]);
        let det = m.determinant();
        volume += det / 6.0;
        first += (a + b + c) * det / 24.0;
        second += m * canonical * m.transpose() * det;
    }
    if volume.abs() < f64::MIN_POSITIVE {
        return (volume, o, Matrix3::zeros());
    }
    let c = first / volume;
    // Second moments about the centroid.
    let central = second - c * c.transpose() * volume;
    let inertia = Matrix3::identity() * central.trace() - central;
    (volume, Point3::from(o.coords + c), inertia)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(size: f64) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let p = |x: f64, y: f64, z: f64| Point3::new(x * size, y * size, z * size);
        let v = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(1., 1., 0.),
            p(0., 1., 0.),
            p(0., 0., 1.),
            p(1., 0., 1.),
            p(1., 1., 1.),
            p(0., 1., 1.),
        ];
        let t = vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ];
        (v, t)
    }

    #[test]
    fn cube_volume_centroid_inertia() {
        let (v, t) = cube(2.0);
        let m = Mesh::new(v, t).unwrap();
        assert!((m.volume - 8.0).abs() < 1e-12);
        assert!((m.centroid - Point3::new(1.0, 1.0, 1.0)).norm() < 1e-12);
        // Solid cube, density 1: I = m (a² + a²) / 12 = 8 * 8 / 12.
        assert!((m.unit_inertia[(0, 0)] - 64.0 / 12.0).abs() < 1e-9);
        assert!(m.unit_inertia[(0, 1)].abs() < 1e-9);
        assert_eq!(m.defective_edges, 0);
    }

    #[test]
    fn open_and_inverted_meshes_are_rejected() {
        let (v, mut t) = cube(1.0);
        t.truncate(10);
        let e = Mesh::new(v.clone(), t).unwrap_err();
        assert!(e.message.contains("not a closed surface"), "{}", e.message);
        let (_, t) = cube(1.0);
        let inverted: Vec<[u32; 3]> = t.iter().map(|t| [t[0], t[2], t[1]]).collect();
        let e = Mesh::new(v, inverted).unwrap_err();
        assert!(e.message.contains("no volume"), "{}", e.message);
        assert!(Mesh::new(Vec::new(), Vec::new()).is_err());
    }
}
