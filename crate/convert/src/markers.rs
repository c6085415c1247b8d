//! Reading an OpenSim marker set (`<MarkerSet>` XML): marker name, body and location (m, in
//! the body frame). Both the OpenSim 3 form (`<body>`) and the OpenSim 4 form
//! (`<socket_parent_frame>`) are read.

use kneeload::geom::Vec3;

/// A marker of the set.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Marker name (`R.Knee.Lat`).
    pub name: String,
    /// Body it is fixed to (`femur_r`).
    pub body: String,
    /// Location in the body frame, m.
    pub location: Vec3,
}

/// Parse the text of a marker set file.
pub fn parse_marker_set(text: &str, file: &str) -> Result<Vec<Marker>, String> {
    let doc = roxmltree::Document::parse(text).map_err(|e| format!("{file}: not readable XML: {e}"))?;
    let mut out = Vec::new();
    for m in doc.descendants().filter(|n| n.has_tag_name("Marker")) {
        let name = m.attribute("name").unwrap_or("").to_string();
        let field = |tag: &str| m.children().find(|c| c.has_tag_name(tag)).and_then(|c| c.text()).map(|t| t.trim().to_string());
        let body = field("body")
            .or_else(|| field("socket_parent_frame").map(|s| s.rsplit('/').next().unwrap_or("").to_string()))
            .ok_or_else(|| format!("{file}: marker {name} has no body"))?;
        let loc = field("location").ok_or_else(|| format!("{file}: marker {name} has no location"))?;
        let v: Vec<f64> = loc
            .split_whitespace()
            .map(|t| t.parse::<f64>().map_err(|_| format!("{file}: marker {name}: \"{t}\" is not a number")))
            .collect::<Result<_, _>>()?;
        if v.len() != 3 {
            return Err(format!("{file}: marker {name}: location needs 3 numbers"));
        }
        out.push(Marker { name, body, location: Vec3::new(v[0], v[1], v[2]) });
    }
    if out.is_empty() {
        return Err(format!("{file}: no <Marker> elements"));
    }
    Ok(out)
}
