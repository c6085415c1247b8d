//! Reading plotters' SVG text in tests: elements, attributes, polyline points.

/// The value of an SVG attribute inside one element's text.
pub fn attr<'a>(element: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = element.find(&key)? + key.len();
    element[start..].find('"').map(|end| &element[start..start + end])
}

/// Every element `<tag ...>` of an SVG, as its text, in drawing order.
pub fn elements<'a>(svg: &'a str, tag: &str) -> Vec<&'a str> {
    let open = format!("<{tag} ");
    svg.match_indices(&open).map(|(i, _)| &svg[i..i + svg[i..].find('>').expect("closed")]).collect()
}

/// A polyline's points, in SVG px.
pub fn points(element: &str) -> Vec<(f64, f64)> {
    attr(element, "points")
        .expect("points")
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').expect("x,y");
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}
