//! Whether a polygon surface is closed and consistently oriented: every directed edge of a face
//! is run once, and its reverse once by another face, so that every edge bounds exactly two
//! faces and they agree on which side is outside. One check for the solids built in code
//! (`solid.rs`) and the meshes read from files (`mesh.rs`).

use std::collections::HashMap;

/// The first edge (in face order) that keeps a surface from being closed and oriented.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeFault {
    /// Faces `first` and `face` both run from vertex `a` to vertex `b`: their outsides
    /// disagree, or the edge bounds more than two faces.
    SameWay {
        first: usize,
        face: usize,
        a: u32,
        b: u32,
    },
    /// The edge `a` -> `b` of `face` is run by no other face the other way: a hole.
    Open { face: usize, a: u32, b: u32 },
}

/// Checks the faces (vertex indices, in order round each face) for an edge fault; the fault
/// reported is the first in face order, so that the same input always names the same edge.
pub fn check_closed<'a, F>(faces: F) -> Result<(), EdgeFault>
where
    F: Iterator<Item = &'a [u32]> + Clone,
{
    let ring = |f: &'a [u32]| (0..f.len()).map(move |j| (f[j], f[(j + 1) % f.len()]));
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for (face, f) in faces.clone().enumerate() {
        for (a, b) in ring(f) {
            if let Some(first) = directed.insert((a, b), face) {
                return Err(EdgeFault::SameWay { first, face, a, b });
            }
        }
    }
    for (face, f) in faces.enumerate() {
        if let Some((a, b)) = ring(f).find(|&(a, b)| !directed.contains_key(&(b, a))) {
            return Err(EdgeFault::Open { face, a, b });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron, faces counter-clockwise seen from outside.
    fn tetra() -> Vec<Vec<u32>> {
        vec![vec![0, 2, 1], vec![0, 1, 3], vec![1, 2, 3], vec![2, 0, 3]]
    }

    #[test]
    fn a_closed_tetrahedron_passes_and_its_faults_are_named() {
        let t = tetra();
        assert_eq!(check_closed(t.iter().map(Vec::as_slice)), Ok(()));
        // Face [2, 0, 3] dropped: face 0's edge 0 -> 2 has lost its reverse.
        let open = &t[..3];
        assert_eq!(
            check_closed(open.iter().map(Vec::as_slice)),
            Err(EdgeFault::Open {
                face: 0,
                a: 0,
                b: 2
            })
        );
        // One face turned over, [3, 1, 0]: its edge 1 -> 0 is face 0's, run the same way.
        let mut flipped = t.clone();
        flipped[1].reverse();
        assert_eq!(
            check_closed(flipped.iter().map(Vec::as_slice)),
            Err(EdgeFault::SameWay {
                first: 0,
                face: 1,
                a: 1,
                b: 0
            })
        );
    }
}
