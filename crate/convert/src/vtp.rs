//! Bone meshes: VTK XML PolyData (`.vtp`) with ASCII point and polygon arrays, as shipped with
//! gait2392, and the few geometric queries the landmark and muscle rules need. Coordinates in
//! metres, in the frame of the body the mesh is attached to.

use kneeload::geom::Vec3;
use roxmltree::Node;

/// A triangulated surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// File name, for messages and source notes.
    pub file: String,
    /// Vertices, m.
    pub points: Vec<Vec3>,
    /// Triangles as vertex indices (polygons fan-triangulated).
    pub triangles: Vec<[usize; 3]>,
}

fn data_array<'a, 'i>(parent: Node<'a, 'i>, name: Option<&str>) -> Option<Node<'a, 'i>> {
    parent.children().find(|c| c.has_tag_name("DataArray") && (name.is_none() || c.attribute("Name") == name))
}

fn ascii_numbers<T: std::str::FromStr>(n: Node, what: &str) -> Result<Vec<T>, String> {
    if n.attribute("format") != Some("ascii") {
        return Err(format!("{what}: only format=\"ascii\" data arrays are supported"));
    }
    n.text().unwrap_or("").split_whitespace().map(|t| t.parse::<T>().map_err(|_| format!("{what}: \"{t}\" is not a number"))).collect()
}

impl Mesh {
    /// Parse the text of a `.vtp` file.
    pub fn parse(text: &str, file: &str) -> Result<Mesh, String> {
        let doc = roxmltree::Document::parse(text).map_err(|e| format!("{file}: not readable XML: {e}"))?;
        let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).ok_or_else(|| format!("{file}: no <Piece>"))?;
        for kind in ["NumberOfVerts", "NumberOfLines", "NumberOfStrips"] {
            if piece.attribute(kind).is_some_and(|v| v.trim() != "0") {
                return Err(format!("{file}: {kind} > 0 is not supported (polygons only)"));
            }
        }
        let pts_node = piece
            .children()
            .find(|c| c.has_tag_name("Points"))
            .and_then(|p| data_array(p, None))
            .ok_or_else(|| format!("{file}: no <Points> data array"))?;
        if pts_node.attribute("NumberOfComponents") != Some("3") {
            return Err(format!("{file}: points need NumberOfComponents=\"3\""));
        }
        let xyz: Vec<f64> = ascii_numbers(pts_node, &format!("{file} points"))?;
        if !xyz.len().is_multiple_of(3) || !xyz.iter().all(|v| v.is_finite()) {
            return Err(format!("{file}: point array is not a list of finite x y z triples"));
        }
        let points: Vec<Vec3> = xyz.chunks(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
        if let Some(n) = piece.attribute("NumberOfPoints").and_then(|v| v.trim().parse::<usize>().ok())
            && n != points.len()
        {
            return Err(format!("{file}: NumberOfPoints is {n} but {} points are listed", points.len()));
        }
        let polys = piece.children().find(|c| c.has_tag_name("Polys")).ok_or_else(|| format!("{file}: no <Polys>"))?;
        let conn: Vec<usize> = ascii_numbers(
            data_array(polys, Some("connectivity")).ok_or_else(|| format!("{file}: no connectivity array"))?,
            &format!("{file} connectivity"),
        )?;
        let offsets: Vec<usize> = ascii_numbers(
            data_array(polys, Some("offsets")).ok_or_else(|| format!("{file}: no offsets array"))?,
            &format!("{file} offsets"),
        )?;
        let mut triangles = Vec::new();
        let mut start = 0;
        for &end in &offsets {
            if end < start + 3 || end > conn.len() {
                return Err(format!("{file}: bad polygon offsets"));
            }
            let poly = &conn[start..end];
            if poly.iter().any(|&i| i >= points.len()) {
                return Err(format!("{file}: polygon refers to a missing point"));
            }
            for k in 1..poly.len() - 1 {
                triangles.push([poly[0], poly[k], poly[k + 1]]);
            }
            start = end;
        }
        if triangles.is_empty() {
            return Err(format!("{file}: no polygons"));
        }
        Ok(Mesh { file: file.to_string(), points, triangles })
    }

    /// The vertices, in file order, for which `keep` holds.
    pub fn vertices_where(&self, keep: impl Fn(&Vec3) -> bool) -> Vec<Vec3> {
        self.points.iter().filter(|p| keep(p)).copied().collect()
    }

    /// The point of the surface nearest to `p`.
    pub fn closest_point(&self, p: &Vec3) -> Vec3 {
        let mut best = (f64::INFINITY, self.points[0]);
        for t in &self.triangles {
            let q = closest_on_triangle(p, &self.points[t[0]], &self.points[t[1]], &self.points[t[2]]);
            let d = (q - p).norm_squared();
            if d < best.0 {
                best = (d, q);
            }
        }
        best.1
    }

    /// Where the surface crosses the plane through `c` with normal `n`: the crossing points of
    /// every triangle edge that straddles the plane (a cross-section outline, unordered).
    pub fn section(&self, c: &Vec3, n: &Vec3) -> Vec<Vec3> {
        let mut out = Vec::new();
        for t in &self.triangles {
            let v = [self.points[t[0]], self.points[t[1]], self.points[t[2]]];
            let d = v.map(|p| (p - c).dot(n));
            for i in 0..3 {
                let j = (i + 1) % 3;
                if (d[i] < 0.0) != (d[j] < 0.0) {
                    let s = d[i] / (d[i] - d[j]);
                    out.push(v[i] + (v[j] - v[i]) * s);
                }
            }
        }
        out
    }
}

/// The point of triangle `abc` nearest to `p` (by the triangle's Voronoi regions).
pub fn closest_on_triangle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let den = 1.0 / (va + vb + vc);
    a + ab * (vb * den) + ac * (vc * den)
}

/// The point of `pts` farthest along `dir`; ties (within 1e-9 m) are averaged so the choice
/// does not depend on vertex order. `None` when `pts` is empty.
pub fn extreme(pts: &[Vec3], dir: &Vec3) -> Option<Vec3> {
    let best = pts.iter().map(|p| p.dot(dir)).fold(f64::NEG_INFINITY, f64::max);
    let tied: Vec<&Vec3> = pts.iter().filter(|p| p.dot(dir) >= best - 1e-9).collect();
    (!tied.is_empty()).then(|| tied.iter().fold(Vec3::zeros(), |a, p| a + **p) / tied.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE: &str = r#"<?xml version="1.0"?>
<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">
 <PolyData>
  <Piece NumberOfPoints="8" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="6">
   <Points>
    <DataArray type="Float32" NumberOfComponents="3" format="ascii">
     0 0 0  1 0 0  1 1 0  0 1 0  0 0 1  1 0 1  1 1 1  0 1 1
    </DataArray>
   </Points>
   <Polys>
    <DataArray type="Int32" Name="connectivity" format="ascii">
     0 3 2 1  4 5 6 7  0 1 5 4  2 3 7 6  0 4 7 3  1 2 6 5
    </DataArray>
    <DataArray type="Int32" Name="offsets" format="ascii"> 4 8 12 16 20 24 </DataArray>
   </Polys>
  </Piece>
 </PolyData>
</VTKFile>"#;

    #[test]
    fn parses_and_queries_a_cube() {
        let m = Mesh::parse(CUBE, "cube.vtp").unwrap();
        assert_eq!(m.points.len(), 8);
        assert_eq!(m.triangles.len(), 12);
        let q = m.closest_point(&Vec3::new(0.5, 0.5, 3.0));
        assert!((q - Vec3::new(0.5, 0.5, 1.0)).norm() < 1e-12);
        let q = m.closest_point(&Vec3::new(2.0, 2.0, 2.0));
        assert!((q - Vec3::new(1.0, 1.0, 1.0)).norm() < 1e-12);
        let s = m.section(&Vec3::new(0.5, 0.5, 0.5), &Vec3::z());
        assert!(!s.is_empty() && s.iter().all(|p| (p.z - 0.5).abs() < 1e-12));
        // The four vertices at x = 1 tie: their mean is returned.
        let e = extreme(&m.points, &Vec3::x()).unwrap();
        assert!((e - Vec3::new(1.0, 0.5, 0.5)).norm() < 1e-12);
    }

    #[test]
    fn refuses_binary_arrays() {
        let bad = CUBE.replacen("format=\"ascii\"", "format=\"binary\"", 1);
        assert!(Mesh::parse(&bad, "cube.vtp").unwrap_err().contains("ascii"));
    }
}
