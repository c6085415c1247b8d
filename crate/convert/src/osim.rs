//! Reading an OpenSim 4 model file (`.osim`, XML) with the parts the converter needs: bodies
//! and their attached meshes, the joints with their offset frames and spatial transforms, and the
//! muscles' path points. Lengths in metres, angles in radians, as in the file.

use super::spline::SimmSpline;
use kneeload::geom::{Mat3, Pose, Vec3};
use roxmltree::Node;
use std::collections::BTreeMap;

/// A function of one generalised coordinate, as used by joints and moving path points.
#[derive(Clone, Debug, PartialEq)]
pub enum Function {
    /// `Constant`: a fixed value.
    Constant(f64),
    /// `LinearFunction`: `slope * q + intercept`.
    Linear {
        /// Slope (first coefficient in the file).
        slope: f64,
        /// Intercept (second coefficient).
        intercept: f64,
    },
    /// `SimmSpline`.
    Spline(SimmSpline),
}

impl Function {
    /// The function's value at `q`.
    pub fn eval(&self, q: f64) -> f64 {
        match self {
            Function::Constant(v) => *v,
            Function::Linear { slope, intercept } => slope * q + intercept,
            Function::Spline(s) => s.eval(q),
        }
    }
}

/// One of the six axes of a `CustomJoint`'s `SpatialTransform`.
#[derive(Clone, Debug, PartialEq)]
pub struct TransformAxis {
    /// `rotation1` ... `translation3`.
    pub name: String,
    /// The coordinate driving it (`None` when the list is empty: a constant).
    pub coordinate: Option<String>,
    /// The axis, unit vector in the joint's parent offset frame.
    pub axis: Vec3,
    /// The displacement (rad or m) as a function of the coordinate.
    pub function: Function,
}

impl TransformAxis {
    /// Whether this is one of the three rotation axes.
    pub fn is_rotation(&self) -> bool {
        self.name.starts_with("rotation")
    }
}

/// A `CustomJoint` between two bodies.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Joint name (`knee_r`).
    pub name: String,
    /// Parent body name (`femur_r`).
    pub parent_body: String,
    /// Child body name (`tibia_r`).
    pub child_body: String,
    /// The parent offset frame in the parent body frame.
    pub parent_offset: Pose,
    /// The child offset frame in the child body frame.
    pub child_offset: Pose,
    /// Coordinate names of the joint.
    pub coordinates: Vec<String>,
    /// The six transform axes, in file order (rotations first).
    pub axes: Vec<TransformAxis>,
}

impl Joint {
    /// The child body frame expressed in the parent body frame with the joint's coordinates set
    /// to the values in `q` (missing coordinates count as 0).
    ///
    /// At most one non-zero rotation is supported (gait2392's knee flexed, or any joint at the
    /// zero posture): with one, the rotation is about its axis whatever the order; OpenSim
    /// composes two or more in a way this converter does not need to reproduce, so they are
    /// reported as an error rather than guessed.
    pub fn child_in_parent(&self, q: &BTreeMap<String, f64>) -> Result<Pose, String> {
        let mut translation = Vec3::zeros();
        let mut rot = Mat3::identity();
        let mut turned: Option<&str> = None;
        for ax in &self.axes {
            let value = ax.function.eval(ax.coordinate.as_ref().and_then(|c| q.get(c)).copied().unwrap_or(0.0));
            if ax.is_rotation() {
                if value.abs() > 1e-12 {
                    if let Some(first) = turned {
                        return Err(format!(
                            "joint {}: {first} and {} are both non-zero at this posture; only one joint rotation at a time is supported",
                            self.name, ax.name
                        ));
                    }
                    turned = Some(&ax.name);
                    let axis = nalgebra::Unit::try_new(ax.axis, 1e-12)
                        .ok_or_else(|| format!("joint {}: {} has a zero axis", self.name, ax.name))?;
                    rot = *nalgebra::Rotation3::from_axis_angle(&axis, value).matrix();
                }
            } else {
                translation += ax.axis * value;
            }
        }
        let mobilizer = Pose { rot, origin: translation };
        Ok(self.parent_offset.compose(&mobilizer).compose(&self.child_offset.inverse()))
    }

    /// The rotation axis driven by `coordinate` and the slope of its (linear) function, if any.
    pub fn rotation_of(&self, coordinate: &str) -> Option<(&TransformAxis, f64)> {
        self.axes.iter().filter(|a| a.is_rotation() && a.coordinate.as_deref() == Some(coordinate)).find_map(|a| match a.function {
            Function::Linear { slope, .. } => Some((a, slope)),
            _ => None,
        })
    }
}

/// A mesh attached to a body.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshRef {
    /// The `.vtp` file name.
    pub file: String,
    /// The mesh's scale factors (1 1 1 in gait2392).
    pub scale: Vec3,
    /// The frame it is attached to (`..` = the body itself).
    pub socket_frame: String,
}

/// One point of a muscle path as written in the model.
#[derive(Clone, Debug, PartialEq)]
pub enum OsimPathPoint {
    /// `PathPoint`: fixed in a body.
    Fixed {
        /// Point name.
        name: String,
        /// Body the point is fixed to.
        body: String,
        /// Location in the body frame, m.
        location: Vec3,
    },
    /// `ConditionalPathPoint`: part of the path only while a coordinate is in `range` (rad).
    Conditional {
        /// Point name.
        name: String,
        /// Body the point is fixed to.
        body: String,
        /// Location in the body frame, m.
        location: Vec3,
        /// Controlling coordinate name (`knee_angle_r`).
        coordinate: String,
        /// Active range of that coordinate, rad, `[min, max]`.
        range: [f64; 2],
    },
    /// `MovingPathPoint`: its location in the body frame is a function of coordinates.
    Moving {
        /// Point name.
        name: String,
        /// Body the point's location is expressed in.
        body: String,
        /// Coordinates driving x, y, z.
        coordinates: [String; 3],
        /// x, y, z as functions (m).
        functions: Box<[Function; 3]>,
    },
}

impl OsimPathPoint {
    /// The point's name.
    pub fn name(&self) -> &str {
        match self {
            OsimPathPoint::Fixed { name, .. } | OsimPathPoint::Conditional { name, .. } | OsimPathPoint::Moving { name, .. } => name,
        }
    }
    /// The body whose frame the point is given in.
    pub fn body(&self) -> &str {
        match self {
            OsimPathPoint::Fixed { body, .. } | OsimPathPoint::Conditional { body, .. } | OsimPathPoint::Moving { body, .. } => body,
        }
    }
    /// Location in the body frame, with moving points evaluated at the coordinate values `q`
    /// (missing coordinates count as 0).
    pub fn location(&self, q: &BTreeMap<String, f64>) -> Vec3 {
        match self {
            OsimPathPoint::Fixed { location, .. } | OsimPathPoint::Conditional { location, .. } => *location,
            OsimPathPoint::Moving { coordinates, functions, .. } => {
                let v = |i: usize| functions[i].eval(q.get(&coordinates[i]).copied().unwrap_or(0.0));
                Vec3::new(v(0), v(1), v(2))
            }
        }
    }
}

/// A muscle's path.
#[derive(Clone, Debug, PartialEq)]
pub struct OsimMuscle {
    /// Muscle name (`vas_med_r`).
    pub name: String,
    /// XML element type (`Thelen2003Muscle`).
    pub kind: String,
    /// Path points, origin first.
    pub points: Vec<OsimPathPoint>,
    /// Number of wrap objects the path uses (none in gait2392).
    pub n_wraps: usize,
    /// `max_isometric_force`, N.
    pub max_isometric_force_n: f64,
}

/// The parts of an OpenSim model the converter uses.
#[derive(Clone, Debug, PartialEq)]
pub struct OsimModel {
    /// The model's `name` attribute.
    pub name: String,
    /// The `<credits>` text.
    pub credits: String,
    /// The `<publications>` text.
    pub publications: String,
    /// Total mass of the bodies, kg.
    pub mass_kg: f64,
    /// Body name -> attached meshes.
    pub bodies: BTreeMap<String, Vec<MeshRef>>,
    /// Joints in file order.
    pub joints: Vec<Joint>,
    /// Muscles by name.
    pub muscles: BTreeMap<String, OsimMuscle>,
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    n.children().find(|c| c.is_element() && c.has_tag_name(tag))
}

fn text_of(n: Node, tag: &str, what: &str) -> Result<String, String> {
    child(n, tag).map(|c| c.text().unwrap_or("").trim().to_string()).ok_or_else(|| format!("{what}: missing <{tag}>"))
}

fn numbers(s: &str, what: &str) -> Result<Vec<f64>, String> {
    s.split_whitespace().map(|t| t.parse::<f64>().map_err(|_| format!("{what}: \"{t}\" is not a number"))).collect()
}

fn vec3_of(n: Node, tag: &str, what: &str) -> Result<Vec3, String> {
    let v = numbers(&text_of(n, tag, what)?, what)?;
    if v.len() != 3 {
        return Err(format!("{what}: <{tag}> needs 3 numbers, found {}", v.len()));
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// `/bodyset/femur_r` -> `femur_r`.
fn body_of_socket(s: &str) -> String {
    s.rsplit('/').next().unwrap_or(s).to_string()
}

/// OpenSim's frame orientation: a body-fixed (frame-fixed) X-Y-Z rotation sequence, rad.
fn xyz_body_fixed(a: Vec3) -> Mat3 {
    let r = |axis: Vec3, ang: f64| *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), ang).matrix();
    r(Vec3::x(), a.x) * r(Vec3::y(), a.y) * r(Vec3::z(), a.z)
}

/// A function element (`Constant`, `LinearFunction` or `SimmSpline`).
fn function_from_element(f: Node, what: &str) -> Result<Function, String> {
    match f.tag_name().name() {
        "Constant" => {
            let v = numbers(&text_of(f, "value", what)?, what)?;
            Ok(Function::Constant(*v.first().ok_or_else(|| format!("{what}: empty Constant"))?))
        }
        "LinearFunction" => {
            let v = numbers(&text_of(f, "coefficients", what)?, what)?;
            if v.len() != 2 {
                return Err(format!("{what}: LinearFunction needs 2 coefficients, found {}", v.len()));
            }
            Ok(Function::Linear { slope: v[0], intercept: v[1] })
        }
        "SimmSpline" => {
            let x = numbers(&text_of(f, "x", what)?, what)?;
            let y = numbers(&text_of(f, "y", what)?, what)?;
            Ok(Function::Spline(SimmSpline::new(x, y).map_err(|e| format!("{what}: {e}"))?))
        }
        other => Err(format!("{what}: function type {other} is not supported")),
    }
}

fn offset_frame(joint: Node, socket: &str, what: &str) -> Result<(String, Pose), String> {
    let frame_name = text_of(joint, socket, what)?;
    let frames = child(joint, "frames").ok_or_else(|| format!("{what}: missing <frames>"))?;
    let f = frames
        .children()
        .find(|c| c.is_element() && c.attribute("name") == Some(frame_name.as_str()))
        .ok_or_else(|| format!("{what}: offset frame {frame_name} not found"))?;
    let w = format!("{what}, frame {frame_name}");
    let body = body_of_socket(&text_of(f, "socket_parent", &w)?);
    let t = vec3_of(f, "translation", &w)?;
    let o = vec3_of(f, "orientation", &w)?;
    Ok((body, Pose { rot: xyz_body_fixed(o), origin: t }))
}

fn parse_joint(j: Node) -> Result<Joint, String> {
    let name = j.attribute("name").unwrap_or("").to_string();
    let what = format!("joint {name}");
    let (parent_body, parent_offset) = offset_frame(j, "socket_parent_frame", &what)?;
    let (child_body, child_offset) = offset_frame(j, "socket_child_frame", &what)?;
    let coordinates = child(j, "coordinates")
        .map(|c| c.children().filter(|e| e.has_tag_name("Coordinate")).filter_map(|e| e.attribute("name").map(String::from)).collect())
        .unwrap_or_default();
    let st = child(j, "SpatialTransform").ok_or_else(|| format!("{what}: only CustomJoints with a SpatialTransform are supported"))?;
    let mut axes = Vec::new();
    for ta in st.children().filter(|c| c.has_tag_name("TransformAxis")) {
        let an = ta.attribute("name").unwrap_or("").to_string();
        let w = format!("{what}, {an}");
        let coord = text_of(ta, "coordinates", &w)?;
        let axis = vec3_of(ta, "axis", &w)?;
        let axis = kneeload::geom::unit(&axis).ok_or_else(|| format!("{w}: zero axis"))?;
        let fnode = ta
            .children()
            .find(|c| c.is_element() && c.attribute("name") == Some("function"))
            .ok_or_else(|| format!("{w}: missing function"))?;
        let function = function_from_element(fnode, &w)?;
        axes.push(TransformAxis { name: an, coordinate: (!coord.is_empty()).then_some(coord), axis, function });
    }
    if axes.len() != 6 {
        return Err(format!("{what}: expected 6 transform axes, found {}", axes.len()));
    }
    Ok(Joint { name, parent_body, child_body, parent_offset, child_offset, coordinates, axes })
}

fn parse_path_point(p: Node, muscle: &str) -> Result<Option<OsimPathPoint>, String> {
    let name = p.attribute("name").unwrap_or("").to_string();
    let what = format!("muscle {muscle}, point {name}");
    let kind = p.tag_name().name();
    let body = || text_of(p, "socket_parent_frame", &what).map(|s| body_of_socket(&s));
    match kind {
        "PathPoint" => Ok(Some(OsimPathPoint::Fixed { name: name.clone(), body: body()?, location: vec3_of(p, "location", &what)? })),
        "ConditionalPathPoint" => {
            let r = numbers(&text_of(p, "range", &what)?, &what)?;
            if r.len() != 2 || r[0] >= r[1] {
                return Err(format!("{what}: <range> needs 2 increasing numbers"));
            }
            Ok(Some(OsimPathPoint::Conditional {
                name: name.clone(),
                body: body()?,
                location: vec3_of(p, "location", &what)?,
                coordinate: body_of_socket(&text_of(p, "socket_coordinate", &what)?),
                range: [r[0], r[1]],
            }))
        }
        "MovingPathPoint" => {
            let mut coordinates: [String; 3] = Default::default();
            let mut functions = Vec::new();
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                coordinates[i] = body_of_socket(&text_of(p, &format!("socket_{axis}_coordinate"), &what)?);
                let loc = child(p, &format!("{axis}_location")).ok_or_else(|| format!("{what}: missing <{axis}_location>"))?;
                let f = loc.children().find(|c| c.is_element()).ok_or_else(|| format!("{what}: empty <{axis}_location>"))?;
                functions.push(function_from_element(f, &what)?);
            }
            let functions: [Function; 3] = functions.try_into().map_err(|_| format!("{what}: bad moving point"))?;
            Ok(Some(OsimPathPoint::Moving { name: name.clone(), body: body()?, coordinates, functions: Box::new(functions) }))
        }
        _ => Ok(None),
    }
}

impl OsimModel {
    /// Parse the text of a `.osim` file (`file` names it in messages).
    pub fn parse(text: &str, file: &str) -> Result<OsimModel, String> {
        let doc = roxmltree::Document::parse(text).map_err(|e| format!("{file}: not readable XML: {e}"))?;
        let model = doc.descendants().find(|n| n.has_tag_name("Model")).ok_or_else(|| format!("{file}: no <Model> element"))?;
        let name = model.attribute("name").unwrap_or("").to_string();
        let credits = child(model, "credits").and_then(|c| c.text()).unwrap_or("").trim().to_string();
        let publications = child(model, "publications").and_then(|c| c.text()).unwrap_or("").trim().to_string();

        let mut bodies = BTreeMap::new();
        let mut mass_kg = 0.0;
        let bodyset = child(model, "BodySet").and_then(|b| child(b, "objects")).ok_or_else(|| format!("{file}: no <BodySet>"))?;
        for b in bodyset.children().filter(|c| c.has_tag_name("Body")) {
            let bname = b.attribute("name").unwrap_or("").to_string();
            mass_kg += child(b, "mass")
                .and_then(|c| c.text())
                .and_then(|t| t.trim().parse::<f64>().ok())
                .filter(|m| m.is_finite() && *m >= 0.0)
                .ok_or_else(|| format!("{file}: body {bname}: no <mass>"))?;
            let mut meshes = Vec::new();
            if let Some(g) = child(b, "attached_geometry") {
                for m in g.children().filter(|c| c.has_tag_name("Mesh")) {
                    let what = format!("{file}: body {bname}, mesh");
                    meshes.push(MeshRef {
                        file: text_of(m, "mesh_file", &what)?,
                        scale: vec3_of(m, "scale_factors", &what)?,
                        socket_frame: text_of(m, "socket_frame", &what)?,
                    });
                }
            }
            bodies.insert(bname, meshes);
        }

        let jointset = child(model, "JointSet").and_then(|b| child(b, "objects")).ok_or_else(|| format!("{file}: no <JointSet>"))?;
        let mut joints = Vec::new();
        for j in jointset.children().filter(|c| c.is_element()) {
            if j.has_tag_name("CustomJoint") {
                joints.push(parse_joint(j).map_err(|e| format!("{file}: {e}"))?);
            } else {
                let jn = j.attribute("name").unwrap_or("");
                return Err(format!("{file}: joint {jn} is a {}; only CustomJoint is supported", j.tag_name().name()));
            }
        }

        let forceset = child(model, "ForceSet").and_then(|b| child(b, "objects")).ok_or_else(|| format!("{file}: no <ForceSet>"))?;
        let mut muscles = BTreeMap::new();
        for m in forceset.children().filter(|c| c.is_element()) {
            let Some(gp) = child(m, "GeometryPath") else { continue };
            let mname = m.attribute("name").unwrap_or("").to_string();
            let objects = child(gp, "PathPointSet")
                .and_then(|s| child(s, "objects"))
                .ok_or_else(|| format!("{file}: muscle {mname}: no <PathPointSet>"))?;
            let mut points = Vec::new();
            for p in objects.children().filter(|c| c.is_element()) {
                match parse_path_point(p, &mname).map_err(|e| format!("{file}: {e}"))? {
                    Some(pp) => points.push(pp),
                    None => return Err(format!("{file}: muscle {mname}: path point type {} is not supported", p.tag_name().name())),
                }
            }
            let n_wraps = child(gp, "PathWrapSet")
                .and_then(|s| child(s, "objects"))
                .map(|o| o.children().filter(|c| c.is_element()).count())
                .unwrap_or(0);
            let fmax = child(m, "max_isometric_force")
                .and_then(|c| c.text())
                .and_then(|t| t.trim().parse::<f64>().ok())
                .filter(|f| f.is_finite() && *f > 0.0)
                .ok_or_else(|| format!("{file}: muscle {mname}: no positive <max_isometric_force>"))?;
            muscles.insert(
                mname.clone(),
                OsimMuscle { name: mname, kind: m.tag_name().name().to_string(), points, n_wraps, max_isometric_force_n: fmax },
            );
        }
        Ok(OsimModel { name, credits, publications, mass_kg, bodies, joints, muscles })
    }

    /// The joint whose child is `body`.
    pub fn joint_to(&self, body: &str) -> Option<&Joint> {
        self.joints.iter().find(|j| j.child_body == body)
    }

    /// The joint that owns `coordinate`.
    pub fn joint_of_coordinate(&self, coordinate: &str) -> Option<&Joint> {
        self.joints.iter().find(|j| j.coordinates.iter().any(|c| c == coordinate))
    }

    /// The pose of `body`'s frame in `root`'s frame with every coordinate at the value in `q`
    /// (0 when absent), composing the joints from `root` down to `body`.
    pub fn body_in(&self, body: &str, root: &str, q: &BTreeMap<String, f64>) -> Result<Pose, String> {
        let mut chain = Vec::new();
        let mut b = body.to_string();
        while b != root {
            let j = self.joint_to(&b).ok_or_else(|| format!("body {body} is not below {root} in the joint tree"))?;
            chain.push(j);
            b = j.parent_body.clone();
        }
        let mut pose = Pose::identity();
        for j in chain.iter().rev() {
            pose = pose.compose(&j.child_in_parent(q)?);
        }
        Ok(pose)
    }

    /// The body that carries the mesh file `file`, checked to be attached to the body frame
    /// itself with unit scale.
    pub fn body_of_mesh(&self, file: &str) -> Result<String, String> {
        let (body, m) = self
            .bodies
            .iter()
            .find_map(|(body, meshes)| meshes.iter().find(|m| m.file == file).map(|m| (body, m)))
            .ok_or_else(|| format!("no body of the model carries mesh {file}"))?;
        if m.socket_frame != ".." || (m.scale - Vec3::new(1.0, 1.0, 1.0)).norm() > 1e-12 {
            return Err(format!("mesh {file} on {body} is offset or scaled; not supported"));
        }
        Ok(body.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // One XML text: concat! joins the raw pieces, so its long lines are split in the source only.
    const MODEL: &str = concat!(
        r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
 <Model name="two_links">
  <credits>Someone. Notes: none. License: CC BY 3.0</credits>
  <BodySet name="bodyset"><objects>
   <Body name="a"><mass>2</mass><attached_geometry><Mesh name="g"><socket_frame>..</socket_frame>"#,
        r#"<scale_factors>1 1 1</scale_factors><mesh_file>a.vtp</mesh_file></Mesh></attached_geometry></Body>
   <Body name="b"><mass>1.5</mass></Body>
  </objects></BodySet>
  <JointSet name="jointset"><objects>
   <CustomJoint name="j">
    <socket_parent_frame>a_offset</socket_parent_frame>
    <socket_child_frame>b_offset</socket_child_frame>
    <coordinates><Coordinate name="q"><default_value>0</default_value></Coordinate></coordinates>
    <frames>
     <PhysicalOffsetFrame name="a_offset"><socket_parent>/bodyset/a</socket_parent>"#,
        r#"<translation>0.1 0 0</translation><orientation>0 0 1.5707963267948966</orientation></PhysicalOffsetFrame>
     <PhysicalOffsetFrame name="b_offset"><socket_parent>/bodyset/b</socket_parent>"#,
        r#"<translation>0 0.02 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
    </frames>
    <SpatialTransform>
     <TransformAxis name="rotation1"><coordinates>q</coordinates><axis>0 0 1</axis>"#,
        r#"<LinearFunction name="function"><coefficients> -1 0</coefficients></LinearFunction></TransformAxis>
     <TransformAxis name="rotation2"><coordinates></coordinates><axis>0 1 0</axis>"#,
        r#"<Constant name="function"><value>0</value></Constant></TransformAxis>
     <TransformAxis name="rotation3"><coordinates></coordinates><axis>1 0 0</axis>"#,
        r#"<Constant name="function"><value>0</value></Constant></TransformAxis>
     <TransformAxis name="translation1"><coordinates>q</coordinates><axis>1 0 0</axis>"#,
        r#"<SimmSpline name="function"><x> -1 0 1</x><y> 0.5 0.25 0</y></SimmSpline></TransformAxis>
     <TransformAxis name="translation2"><coordinates></coordinates><axis>0 1 0</axis>"#,
        r#"<Constant name="function"><value>-0.3</value></Constant></TransformAxis>
     <TransformAxis name="translation3"><coordinates></coordinates><axis>0 0 1</axis>"#,
        r#"<Constant name="function"><value>0</value></Constant></TransformAxis>
    </SpatialTransform>
   </CustomJoint>
  </objects></JointSet>
  <ForceSet name="forceset"><objects>
   <Thelen2003Muscle name="m"><max_isometric_force>500</max_isometric_force><GeometryPath name="geometrypath"><PathPointSet><objects>
    <PathPoint name="m-P1"><socket_parent_frame>/bodyset/a</socket_parent_frame><location>0 0.1 0</location></PathPoint>
    <ConditionalPathPoint name="m-P2"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>0 -0.1 0</location>"#,
        r#"<socket_coordinate>/jointset/j/q</socket_coordinate><range>-0.5 0.2</range></ConditionalPathPoint>
    <MovingPathPoint name="m-P3"><socket_parent_frame>/bodyset/b</socket_parent_frame>
     <socket_x_coordinate>/jointset/j/q</socket_x_coordinate>"#,
        r#"<socket_y_coordinate>/jointset/j/q</socket_y_coordinate><socket_z_coordinate>/jointset/j/q</socket_z_coordinate>
     <x_location><SimmSpline><x> -1 1</x><y> 0 0.02</y></SimmSpline></x_location>
     <y_location><SimmSpline><x> -1 1</x><y> -0.2 -0.2</y></SimmSpline></y_location>
     <z_location><SimmSpline><x> -1 1</x><y> 0.01 0.01</y></SimmSpline></z_location>
    </MovingPathPoint>
   </objects></PathPointSet><PathWrapSet><objects/></PathWrapSet></GeometryPath></Thelen2003Muscle>
  </objects></ForceSet>
 </Model>
</OpenSimDocument>"#
    );

    #[test]
    fn reads_joints_offsets_and_path_points() {
        let m = OsimModel::parse(MODEL, "two_links.osim").unwrap();
        assert_eq!(m.name, "two_links");
        assert_eq!(m.mass_kg, 3.5);
        assert_eq!(m.muscles["m"].max_isometric_force_n, 500.0);
        assert_eq!(m.body_of_mesh("a.vtp").unwrap(), "a");
        let j = m.joint_to("b").unwrap();
        assert_eq!((j.parent_body.as_str(), j.child_body.as_str()), ("a", "b"));
        // At q = 0: translation (0.25, -0.3, 0) in the parent offset frame, which is turned 90
        // degrees about Z (frame-fixed X-Y-Z sequence) and sits at (0.1, 0, 0) in body a; the
        // child body origin is 0.02 below its offset frame along its own Y.
        let f = m.body_in("b", "a", &BTreeMap::new()).unwrap();
        let expect_origin = Vec3::new(0.1, 0.0, 0.0) + Vec3::new(0.3, 0.25, 0.0) + Vec3::new(0.02, 0.0, 0.0);
        assert!((f.origin - expect_origin).norm() < 1e-12, "{:?}", f.origin);
        assert!((f.vector_to_parent(&Vec3::x()) - Vec3::y()).norm() < 1e-12);
        // One non-zero rotation turns the child about its axis (here -q about the offset
        // frame's Z); two at once are refused rather than guessed.
        let q = BTreeMap::from([("q".to_string(), 0.3)]);
        let f = m.body_in("b", "a", &q).unwrap();
        let turn = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), -0.3);
        let offset = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let t = Vec3::new(j.axes[3].function.eval(0.3), -0.3, 0.0);
        let expect_origin = Vec3::new(0.1, 0.0, 0.0) + offset * (t + turn * Vec3::new(0.0, -0.02, 0.0));
        assert!((f.origin - expect_origin).norm() < 1e-12, "{:?}", f.origin);
        assert!((f.rot - (offset * turn).matrix()).norm() < 1e-12);
        let two = MODEL.replace(
            "<axis>0 1 0</axis><Constant name=\"function\"><value>0</value>",
            "<axis>0 1 0</axis><Constant name=\"function\"><value>0.1</value>",
        );
        let two = OsimModel::parse(&two, "x.osim").unwrap();
        assert!(two.body_in("b", "a", &BTreeMap::new()).is_ok());
        assert!(two.body_in("b", "a", &q).unwrap_err().contains("only one joint rotation at a time"));
        let (ax, slope) = j.rotation_of("q").unwrap();
        assert_eq!((ax.axis, slope), (Vec3::z(), -1.0));

        let mus = &m.muscles["m"];
        assert_eq!(mus.points.len(), 3);
        assert!(
            matches!(&mus.points[1], OsimPathPoint::Conditional { coordinate, range, .. } if coordinate == "q" && *range == [-0.5, 0.2])
        );
        let moving = mus.points[2].location(&BTreeMap::from([("q".to_string(), 0.0)]));
        assert!((moving - Vec3::new(0.01, -0.2, 0.01)).norm() < 1e-12);
        assert_eq!(mus.points[2].body(), "b");
    }

    #[test]
    fn refuses_unsupported_content() {
        let bad = MODEL.replace("<Constant name=\"function\"><value>-0.3</value></Constant>", "<PolynomialFunction name=\"function\"/>");
        assert!(OsimModel::parse(&bad, "x.osim").unwrap_err().contains("PolynomialFunction is not supported"));
        let bad = MODEL.replace("<range>-0.5 0.2</range>", "<range>0.2 -0.5</range>");
        assert!(OsimModel::parse(&bad, "x.osim").unwrap_err().contains("increasing"));
        let bad = MODEL.replace("<scale_factors>1 1 1</scale_factors>", "<scale_factors>1 2 1</scale_factors>");
        assert!(OsimModel::parse(&bad, "x.osim").unwrap().body_of_mesh("a.vtp").is_err());
    }
}
