//! Block shapes from files: Wavefront OBJ (read by `tobj`, f64 coordinates, polygons kept as
//! they are, materials ignored) and STL, ASCII or binary (read by `stl_io`, f32 coordinates, its
//! repeated corners merged). Coordinates are taken in metres, faces counter-clockwise seen from
//! outside as both formats prescribe.

use std::path::Path;
use talus_geometry::{mesh_block, SpheroPolyhedron, Vector};

/// A polygon mesh as read: vertex positions (m) and faces (0-based vertex indices).
pub type Polygons = (Vec<Vector>, Vec<Vec<u32>>);

/// Reads an OBJ or STL file (by its extension, either case) as vertices and faces.
pub fn read_mesh(path: &Path) -> Result<Polygons, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => read_obj(path),
        Some("stl") => read_stl(path),
        _ => Err("a mesh file must end in .obj or .stl".into()),
    }
}

fn read_obj(path: &Path) -> Result<Polygons, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read the file: {e}"))?;
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ..Default::default()
    };
    // Materials (.mtl) play no part in a block's shape: none is loaded.
    let (models, _) = tobj::load_obj_buf(&mut std::io::BufReader::new(file), &options, |_| {
        Ok(Default::default())
    })
    .map_err(|e| format!("not a readable OBJ file: {e}"))?;
    let mut vertices = Vec::new();
    let mut faces = Vec::new();
    for m in &models {
        let mesh = &m.mesh;
        let base = vertices.len() as u32;
        vertices.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|p| Vector::new(p[0], p[1], p[2])),
        );
        // No arities: every face is a triangle.
        let arities: Vec<u32> = if mesh.face_arities.is_empty() {
            vec![3; mesh.indices.len() / 3]
        } else {
            mesh.face_arities.clone()
        };
        let mut at = 0usize;
        for n in arities {
            let n = n as usize;
            faces.push(mesh.indices[at..at + n].iter().map(|i| i + base).collect());
            at += n;
        }
    }
    if faces.is_empty() {
        return Err("the OBJ file has no faces (`f` lines)".into());
    }
    Ok((vertices, faces))
}

fn read_stl(path: &Path) -> Result<Polygons, String> {
    let mut file = std::fs::File::open(path).map_err(|e| format!("cannot read the file: {e}"))?;
    let mesh = stl_io::read_stl(&mut file).map_err(|e| format!("not a readable STL file: {e}"))?;
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| Vector::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    let faces: Vec<Vec<u32>> = mesh
        .faces
        .iter()
        .map(|f| f.vertices.iter().map(|&i| i as u32).collect())
        .collect();
    if faces.is_empty() {
        return Err("the STL file has no facets".into());
    }
    Ok((vertices, faces))
}

/// The block of a mesh file at `path`: its convex hull when `hull`, else the mesh itself,
/// refused unless closed and convex; every error names the file.
pub fn mesh_shape(path: &Path, radius: f64, hull: bool) -> Result<SpheroPolyhedron, String> {
    let (vertices, faces) = read_mesh(path).map_err(|e| format!("{}: {e}", path.display()))?;
    mesh_block(&vertices, &faces, radius, hull).map_err(|e| format!("{}: {e}", path.display()))
}
