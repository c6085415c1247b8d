//! The three components gait2392 lacks (method.md §6), derived from documented anatomy with
//! geometric constructions on gait2392's attachment points and bone meshes. Each function
//! returns the path and the lead of its source note, which states the rule and the numbers it
//! gave. Frames: pelvis and femur_r (thigh) body frames, m.

use super::landmarks::{KeyPoints, PATELLAR_K, distance_from_epicondylar_axis};
use super::vtp::{Mesh, extreme};
use super::{Gait2392, mm, mm3, round_point};
use kneeload::anatomy::SegmentKind;
use kneeload::geom::{Mat3, Vec3, perpendicular_unit, unit};
use kneeload::model::database::DbPathPoint;
use std::collections::{BTreeMap, VecDeque};

/// Pixel size of the sagittal projection used to find the obturator foramen, m.
const FORAMEN_PIXEL: f64 = 0.0005;
/// Fibre angle of vastus medialis oblique to the femoral shaft in the frontal plane, deg
/// (Lieb & Perry 1968: 50-55 deg).
pub const VMO_ANGLE_DEG: f64 = 50.0;
/// The VMO origin is kept at least this many patellar-cylinder radii (at the default k) from
/// the epicondylar axis, so it stays outside the cylinder for k up to 0.5 x this factor.
pub const VMO_CLEARANCE: f64 = 1.25;
/// Cross-sections of the femoral neck keep outline points within this distance of the neck
/// axis (the neck is ~1.5 cm in radius; the shaft and trochanters lie farther), m.
const NECK_RADIUS_LIMIT: f64 = 0.03;

/// The obturator foramen of the hemipelvis mesh, from its sagittal projection.
#[derive(Clone, Debug)]
pub struct Foramen {
    /// Centroid of the hole in the sagittal (X-Y) projection, pelvis frame, m.
    pub centre_xy: [f64; 2],
    /// Medial (internal, pelvic-cavity) surface of the bony rim at the centroid: Z of the
    /// plane fitted through the rim's most medial surface points, m.
    pub inner_z: f64,
    /// Lateral (external) surface of the rim at the centroid, m.
    pub outer_z: f64,
    /// Area of the hole in projection, m².
    pub area: f64,
}

/// Least-squares plane z = c0 + c1 x + c2 y through the points; its value at (x, y).
fn plane_z_at(pts: &[[f64; 3]], x: f64, y: f64) -> Result<f64, String> {
    let mut a = Mat3::zeros();
    let mut b = Vec3::zeros();
    for p in pts {
        let r = Vec3::new(1.0, p[0], p[1]);
        a += r * r.transpose();
        b += r * p[2];
    }
    let c = a.lu().solve(&b).ok_or("degenerate obturator foramen rim")?;
    Ok(c[0] + c[1] * x + c[2] * y)
}

/// Find the obturator foramen: project the hemipelvis mesh onto its sagittal plane (X-Y) on a
/// FORAMEN_PIXEL grid; the empty pixels not connected to the image border are holes through the
/// bone; the largest hole below the hip joint centre is the obturator foramen.
pub fn obturator_foramen(pelvis: &Mesh, hjc: &Vec3) -> Result<Foramen, String> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &pelvis.points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let margin = 6.0 * FORAMEN_PIXEL;
    let (x0, y0) = (lo[0] - margin, lo[1] - margin);
    let nx = ((hi[0] - lo[0] + 2.0 * margin) / FORAMEN_PIXEL).ceil() as usize;
    let ny = ((hi[1] - lo[1] + 2.0 * margin) / FORAMEN_PIXEL).ceil() as usize;
    let centre = |i: usize, j: usize| (x0 + (i as f64 + 0.5) * FORAMEN_PIXEL, y0 + (j as f64 + 0.5) * FORAMEN_PIXEL);
    let idx = |i: usize, j: usize| i * ny + j;
    let mut filled = vec![false; nx * ny];
    let mut zmin = vec![f64::INFINITY; nx * ny];
    let mut zmax = vec![f64::NEG_INFINITY; nx * ny];
    for t in &pelvis.triangles {
        let [a, b, c] = t.map(|k| pelvis.points[k]);
        let den = (b.y - c.y) * (a.x - c.x) + (c.x - b.x) * (a.y - c.y);
        if den.abs() < 1e-14 {
            continue; // edge-on in projection
        }
        let i0 = ((a.x.min(b.x).min(c.x) - x0) / FORAMEN_PIXEL).floor().max(0.0) as usize;
        let i1 = (((a.x.max(b.x).max(c.x) - x0) / FORAMEN_PIXEL).ceil() as usize).min(nx - 1);
        let j0 = ((a.y.min(b.y).min(c.y) - y0) / FORAMEN_PIXEL).floor().max(0.0) as usize;
        let j1 = (((a.y.max(b.y).max(c.y) - y0) / FORAMEN_PIXEL).ceil() as usize).min(ny - 1);
        for i in i0..=i1 {
            for j in j0..=j1 {
                let (x, y) = centre(i, j);
                let l1 = ((b.y - c.y) * (x - c.x) + (c.x - b.x) * (y - c.y)) / den;
                let l2 = ((c.y - a.y) * (x - c.x) + (a.x - c.x) * (y - c.y)) / den;
                let l3 = 1.0 - l1 - l2;
                if l1 >= 0.0 && l2 >= 0.0 && l3 >= 0.0 {
                    let z = l1 * a.z + l2 * b.z + l3 * c.z;
                    let k = idx(i, j);
                    filled[k] = true;
                    zmin[k] = zmin[k].min(z);
                    zmax[k] = zmax[k].max(z);
                }
            }
        }
    }
    let neighbours = |i: usize, j: usize| {
        let mut v = Vec::with_capacity(4);
        if i > 0 {
            v.push((i - 1, j));
        }
        if i + 1 < nx {
            v.push((i + 1, j));
        }
        if j > 0 {
            v.push((i, j - 1));
        }
        if j + 1 < ny {
            v.push((i, j + 1));
        }
        v
    };
    // Label empty regions (4-connected); those touching the border are outside the bone.
    let mut label = vec![0usize; nx * ny];
    let mut regions: Vec<(Vec<(usize, usize)>, bool)> = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            if filled[idx(i, j)] || label[idx(i, j)] != 0 {
                continue;
            }
            let id = regions.len() + 1;
            let mut cells = Vec::new();
            let mut border = false;
            let mut queue = VecDeque::from([(i, j)]);
            label[idx(i, j)] = id;
            while let Some((a, b)) = queue.pop_front() {
                cells.push((a, b));
                border |= a == 0 || b == 0 || a + 1 == nx || b + 1 == ny;
                for (c, d) in neighbours(a, b) {
                    if !filled[idx(c, d)] && label[idx(c, d)] == 0 {
                        label[idx(c, d)] = id;
                        queue.push_back((c, d));
                    }
                }
            }
            regions.push((cells, border));
        }
    }
    let centroid = |cells: &[(usize, usize)]| {
        let (sx, sy) = cells.iter().fold((0.0, 0.0), |(sx, sy), &(i, j)| {
            let (x, y) = centre(i, j);
            (sx + x, sy + y)
        });
        (sx / cells.len() as f64, sy / cells.len() as f64)
    };
    let (best, (cells, _)) = regions
        .iter()
        .enumerate()
        .filter(|(_, (cells, border))| !border && centroid(cells).1 < hjc.y)
        .max_by_key(|(_, (cells, _))| cells.len())
        .ok_or_else(|| format!("{}: no hole below the hip joint centre in the sagittal projection (obturator foramen)", pelvis.file))?;
    let id = best + 1;
    let (cx, cy) = centroid(cells);
    let mut inner = Vec::new();
    let mut outer = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            let k = idx(i, j);
            if filled[k] && neighbours(i, j).iter().any(|&(a, b)| label[idx(a, b)] == id) {
                let (x, y) = centre(i, j);
                inner.push([x, y, zmin[k]]);
                outer.push([x, y, zmax[k]]);
            }
        }
    }
    Ok(Foramen {
        centre_xy: [cx, cy],
        inner_z: plane_z_at(&inner, cx, cy)?,
        outer_z: plane_z_at(&outer, cx, cy)?,
        area: cells.len() as f64 * FORAMEN_PIXEL * FORAMEN_PIXEL,
    })
}

fn fixed_points(g: &Gait2392, muscle: &str) -> Result<Vec<(String, Vec3)>, String> {
    let m = g.muscle(muscle)?;
    let zero = BTreeMap::new();
    Ok(m.points.iter().map(|p| (p.body().to_string(), p.location(&zero))).collect())
}

fn point(seg: SegmentKind, p: &Vec3) -> DbPathPoint {
    DbPathPoint { segment: seg, point: round_point(p), active: None }
}

/// Obturator internus: origin on the internal surface of the obturator membrane, a via at the
/// lesser sciatic notch (where the tendon turns ~90 degrees to leave the pelvis), and the
/// insertion shared with the gemelli on the medial face of the greater trochanter.
///
/// Rule: origin = the obturator foramen centroid ([`obturator_foramen`]) on the rim's medial
/// (internal) surface plane; via = gait2392's gemelli origin (gem_r, first point), which lies
/// between the ischial spine and tuberosity, i.e. at the notch; insertion = gait2392's gemelli
/// insertion (gem_r, last point). Pelvis -> pelvis -> thigh.
pub fn obturator_internus(g: &Gait2392) -> Result<(Vec<DbPathPoint>, String), String> {
    let hjc = g.pose("femur_r")?.origin;
    let f = obturator_foramen(g.mesh("pelvis.vtp")?, &hjc)?;
    let gem = fixed_points(g, "gem_r")?;
    if gem.len() != 2 || gem[0].0 != "pelvis" || gem[1].0 != "femur_r" {
        return Err("gem_r is expected to run pelvis -> femur_r with two points".into());
    }
    let origin = Vec3::new(f.centre_xy[0], f.centre_xy[1], f.inner_z);
    let path = vec![point(SegmentKind::Pelvis, &origin), point(SegmentKind::Pelvis, &gem[0].1), point(SegmentKind::Thigh, &gem[1].1)];
    let lead = format!(
        "Derived: gait2392 has no obturator internus. Origin on the internal surface of the obturator membrane: the centroid \
         of the obturator foramen, found as the largest hole below the hip joint centre in the sagittal projection of \
         pelvis.vtp ({} mm² in projection), placed on the plane fitted through the foramen rim's medial (pelvic) surface: \
         {}. Via at the lesser sciatic notch, around which the tendon turns to leave the pelvis: gait2392's gemelli origin \
         (gem_r), which lies between the ischial spine and tuberosity. Insertion shared with the gemelli (anatomically one \
         tendon, triceps coxae): gait2392's gem_r femoral insertion. So at the hip it acts along the gemelli's line",
        mm(f.area * 1000.0),
        mm3(&origin)
    );
    Ok((path, lead))
}

/// Obturator externus: origin on the external surface of the obturator membrane, passing
/// below and then behind the femoral neck into the trochanteric fossa (method.md §6: pelvis ->
/// thigh with two thigh vias).
///
/// Rule, in the femur_r frame (origin = femoral head centre H, checked to be the hip joint
/// centre): neck axis a = unit(GT - H). Insertion F = the femur_r.vtp surface point nearest the
/// midpoint of gait2392's gemelli and quadratus femoris femoral insertions, which bracket the
/// trochanteric fossa (the common obturator internus/gemelli tendon above, the quadrate tubercle
/// below and behind). Via 1 (below the neck) = the most inferior point of the neck's cross-
/// section halfway from H to GT. Via 2 (behind the neck) = the most postero-inferior point of the
/// neck's cross-section halfway between via 1's section and F's, so the path spirals under and
/// behind the neck as the tendon does. Origin = the foramen centroid on the rim's lateral
/// surface plane.
pub fn obturator_externus(g: &Gait2392, keys: &KeyPoints) -> Result<(Vec<DbPathPoint>, String), String> {
    let hjc = g.pose("femur_r")?.origin;
    let f = obturator_foramen(g.mesh("pelvis.vtp")?, &hjc)?;
    let femur = g.mesh("femur_r.vtp")?;
    let head = g.point_in("pelvis", &hjc, "femur_r")?;
    if head.norm() > 1e-9 {
        return Err("the femur_r origin is not the hip joint centre; the neck rule assumes it".into());
    }
    let neck = keys.gt - head;
    let len = neck.norm();
    let a = neck / len;
    let inferior = perpendicular_unit(&-Vec3::y(), &a).ok_or("neck axis is vertical")?;
    let posterior = perpendicular_unit(&-Vec3::x(), &a).ok_or("neck axis is antero-posterior")?;
    let postero_inferior = unit(&(inferior + posterior)).ok_or("degenerate neck directions")?;

    let gem_ins = g.last_point_in("femur_r", "gem_r")?;
    let qf_ins = g.last_point_in("femur_r", "quad_fem_r")?;
    let fossa = femur.closest_point(&((gem_ins + qf_ins) / 2.0));
    let f_fossa = (fossa - head).dot(&a) / len;
    let f1 = 0.5;
    if f_fossa <= f1 {
        return Err(format!(
            "the trochanteric fossa lies only {f_fossa:.2} of the way along the neck; the via rule needs it beyond the neck's middle"
        ));
    }
    let f2 = 0.5 * (f1 + f_fossa);
    let outline = |frac: f64| {
        let c = head + a * (frac * len);
        femur
            .section(&c, &a)
            .into_iter()
            .filter(|p| {
                let d = p - c;
                (d - a * a.dot(&d)).norm() <= NECK_RADIUS_LIMIT
            })
            .collect::<Vec<_>>()
    };
    let via1 = extreme(&outline(f1), &inferior).ok_or("empty femoral neck section (via 1)")?;
    let via2 = extreme(&outline(f2), &postero_inferior).ok_or("empty femoral neck section (via 2)")?;
    let origin = Vec3::new(f.centre_xy[0], f.centre_xy[1], f.outer_z);
    let path = vec![
        point(SegmentKind::Pelvis, &origin),
        point(SegmentKind::Thigh, &via1),
        point(SegmentKind::Thigh, &via2),
        point(SegmentKind::Thigh, &fossa),
    ];
    let lead = format!(
        "Derived: gait2392 has no obturator externus. Origin on the external surface of the obturator membrane: the obturator \
         foramen centroid (largest hole below the hip joint centre in the sagittal projection of pelvis.vtp) on the plane \
         fitted through the rim's lateral surface: {}. Insertion in the trochanteric fossa: the femur_r.vtp surface point \
         nearest the midpoint of gait2392's gem_r and quad_fem_r femoral insertions, which bracket the fossa: {}. Femoral neck \
         axis from the head centre (femur_r origin) to RGT. Via 1 below the neck: the most inferior point of the femur_r.vtp \
         cross-section at {f1:.2} of the neck axis: {}. Via 2 behind the neck: the most postero-inferior point of the \
         cross-section at {f2:.2} (halfway to the fossa's {f_fossa:.2}): {}. The tendon thus passes below and behind the neck",
        mm3(&origin),
        mm3(&fossa),
        mm3(&via1),
        mm3(&via2)
    );
    Ok((path, lead))
}

/// Vastus medialis oblique: the distal, oblique fibres of vastus medialis, arising from the
/// adductor magnus tendon just above the adductor tubercle and running to the superomedial
/// patella at ~50 degrees to the femoral shaft in the frontal plane (Lieb & Perry 1968; Bose
/// et al. 1980); in KneeLoad it shares the quadriceps' wrap and tibial-tuberosity insertion.
///
/// Rule, femur_r frame, reference posture:
/// 1. P = gait2392's vastus medialis patellar point (vas_med_r moving point at knee angle 0).
/// 2. Shaft axis u = principal axis of the femur_r.vtp vertices between 25 % and 75 % of the
///    way from the hip joint centre to the epicondyle midpoint, pointing proximally.
/// 3. Frontal plane: spanned by u and the epicondylar axis e = unit(LE - ME); m = the medial
///    direction in it (-e made perpendicular to u); n = its normal, pointing anteriorly.
/// 4. The fibre line through P in that plane at VMO_ANGLE_DEG to u, running proximally and
///    medially, meets the frontal projection of the adductor magnus tendon (gait2392 add_mag3_r
///    from its ischial origin to the adductor tubercle) at O0: the origin's frontal position.
/// 5. O0 is inside KneeLoad's patellar cylinder (which stands in for the condyles), so it is moved
///    anteriorly along n until it is VMO_CLEARANCE cylinder radii from the epicondylar axis; this
///    keeps its frontal projection, hence the 50 degree obliquity.
pub fn vastus_medialis_oblique(g: &Gait2392, keys: &KeyPoints) -> Result<(Vec<DbPathPoint>, String), String> {
    let vm = g.muscle("vas_med_r")?;
    let moving = vm
        .points
        .iter()
        .find(|p| matches!(p, super::osim::OsimPathPoint::Moving { .. }))
        .ok_or("vas_med_r has no patellar moving point")?;
    let zero = BTreeMap::new();
    let pat = g.point_in(moving.body(), &moving.location(&zero), "femur_r")?;

    let femur = g.mesh("femur_r.vtp")?;
    let hjc = g.point_in("pelvis", &g.pose("femur_r")?.origin, "femur_r")?;
    let kjc = keys.kjc();
    let along = (kjc - hjc).normalize();
    let flen = (kjc - hjc).norm();
    let shaft: Vec<Vec3> = femur.vertices_where(|p| {
        let s = (p - hjc).dot(&along);
        s >= 0.25 * flen && s <= 0.75 * flen
    });
    if shaft.len() < 10 {
        return Err(format!("femur_r.vtp: only {} diaphysis vertices", shaft.len()));
    }
    let c = shaft.iter().fold(Vec3::zeros(), |s, p| s + p) / shaft.len() as f64;
    let cov = shaft.iter().fold(Mat3::zeros(), |s, p| s + (p - c) * (p - c).transpose());
    let eig = cov.symmetric_eigen();
    let imax = (0..3).max_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j])).unwrap_or(0);
    let mut u: Vec3 = eig.eigenvectors.column(imax).into_owned();
    if u.dot(&(hjc - kjc)) < 0.0 {
        u = -u;
    }
    let e = (keys.le - keys.me).normalize();
    let medial = perpendicular_unit(&-e, &u).ok_or("epicondylar axis parallel to the shaft")?;
    let mut n = u.cross(&medial).normalize();
    if n.x < 0.0 {
        n = -n;
    }
    let ang = VMO_ANGLE_DEG.to_radians();
    let d = u * ang.cos() + medial * ang.sin();

    let am = fixed_points(g, "add_mag3_r")?;
    let (b0, p0) = am.first().ok_or("add_mag3_r has no points")?;
    let (b1, p1) = am.last().ok_or("add_mag3_r has no points")?;
    let a_origin = g.point_in(b0, p0, "femur_r")?;
    let a_ins = g.point_in(b1, p1, "femur_r")?;
    let tendon = a_origin - a_ins;
    // Frontal-plane components (u, medial) of P + t d = A + s tendon.
    let m2 = nalgebra::Matrix2::new(d.dot(&u), -tendon.dot(&u), d.dot(&medial), -tendon.dot(&medial));
    let rhs = nalgebra::Vector2::new((a_ins - pat).dot(&u), (a_ins - pat).dot(&medial));
    let ts = m2.lu().solve(&rhs).ok_or("VMO fibre line parallel to the adductor magnus tendon")?;
    let (t, s) = (ts[0], ts[1]);
    if t <= 0.0 || !(0.0..=1.0).contains(&s) {
        return Err(format!("VMO construction: the fibre line meets the adductor magnus tendon outside it (t = {t:.3} m, s = {s:.3})"));
    }
    let o0 = a_ins + tendon * s;
    let radius = PATELLAR_K * (keys.le - keys.me).norm();
    let target = VMO_CLEARANCE * radius;
    let r0 = distance_from_epicondylar_axis(&o0, &keys.le, &keys.me);
    // Smallest shift lambda >= 0 along n with distance(o0 + lambda n) = target (a quadratic).
    let w = {
        let v = o0 - keys.me;
        v - e * e.dot(&v)
    };
    let np = n - e * e.dot(&n);
    let lambda = if r0 >= target {
        0.0
    } else {
        let (qa, qb, qc) = (np.norm_squared(), 2.0 * w.dot(&np), w.norm_squared() - target * target);
        (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa)
    };
    let origin = o0 + n * lambda;
    let r1 = distance_from_epicondylar_axis(&origin, &keys.le, &keys.me);
    let rel = origin - pat;
    let frontal_angle = rel.dot(&medial).atan2(rel.dot(&u)).to_degrees();
    let shaft_tilt = u.z.atan2(u.y).to_degrees();
    let path = vec![point(SegmentKind::Thigh, &origin), point(SegmentKind::Shank, &keys.tt)];
    let lead = format!(
        "Derived: gait2392 has no vastus medialis oblique (VMO), the distal, oblique fibres of vastus medialis, which arise from \
         the adductor magnus tendon above the adductor tubercle (Bose et al. 1980) and run to the superomedial patella at 50-55 deg \
         to the femoral shaft in the frontal plane (Lieb & Perry 1968). Construction in femur_r: P = vas_med_r's patellar point at \
         knee angle 0, {}; femoral shaft axis = principal axis of the femur_r.vtp vertices between 25 % and 75 % of the hip-to-knee \
         length ({shaft_tilt:.1} deg from femur_r Y in the frontal plane); the fibre line through P at {VMO_ANGLE_DEG} deg to the \
         shaft, proximal and medial in the frontal plane (shaft and epicondylar axis), meets the frontal projection of the adductor \
         magnus tendon (add_mag3_r, ischium to adductor tubercle) at {} ({} mm above the tubercle along the tendon); that point \
         lies {} mm from the epicondylar axis, inside the patellar cylinder ({} mm) that stands in for the condyles, so it is moved \
         anteriorly, normal to the frontal plane, by {} mm to {} radii ({} mm): origin {}, at {frontal_angle:.1} deg to the shaft \
         in the frontal plane. Same patellar-cylinder wrap and tibial-tuberosity insertion (RTT) as the other quadriceps",
        mm3(&pat),
        mm3(&o0),
        mm(s * tendon.norm()),
        mm(r0),
        mm(radius),
        mm(lambda),
        VMO_CLEARANCE,
        mm(r1),
        mm3(&origin)
    );
    Ok((path, lead))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square plate 0..10 cm in X and Y with a 2 x 4 cm window (x 3-5 cm, y 2-6 cm), its
    /// medial face at z = 1 cm and its lateral face at z = 3 cm (no rims: only the two faces
    /// project, which is all the foramen search looks at).
    fn plate_with_window() -> Mesh {
        let xs = [0.0, 0.03, 0.05, 0.10];
        let ys = [0.0, 0.02, 0.06, 0.10];
        let mut points = Vec::new();
        let mut triangles = Vec::new();
        for z in [0.01, 0.03] {
            let base = points.len();
            for &y in &ys {
                for &x in &xs {
                    points.push(Vec3::new(x, y, z));
                }
            }
            for j in 0..3 {
                for i in 0..3 {
                    if (i, j) == (1, 1) {
                        continue; // the window
                    }
                    let k = base + j * 4 + i;
                    triangles.push([k, k + 1, k + 5]);
                    triangles.push([k, k + 5, k + 4]);
                }
            }
        }
        Mesh { file: "plate.vtp".into(), points, triangles }
    }

    #[test]
    fn finds_the_window_of_a_plate_as_the_foramen() {
        let f = obturator_foramen(&plate_with_window(), &Vec3::new(0.0, 0.2, 0.0)).unwrap();
        assert!((f.centre_xy[0] - 0.04).abs() < 1e-9 && (f.centre_xy[1] - 0.04).abs() < 1e-9, "{:?}", f.centre_xy);
        assert!((f.inner_z - 0.01).abs() < 1e-9 && (f.outer_z - 0.03).abs() < 1e-9);
        assert!((f.area - 0.0008).abs() < 0.0001 * 0.0008 + 2e-6, "{}", f.area);
    }

    #[test]
    fn a_hole_above_the_hip_centre_is_not_the_foramen() {
        assert!(obturator_foramen(&plate_with_window(), &Vec3::new(0.0, -0.2, 0.0)).is_err());
    }
}
